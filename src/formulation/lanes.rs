//! Neighbour sums over fixed reference pairs, four rows at a time.
//!
//! A total-Lagrangian neighbour list never changes, so it can be laid out
//! once for lane-parallel sums: rows are taken in blocks of [`LANES`]
//! consecutive particles, and slot `s` of a block holds the `s`-th pair of
//! each of its rows. A row shorter than its block's longest points its
//! missing slots at itself and at a padding pair whose weights are zero, so
//! every lane adds exactly what the row-by-row sum adds, in the same order,
//! plus zeros: the results are bitwise those of the row-by-row loops.
//!
//! A kernel implements [`Rows`]; [`run`] and [`for_each_chunk`] call it in
//! the [`Build`] its solver chose when it was made: from a function
//! compiled for AVX2 where the processor has it (checked at run time),
//! where it may use the four-lane types of the `simd` module; where the
//! processor has AVX-512F and AVX-512VL too, from one compiled for those,
//! where it may also sum two blocks with as many slots as eight lanes (the
//! `lane_width` module); elsewhere, and with the `portable` feature, row by
//! row.

use crate::error::{Error, Result};
use crate::neighbour::NeighbourList;
use crate::simd::{Avx2, Avx512};

/// Rows per block: four `f64` lanes, one AVX2 register.
pub(crate) const LANES: usize = 4;

/// Rows per parallel task: a multiple of [`LANES`].
pub(crate) const CHUNK: usize = 512;

/// The reference pairs of a neighbour list, laid out slot by slot for
/// blocks of [`LANES`] rows.
#[derive(Debug, Clone, Default)]
pub(crate) struct LaneTable {
    /// `offsets[b]..offsets[b + 1]` are block `b`'s slots.
    offsets: Vec<usize>,
    /// Neighbour of each lane in each slot (the lane's own row where its
    /// row has no such slot).
    j: Vec<[u32; LANES]>,
    /// Pair index of each lane in each slot (`pad` where its row has no such
    /// slot).
    k: Vec<[u32; LANES]>,
    /// Whether each slot's neighbours are consecutive particles
    /// (`j[l] = j[0] + l`), so that their data loads as one block.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    consecutive: Vec<bool>,
    /// Number of full blocks; rows from `blocks · LANES` on are summed row
    /// by row.
    blocks: usize,
}

/// Refuses, with [`Error::IncompatibleParts`], a list from a neighbour
/// search that is not [a well-formed list](NeighbourList::is_list_of) of
/// the `n` particles: the lane passes read particle data at its indices
/// without bounds checks.
pub(crate) fn check_list(list: &NeighbourList, n: usize) -> Result<()> {
    if list.is_list_of(n) {
        Ok(())
    } else {
        Err(Error::IncompatibleParts(format!(
            "the neighbour search returned a list that is not a neighbour list of the {n} particles \
             (offsets must run from 0 to the pair count, indices below {n})"
        )))
    }
}

impl LaneTable {
    /// Lays out `list`, a neighbour list of `n` particles; missing slots
    /// point at pair index `pad` (the list's pair count), which the caller
    /// keeps at zero weight in every pair array. The lane passes read
    /// particle data at these indices without bounds checks, so a list
    /// that is not a well-formed list of `n` particles is refused.
    pub(crate) fn new(list: &NeighbourList, n: usize) -> Result<Self> {
        check_list(list, n)?;
        let blocks = n / LANES;
        let pad = list.indices.len() as u32;
        let mut offsets = Vec::with_capacity(blocks + 1);
        let (mut j, mut k, mut consecutive) = (Vec::new(), Vec::new(), Vec::new());
        offsets.push(0);
        for b in 0..blocks {
            let rows = b * LANES..(b + 1) * LANES;
            let len = rows
                .clone()
                .map(|i| list.offsets[i + 1] - list.offsets[i])
                .max()
                .unwrap_or(0);
            for s in 0..len {
                let mut js = [0u32; LANES];
                let mut ks = [pad; LANES];
                for (l, i) in rows.clone().enumerate() {
                    let at = list.offsets[i] + s;
                    if at < list.offsets[i + 1] {
                        js[l] = list.indices[at];
                        ks[l] = at as u32;
                    } else {
                        js[l] = i as u32;
                    }
                }
                consecutive.push((0..LANES).all(|l| js[l] == js[0] + l as u32));
                j.push(js);
                k.push(ks);
            }
            offsets.push(j.len());
        }
        Ok(Self {
            offsets,
            j,
            k,
            consecutive,
            blocks,
        })
    }

    /// Number of full blocks.
    #[inline]
    pub(crate) fn blocks(&self) -> usize {
        self.blocks
    }

    /// The full blocks that hold the rows `rows` (rows past the last full
    /// block have none), each once, in order, into `out`.
    pub(crate) fn blocks_of(&self, rows: &[usize], out: &mut Vec<usize>) {
        out.clear();
        out.extend(rows.iter().map(|&i| i / LANES).filter(|&b| b < self.blocks));
        out.sort_unstable();
        out.dedup();
    }

    /// Block `b`'s slots: the neighbours of its lanes, and whether they
    /// are consecutive particles.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline]
    pub(crate) fn slots(&self, b: usize) -> Slots<'_> {
        let r = self.offsets[b]..self.offsets[b + 1];
        Slots {
            j: &self.j[r.clone()],
            consecutive: &self.consecutive[r],
        }
    }
}

/// A per-pair vector field copied into a [`LaneTable`]'s layout: for each
/// slot, the x and y components of its four lanes, so that a slot's values
/// load as two vectors.
///
/// Where a slot's four lanes hold the same vector, bit for bit (interior
/// rows of a regular lattice: the same neighbour geometry, and so the same
/// kernel gradients), the slot points at one shared entry of a small table
/// of such vectors instead of lanes of its own, so that a pass over the
/// pairs reads a few bytes for it instead of 64, from entries that stay in
/// cache. The lanes read are the same values either way.
#[derive(Debug, Clone, Default)]
pub(crate) struct LaneVectors {
    /// Per slot, where its lanes are in `x` and `y`.
    at: Vec<u32>,
    /// The lanes: first the shared entries (each four equal values), then
    /// the slots' own.
    x: Vec<[f64; LANES]>,
    y: Vec<[f64; LANES]>,
    /// How many of the entries are shared ones; a slot whose entry is
    /// below this must not write its lanes there.
    shared: usize,
}

impl PartialEq for LaneVectors {
    /// The same lanes in every slot, wherever they are kept.
    fn eq(&self, other: &Self) -> bool {
        self.at.len() == other.at.len() && (0..self.at.len()).all(|s| self.slot(s) == other.slot(s))
    }
}

impl LaneVectors {
    /// Copies `field` (indexed by pair, its padding entry included) into
    /// the slots of every block.
    pub(crate) fn refresh_all(&mut self, table: &LaneTable, field: &[glam::DVec2]) {
        let slots = table.j.len();
        let lanes = |s: usize| table.k[s].map(|k| field[k as usize]);
        // The shared entries first, each vector once, in the order met.
        let mut index = std::collections::HashMap::new();
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for s in 0..slots {
            if let Some(v) = uniform(&lanes(s)) {
                index
                    .entry((v.x.to_bits(), v.y.to_bits()))
                    .or_insert_with(|| {
                        x.push([v.x; LANES]);
                        y.push([v.y; LANES]);
                        x.len() - 1
                    });
            }
        }
        let shared = x.len();
        let mut at = Vec::with_capacity(slots);
        for s in 0..slots {
            let v = lanes(s);
            match uniform(&v) {
                Some(u) => at.push(index[&(u.x.to_bits(), u.y.to_bits())] as u32),
                None => {
                    at.push(x.len() as u32);
                    x.push(v.map(|v| v.x));
                    y.push(v.map(|v| v.y));
                }
            }
        }
        *self = Self { at, x, y, shared };
    }

    /// Copies `field` into the lanes of the rows `rows` (each row's lane
    /// of its block's slots; rows past the last full block have none),
    /// after a [`Self::refresh_all`]: a quarter of copying their blocks,
    /// where the other rows of a block did not change. A slot that shared
    /// its lanes and now differs from them gets lanes of its own.
    pub(crate) fn refresh_rows(
        &mut self,
        table: &LaneTable,
        field: &[glam::DVec2],
        rows: &[usize],
    ) {
        for &i in rows {
            let (b, l) = (i / LANES, i % LANES);
            if b >= table.blocks {
                continue;
            }
            for s in table.offsets[b]..table.offsets[b + 1] {
                let v = field[table.k[s][l] as usize];
                let a = self.at[s] as usize;
                if self.x[a][l].to_bits() == v.x.to_bits()
                    && self.y[a][l].to_bits() == v.y.to_bits()
                {
                    continue;
                }
                let a = if a < self.shared {
                    // Lanes of its own, from the shared ones.
                    let own = self.x.len();
                    self.x.push(self.x[a]);
                    self.y.push(self.y[a]);
                    self.at[s] = own as u32;
                    own
                } else {
                    a
                };
                (self.x[a][l], self.y[a][l]) = (v.x, v.y);
            }
        }
    }

    /// Slot `s`'s x and y lanes.
    #[inline]
    pub(crate) fn slot(&self, s: usize) -> (&[f64; LANES], &[f64; LANES]) {
        let a = self.at[s] as usize;
        (&self.x[a], &self.y[a])
    }

    /// Block `b`'s slots, as where each slot's lanes are in the tables of
    /// x and y lanes; every entry of the first is an index into the other
    /// two.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    pub(crate) fn block(
        &self,
        table: &LaneTable,
        b: usize,
    ) -> (&[u32], &[[f64; LANES]], &[[f64; LANES]]) {
        (
            &self.at[table.offsets[b]..table.offsets[b + 1]],
            &self.x,
            &self.y,
        )
    }
}

/// The vector all four lanes hold, bit for bit, if they do.
fn uniform(v: &[glam::DVec2; LANES]) -> Option<glam::DVec2> {
    let bits = |v: glam::DVec2| (v.x.to_bits(), v.y.to_bits());
    v.iter().all(|&w| bits(w) == bits(v[0])).then_some(v[0])
}

/// Which slots of each block of a [`LaneVectors`] hold a non-zero value in
/// some lane: one bit per slot, in words of 64, so that a sparse field's
/// sum can skip the slots that add only zeros.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct SlotMask {
    /// `offsets[b]..offsets[b + 1]` are block `b`'s words; bit `s % 64` of
    /// its word `s / 64` is slot `s`.
    offsets: Vec<usize>,
    words: Vec<u64>,
}

impl SlotMask {
    /// The mask of every block of `field` (in `table`'s layout).
    pub(crate) fn refresh_all(&mut self, table: &LaneTable, field: &LaneVectors) {
        self.offsets.clear();
        self.offsets.push(0);
        for b in 0..table.blocks {
            let len = table.offsets[b + 1] - table.offsets[b];
            self.offsets.push(self.offsets[b] + len.div_ceil(64));
        }
        self.words = vec![0; self.offsets[table.blocks]];
        for b in 0..table.blocks {
            self.mark_block(table, field, b);
        }
    }

    /// The mask of the full blocks `blocks` (see [`LaneTable::blocks_of`]),
    /// after a [`Self::refresh_all`].
    pub(crate) fn refresh_blocks(
        &mut self,
        table: &LaneTable,
        field: &LaneVectors,
        blocks: &[usize],
    ) {
        for &b in blocks {
            if b < table.blocks {
                self.mark_block(table, field, b);
            }
        }
    }

    fn mark_block(&mut self, table: &LaneTable, field: &LaneVectors, b: usize) {
        let words = &mut self.words[self.offsets[b]..self.offsets[b + 1]];
        words.fill(0);
        for (s, slot) in (table.offsets[b]..table.offsets[b + 1]).enumerate() {
            let (x, y) = field.slot(slot);
            if x.iter().chain(y).any(|&v| v != 0.0) {
                words[s / 64] |= 1 << (s % 64);
            }
        }
    }

    /// Block `b`'s words.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn block(&self, b: usize) -> &[u64] {
        &self.words[self.offsets[b]..self.offsets[b + 1]]
    }
}

/// One block's slots (see [`LaneTable::slots`]).
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
#[derive(Debug, Clone, Copy)]
pub(crate) struct Slots<'a> {
    /// Neighbour of each lane, per slot.
    pub j: &'a [[u32; LANES]],
    /// Whether the slot's neighbours are consecutive particles.
    pub consecutive: &'a [bool],
}

/// A computation of consecutive rows, run by [`run`] and
/// [`for_each_chunk`].
pub(crate) trait Rows: Sync {
    /// Where the rows' results go: slices of the output arrays, one entry
    /// per row.
    type Out<'a>;
    /// What a call returns besides its rows.
    type Ret;
    /// Computes rows `first..`, as many as `out` holds; `first` is a
    /// multiple of [`LANES`]. `build`: the build the call runs in, whose
    /// instructions its code may use ([`Build::wide`], [`Build::eight`]).
    /// Implementations mark this `#[inline(always)]` so that it is
    /// compiled into each build, where `build` is a constant.
    fn rows(&self, first: usize, out: Self::Out<'_>, build: Build) -> Self::Ret;
}

/// The instruction sets a [`Rows`] kernel may be compiled for, narrowest
/// first. Private, so that only [`Build::detect`] makes a [`Build`] wider
/// than row by row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
enum Level {
    /// Row by row, without AVX2 code.
    RowByRow,
    /// Compiled for AVX2 and FMA.
    Avx2,
    /// The same code compiled with AVX-512F and AVX-512VL enabled: with 32
    /// vector registers instead of 16, so that the pair loops keep their
    /// constants in registers, and with eight-lane pair loops (two blocks
    /// at once) where a kernel has them.
    Avx512Vl,
}

/// The build a solver runs its [`Rows`] kernels in: a checked capability.
/// A build wider than row by row exists only where [`Build::detect`] found
/// the processor's instructions for it, so [`run`] may enter code compiled
/// for them. A solver chooses its build once, when it is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) struct Build(Level);

impl Build {
    /// Row by row: the portable path, on every processor.
    pub(crate) const ROW_BY_ROW: Build = Build(Level::RowByRow);

    /// The widest build this processor runs; row by row on other
    /// architectures, and with the `portable` feature.
    pub(crate) fn detect() -> Build {
        #[cfg(target_arch = "x86_64")]
        {
            if Avx512::detect().is_some() {
                return Build(Level::Avx512Vl);
            }
            if Avx2::detect().is_some() {
                return Build(Level::Avx2);
            }
        }
        Build::ROW_BY_ROW
    }

    /// Every build this processor runs, widest first (each once), for
    /// tests that check the builds against each other.
    #[cfg(test)]
    pub(crate) fn every() -> Vec<Build> {
        let widest = Build::detect();
        let mut all: Vec<Build> = [Level::Avx512Vl, Level::Avx2, Level::RowByRow]
            .into_iter()
            .map(Build)
            .filter(|b| *b <= widest)
            .collect();
        all.dedup();
        all
    }

    /// Whether the build may use AVX2 code (four lanes).
    #[inline(always)]
    pub(crate) fn wide(self) -> bool {
        self.0 != Level::RowByRow
    }

    /// The capability of four-lane code, in a build that may use it.
    #[inline(always)]
    pub(crate) fn avx2(self) -> Option<Avx2> {
        #[cfg(target_arch = "x86_64")]
        if self.wide() {
            return Avx2::detect();
        }
        None
    }

    /// The capability of eight-lane code, in a build that may use it.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    #[inline(always)]
    pub(crate) fn avx512(self) -> Option<Avx512> {
        #[cfg(target_arch = "x86_64")]
        if self.eight() {
            return Avx512::detect();
        }
        None
    }

    /// Whether the build may use AVX-512F code (eight lanes).
    #[inline(always)]
    pub(crate) fn eight(self) -> bool {
        self.0 == Level::Avx512Vl
    }
}

/// A count of rows a lane path computed, kept by solvers in test builds so
/// that tests can check the lane paths ran (a failed precondition falls
/// back to the row-by-row path silently, with the same results).
#[cfg(test)]
#[derive(Debug, Default)]
pub(crate) struct LaneCount(std::sync::atomic::AtomicUsize);

#[cfg(test)]
impl LaneCount {
    /// Adds `rows`.
    pub(crate) fn add(&self, rows: usize) {
        self.0.fetch_add(rows, std::sync::atomic::Ordering::Relaxed);
    }

    /// The count so far.
    pub(crate) fn get(&self) -> usize {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

#[cfg(test)]
impl Clone for LaneCount {
    fn clone(&self) -> Self {
        Self(std::sync::atomic::AtomicUsize::new(self.get()))
    }
}

/// Runs `kernel` on rows `first..` (`out`'s rows) in `build`. In a wide
/// build the kernel runs inlined into a function compiled for AVX2 and FMA
/// (with AVX-512VL's registers in the widest); it must give the same
/// results in every build. Plain arithmetic does: the compiler fuses no
/// multiply and add by itself, so a kernel fuses one only where it writes
/// `mul_add`, and its row-by-row code writes `f64::mul_add` there.
#[inline]
pub(crate) fn run<R: Rows>(kernel: &R, build: Build, first: usize, out: R::Out<'_>) -> R::Ret {
    match build.0 {
        // SAFETY: a `Build` of this level exists only where `Build::detect`
        // found AVX2, FMA, AVX-512F and AVX-512VL.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512Vl => unsafe { rows_avx512vl(kernel, first, out) },
        // SAFETY: a `Build` of this level exists only where `Build::detect`
        // found AVX2 and FMA.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => unsafe { rows_avx2(kernel, first, out) },
        _ => kernel.rows(first, out, Build::ROW_BY_ROW),
    }
}

/// Runs `kernel` over consecutive chunks of [`CHUNK`] rows of `out`, in
/// parallel ([`crate::parallel::map_reduce_ranges`]), through [`run`] in
/// `build`.
pub(crate) fn for_each_chunk<T, R>(out: &mut [T], kernel: &R, build: Build)
where
    T: Send,
    R: for<'a> Rows<Out<'a> = &'a mut [T], Ret = ()>,
{
    let n = out.len();
    let shared = crate::parallel::SharedSlice::new(out);
    crate::parallel::map_reduce_ranges(
        n,
        CHUNK,
        (),
        |rows| {
            // SAFETY: each chunk index is visited once, and the chunks'
            // ranges are disjoint.
            run(kernel, build, rows.start, unsafe { shared.range_mut(rows) })
        },
        |(), ()| (),
    );
}

/// Runs `kernel` as [`for_each_chunk`] does, over the rows of `out` and,
/// where given, the same rows of `second` (which must have as many).
pub(crate) fn for_each_chunk_with<T, U, R>(
    out: &mut [T],
    second: Option<&mut [U]>,
    kernel: &R,
    build: Build,
) where
    T: Send,
    U: Send,
    R: for<'a> Rows<Out<'a> = (&'a mut [T], Option<&'a mut [U]>), Ret = ()>,
{
    let n = out.len();
    let second = second.filter(|s| s.len() == n);
    let shared = crate::parallel::SharedSlice::new(out);
    let shared2 = second.map(crate::parallel::SharedSlice::new);
    crate::parallel::map_reduce_ranges(
        n,
        CHUNK,
        (),
        |rows| {
            // SAFETY: each chunk index is visited once, and the chunks'
            // ranges are disjoint (in both slices, which have `n` rows).
            let (a, b) = unsafe {
                (
                    shared.range_mut(rows.clone()),
                    shared2.as_ref().map(|s| s.range_mut(rows.clone())),
                )
            };
            run(kernel, build, rows.start, (a, b))
        },
        |(), ()| (),
    );
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn rows_avx2<R: Rows>(kernel: &R, first: usize, out: R::Out<'_>) -> R::Ret {
    kernel.rows(first, out, Build(Level::Avx2))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl,fma")]
unsafe fn rows_avx512vl<R: Rows>(kernel: &R, first: usize, out: R::Out<'_>) -> R::Ret {
    kernel.rows(first, out, Build(Level::Avx512Vl))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_lists_every_pair_once_and_pads_with_self() {
        // Rows of lengths 2, 0, 3, 1, 2 (the last row is a tail row).
        let list = NeighbourList {
            offsets: vec![0, 2, 2, 5, 6, 8],
            indices: vec![1, 2, 0, 1, 3, 2, 0, 1],
        };
        let t = LaneTable::new(&list, 5).unwrap();
        assert_eq!(t.blocks(), 1);
        let sl = t.slots(0);
        let (j, k) = (sl.j, &t.k[..]);
        assert_eq!(j.len(), 3);
        assert_eq!(sl.consecutive, &[false, false, false]);
        let pad = list.indices.len() as u32;
        let mut seen = vec![0; list.indices.len()];
        for s in 0..3 {
            for l in 0..LANES {
                if k[s][l] == pad {
                    assert_eq!(j[s][l], l as u32);
                } else {
                    let at = k[s][l] as usize;
                    assert_eq!(at - list.offsets[l], s);
                    assert_eq!(j[s][l], list.indices[at]);
                    seen[at] += 1;
                }
            }
        }
        assert_eq!(&seen[..6], &[1; 6]);
        // A neighbour index past the particles is refused.
        assert!(LaneTable::new(&list, 3).is_err());
        let bad = NeighbourList {
            offsets: vec![0, 1, 1],
            indices: vec![2],
        };
        assert!(LaneTable::new(&bad, 2).is_err());
    }

    /// Two blocks of rows with two pairs each (16 pairs; the padding pair
    /// is the 17th entry of a field), laid out.
    fn two_blocks_of_two_pairs() -> LaneTable {
        let list = NeighbourList {
            offsets: vec![0, 2, 4, 6, 8, 10, 12, 14, 16],
            indices: vec![1, 2, 0, 2, 0, 1, 2, 4, 5, 6, 4, 6, 4, 5, 6, 4],
        };
        LaneTable::new(&list, 8).unwrap()
    }

    #[test]
    fn lane_vectors_follow_the_rows_listed() {
        let t = two_blocks_of_two_pairs();
        let mut field: Vec<glam::DVec2> = (0..=16)
            .map(|k| glam::DVec2::new(k as f64, -(k as f64)))
            .collect();
        field[16] = glam::DVec2::ZERO;
        let mut lanes = LaneVectors::default();
        lanes.refresh_all(&t, &field);
        let expect = |lanes: &LaneVectors, field: &[glam::DVec2], b: usize| {
            for s in t.offsets[b]..t.offsets[b + 1] {
                let (x, y) = lanes.slot(s);
                for l in 0..LANES {
                    let v = field[t.k[s][l] as usize];
                    assert_eq!((x[l], y[l]), (v.x, v.y));
                }
            }
        };
        expect(&lanes, &field, 0);
        expect(&lanes, &field, 1);
        // Row 5's pairs change: only block 1 is copied again.
        let old = field.clone();
        field[10] *= 3.0;
        field[11] *= 3.0;
        field[0] *= 3.0;
        let mut blocks = Vec::new();
        t.blocks_of(&[5, 4, 5], &mut blocks);
        assert_eq!(blocks, [1]);
        // Row 5 (whose pairs are entries 10 and 11) and row 4 are copied
        // again; block 0 keeps the old entry 0, as its rows are not listed.
        lanes.refresh_rows(&t, &field, &[5, 4]);
        expect(&lanes, &field, 1);
        expect(&lanes, &old, 0);
        // Rows past the last full block have no slots.
        t.blocks_of(&[8, 9], &mut blocks);
        assert!(blocks.is_empty());
        lanes.refresh_rows(&t, &field, &[8, 9]);
        expect(&lanes, &old, 0);
    }

    #[test]
    fn slots_whose_lanes_agree_share_one_entry_until_a_row_changes() {
        // Every row's first pair holds (1, 2), its second (3, 4); the
        // padding pair is zero.
        let t = two_blocks_of_two_pairs();
        let mut field: Vec<glam::DVec2> = (0..16)
            .map(|k| match k % 2 {
                0 => glam::DVec2::new(1.0, 2.0),
                _ => glam::DVec2::new(3.0, 4.0),
            })
            .collect();
        field.push(glam::DVec2::ZERO);
        let mut lanes = LaneVectors::default();
        lanes.refresh_all(&t, &field);
        // Four uniform slots, two distinct vectors: two shared entries.
        assert_eq!((lanes.shared, lanes.x.len()), (2, 2));
        assert_eq!(lanes.slot(0), lanes.slot(2));
        // Row 5's first pair changes: its slot gets lanes of its own, the
        // other slots keep reading the shared ones.
        field[10] = glam::DVec2::new(-1.0, 0.5);
        lanes.refresh_rows(&t, &field, &[5]);
        assert_eq!(lanes.x.len(), 3);
        let mut fresh = LaneVectors::default();
        fresh.refresh_all(&t, &field);
        assert_eq!(lanes, fresh);
        assert_eq!(
            lanes.slot(2),
            (&[1.0, -1.0, 1.0, 1.0], &[2.0, 0.5, 2.0, 2.0])
        );
        assert_eq!(lanes.slot(0), (&[1.0; 4], &[2.0; 4]));
        // A second change to the same slot writes its own lanes in place.
        field[10] = glam::DVec2::new(1.0, 2.0);
        lanes.refresh_rows(&t, &field, &[5]);
        assert_eq!(lanes.x.len(), 3);
        assert_eq!(lanes.slot(2), (&[1.0; 4], &[2.0; 4]));
    }

    #[test]
    fn slot_mask_marks_the_slots_with_a_non_zero_lane() {
        // Block 0: rows of 70 pairs (two words of mask); block 1: rows of
        // two pairs.
        let mut offsets = vec![0];
        let mut indices = Vec::new();
        for i in 0..8u32 {
            let len = if i < 4 { 70 } else { 2 };
            indices.extend((0..len).map(|s| (i + 1 + s) % 8));
            offsets.push(indices.len());
        }
        let list = NeighbourList { offsets, indices };
        let t = LaneTable::new(&list, 8).unwrap();
        let pad = list.indices.len();
        let mut field = vec![glam::DVec2::ZERO; pad + 1];
        // Row 1's pair 3 (x only), row 2's pair 65 (y only), row 5's pair 1.
        field[list.offsets[1] + 3].x = 2.0;
        field[list.offsets[2] + 65].y = -1.0;
        field[list.offsets[5] + 1] = glam::DVec2::new(0.5, 0.25);
        let mut lanes = LaneVectors::default();
        lanes.refresh_all(&t, &field);
        let mut mask = SlotMask::default();
        mask.refresh_all(&t, &lanes);
        assert_eq!(mask.block(0), &[1 << 3, 1 << 1]);
        assert_eq!(mask.block(1), &[1 << 1]);
        // Row 5's pair zeroes again and row 4's pair 0 turns non-zero:
        // only block 1 is marked again.
        field[list.offsets[5] + 1] = glam::DVec2::ZERO;
        field[list.offsets[4]].x = 1.0;
        field[list.offsets[1] + 3].x = 0.0;
        lanes.refresh_all(&t, &field);
        let mut blocks = Vec::new();
        t.blocks_of(&[5, 9], &mut blocks);
        mask.refresh_blocks(&t, &lanes, &blocks);
        assert_eq!(mask.block(0), &[1 << 3, 1 << 1]);
        assert_eq!(mask.block(1), &[1]);
    }
}
