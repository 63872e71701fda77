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

/// Sets its flag (with release ordering) when dropped, also by unwinding:
/// how a job tells a spinning thread that it has ended.
struct SetOnDrop<'a>(&'a std::sync::atomic::AtomicBool);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, std::sync::atomic::Ordering::Release);
    }
}

/// Calls `f(c)` for every chunk index `c < n` and returns the `reduce` of
/// the results with `identity` (`reduce` must be associative and
/// commutative). With two threads in rayon's pool, the calling thread
/// claims chunks from the front and the other worker from the back until
/// they meet, so that each keeps to its end of the rows from one pass to
/// the next (and the data the last pass left in its cache); once no chunk
/// is left, the calling thread waits for the other's last one by
/// spinning. A worker that waits inside a `rayon::join` for longer than a
/// few tens of microseconds goes to sleep, and waking it costs as long, on
/// the critical path of the pass. With any other thread count, a plain
/// parallel loop.
pub(crate) fn claim_chunks<R, F, G>(n: usize, identity: R, f: F, reduce: G) -> R
where
    R: Copy + Send + Sync,
    F: Fn(usize) -> R + Sync,
    G: Fn(R, R) -> R + Sync,
{
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    if rayon::current_num_threads() != 2 || n < 2 || n > u32::MAX as usize {
        return (0..n).into_par_iter().map(&f).reduce(|| identity, &reduce);
    }
    // Front in the low 32 bits, back (one past the last unclaimed chunk)
    // in the high ones.
    let ends = AtomicU64::new((n as u64) << 32);
    let claim = |front: bool| -> Option<usize> {
        let mut cur = ends.load(Ordering::Relaxed);
        loop {
            let (lo, hi) = (cur & 0xffff_ffff, cur >> 32);
            if lo >= hi {
                return None;
            }
            let (next, c) = if front {
                (cur + 1, lo)
            } else {
                (cur - (1 << 32), hi - 1)
            };
            match ends.compare_exchange_weak(cur, next, Ordering::Relaxed, Ordering::Relaxed) {
                Ok(_) => return Some(c as usize),
                Err(now) => cur = now,
            }
        }
    };
    let (started, finished) = (AtomicBool::new(false), AtomicBool::new(false));
    let mut other = identity;
    let mine = rayon::scope(|scope| {
        let other = &mut other;
        let (claim, f, reduce) = (&claim, &f, &reduce);
        let (started, finished) = (&started, &finished);
        scope.spawn(move |_| {
            started.store(true, Ordering::Relaxed);
            // Tells the calling thread that this job has ended, also by
            // unwinding (the scope passes the panic on).
            let _finished = SetOnDrop(finished);
            let mut acc = identity;
            while let Some(c) = claim(false) {
                acc = reduce(acc, f(c));
            }
            *other = acc;
        });
        let mut acc = identity;
        while let Some(c) = claim(true) {
            acc = reduce(acc, f(c));
        }
        // Every chunk is claimed. If the other worker took the job, its
        // last chunk is being computed: wait for it here. If not, the
        // scope runs the job itself, which finds nothing left.
        if started.load(Ordering::Relaxed) {
            while !finished.load(Ordering::Acquire) {
                std::hint::spin_loop();
            }
        }
        acc
    });
    reduce(mine, other)
}

/// [`claim_chunks`] over the items `0..len` in chunks of `chunk` items
/// (the last may be shorter): calls `f` with each chunk's range of items.
pub(crate) fn claim_ranges<R, F, G>(len: usize, chunk: usize, identity: R, f: F, reduce: G) -> R
where
    R: Copy + Send + Sync,
    F: Fn(std::ops::Range<usize>) -> R + Sync,
    G: Fn(R, R) -> R + Sync,
{
    let chunk = chunk.max(1);
    claim_chunks(
        len.div_ceil(chunk),
        identity,
        |c| f(c * chunk..((c + 1) * chunk).min(len)),
        reduce,
    )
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
    let done = AtomicBool::new(false);
    let (r, ()) = rayon::join(
        || {
            // Tells the waiting worker that `f` has ended, also by
            // unwinding (`rayon::join` waits for both halves before it
            // passes a panic on).
            let _done = SetOnDrop(&done);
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
    #[test]
    fn claimed_chunks_run_once_each_for_any_thread_count() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for n in [0, 1, 2, 7, 64] {
                let calls: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
                let (sum, count) = pool.install(|| {
                    super::claim_chunks(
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
    fn claimed_ranges_cover_the_items_once_in_chunks() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        for (len, chunk) in [(0, 4), (3, 4), (8, 4), (1001, 64)] {
            let hits: Vec<AtomicUsize> = (0..len).map(|_| AtomicUsize::new(0)).collect();
            let longest = pool.install(|| {
                super::claim_ranges(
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

    #[test]
    fn claimed_chunks_finish_while_the_other_worker_is_busy() {
        use std::sync::atomic::{AtomicBool, Ordering};
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let release = AtomicBool::new(false);
        let total = pool.install(|| {
            let (total, ()) = rayon::join(
                || {
                    // The other worker is held here, so the calling
                    // thread computes every chunk itself.
                    let t = super::claim_chunks(40, 0usize, |c| c, |a, b| a + b);
                    release.store(true, Ordering::Release);
                    t
                },
                || {
                    while !release.load(Ordering::Acquire) {
                        std::hint::spin_loop();
                    }
                },
            );
            total
        });
        assert_eq!(total, 40 * 39 / 2);
    }

    #[test]
    #[should_panic(expected = "chunk 5")]
    fn a_panic_in_a_claimed_chunk_is_passed_on() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| {
            super::claim_chunks(
                16,
                (),
                |c| {
                    assert_ne!(c, 5, "chunk 5");
                },
                |(), ()| (),
            )
        });
    }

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
