//! Symmetric second-order tensors for plane problems.
//!
//! Plane strain and plane stress are two-dimensional in the plane but not out
//! of it: plane strain has `σ_zz = ν (σ_xx + σ_yy)`, plane stress has
//! `ε_zz ≠ 0`. [`SymTensor2`] therefore keeps the in-plane components
//! `xx, yy, xy` and the out-of-plane normal component `zz` (the shear
//! components `xz, yz` vanish in both states).

use glam::{DMat2, DVec2};
use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A symmetric tensor `[[xx, xy, 0], [xy, yy, 0], [0, 0, zz]]`.
///
/// Used for stress (Pa), strain (dimensionless) and strain rate (1/s); the
/// unit is that of the quantity it holds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SymTensor2 {
    /// In-plane normal component along x.
    pub xx: f64,
    /// In-plane normal component along y.
    pub yy: f64,
    /// In-plane shear component (tensor, not engineering, shear).
    pub xy: f64,
    /// Out-of-plane normal component.
    pub zz: f64,
}

/// In-plane principal values and the direction of the larger one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Principal2 {
    /// Larger in-plane principal value (same unit as the tensor).
    pub max: f64,
    /// Smaller in-plane principal value (same unit as the tensor).
    pub min: f64,
    /// Angle (rad) from the x axis to the direction of `max`, in `(-π/2, π/2]`.
    pub angle: f64,
}

impl Principal2 {
    /// Unit vector along the direction of the larger principal value.
    pub fn max_direction(&self) -> DVec2 {
        DVec2::new(self.angle.cos(), self.angle.sin())
    }

    /// Unit vector along the direction of the smaller principal value.
    pub fn min_direction(&self) -> DVec2 {
        DVec2::new(-self.angle.sin(), self.angle.cos())
    }
}

impl SymTensor2 {
    /// The zero tensor.
    pub const ZERO: Self = Self {
        xx: 0.0,
        yy: 0.0,
        xy: 0.0,
        zz: 0.0,
    };

    /// The identity tensor (`zz = 1` too).
    pub const IDENTITY: Self = Self {
        xx: 1.0,
        yy: 1.0,
        xy: 0.0,
        zz: 1.0,
    };

    /// Builds a tensor from its four independent components.
    pub const fn new(xx: f64, yy: f64, xy: f64, zz: f64) -> Self {
        Self { xx, yy, xy, zz }
    }

    /// The symmetric part of an in-plane matrix, with the given `zz`.
    pub fn from_mat2_sym(m: DMat2, zz: f64) -> Self {
        Self {
            xx: m.x_axis.x,
            yy: m.y_axis.y,
            xy: 0.5 * (m.y_axis.x + m.x_axis.y),
            zz,
        }
    }

    /// Rebuilds a tensor from in-plane principal values, the angle (rad) of
    /// the first one, and `zz`.
    pub fn from_principal(max: f64, min: f64, angle: f64, zz: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self {
            xx: max * c * c + min * s * s,
            yy: max * s * s + min * c * c,
            xy: (max - min) * s * c,
            zz,
        }
    }

    /// The in-plane block as a `glam` matrix (column-major).
    pub fn to_mat2(&self) -> DMat2 {
        DMat2::from_cols(DVec2::new(self.xx, self.xy), DVec2::new(self.xy, self.yy))
    }

    /// Full trace `xx + yy + zz`.
    pub fn trace(&self) -> f64 {
        self.xx + self.yy + self.zz
    }

    /// In-plane trace `xx + yy`.
    pub fn trace_in_plane(&self) -> f64 {
        self.xx + self.yy
    }

    /// Deviatoric part, `A - ⅓ tr(A) I` (three-dimensional trace).
    pub fn deviatoric(&self) -> Self {
        let m = self.trace() / 3.0;
        Self {
            xx: self.xx - m,
            yy: self.yy - m,
            xy: self.xy,
            zz: self.zz - m,
        }
    }

    /// Double contraction `A : B` (three-dimensional, shear counted twice).
    pub fn double_dot(&self, other: &Self) -> f64 {
        self.xx * other.xx + self.yy * other.yy + 2.0 * self.xy * other.xy + self.zz * other.zz
    }

    /// Second invariant of the deviator, `J2 = ½ s : s`.
    pub fn j2(&self) -> f64 {
        let s = self.deviatoric();
        0.5 * s.double_dot(&s)
    }

    /// Von Mises equivalent value `sqrt(3 J2)` (for stress: Pa).
    pub fn von_mises(&self) -> f64 {
        (3.0 * self.j2()).sqrt()
    }

    /// In-plane tensor–vector product `A · v` (the `zz` part does not act on
    /// in-plane vectors).
    pub fn dot_vec(&self, v: DVec2) -> DVec2 {
        DVec2::new(self.xx * v.x + self.xy * v.y, self.xy * v.x + self.yy * v.y)
    }

    /// Maps the in-plane principal values through `f`, keeping the
    /// principal directions: `f(σ1) P1 + f(σ2) P2` with the spectral
    /// projections `P1 = (σ - σ2 I)/(σ1 - σ2)`, `P2 = I - P1`, found without
    /// angles; `zz` becomes `zz`. Equal principal values give `f(σ1) I`.
    pub fn map_principal(&self, f: impl Fn(f64) -> f64, zz: f64) -> Self {
        let centre = 0.5 * (self.xx + self.yy);
        let radius = (0.5 * (self.xx - self.yy)).hypot(self.xy);
        let (s1, s2) = (centre + radius, centre - radius);
        let (f1, f2) = (f(s1), f(s2));
        if radius <= 1e-14 * centre.abs() || radius.is_nan() || f1 == f2 {
            return Self::new(f1, f1, 0.0, zz);
        }
        let k = (f1 - f2) / (2.0 * radius);
        Self::new(
            f2 + k * (self.xx - s2),
            f2 + k * (self.yy - s2),
            k * self.xy,
            zz,
        )
    }

    /// In-plane principal values and the direction of the larger one.
    pub fn principal(&self) -> Principal2 {
        let centre = 0.5 * (self.xx + self.yy);
        let half_diff = 0.5 * (self.xx - self.yy);
        let radius = half_diff.hypot(self.xy);
        let mut angle = 0.5 * self.xy.atan2(half_diff);
        if angle <= -std::f64::consts::FRAC_PI_2 {
            angle += std::f64::consts::PI;
        }
        Principal2 {
            max: centre + radius,
            min: centre - radius,
            angle,
        }
    }

    /// All three principal values (in-plane pair and `zz`), largest first.
    pub fn principal_values_3d(&self) -> [f64; 3] {
        let p = self.principal();
        let mut v = [p.max, p.min, self.zz];
        v.sort_by(|a, b| b.total_cmp(a));
        v
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.xx.is_finite() && self.yy.is_finite() && self.xy.is_finite() && self.zz.is_finite()
    }
}

impl Add for SymTensor2 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(
            self.xx + o.xx,
            self.yy + o.yy,
            self.xy + o.xy,
            self.zz + o.zz,
        )
    }
}

impl Sub for SymTensor2 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(
            self.xx - o.xx,
            self.yy - o.yy,
            self.xy - o.xy,
            self.zz - o.zz,
        )
    }
}

impl Neg for SymTensor2 {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.xx, -self.yy, -self.xy, -self.zz)
    }
}

impl Mul<f64> for SymTensor2 {
    type Output = Self;
    fn mul(self, s: f64) -> Self {
        Self::new(self.xx * s, self.yy * s, self.xy * s, self.zz * s)
    }
}

impl Mul<SymTensor2> for f64 {
    type Output = SymTensor2;
    fn mul(self, t: SymTensor2) -> SymTensor2 {
        t * self
    }
}

impl AddAssign for SymTensor2 {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl SubAssign for SymTensor2 {
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_principal_equals_the_rotation_through_principal_axes() {
        let f = |v: f64| if v > 0.0 { -0.3 * v } else { 0.0 };
        for (k, t) in [
            SymTensor2::new(2.0, -1.0, 0.7, 0.3),
            SymTensor2::new(-1.0, -2.0, 0.3, 0.0),
            SymTensor2::new(1.0, 3.0, -2.0, 0.0),
            SymTensor2::new(1.5, 1.5, 0.0, 0.0),
            SymTensor2::new(0.0, 0.0, 1e-9, 0.0),
        ]
        .iter()
        .enumerate()
        {
            let p = t.principal();
            let expected = SymTensor2::from_principal(f(p.max), f(p.min), p.angle, 0.0);
            let got = t.map_principal(f, 0.0);
            let scale = 1e-12 * (1.0 + t.xx.abs() + t.yy.abs() + t.xy.abs());
            for (a, b) in [
                (got.xx, expected.xx),
                (got.yy, expected.yy),
                (got.xy, expected.xy),
            ] {
                assert!((a - b).abs() < scale, "case {k}: {got:?} vs {expected:?}");
            }
        }
    }
    use approx::assert_relative_eq;

    #[test]
    fn principal_values_of_pure_shear() {
        let t = SymTensor2::new(0.0, 0.0, 2.0, 0.0);
        let p = t.principal();
        assert_relative_eq!(p.max, 2.0, epsilon = 1e-14);
        assert_relative_eq!(p.min, -2.0, epsilon = 1e-14);
        assert_relative_eq!(p.angle, std::f64::consts::FRAC_PI_4, epsilon = 1e-14);
    }

    #[test]
    fn principal_round_trip_and_eigenvectors() {
        let t = SymTensor2::new(3.0, -1.5, 0.7, 0.4);
        let p = t.principal();
        let back = SymTensor2::from_principal(p.max, p.min, p.angle, t.zz);
        assert_relative_eq!(back.xx, t.xx, epsilon = 1e-13);
        assert_relative_eq!(back.yy, t.yy, epsilon = 1e-13);
        assert_relative_eq!(back.xy, t.xy, epsilon = 1e-13);
        let e1 = p.max_direction();
        let e2 = p.min_direction();
        assert!((t.dot_vec(e1) - p.max * e1).length() < 1e-13);
        assert!((t.dot_vec(e2) - p.min * e2).length() < 1e-13);
        assert_relative_eq!(p.max + p.min, t.trace_in_plane(), epsilon = 1e-13);
    }

    #[test]
    fn principal_of_diagonal_with_yy_larger() {
        let p = SymTensor2::new(-1.0, 5.0, 0.0, 0.0).principal();
        assert_eq!(p.max, 5.0);
        assert_eq!(p.min, -1.0);
        assert_relative_eq!(p.max_direction().y.abs(), 1.0, epsilon = 1e-14);
    }

    #[test]
    fn three_d_principal_values_sorted() {
        let v = SymTensor2::new(1.0, 2.0, 0.0, 7.0).principal_values_3d();
        assert_eq!(v, [7.0, 2.0, 1.0]);
    }

    #[test]
    fn deviator_is_traceless_and_von_mises_of_uniaxial() {
        let s = SymTensor2::new(10.0, 0.0, 0.0, 0.0);
        assert_relative_eq!(s.deviatoric().trace(), 0.0, epsilon = 1e-14);
        assert_relative_eq!(s.von_mises(), 10.0, epsilon = 1e-12);
    }
}
