//! The cubic B-spline kernel (Monaghan & Lattanzio 1985), the seed paper's.

use super::{Dimension, Kernel};
use crate::error::{require_positive, Result};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Cubic B-spline with support `2h`:
/// `W = α (1 - 1.5 q² + 0.75 q³)` for `q = r/h < 1`,
/// `W = α 0.25 (2 - q)³` for `1 ≤ q < 2`, zero beyond;
/// `α = 2/(3h)`, `10/(7π h²)`, `1/(π h³)` in 1D, 2D, 3D.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CubicSpline {
    h: f64,
    inv_h: f64,
    norm: f64,
    dimension: Dimension,
}

impl CubicSpline {
    /// A cubic spline of smoothing length `h` (m) normalised in `dimension`.
    pub fn new(h: f64, dimension: Dimension) -> Result<Self> {
        require_positive("h", h)?;
        let norm = match dimension {
            Dimension::One => 2.0 / (3.0 * h),
            Dimension::Two => 10.0 / (7.0 * std::f64::consts::PI * h * h),
            Dimension::Three => 1.0 / (std::f64::consts::PI * h * h * h),
        };
        Ok(Self {
            h,
            inv_h: 1.0 / h,
            norm,
            dimension,
        })
    }

    /// The dimension the kernel is normalised for.
    pub fn dimension(&self) -> Dimension {
        self.dimension
    }
}

impl Kernel for CubicSpline {
    #[inline]
    fn smoothing_length(&self) -> f64 {
        self.h
    }

    #[inline]
    fn support_radius(&self) -> f64 {
        2.0 * self.h
    }

    #[inline]
    fn value(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 1.0 {
            self.norm * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            self.norm * 0.25 * t * t * t
        } else {
            0.0
        }
    }

    #[inline]
    fn derivative(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 1.0 {
            self.norm * self.inv_h * (-3.0 * q + 2.25 * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            -self.norm * self.inv_h * 0.75 * t * t
        } else {
            0.0
        }
    }

    /// Four pairs at a time in AVX2 lanes where the processor has it (the
    /// square root and the division then run four-wide), term for term as
    /// [`Kernel::value`] and [`Kernel::gradient`]; the rest pair by pair.
    #[cfg_attr(not(target_arch = "x86_64"), allow(unused_mut))]
    fn gradients_and_values(&self, x: &mut [DVec2], w: &mut [f64]) {
        let mut done = 0;
        #[cfg(target_arch = "x86_64")]
        if let Some(cap) = crate::simd::Avx2::detect() {
            // SAFETY: the processor has AVX2 and FMA (`cap`).
            done = unsafe { self.groups_avx2(cap, x, w) };
        }
        for (x, w) in x[done..].iter_mut().zip(w[done..].iter_mut()) {
            *w = self.value(x.length());
            *x = self.gradient(*x);
        }
    }
}

impl CubicSpline {
    /// [`Kernel::gradients_and_values`] for the whole groups of four pairs
    /// of `x`; returns how many pairs it did.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn groups_avx2(&self, cap: crate::simd::Avx2, x: &mut [DVec2], w: &mut [f64]) -> usize {
        use crate::simd::{F64x4, Vec2x4};
        let (one, two, zero) = (
            F64x4::splat(cap, 1.0),
            F64x4::splat(cap, 2.0),
            F64x4::zero(cap),
        );
        let (inv_h, norm) = (F64x4::splat(cap, self.inv_h), F64x4::splat(cap, self.norm));
        let (a1, a2) = (F64x4::splat(cap, 1.5), F64x4::splat(cap, 0.75));
        let outer_w = F64x4::splat(cap, self.norm * 0.25);
        let (b1, b2) = (F64x4::splat(cap, -3.0), F64x4::splat(cap, 2.25));
        let inner_d = F64x4::splat(cap, self.norm * self.inv_h);
        let outer_d = F64x4::splat(cap, -self.norm * self.inv_h * 0.75);
        let groups = x.len().min(w.len()) / 4 * 4;
        for k in (0..groups).step_by(4) {
            let s = Vec2x4::load(cap, &x[k..k + 4]);
            let r = (s.x * s.x + s.y * s.y).sqrt();
            let q = r * inv_h;
            let t = two - q;
            // `value` and `derivative`, each piece term for term.
            let value_in = norm * ((one - a1 * q * q) + a2 * q * q * q);
            let value_out = outer_w * t * t * t;
            let value = q.where_below(one, value_in, q.where_below(two, value_out, zero));
            let d_in = inner_d * (b1 * q + b2 * q * q);
            let d_out = outer_d * t * t;
            let d = q.where_below(one, d_in, q.where_below(two, d_out, zero));
            // `gradient`: x (dW/dr / r) where r > 0, zero elsewhere.
            let f = d / r;
            let g = Vec2x4 {
                x: zero.where_below(r, s.x * f, zero),
                y: zero.where_below(r, s.y * f, zero),
            };
            g.store(&mut x[k..k + 4]);
            value.store(&mut w[k..k + 4]);
        }
        groups
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::tests_common::check_kernel;

    #[test]
    fn normalised_compact_and_consistent_in_every_dimension() {
        for dim in [Dimension::One, Dimension::Two, Dimension::Three] {
            for h in [0.45, 1.0, 2.6e-3] {
                check_kernel(&CubicSpline::new(h, dim).unwrap(), dim);
            }
        }
    }

    #[test]
    fn batched_gradients_and_values_are_the_single_ones() {
        let k = CubicSpline::new(0.65, Dimension::Two).unwrap();
        // Every piece, both edges, r = 0 and a NaN; 4k + 3 pairs, so that
        // a tail is left for the pair-by-pair loop.
        let mut x: Vec<DVec2> = (0..32)
            .map(|i| DVec2::from_angle(0.7 * i as f64) * (0.05 * i as f64))
            .collect();
        x.extend([DVec2::ZERO, DVec2::new(0.65, 0.0), DVec2::new(0.0, 1.3)]);
        x.extend([
            DVec2::new(f64::NAN, 0.1),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.3, -0.2),
        ]);
        x.push(DVec2::new(-0.4, 0.5));
        assert_eq!(x.len() % 4, 3);
        let mut g = x.clone();
        let mut w = vec![0.0; x.len()];
        k.gradients_and_values(&mut g, &mut w);
        for (i, s) in x.iter().enumerate() {
            let bits = |v: DVec2| v.to_array().map(f64::to_bits);
            assert_eq!(bits(g[i]), bits(k.gradient(*s)), "gradient {i}");
            assert_eq!(w[i].to_bits(), k.value(s.length()).to_bits(), "value {i}");
        }
    }

    #[test]
    fn rejects_bad_h() {
        assert!(CubicSpline::new(0.0, Dimension::Two).is_err());
        assert!(CubicSpline::new(f64::NAN, Dimension::Two).is_err());
    }
}
