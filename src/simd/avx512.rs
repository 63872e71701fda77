//! Eight `f64` lanes in one AVX-512 register, for the pair sums that take
//! two blocks of rows at once. As in the `avx2` module, every method is
//! `#[inline(always)]` and may only run on a processor that has AVX-512F
//! (and AVX-512VL, which the build that uses it enables).

use super::avx2::{lane_arithmetic, Avx2};
use super::Lanes;
use glam::DVec2;
use std::arch::x86_64::*;

/// Proof that the processor has AVX2, FMA, AVX-512F and AVX-512VL: the
/// capability eight-lane values are made with. Only [`Avx512::detect`]
/// makes one.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx512(());

impl Avx512 {
    /// The capability, where the processor has AVX2, FMA, AVX-512F and
    /// AVX-512VL (never with the `portable` feature).
    pub(crate) fn detect() -> Option<Self> {
        use std::arch::is_x86_feature_detected as has;
        Avx2::detect()?;
        (has!("avx512f") && has!("avx512vl")).then_some(Avx512(()))
    }

    /// The four-lane capability, which this one includes.
    pub(crate) fn avx2(self) -> Avx2 {
        // SAFETY: an `Avx512` exists only where AVX2 and FMA were found.
        unsafe { Avx2::new_unchecked() }
    }
}

/// Eight `f64` lanes in one AVX-512 register.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F64x8(__m512d);

// SAFETY (for every `unsafe` block below that calls intrinsics): they need
// AVX-512F and AVX-512VL, which a value of this type or an `Avx512` proves
// the processor has; the pointers read are derived from references to at
// least as many elements as are read.

impl F64x8 {
    /// Lanes `lo` then `hi`.
    #[inline(always)]
    pub(crate) fn join(_: Avx512, lo: &[f64; 4], hi: &[f64; 4]) -> Self {
        unsafe {
            let a = _mm256_loadu_pd(lo.as_ptr());
            let b = _mm256_loadu_pd(hi.as_ptr());
            Self(_mm512_insertf64x4::<1>(_mm512_castpd256_pd512(a), b))
        }
    }

    /// Lanes `v[i..i + 4]` then `v[k..k + 4]`, without bounds checks.
    ///
    /// # Safety
    /// `i + 4 <= v.len()` and `k + 4 <= v.len()`.
    #[inline(always)]
    pub(crate) unsafe fn load_two_unchecked(_: Avx512, v: &[f64], i: usize, k: usize) -> Self {
        debug_assert!(i + 4 <= v.len() && k + 4 <= v.len());
        unsafe {
            let a = _mm256_loadu_pd(v.as_ptr().add(i));
            let b = _mm256_loadu_pd(v.as_ptr().add(k));
            Self(_mm512_insertf64x4::<1>(_mm512_castpd256_pd512(a), b))
        }
    }

    /// Lanes `v[idx[l]]`, without bounds checks.
    ///
    /// # Safety
    /// Every index in `idx` is below `v.len()`.
    #[inline(always)]
    pub(crate) unsafe fn gather_unchecked(_: Avx512, v: &[f64], idx: __m256i) -> Self {
        unsafe { Self(_mm512_i32gather_pd::<8>(idx, v.as_ptr())) }
    }

    /// The x components (even entries) and the y components (odd
    /// entries) of eight vectors stored `a` (the first four) then `b`.
    #[inline(always)]
    fn deinterleave(_: Avx512, a: __m512d, b: __m512d) -> (Self, Self) {
        unsafe {
            let even = _mm512_set_epi64(14, 12, 10, 8, 6, 4, 2, 0);
            let odd = _mm512_set_epi64(15, 13, 11, 9, 7, 5, 3, 1);
            (
                Self(_mm512_permutex2var_pd(a, even, b)),
                Self(_mm512_permutex2var_pd(a, odd, b)),
            )
        }
    }

    /// The x and y components of `v[i..i + 4]` then `v[k..k + 4]`,
    /// without bounds checks.
    ///
    /// # Safety
    /// `i + 4 <= v.len()` and `k + 4 <= v.len()`.
    #[inline(always)]
    pub(crate) unsafe fn load_two_pairs_unchecked(
        cap: Avx512,
        v: &[DVec2],
        i: usize,
        k: usize,
    ) -> (Self, Self) {
        debug_assert!(i + 4 <= v.len() && k + 4 <= v.len());
        unsafe {
            let a = _mm512_loadu_pd(v.as_ptr().add(i) as *const f64);
            let b = _mm512_loadu_pd(v.as_ptr().add(k) as *const f64);
            Self::deinterleave(cap, a, b)
        }
    }

    /// The x and y components of `v[idx[l]]`, without bounds checks.
    ///
    /// # Safety
    /// Every index in `idx` is below `v.len()`, and below 2³⁰ (it is
    /// doubled as an `i32`).
    #[inline(always)]
    pub(crate) unsafe fn gather_pairs_unchecked(
        _: Avx512,
        v: &[DVec2],
        idx: __m256i,
    ) -> (Self, Self) {
        unsafe {
            let at = _mm256_slli_epi32::<1>(idx);
            let p = v.as_ptr() as *const f64;
            (
                Self(_mm512_i32gather_pd::<8>(at, p)),
                Self(_mm512_i32gather_pd::<8>(at, p.add(1))),
            )
        }
    }
}

impl Lanes for F64x8 {
    type Cap = Avx512;
    const N: usize = 8;

    #[inline(always)]
    fn cap(self) -> Avx512 {
        // A value exists only where an `Avx512` was given.
        Avx512(())
    }

    #[inline(always)]
    fn from_fn<F: Fn(usize) -> f64>(_: Avx512, f: F) -> Self {
        unsafe {
            Self(_mm512_set_pd(
                f(7),
                f(6),
                f(5),
                f(4),
                f(3),
                f(2),
                f(1),
                f(0),
            ))
        }
    }

    #[inline(always)]
    fn all_non_zero(self) -> bool {
        unsafe { _mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(self.0, _mm512_setzero_pd()) == 0xff }
    }

    #[inline(always)]
    fn splat(_: Avx512, x: f64) -> Self {
        unsafe { Self(_mm512_set1_pd(x)) }
    }

    #[inline(always)]
    unsafe fn load_unchecked(_: Avx512, v: &[f64], i: usize) -> Self {
        debug_assert!(i + 8 <= v.len());
        unsafe { Self(_mm512_loadu_pd(v.as_ptr().add(i))) }
    }

    #[inline(always)]
    unsafe fn load_pairs_unchecked(cap: Avx512, v: &[DVec2], i: usize) -> (Self, Self) {
        // SAFETY: the caller's contract: `v[i..i + 4]` and `v[i + 4..i +
        // 8]`.
        unsafe { Self::load_two_pairs_unchecked(cap, v, i, i + 4) }
    }

    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        assert!(out.len() >= 8);
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) }
    }

    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        unsafe { Self(_mm512_fmadd_pd(self.0, b.0, c.0)) }
    }

    #[inline(always)]
    fn mul_sub(self, b: Self, c: Self) -> Self {
        unsafe { Self(_mm512_fmsub_pd(self.0, b.0, c.0)) }
    }

    #[inline(always)]
    fn neg_mul_add(self, b: Self, c: Self) -> Self {
        unsafe { Self(_mm512_fnmadd_pd(self.0, b.0, c.0)) }
    }

    #[inline(always)]
    fn store_pairs(x: Self, y: Self, out: &mut [DVec2]) {
        assert!(out.len() >= 8);
        unsafe {
            // (x0 y0 … x3 y3), (x4 y4 … x7 y7).
            let lo = _mm512_set_epi64(11, 3, 10, 2, 9, 1, 8, 0);
            let hi = _mm512_set_epi64(15, 7, 14, 6, 13, 5, 12, 4);
            let p = out.as_mut_ptr() as *mut f64;
            _mm512_storeu_pd(p, _mm512_permutex2var_pd(x.0, lo, y.0));
            _mm512_storeu_pd(p.add(8), _mm512_permutex2var_pd(x.0, hi, y.0));
        }
    }

    #[inline(always)]
    fn zero_where_non_negative(self, value: Self) -> Self {
        unsafe {
            // Not (x >= 0), unordered: true for negative x and for NaN.
            let keep = _mm512_cmp_pd_mask::<_CMP_NGE_UQ>(self.0, _mm512_setzero_pd());
            Self(_mm512_maskz_mov_pd(keep, value.0))
        }
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        unsafe { Self(_mm512_sqrt_pd(self.0)) }
    }

    #[inline(always)]
    fn where_below(self, bound: Self, then: Self, otherwise: Self) -> Self {
        unsafe {
            let lt = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, bound.0);
            Self(_mm512_mask_blend_pd(lt, otherwise.0, then.0))
        }
    }

    #[inline(always)]
    fn any_below(self, bound: Self) -> bool {
        unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, bound.0) != 0 }
    }
}

lane_arithmetic!(F64x8: _mm512_add_pd, _mm512_sub_pd, _mm512_mul_pd, _mm512_div_pd);
