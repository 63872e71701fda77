//! The few places where the library runs loops in parallel.
//!
//! Physics code writes per-particle functions; these helpers run them over
//! all particles with rayon. Every particle's value is computed by one call
//! that gathers from its neighbours in a fixed order, so results are
//! bitwise identical for any number of threads.

use rayon::prelude::*;

/// Particles per rayon task: big enough to amortise scheduling, small
/// enough to balance two to sixteen cores.
pub(crate) const MIN_LEN: usize = 512;

/// Particles per task of the `fill` helpers, which run each task as a
/// plain loop: a parallel iterator taken item by item costs more than the
/// light per-particle work of the integrators' passes.
pub(crate) const CHUNK: usize = 1024;

/// Sets `out[i] = f(i)` for every `i`, in parallel.
#[inline]
pub fn fill<T, F>(out: &mut [T], f: F)
where
    T: Send,
    F: Fn(usize) -> T + Sync + Send,
{
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
        for (r, o) in out.iter_mut().enumerate() {
            *o = f(c * CHUNK + r);
        }
    });
}

/// Calls `f(i, &mut out[i])` for every `i`, in parallel.
#[inline]
pub fn for_each_mut<T, F>(out: &mut [T], f: F)
where
    T: Send,
    F: Fn(usize, &mut T) + Sync + Send,
{
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
        for (r, o) in out.iter_mut().enumerate() {
            f(c * CHUNK + r, o);
        }
    });
}

/// Calls `f(i, &mut a[i], &mut b[i])` for every `i`, in parallel.
#[inline]
pub fn fill2<A, B, F>(a: &mut [A], b: &mut [B], f: F)
where
    A: Send,
    B: Send,
    F: Fn(usize, &mut A, &mut B) + Sync + Send,
{
    (a.par_chunks_mut(CHUNK), b.par_chunks_mut(CHUNK))
        .into_par_iter()
        .enumerate()
        .for_each(|(c, (a, b))| {
            for (r, (x, y)) in a.iter_mut().zip(b).enumerate() {
                f(c * CHUNK + r, x, y);
            }
        });
}

/// Calls `f(i, &mut a[i], &mut b[i], &mut c[i])` for every `i`, in
/// parallel.
#[inline]
pub fn fill3<A, B, C, F>(a: &mut [A], b: &mut [B], c: &mut [C], f: F)
where
    A: Send,
    B: Send,
    C: Send,
    F: Fn(usize, &mut A, &mut B, &mut C) + Sync + Send,
{
    (
        a.par_chunks_mut(CHUNK),
        b.par_chunks_mut(CHUNK),
        c.par_chunks_mut(CHUNK),
    )
        .into_par_iter()
        .enumerate()
        .for_each(|(k, (a, b, c))| {
            for (r, ((x, y), z)) in a.iter_mut().zip(b).zip(c).enumerate() {
                f(k * CHUNK + r, x, y, z);
            }
        });
}

/// Sum of `f(i)` over `i < n`: each run of [`CHUNK`] indices summed in
/// index order, in parallel, then the runs' sums in order, so that the
/// result is the same for any number of threads.
pub fn sum_of<F>(n: usize, f: F) -> f64
where
    F: Fn(usize) -> f64 + Sync + Send,
{
    let runs: Vec<f64> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum())
        .collect();
    runs.into_iter().sum()
}

/// Calls `f(i)` for every `i < n`, in parallel.
#[inline]
pub fn for_each_index<F>(n: usize, f: F)
where
    F: Fn(usize) + Sync + Send,
{
    (0..n).into_par_iter().with_min_len(MIN_LEN).for_each(f);
}

/// Calls `f(c)` for every chunk index `c < n`, in parallel on rayon's
/// pool, and returns the `reduce` of the results with `identity`
/// (`reduce` must be associative and commutative, so that the result does
/// not depend on how rayon splits the work).
pub(crate) fn map_reduce_chunks<R, F, G>(n: usize, identity: R, f: F, reduce: G) -> R
where
    R: Copy + Send + Sync,
    F: Fn(usize) -> R + Sync,
    G: Fn(R, R) -> R + Sync,
{
    (0..n).into_par_iter().map(&f).reduce(|| identity, &reduce)
}

/// [`map_reduce_chunks`] over the items `0..len` in chunks of `chunk` items
/// (the last may be shorter): calls `f` with each chunk's range of items.
pub(crate) fn map_reduce_ranges<R, F, G>(
    len: usize,
    chunk: usize,
    identity: R,
    f: F,
    reduce: G,
) -> R
where
    R: Copy + Send + Sync,
    F: Fn(std::ops::Range<usize>) -> R + Sync,
    G: Fn(R, R) -> R + Sync,
{
    let chunk = chunk.max(1);
    map_reduce_chunks(
        len.div_ceil(chunk),
        identity,
        |c| f(c * chunk..((c + 1) * chunk).min(len)),
        reduce,
    )
}

/// A slice that parallel tasks fill in disjoint ranges (a CSR array filled
/// row by row, each row by one task).
pub struct SharedSlice<'a, T> {
    ptr: *mut T,
    len: usize,
    _life: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: tasks use disjoint ranges (the caller's contract on `range_mut`),
// and `T: Send` values may be written from any thread.
unsafe impl<T: Send> Sync for SharedSlice<'_, T> {}
unsafe impl<T: Send> Send for SharedSlice<'_, T> {}

impl<'a, T> SharedSlice<'a, T> {
    /// Wraps a mutable slice for disjoint parallel writes.
    pub fn new(slice: &'a mut [T]) -> Self {
        Self {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            _life: std::marker::PhantomData,
        }
    }

    /// The elements at `range`, for one task to fill.
    ///
    /// # Safety
    /// No other call, from any thread, may touch an index in `range` while
    /// the returned slice lives.
    #[inline]
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn range_mut(&self, range: std::ops::Range<usize>) -> &mut [T] {
        assert!(
            range.start <= range.end && range.end <= self.len,
            "range {range:?} out of bounds {}",
            self.len
        );
        // SAFETY: in bounds (checked above); exclusive use of the range is
        // the caller's contract.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(range.start), range.len()) }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn chunks_run_once_each_for_any_thread_count() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for n in [0, 1, 2, 7, 64] {
                let calls: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
                let (sum, count) = pool.install(|| {
                    super::map_reduce_chunks(
                        n,
                        (0usize, 0usize),
                        |c| {
                            calls[c].fetch_add(1, Ordering::Relaxed);
                            (c, 1)
                        },
                        |a, b| (a.0 + b.0, a.1 + b.1),
                    )
                });
                assert_eq!(
                    (sum, count),
                    (n * n.saturating_sub(1) / 2, n),
                    "{threads} threads, {n} chunks"
                );
                assert!(calls.iter().all(|c| c.load(Ordering::Relaxed) == 1));
            }
        }
    }

    #[test]
    fn ranges_cover_the_items_once_in_chunks() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        for (len, chunk) in [(0, 4), (3, 4), (8, 4), (1001, 64)] {
            let hits: Vec<AtomicUsize> = (0..len).map(|_| AtomicUsize::new(0)).collect();
            let longest = pool.install(|| {
                super::map_reduce_ranges(
                    len,
                    chunk,
                    0,
                    |r| {
                        assert_eq!(r.start % chunk, 0);
                        for h in &hits[r.clone()] {
                            h.fetch_add(1, Ordering::Relaxed);
                        }
                        r.len()
                    },
                    usize::max,
                )
            });
            assert!(hits.iter().all(|h| h.load(Ordering::Relaxed) == 1));
            assert_eq!(longest, len.min(chunk));
        }
    }
}
