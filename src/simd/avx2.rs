//! Four `f64` lanes in one AVX register, for the lane-parallel pair sums.
//!
//! IEEE add, subtract, multiply and divide are offered, and the fused
//! multiply–add only as a method of its own ([`F64x4::mul_add`], as
//! `f64::mul_add`), so a sum written lane-wise with [`F64x4`] rounds
//! exactly as the same sum written with scalars. Every method is
//! `#[inline(always)]`: it is meant to be inlined into a function compiled
//! with `#[target_feature(enable = "avx2,fma")]`. Every constructor takes
//! an [`Avx2`], which exists only on a processor with AVX2 and FMA, and
//! every other method a value made with one, so none can run elsewhere.

use super::Lanes;
use glam::{DMat2, DVec2};
use std::arch::x86_64::*;

/// Proof that the processor has AVX2 and FMA: the capability four-lane
/// values are made with. Only [`Avx2::detect`] and
/// [`Avx512::avx2`](super::Avx512::avx2) make one.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx2(());

impl Avx2 {
    /// The capability, where the processor has AVX2 and FMA (never with
    /// the `portable` feature).
    pub(crate) fn detect() -> Option<Self> {
        #[cfg(not(feature = "portable"))]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx2") && has!("fma") {
                return Some(Avx2(()));
            }
        }
        None
    }

    /// The capability, given that the processor has AVX2 and FMA.
    ///
    /// # Safety
    /// The processor has AVX2 and FMA.
    pub(super) unsafe fn new_unchecked() -> Self {
        Avx2(())
    }
}

/// Four `f64` lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F64x4(__m256d);

// SAFETY (for every `unsafe` block below): the intrinsics need AVX2 and
// FMA, which a value of these types or an `Avx2` proves the processor has;
// the pointers read are derived from references to at least as many
// elements as are read.

impl F64x4 {
    /// All lanes `x`.
    #[inline(always)]
    pub(crate) fn splat(_: Avx2, x: f64) -> Self {
        unsafe { Self(_mm256_set1_pd(x)) }
    }

    /// All lanes zero.
    #[inline(always)]
    pub(crate) fn zero(_: Avx2) -> Self {
        unsafe { Self(_mm256_setzero_pd()) }
    }

    /// Lanes `[v[0], v[1], v[2], v[3]]`.
    #[inline(always)]
    pub(crate) fn load(_: Avx2, v: &[f64]) -> Self {
        assert!(v.len() >= 4);
        unsafe { Self(_mm256_loadu_pd(v.as_ptr())) }
    }

    /// Lanes `v[i..i + 4]`, without a bounds check.
    ///
    /// # Safety
    /// `i + 4 <= v.len()`.
    #[inline(always)]
    pub(crate) unsafe fn load_unchecked(_: Avx2, v: &[f64], i: usize) -> Self {
        debug_assert!(i + 4 <= v.len());
        unsafe { Self(_mm256_loadu_pd(v.as_ptr().add(i))) }
    }

    /// Lanes `[v[idx[0]], …, v[idx[3]]]`, without bounds checks.
    ///
    /// # Safety
    /// Every `idx[l] < v.len()`.
    #[inline(always)]
    pub(crate) unsafe fn gather_unchecked(cap: Avx2, v: &[f64], idx: [usize; 4]) -> Self {
        debug_assert!(idx.iter().all(|&i| i < v.len()));
        unsafe { Self::from_fn(cap, |l| *v.get_unchecked(idx[l])) }
    }

    /// Lanes `[f(0), f(1), f(2), f(3)]`.
    #[inline(always)]
    pub(crate) fn from_fn<F: Fn(usize) -> f64>(_: Avx2, f: F) -> Self {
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

    /// `self · b + c` with one rounding, lane by lane: `f64::mul_add`.
    /// Needs FMA.
    #[inline(always)]
    pub(crate) fn mul_add(self, b: Self, c: Self) -> Self {
        unsafe { Self(_mm256_fmadd_pd(self.0, b.0, c.0)) }
    }

    /// `self · b - c` with one rounding, lane by lane: `f64::mul_add` of
    /// `-c`. Needs FMA.
    #[inline(always)]
    pub(crate) fn mul_sub(self, b: Self, c: Self) -> Self {
        unsafe { Self(_mm256_fmsub_pd(self.0, b.0, c.0)) }
    }

    /// `c - self · b` with one rounding, lane by lane: `f64::mul_add` of
    /// `-self`. Needs FMA.
    #[inline(always)]
    pub(crate) fn neg_mul_add(self, b: Self, c: Self) -> Self {
        unsafe { Self(_mm256_fnmadd_pd(self.0, b.0, c.0)) }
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

    /// Whether `self < bound` in some lane (ordered, so NaN fails the
    /// test).
    #[inline(always)]
    pub(crate) fn any_below(self, bound: Self) -> bool {
        unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, bound.0)) != 0 }
    }

    /// Stores the lanes in `out[0..4]`.
    #[inline(always)]
    pub(crate) fn store(self, out: &mut [f64]) {
        assert!(out.len() >= 4);
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) }
    }

    /// Whether every lane of every value in `values` is finite.
    #[inline(always)]
    pub(crate) fn all_finite(values: &[F64x4]) -> bool {
        // x · 0 is ±0 for finite x and NaN for infinite or NaN x.
        let Some(first) = values.first() else {
            return true;
        };
        let zero = F64x4::zero(first.cap());
        let mut acc = zero;
        for &v in values {
            acc += v * zero;
        }
        unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_EQ_OQ>(acc.0, zero.0)) == 0b1111 }
    }

    /// Whether every lane is `!= 0.0` (NaN included, as `f64`'s `!=`).
    #[inline(always)]
    pub(crate) fn all_non_zero(self) -> bool {
        unsafe {
            let ne = _mm256_cmp_pd::<_CMP_NEQ_UQ>(self.0, _mm256_setzero_pd());
            _mm256_movemask_pd(ne) == 0b1111
        }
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

/// IEEE `+ - * /` and `+=` for a lane type `$t` wrapping one register,
/// from the lane-wise intrinsics `$add`, `$sub`, `$mul` and `$div` (the
/// four- and eight-lane types share it).
macro_rules! lane_arithmetic {
    ($t:ty: $add:ident, $sub:ident, $mul:ident, $div:ident) => {
        lane_arithmetic!(@op $t, Add, add, $add);
        lane_arithmetic!(@op $t, Sub, sub, $sub);
        lane_arithmetic!(@op $t, Mul, mul, $mul);
        lane_arithmetic!(@op $t, Div, div, $div);

        impl std::ops::AddAssign for $t {
            #[inline(always)]
            fn add_assign(&mut self, o: Self) {
                *self = *self + o;
            }
        }
    };
    (@op $t:ty, $op:ident, $method:ident, $f:ident) => {
        impl std::ops::$op for $t {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                unsafe { Self($f(self.0, o.0)) }
            }
        }
    };
}
pub(crate) use lane_arithmetic;

lane_arithmetic!(F64x4: _mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd, _mm256_div_pd);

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
    pub(crate) fn load(_: Avx2, v: &[DVec2]) -> Self {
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
    pub(crate) unsafe fn gather_unchecked(cap: Avx2, v: &[DVec2], idx: [usize; 4]) -> Self {
        debug_assert!(idx.iter().all(|&i| i < v.len()));
        let at = |l: usize| unsafe { *v.get_unchecked(idx[l]) };
        let (a, b, c, d) = (at(0), at(1), at(2), at(3));
        Self {
            x: F64x4::from_fn(cap, |l| [a.x, b.x, c.x, d.x][l]),
            y: F64x4::from_fn(cap, |l| [a.y, b.y, c.y, d.y][l]),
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

impl Lanes for F64x4 {
    type Cap = Avx2;
    const N: usize = 4;

    #[inline(always)]
    fn cap(self) -> Avx2 {
        // SAFETY: a value exists only where an `Avx2` was given.
        unsafe { Avx2::new_unchecked() }
    }

    #[inline(always)]
    fn splat(cap: Avx2, x: f64) -> Self {
        F64x4::splat(cap, x)
    }

    #[inline(always)]
    fn from_fn<F: Fn(usize) -> f64>(cap: Avx2, f: F) -> Self {
        F64x4::from_fn(cap, f)
    }

    #[inline(always)]
    unsafe fn load_mat2s_unchecked(_: Avx2, m: &[DMat2], i: usize) -> [Self; 4] {
        debug_assert!(i + 4 <= m.len());
        // SAFETY: the caller's contract: `m[i..i + 4]`, 16 values.
        unsafe {
            let p = m.as_ptr().add(i) as *const f64;
            // (a0 a1 c0 c1), (b0 b1 d0 d1), (a2 a3 c2 c3), (b2 b3 d2 d3)
            // for matrices a, b, c, d as glam lays them out.
            let e: [__m256d; 4] = std::array::from_fn(|l| _mm256_loadu_pd(p.add(4 * l)));
            let l01 = _mm256_unpacklo_pd(e[0], e[1]);
            let h01 = _mm256_unpackhi_pd(e[0], e[1]);
            let l23 = _mm256_unpacklo_pd(e[2], e[3]);
            let h23 = _mm256_unpackhi_pd(e[2], e[3]);
            [
                F64x4(_mm256_permute2f128_pd::<0x20>(l01, l23)),
                F64x4(_mm256_permute2f128_pd::<0x20>(h01, h23)),
                F64x4(_mm256_permute2f128_pd::<0x31>(l01, l23)),
                F64x4(_mm256_permute2f128_pd::<0x31>(h01, h23)),
            ]
        }
    }

    #[inline(always)]
    unsafe fn load_unchecked(cap: Avx2, v: &[f64], i: usize) -> Self {
        // SAFETY: the caller's contract.
        unsafe { F64x4::load_unchecked(cap, v, i) }
    }

    #[inline(always)]
    unsafe fn load_pairs_unchecked(cap: Avx2, v: &[DVec2], i: usize) -> (Self, Self) {
        debug_assert!(i + 4 <= v.len());
        // SAFETY: the caller's contract.
        let p = Vec2x4::load(cap, unsafe { v.get_unchecked(i..i + 4) });
        (p.x, p.y)
    }

    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        F64x4::store(self, out)
    }

    #[inline(always)]
    fn store_pairs(x: Self, y: Self, out: &mut [DVec2]) {
        Vec2x4 { x, y }.store(out)
    }

    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        F64x4::mul_add(self, b, c)
    }

    #[inline(always)]
    fn mul_sub(self, b: Self, c: Self) -> Self {
        F64x4::mul_sub(self, b, c)
    }

    #[inline(always)]
    fn neg_mul_add(self, b: Self, c: Self) -> Self {
        F64x4::neg_mul_add(self, b, c)
    }

    #[inline(always)]
    fn zero_where_non_negative(self, value: Self) -> Self {
        F64x4::zero_where_non_negative(self, value)
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        F64x4::sqrt(self)
    }

    #[inline(always)]
    fn where_below(self, bound: Self, then: Self, otherwise: Self) -> Self {
        F64x4::where_below(self, bound, then, otherwise)
    }

    #[inline(always)]
    fn any_below(self, bound: Self) -> bool {
        F64x4::any_below(self, bound)
    }

    #[inline(always)]
    fn all_non_zero(self) -> bool {
        F64x4::all_non_zero(self)
    }

    #[inline(always)]
    fn all_finite(values: &[Self]) -> bool {
        F64x4::all_finite(values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[target_feature(enable = "avx2,fma")]
    fn check_layouts(cap: Avx2) {
        let v: Vec<DVec2> = (0..6)
            .map(|i| DVec2::new(i as f64, 10.0 + i as f64))
            .collect();
        let a = Vec2x4::load(cap, &v[1..]).to_array();
        // SAFETY: the indices are in bounds.
        let b = unsafe { Vec2x4::gather_unchecked(cap, &v, [1, 2, 3, 4]) }.to_array();
        assert_eq!(a, [v[1], v[2], v[3], v[4]]);
        assert_eq!(a, b);
        // Matrices in four lanes round as glam's, bit for bit.
        crate::simd::mat2::tests::check::<F64x4>(cap);

        let x = F64x4::from_fn(cap, |l| [-1.0, 0.0, 2.0, f64::NAN][l]);
        let z = x.zero_where_non_negative(F64x4::splat(cap, 5.0)).to_array();
        assert_eq!(z, [5.0, 0.0, 0.0, 5.0]);
        let finite = F64x4::from_fn(cap, |l| [-1.0, 0.0, 2.0, 1e300][l]);
        assert!(F64x4::all_finite(&[
            finite,
            finite * F64x4::splat(cap, 1e-10)
        ]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let y = F64x4::from_fn(cap, |l| if l == 2 { bad } else { 1.0 });
            assert!(!F64x4::all_finite(&[finite, y]));
        }
        assert!(!finite.all_non_zero());
        assert!(F64x4::from_fn(cap, |l| [-1.0, 3.0, f64::NAN, 1e-300][l]).all_non_zero());
        assert!(!F64x4::from_fn(cap, |l| [-1.0, 3.0, -0.0, 1.0][l]).all_non_zero());

        // The fused multiply–adds round once, as `f64::mul_add`: here
        // 1 + 2⁻³⁰ squared less 1 keeps the 2⁻⁶⁰ that a product rounded
        // first would lose.
        let e = 1.0 + 2f64.powi(-30);
        let a = [e, -3.25, 1e300, 0.1];
        let b = [e, 7.5, 1e10, 0.3];
        let c = [1.0, 0.5, f64::INFINITY, -0.03];
        let lanes = |v: [f64; 4]| F64x4::from_fn(cap, |l| v[l]);
        let (la, lb, lc) = (lanes(a), lanes(b), lanes(c));
        let fused = la.mul_add(lb, lc).to_array().map(f64::to_bits);
        let less = la.mul_sub(lb, lc).to_array().map(f64::to_bits);
        let from = la.neg_mul_add(lb, lc).to_array().map(f64::to_bits);
        for l in 0..4 {
            assert_eq!(fused[l], a[l].mul_add(b[l], c[l]).to_bits(), "lane {l}");
            assert_eq!(less[l], a[l].mul_add(b[l], -c[l]).to_bits(), "lane {l}");
            assert_eq!(from[l], (-a[l]).mul_add(b[l], c[l]).to_bits(), "lane {l}");
        }
        // c - a·b of zeros keeps the sign `f64::mul_add` gives it.
        let z = F64x4::from_fn(cap, |l| [0.0, -0.0, 0.0, -0.0][l]);
        let zc = F64x4::from_fn(cap, |l| [0.0, 0.0, -0.0, -0.0][l]);
        let got = z.neg_mul_add(F64x4::splat(cap, 1.0), zc).to_array();
        for l in 0..4 {
            let want = (-[0.0, -0.0, 0.0, -0.0f64][l]).mul_add(1.0, [0.0, 0.0, -0.0, -0.0][l]);
            assert_eq!(got[l].to_bits(), want.to_bits(), "zero lane {l}");
        }
        assert_ne!(e.mul_add(e, -1.0), e * e - 1.0);
    }

    #[test]
    fn lanes_match_glam() {
        if let Some(cap) = Avx2::detect() {
            // SAFETY: the processor has AVX2 and FMA (`cap`).
            unsafe { check_layouts(cap) };
        }
    }
}
