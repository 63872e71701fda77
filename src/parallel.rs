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

/// Sum of `f(i)` in index order (serial, so independent of threads).
pub fn sum_of<F>(n: usize, f: F) -> f64
where
    F: Fn(usize) -> f64,
{
    (0..n).map(f).sum()
}

/// Calls `f(i)` for every `i < n`, in parallel.
#[inline]
pub fn for_each_index<F>(n: usize, f: F)
where
    F: Fn(usize) + Sync + Send,
{
    (0..n).into_par_iter().with_min_len(MIN_LEN).for_each(f);
}

/// Runs `f` with one other worker of rayon's pool kept awake until it
/// returns: that worker waits for `f` by taking pending work from the pool
/// and spinning in between (yielding to the operating system now and then),
/// instead of going to sleep. `f` should be a short burst of parallel passes
/// with serial work in between, such as a time step: otherwise a worker
/// idle for a few tens of microseconds sleeps, and waking it again for the
/// next pass costs about as long. With one thread, `f` simply runs. A
/// panic in `f` ends the wait too, and is passed on.
pub(crate) fn with_pool_awake<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    use std::sync::atomic::{AtomicBool, Ordering};
    /// Tells the waiting worker that `f` has ended, also by unwinding
    /// (`rayon::join` waits for both halves before it passes a panic on).
    struct Done<'a>(&'a AtomicBool);
    impl Drop for Done<'_> {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Release);
        }
    }
    let done = AtomicBool::new(false);
    let (r, ()) = rayon::join(
        || {
            let _done = Done(&done);
            f()
        },
        || {
            // Run by another worker if one takes it while `f` runs; else
            // by this one after `f`, when there is nothing left to wait for.
            let mut idle = 0u32;
            while !done.load(Ordering::Acquire) {
                if rayon::yield_now() == Some(rayon::Yield::Executed) {
                    idle = 0;
                } else {
                    idle = idle.wrapping_add(1);
                    if idle.is_multiple_of(64) {
                        std::thread::yield_now();
                    } else {
                        std::hint::spin_loop();
                    }
                }
            }
        },
    );
    r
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
    use super::*;

    #[test]
    fn a_pool_kept_awake_runs_the_work_and_returns_its_result() {
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut out = vec![0usize; 10_000];
            let sum = pool.install(|| {
                with_pool_awake(|| {
                    // Parallel passes with serial work between them.
                    let mut total = 0;
                    for pass in 1..=3 {
                        fill(&mut out, |i| i * pass);
                        total += out.iter().sum::<usize>();
                        std::thread::sleep(std::time::Duration::from_micros(200));
                    }
                    total
                })
            });
            let n = out.len();
            assert_eq!(sum, 6 * n * (n - 1) / 2, "{threads} threads");
            assert!(out.iter().enumerate().all(|(i, &v)| v == 3 * i));
            // Nested, and from outside the pool.
            assert_eq!(with_pool_awake(|| with_pool_awake(|| 7)), 7);
            // A panic is passed on instead of leaving the other worker
            // waiting for ever.
            let caught = pool
                .install(|| std::panic::catch_unwind(|| with_pool_awake(|| panic!("in the step"))));
            assert!(caught.is_err(), "{threads} threads");
        }
    }
}
