//! One `f64` lane: the portable lane type, whose passes are the row-by-row
//! code on every processor.

use super::Lanes;
use glam::DVec2;

/// A plain `f64` is one lane. Its loads check their bounds (one compare a
/// row), so a pass instantiated with it is safe whatever the indices.
impl Lanes for f64 {
    type Cap = ();
    const N: usize = 1;

    #[inline(always)]
    fn cap(self) {}

    #[inline(always)]
    fn splat((): (), x: f64) -> Self {
        x
    }

    #[inline(always)]
    fn from_fn<F: Fn(usize) -> f64>((): (), f: F) -> Self {
        f(0)
    }

    #[inline(always)]
    unsafe fn load_unchecked((): (), v: &[f64], i: usize) -> Self {
        v[i]
    }

    #[inline(always)]
    unsafe fn load_pairs_unchecked((): (), v: &[DVec2], i: usize) -> (Self, Self) {
        (v[i].x, v[i].y)
    }

    #[inline(always)]
    unsafe fn load_mat2s_unchecked((): (), m: &[glam::DMat2], i: usize) -> [Self; 4] {
        m[i].to_cols_array()
    }

    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        out[0] = self;
    }

    #[inline(always)]
    fn store_pairs(x: Self, y: Self, out: &mut [DVec2]) {
        out[0] = DVec2::new(x, y);
    }

    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        f64::mul_add(self, b, c)
    }

    #[inline(always)]
    fn mul_sub(self, b: Self, c: Self) -> Self {
        f64::mul_add(self, b, -c)
    }

    #[inline(always)]
    fn neg_mul_add(self, b: Self, c: Self) -> Self {
        f64::mul_add(-self, b, c)
    }

    #[inline(always)]
    fn zero_where_non_negative(self, value: Self) -> Self {
        if self >= 0.0 {
            0.0
        } else {
            value
        }
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }

    #[inline(always)]
    fn where_below(self, bound: Self, then: Self, otherwise: Self) -> Self {
        if self < bound {
            then
        } else {
            otherwise
        }
    }

    #[inline(always)]
    fn any_below(self, bound: Self) -> bool {
        self < bound
    }

    #[inline(always)]
    fn all_non_zero(self) -> bool {
        self != 0.0
    }

    #[inline(always)]
    fn all_finite(values: &[Self]) -> bool {
        values.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_lane_rounds_and_selects_as_f64() {
        let (a, b, c) = (1.0 + 2f64.powi(-30), 1.0 + 2f64.powi(-30), -1.0);
        assert_eq!(Lanes::mul_add(a, b, c), a.mul_add(b, c));
        assert_ne!(Lanes::mul_add(a, b, c), a * b + c);
        assert_eq!(Lanes::mul_sub(a, b, -c), a.mul_add(b, c));
        assert_eq!(Lanes::neg_mul_add(a, b, -c), (-a).mul_add(b, -c));
        assert_eq!(
            Lanes::neg_mul_add(0.0, 1.0, -0.0).to_bits(),
            (-0.0f64).to_bits()
        );
        assert_eq!((-1.0f64).zero_where_non_negative(5.0), 5.0);
        assert_eq!(f64::NAN.zero_where_non_negative(5.0), 5.0);
        assert_eq!(0.0f64.zero_where_non_negative(5.0), 0.0);
        assert_eq!(f64::NAN.where_below(1.0, 2.0, 3.0), 3.0);
        assert_eq!(0.5f64.where_below(1.0, 2.0, 3.0), 2.0);
        assert!(!f64::NAN.any_below(1.0));
        assert!(f64::NAN.all_non_zero() && !(-0.0f64).all_non_zero());
        assert!(<f64 as Lanes>::all_finite(&[1.0, -1e300]));
        assert!(!<f64 as Lanes>::all_finite(&[1.0, f64::INFINITY]));
        let mut out = [DVec2::ZERO; 2];
        f64::store_pairs(1.0, 2.0, &mut out[1..]);
        assert_eq!(out, [DVec2::ZERO, DVec2::new(1.0, 2.0)]);
    }
}
