//! Four `f64` lanes in one AVX register, for the lane-parallel pair sums.
//!
//! Only IEEE add, subtract, multiply and divide are offered (no fused
//! multiply–add), so a sum written lane-wise with [`F64x4`] rounds exactly
//! as the same sum written with scalars. Every method is
//! `#[inline(always)]`: it is meant to be inlined into a function compiled
//! with `#[target_feature(enable = "avx2")]`, and it may only run on a
//! processor that has AVX2.

use glam::{DMat2, DVec2};
use std::arch::x86_64::*;
use std::ops::{Add, AddAssign, Div, Mul, Sub};

/// `v[i..i + 4]` without a bounds check, for the `load` functions below.
///
/// # Safety
/// `i + 4 <= v.len()`.
#[inline(always)]
pub(crate) unsafe fn four<T>(v: &[T], i: usize) -> &[T] {
    debug_assert!(i + 4 <= v.len());
    unsafe { v.get_unchecked(i..i + 4) }
}

/// Four `f64` lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F64x4(__m256d);

// SAFETY (for every `unsafe` block below): the intrinsics need AVX, which
// the callers check at run time (see the module documentation); the
// pointers read are derived from references to at least as many elements
// as are read.

impl F64x4 {
    /// All lanes `x`.
    #[inline(always)]
    pub(crate) fn splat(x: f64) -> Self {
        unsafe { Self(_mm256_set1_pd(x)) }
    }

    /// All lanes zero.
    #[inline(always)]
    pub(crate) fn zero() -> Self {
        unsafe { Self(_mm256_setzero_pd()) }
    }

    /// Lanes `[v[0], v[1], v[2], v[3]]`.
    #[inline(always)]
    pub(crate) fn load(v: &[f64]) -> Self {
        assert!(v.len() >= 4);
        unsafe { Self(_mm256_loadu_pd(v.as_ptr())) }
    }

    /// Lanes `[v[idx[0]], …, v[idx[3]]]`, without bounds checks.
    ///
    /// # Safety
    /// Every `idx[l] < v.len()`.
    #[inline(always)]
    pub(crate) unsafe fn gather_unchecked(v: &[f64], idx: [usize; 4]) -> Self {
        debug_assert!(idx.iter().all(|&i| i < v.len()));
        unsafe { Self::from_fn(|l| *v.get_unchecked(idx[l])) }
    }

    /// Lanes `[f(0), f(1), f(2), f(3)]`.
    #[inline(always)]
    pub(crate) fn from_fn<F: Fn(usize) -> f64>(f: F) -> Self {
        unsafe { Self(_mm256_set_pd(f(3), f(2), f(1), f(0))) }
    }

    /// The lanes as an array.
    #[inline(always)]
    pub(crate) fn to_array(self) -> [f64; 4] {
        let mut out = [0.0; 4];
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }

    /// Lane-wise square root, correctly rounded as `f64::sqrt`.
    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        unsafe { Self(_mm256_sqrt_pd(self.0)) }
    }

    /// Lane by lane: `then` where `self < bound` (ordered, so NaN fails
    /// the test), `otherwise` elsewhere; as
    /// `if x < bound { then } else { otherwise }`.
    #[inline(always)]
    pub(crate) fn where_below(self, bound: Self, then: Self, otherwise: Self) -> Self {
        unsafe {
            let lt = _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, bound.0);
            Self(_mm256_blendv_pd(otherwise.0, then.0, lt))
        }
    }

    /// Stores the lanes in `out[0..4]`.
    #[inline(always)]
    pub(crate) fn store(self, out: &mut [f64]) {
        assert!(out.len() >= 4);
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) }
    }

    /// Lane by lane: `0` where `self >= 0` (ordered, so NaN fails the
    /// test), `value` elsewhere; as `if x >= 0.0 { 0.0 } else { value }`.
    #[inline(always)]
    pub(crate) fn zero_where_non_negative(self, value: Self) -> Self {
        unsafe {
            let ge = _mm256_cmp_pd::<_CMP_GE_OQ>(self.0, _mm256_setzero_pd());
            Self(_mm256_andnot_pd(ge, value.0))
        }
    }
}

/// `impl $op for F64x4` with the lane-wise intrinsic `$f`.
macro_rules! lane_op {
    ($op:ident, $method:ident, $f:ident) => {
        impl $op for F64x4 {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                unsafe { Self($f(self.0, o.0)) }
            }
        }
    };
}

lane_op!(Add, add, _mm256_add_pd);
lane_op!(Sub, sub, _mm256_sub_pd);
lane_op!(Mul, mul, _mm256_mul_pd);
lane_op!(Div, div, _mm256_div_pd);

impl AddAssign for F64x4 {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

/// The x and y components of four vectors, one per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Vec2x4 {
    /// x components.
    pub x: F64x4,
    /// y components.
    pub y: F64x4,
}

impl Vec2x4 {
    /// `v[0..4]`, four consecutive vectors.
    #[inline(always)]
    pub(crate) fn load(v: &[DVec2]) -> Self {
        assert!(v.len() >= 4);
        unsafe {
            let p = v.as_ptr() as *const f64;
            // (x0 y0 x1 y1), (x2 y2 x3 y3).
            let a = _mm256_loadu_pd(p);
            let b = _mm256_loadu_pd(p.add(4));
            // (x0 y0 x2 y2), (x1 y1 x3 y3).
            let lo = _mm256_permute2f128_pd::<0x20>(a, b);
            let hi = _mm256_permute2f128_pd::<0x31>(a, b);
            Self {
                x: F64x4(_mm256_unpacklo_pd(lo, hi)),
                y: F64x4(_mm256_unpackhi_pd(lo, hi)),
            }
        }
    }

    /// `v[idx[0]], …, v[idx[3]]`, without bounds checks.
    ///
    /// # Safety
    /// Every `idx[l] < v.len()`.
    #[inline(always)]
    pub(crate) unsafe fn gather_unchecked(v: &[DVec2], idx: [usize; 4]) -> Self {
        debug_assert!(idx.iter().all(|&i| i < v.len()));
        let at = |l: usize| unsafe { *v.get_unchecked(idx[l]) };
        let (a, b, c, d) = (at(0), at(1), at(2), at(3));
        Self {
            x: F64x4::from_fn(|l| [a.x, b.x, c.x, d.x][l]),
            y: F64x4::from_fn(|l| [a.y, b.y, c.y, d.y][l]),
        }
    }

    /// Zero in every lane.
    #[inline(always)]
    pub(crate) fn zero() -> Self {
        Self {
            x: F64x4::zero(),
            y: F64x4::zero(),
        }
    }

    /// Stores the four vectors in `out[0..4]`.
    #[inline(always)]
    pub(crate) fn store(self, out: &mut [DVec2]) {
        out[..4].copy_from_slice(&self.to_array());
    }

    /// The four vectors.
    #[inline(always)]
    pub(crate) fn to_array(self) -> [DVec2; 4] {
        let (x, y) = (self.x.to_array(), self.y.to_array());
        std::array::from_fn(|l| DVec2::new(x[l], y[l]))
    }
}

/// Four 2×2 matrices, one per lane, entry by entry (`xx` is
/// `x_axis.x`, `xy` is `x_axis.y`, and so on, as glam stores them).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Mat2x4 {
    /// `x_axis.x`.
    pub xx: F64x4,
    /// `x_axis.y`.
    pub xy: F64x4,
    /// `y_axis.x`.
    pub yx: F64x4,
    /// `y_axis.y`.
    pub yy: F64x4,
}

impl Mat2x4 {
    /// From four matrices, each as glam lays it out in memory.
    #[inline(always)]
    fn transpose(m: [__m256d; 4]) -> Self {
        unsafe {
            // (a0 a1 c0 c1), (b0 b1 d0 d1), (a2 a3 c2 c3), (b2 b3 d2 d3).
            let l01 = _mm256_unpacklo_pd(m[0], m[1]);
            let h01 = _mm256_unpackhi_pd(m[0], m[1]);
            let l23 = _mm256_unpacklo_pd(m[2], m[3]);
            let h23 = _mm256_unpackhi_pd(m[2], m[3]);
            Self {
                xx: F64x4(_mm256_permute2f128_pd::<0x20>(l01, l23)),
                xy: F64x4(_mm256_permute2f128_pd::<0x20>(h01, h23)),
                yx: F64x4(_mm256_permute2f128_pd::<0x31>(l01, l23)),
                yy: F64x4(_mm256_permute2f128_pd::<0x31>(h01, h23)),
            }
        }
    }

    /// `m[0..4]`, four consecutive matrices.
    #[inline(always)]
    pub(crate) fn load(m: &[DMat2]) -> Self {
        assert!(m.len() >= 4);
        unsafe {
            let p = m.as_ptr() as *const f64;
            Self::transpose(std::array::from_fn(|l| _mm256_loadu_pd(p.add(4 * l))))
        }
    }

    /// `m[idx[0]], …, m[idx[3]]`, without bounds checks.
    ///
    /// # Safety
    /// Every `idx[l] < m.len()`.
    #[inline(always)]
    pub(crate) unsafe fn gather_unchecked(m: &[DMat2], idx: [usize; 4]) -> Self {
        debug_assert!(idx.iter().all(|&i| i < m.len()));
        let rows: [&DMat2; 4] = std::array::from_fn(|l| unsafe { m.get_unchecked(idx[l]) });
        unsafe {
            Self::transpose(std::array::from_fn(|l| {
                _mm256_loadu_pd(rows[l] as *const DMat2 as *const f64)
            }))
        }
    }

    /// `(self + o) · v`, lane by lane, rounded as glam's
    /// `(a + b) * v` is: `x = (a+b).xx v.x + (a+b).yx v.y`.
    #[inline(always)]
    pub(crate) fn sum_times(&self, o: &Self, v: Vec2x4) -> Vec2x4 {
        Vec2x4 {
            x: (self.xx + o.xx) * v.x + (self.yx + o.yx) * v.y,
            y: (self.xy + o.xy) * v.x + (self.yy + o.yy) * v.y,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[target_feature(enable = "avx2")]
    fn check_layouts() {
        let v: Vec<DVec2> = (0..6)
            .map(|i| DVec2::new(i as f64, 10.0 + i as f64))
            .collect();
        let a = Vec2x4::load(&v[1..]).to_array();
        // SAFETY: the indices are in bounds.
        let b = unsafe { Vec2x4::gather_unchecked(&v, [1, 2, 3, 4]) }.to_array();
        assert_eq!(a, [v[1], v[2], v[3], v[4]]);
        assert_eq!(a, b);
        let m: Vec<DMat2> = (0..5)
            .map(|i| DMat2::from_cols_array(&[1.0, 2.0, 3.0, 4.0].map(|e| e + 10.0 * i as f64)))
            .collect();
        let lm = Mat2x4::load(&m[1..]);
        // SAFETY: the indices are in bounds.
        let gm = unsafe { Mat2x4::gather_unchecked(&m, [4, 3, 2, 1]) };
        let g = DVec2::new(0.3, -0.7);
        let s = lm.sum_times(&gm, Vec2x4::load(&[g; 4])).to_array();
        for l in 0..4 {
            assert_eq!(s[l], (m[1 + l] + m[4 - l]) * g);
        }
        let x = F64x4::from_fn(|l| [-1.0, 0.0, 2.0, f64::NAN][l]);
        let z = x.zero_where_non_negative(F64x4::splat(5.0)).to_array();
        assert_eq!(z, [5.0, 0.0, 0.0, 5.0]);
    }

    #[test]
    fn lanes_match_glam() {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2.
            unsafe { check_layouts() };
        }
    }
}
