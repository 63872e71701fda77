//! Lanes of `f64`: the one arithmetic interface the pair and particle
//! passes are written against.
//!
//! A pass is written once, generic over a [`Lanes`] type, and computes one
//! row per lane. The lane types are:
//!
//! - `f64`, one lane: the portable path, on every processor;
//! - [`F64x4`], four lanes in one AVX register (x86-64 with AVX2 and FMA);
//! - [`F64x8`], eight lanes in one AVX-512 register (x86-64 with
//!   AVX-512F and AVX-512VL as well).
//!
//! Every operation rounds as the same `f64` operation: IEEE add, subtract,
//! multiply, divide and square root, and the fused multiply–add only where
//! a pass writes [`Lanes::mul_add`] (as `f64::mul_add`). So a pass gives
//! the same bits at every width.
//!
//! A wide lane type executes instructions that not every x86-64 processor
//! has, so making one takes a capability value ([`Lanes::Cap`]):
//! [`Avx2`] or [`Avx512`], which exist only where the processor was found
//! to have those instructions ([`Avx2::detect`], [`Avx512::detect`]). Every
//! constructor takes the capability, and an existing value hands it on
//! ([`Lanes::cap`]), so no safe function can run a wide instruction on a
//! processor without it. The methods are `#[inline(always)]` and meant to
//! be inlined into a function compiled for their instructions, which
//! `formulation::lanes::run` enters for the build a solver chose.

mod mat2;

mod scalar;

pub(crate) use mat2::LaneMat2;

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;

#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::{Avx2, F64x4, Vec2x4};
#[cfg(target_arch = "x86_64")]
pub(crate) use avx512::{Avx512, F64x8};

/// No processor of this architecture runs the four-lane type: the
/// capability has no value, so `Option<Avx2>` is always `None`.
#[cfg(not(target_arch = "x86_64"))]
#[derive(Clone, Copy, Debug)]
pub(crate) enum Avx2 {}

/// No processor of this architecture runs the eight-lane type (see
/// [`Avx2`]).
#[cfg(not(target_arch = "x86_64"))]
#[derive(Clone, Copy, Debug)]
#[allow(dead_code)]
pub(crate) enum Avx512 {}

use glam::{DMat2, DVec2};
use std::ops::{Add, AddAssign, Div, Mul, Sub};

/// `f64` lanes: the arithmetic and loads the passes share.
pub(crate) trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + AddAssign
{
    /// The proof that the processor runs this type's instructions, which
    /// every constructor takes: `()` for `f64`.
    type Cap: Copy;

    /// Number of lanes.
    const N: usize;

    /// The capability this value proves (it could not have been made
    /// without it).
    fn cap(self) -> Self::Cap;

    /// All lanes `x`.
    fn splat(cap: Self::Cap, x: f64) -> Self;

    /// Lanes `[f(0), …, f(N - 1)]`.
    fn from_fn<F: Fn(usize) -> f64>(cap: Self::Cap, f: F) -> Self;

    /// Lanes `v[i..i + N]`, without a bounds check (the one-lane type
    /// checks it).
    ///
    /// # Safety
    /// `i + N <= v.len()`.
    unsafe fn load_unchecked(cap: Self::Cap, v: &[f64], i: usize) -> Self;

    /// The x and y components of `v[i..i + N]`, as two sets of lanes,
    /// without a bounds check (the one-lane type checks it).
    ///
    /// # Safety
    /// `i + N <= v.len()`.
    unsafe fn load_pairs_unchecked(cap: Self::Cap, v: &[DVec2], i: usize) -> (Self, Self);

    /// The entries `[xx, xy, yx, yy]` (glam's order) of the matrices
    /// `m[i..i + N]`, one matrix per lane, without a bounds check (the
    /// one-lane type checks it).
    ///
    /// # Safety
    /// `i + N <= m.len()`.
    #[inline(always)]
    unsafe fn load_mat2s_unchecked(cap: Self::Cap, m: &[DMat2], i: usize) -> [Self; 4] {
        debug_assert!(i + Self::N <= m.len());
        // SAFETY: the caller's contract.
        let at = |l: usize| unsafe { m.get_unchecked(i + l).to_cols_array() };
        [0, 1, 2, 3].map(|e| Self::from_fn(cap, |l| at(l)[e]))
    }

    /// Stores the lanes in `out[0..N]`.
    fn store(self, out: &mut [f64]);

    /// Stores the vectors with x components `x` and y components `y` in
    /// `out[0..N]`, lane by lane.
    fn store_pairs(x: Self, y: Self, out: &mut [DVec2]);

    /// `self · b + c` with one rounding, lane by lane: `f64::mul_add`
    /// (a fused multiply–add; the builds that run the wide lanes enable
    /// it).
    fn mul_add(self, b: Self, c: Self) -> Self;

    /// `self · b - c` with one rounding, lane by lane: `f64::mul_add` of
    /// `-c`.
    fn mul_sub(self, b: Self, c: Self) -> Self;

    /// `c - self · b` with one rounding, lane by lane: `f64::mul_add` of
    /// `-self`.
    fn neg_mul_add(self, b: Self, c: Self) -> Self;

    /// Lane by lane: `0` where `self >= 0` (ordered, so NaN fails the
    /// test), `value` elsewhere.
    fn zero_where_non_negative(self, value: Self) -> Self;

    /// Lane-wise square root, correctly rounded as `f64::sqrt`.
    fn sqrt(self) -> Self;

    /// Lane by lane: `then` where `self < bound` (ordered, so NaN fails
    /// the test), `otherwise` elsewhere.
    fn where_below(self, bound: Self, then: Self, otherwise: Self) -> Self;

    /// Whether `self < bound` in some lane (ordered, so NaN fails the
    /// test).
    fn any_below(self, bound: Self) -> bool;

    /// Whether every lane is `!= 0.0` (NaN included, as `f64`'s `!=`).
    fn all_non_zero(self) -> bool;

    /// Whether every lane of every value in `values` is finite.
    #[inline(always)]
    fn all_finite(values: &[Self]) -> bool {
        // x · 0 is ±0 for finite x and NaN for infinite or NaN x, and a
        // sum of them is NaN where one is; `±0 < 1` holds, `NaN < 1` not.
        let Some(first) = values.first() else {
            return true;
        };
        let (zero, one) = (Self::zero(first.cap()), Self::splat(first.cap(), 1.0));
        let mut acc = zero;
        for &v in values {
            acc += v * zero;
        }
        acc.where_below(one, one, zero).all_non_zero()
    }

    /// All lanes zero.
    #[inline(always)]
    fn zero(cap: Self::Cap) -> Self {
        Self::splat(cap, 0.0)
    }
}
