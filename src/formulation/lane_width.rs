//! The lane tables' rows as [`LaneRows`] for the wide lane types: one
//! block of four rows ([`Quads`], AVX2) or two blocks with as many slots
//! each ([`Octets`], AVX-512F), whose lanes are the first block's rows
//! followed by the second's. Each lane still adds its own row's pairs, in
//! the same order, with the same IEEE operations, so both widths give the
//! one-lane results bit for bit. As in the `simd` module, every method is
//! `#[inline(always)]` and meant to be inlined into a function compiled
//! for the instructions it uses (AVX2 and FMA for four lanes, AVX-512F
//! too for eight), which `lanes::run` enters only in a build that has
//! them; a loop over lanes must call lane methods directly, not from a
//! closure, which would be compiled without those instructions.

use super::lane_rows::{LaneRows, Neighbours};
use super::lanes::{LaneTable, LaneVectors, Slots, LANES};
use crate::simd::{Avx2, Avx512, F64x4, F64x8, Lanes, Vec2x4};
use glam::DVec2;
use std::arch::x86_64::*;

/// One block's slot: four lanes' neighbours.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Quad {
    j: [u32; LANES],
    consecutive: bool,
    cap: Avx2,
}

impl Neighbours for Quad {
    type V = F64x4;

    #[inline(always)]
    unsafe fn load(&self, v: &[f64]) -> F64x4 {
        // SAFETY: the caller's contract.
        unsafe {
            if self.consecutive {
                F64x4::load_unchecked(self.cap, v, self.j[0] as usize)
            } else {
                F64x4::gather_unchecked(self.cap, v, self.j.map(|j| j as usize))
            }
        }
    }

    #[inline(always)]
    unsafe fn load_pairs(&self, v: &[DVec2]) -> (F64x4, F64x4) {
        // SAFETY: the caller's contract.
        unsafe {
            if self.consecutive {
                F64x4::load_pairs_unchecked(self.cap, v, self.j[0] as usize)
            } else {
                let p = Vec2x4::gather_unchecked(self.cap, v, self.j.map(|j| j as usize));
                (p.x, p.y)
            }
        }
    }
}

/// Two blocks' slot: eight lanes' neighbours, loaded as one run of eight,
/// two runs of four or a gather.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Octet {
    /// The first neighbour of each block's four lanes.
    first: [usize; 2],
    /// 0: one run of eight; 1: two runs of four; 2: a gather.
    how: u8,
    /// The eight neighbours, for the gather.
    idx: __m256i,
    cap: Avx512,
}

impl Neighbours for Octet {
    type V = F64x8;

    #[inline(always)]
    unsafe fn load(&self, v: &[f64]) -> F64x8 {
        // SAFETY: the caller's contract; a run of eight is a first run of
        // four followed by the second.
        unsafe {
            match self.how {
                0 => F64x8::load_unchecked(self.cap, v, self.first[0]),
                1 => F64x8::load_two_unchecked(self.cap, v, self.first[0], self.first[1]),
                _ => F64x8::gather_unchecked(self.cap, v, self.idx),
            }
        }
    }

    #[inline(always)]
    unsafe fn load_pairs(&self, v: &[DVec2]) -> (F64x8, F64x8) {
        // SAFETY: as for `load`; the caller's contract bounds the doubled
        // indices of the gather.
        unsafe {
            match self.how {
                0 => F64x8::load_pairs_unchecked(self.cap, v, self.first[0]),
                1 => F64x8::load_two_pairs_unchecked(self.cap, v, self.first[0], self.first[1]),
                _ => F64x8::gather_pairs_unchecked(self.cap, v, self.idx),
            }
        }
    }
}

/// One block of four rows.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Quads<'a> {
    cap: Avx2,
    slots: Slots<'a>,
    /// Where each slot's lanes are in `gx` and `gy`.
    at: &'a [u32],
    gx: &'a [[f64; LANES]],
    gy: &'a [[f64; LANES]],
}

impl<'a> Quads<'a> {
    /// Block `b` of `table`, with `field` in its layout.
    #[inline(always)]
    pub(crate) fn new(cap: Avx2, table: &'a LaneTable, field: &'a LaneVectors, b: usize) -> Self {
        let (at, gx, gy) = field.block(table, b);
        let slots = table.slots(b);
        // Every slice cut to the slot count, which `slot` relies on (the
        // field is in the table's layout, so none is shorter); every entry
        // of `at` indexes `gx` and `gy` (`LaneVectors::block`).
        let n = slots.j.len();
        Self {
            cap,
            slots: Slots {
                j: slots.j,
                consecutive: &slots.consecutive[..n],
            },
            at: &at[..n],
            gx,
            gy,
        }
    }
}

impl LaneRows for Quads<'_> {
    type V = F64x4;
    type Slot = Quad;

    #[inline(always)]
    fn cap(&self) -> Avx2 {
        self.cap
    }

    #[inline(always)]
    fn len(&self) -> usize {
        self.slots.j.len()
    }

    #[inline(always)]
    unsafe fn slot(&self, s: usize) -> (Quad, F64x4, F64x4) {
        debug_assert!(s < self.len());
        // SAFETY: `s < len()`, the length of every slice of slots, whose
        // entries of `at` index `gx` and `gy` (`Quads::new`).
        unsafe {
            let q = Quad {
                j: *self.slots.j.get_unchecked(s),
                consecutive: *self.slots.consecutive.get_unchecked(s),
                cap: self.cap,
            };
            let a = *self.at.get_unchecked(s) as usize;
            (
                q,
                F64x4::load(self.cap, self.gx.get_unchecked(a)),
                F64x4::load(self.cap, self.gy.get_unchecked(a)),
            )
        }
    }
}

/// Two consecutive blocks of four rows with as many slots each, as eight
/// lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Octets<'a> {
    cap: Avx512,
    blocks: [Quads<'a>; 2],
}

impl<'a> Octets<'a> {
    /// Blocks `b` and `b + 1` of `table`, with `field` in their layout;
    /// `None` unless both are full blocks with as many slots.
    #[inline(always)]
    pub(crate) fn new(
        cap: Avx512,
        table: &'a LaneTable,
        field: &'a LaneVectors,
        b: usize,
    ) -> Option<Self> {
        if b + 1 >= table.blocks() {
            return None;
        }
        let four = cap.avx2();
        let blocks = [
            Quads::new(four, table, field, b),
            Quads::new(four, table, field, b + 1),
        ];
        (blocks[0].len() == blocks[1].len()).then_some(Self { cap, blocks })
    }
}

impl LaneRows for Octets<'_> {
    type V = F64x8;
    type Slot = Octet;

    #[inline(always)]
    fn cap(&self) -> Avx512 {
        self.cap
    }

    #[inline(always)]
    fn len(&self) -> usize {
        self.blocks[0].len()
    }

    #[inline(always)]
    unsafe fn slot(&self, s: usize) -> (Octet, F64x8, F64x8) {
        debug_assert!(s < self.len());
        let [a, b] = &self.blocks;
        // SAFETY: `s < len()`, the length of every slice of both blocks
        // (`Octets::new`).
        let (ja, jb, ca, cb, gxa, gxb, gya, gyb) = unsafe {
            let (at_a, at_b) = (
                *a.at.get_unchecked(s) as usize,
                *b.at.get_unchecked(s) as usize,
            );
            (
                *a.slots.j.get_unchecked(s),
                *b.slots.j.get_unchecked(s),
                *a.slots.consecutive.get_unchecked(s),
                *b.slots.consecutive.get_unchecked(s),
                a.gx.get_unchecked(at_a),
                b.gx.get_unchecked(at_b),
                a.gy.get_unchecked(at_a),
                b.gy.get_unchecked(at_b),
            )
        };
        let runs = ca && cb;
        let how = match (runs, jb[0] == ja[0] + LANES as u32) {
            (true, true) => 0,
            (true, false) => 1,
            _ => 2,
        };
        // SAFETY: both arrays hold four u32, read unaligned; the processor
        // has AVX (`self.cap`).
        let idx = unsafe {
            _mm256_loadu2_m128i(jb.as_ptr() as *const __m128i, ja.as_ptr() as *const __m128i)
        };
        let o = Octet {
            first: [ja[0] as usize, jb[0] as usize],
            how,
            idx,
            cap: self.cap,
        };
        let gx = F64x8::join(self.cap, gxa, gxb);
        let gy = F64x8::join(self.cap, gya, gyb);
        (o, gx, gy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbour::NeighbourList;

    /// Sixteen rows in four blocks: rows 0–7 have neighbours `i + 1` and
    /// `i + 8` (block 1's slots run on from block 0's), rows 8–11 one
    /// scattered neighbour each, rows 12–15 neighbours 0–3.
    fn table() -> (LaneTable, LaneVectors, Vec<f64>) {
        let mut offsets = vec![0];
        let mut indices = Vec::new();
        for i in 0..16u32 {
            match i {
                0..8 => indices.extend([i + 1, i + 8]),
                8..12 => indices.push([3, 0, 11, 5][i as usize - 8]),
                _ => indices.push(i - 12),
            }
            offsets.push(indices.len());
        }
        let list = NeighbourList { offsets, indices };
        let t = LaneTable::new(&list, 16).unwrap();
        let field: Vec<glam::DVec2> = (0..=list.indices.len())
            .map(|k| glam::DVec2::new(k as f64, 0.5 - k as f64))
            .collect();
        let mut lanes = LaneVectors::default();
        lanes.refresh_all(&t, &field);
        let values = (0..16).map(|i| 1.5 * i as f64 - 4.0).collect();
        (t, lanes, values)
    }

    #[target_feature(enable = "avx2,avx512f,avx512vl,fma")]
    fn check_eight_lanes(cap: Avx512) {
        let (t, lanes, v) = table();
        // Blocks 1 and 2 have different slot counts; block 3 is the last.
        assert!(Octets::new(cap, &t, &lanes, 1).is_none());
        assert!(Octets::new(cap, &t, &lanes, 3).is_none());
        assert_eq!(Octets::new(cap, &t, &lanes, 2).map(|r| r.len()), Some(1));
        let rows = Octets::new(cap, &t, &lanes, 0).unwrap();
        assert_eq!(rows.len(), 2);
        let mut out = [0.0; 8];
        for s in 0..rows.len() {
            // SAFETY: `s < len()`.
            let (slot, gx, gy) = unsafe { rows.slot(s) };
            // SAFETY: every neighbour is below 16.
            unsafe { slot.load(&v) }.store(&mut out);
            let want: Vec<f64> = (0..8).map(|i| v[[i + 1, i + 8][s]]).collect();
            assert_eq!(out.to_vec(), want, "slot {s}");
            let (mut x, mut y) = ([0.0; 8], [0.0; 8]);
            gx.store(&mut x);
            gy.store(&mut y);
            for (l, q) in [
                Quads::new(cap.avx2(), &t, &lanes, 0),
                Quads::new(cap.avx2(), &t, &lanes, 1),
            ]
            .iter()
            .enumerate()
            {
                // SAFETY: both blocks have as many slots as `rows`.
                let (_, qx, qy) = unsafe { q.slot(s) };
                assert_eq!(&x[4 * l..4 * l + 4], &qx.to_array());
                assert_eq!(&y[4 * l..4 * l + 4], &qy.to_array());
            }
        }
        // The three ways to load eight lanes.
        let at = |first: [usize; 2], how: u8, j: [i32; 8]| {
            // SAFETY: the indices are below 16.
            let idx = unsafe { _mm256_loadu_si256(j.as_ptr() as *const __m256i) };
            let o = Octet {
                first,
                how,
                idx,
                cap,
            };
            let mut out = [0.0; 8];
            // SAFETY: as above.
            unsafe { o.load(&v) }.store(&mut out);
            out
        };
        let run: [f64; 8] = std::array::from_fn(|l| v[2 + l]);
        assert_eq!(at([2, 6], 0, [0; 8]), run);
        let two: [f64; 8] = std::array::from_fn(|l| v[[1, 2, 3, 4, 9, 10, 11, 12][l]]);
        assert_eq!(at([1, 9], 1, [0; 8]), two);
        let j = [15, 0, 7, 7, 3, 12, 1, 8];
        assert_eq!(at([0, 0], 2, j), j.map(|j| v[j as usize]));

        // Arithmetic is IEEE lane by lane; the screen keeps negative and NaN.
        let a: [f64; 8] = [-1.0, 0.0, -0.0, 2.0, f64::NAN, 1e-300, -3.5, 7.0];
        let b: [f64; 8] = [3.0, -2.0, 5.0, 0.25, 1.0, 1e300, 0.1, -7.0];
        // SAFETY: both hold eight values.
        let (x, y) = unsafe {
            (
                F64x8::load_unchecked(cap, &a, 0),
                F64x8::load_unchecked(cap, &b, 0),
            )
        };
        let lanes_of = |z: F64x8| {
            let mut out = [0.0; 8];
            z.store(&mut out);
            out.map(f64::to_bits)
        };
        type Op = fn(f64, f64) -> f64;
        let ops: [(F64x8, Op); 4] = [
            (x + y, |p, q| p + q),
            (x - y, |p, q| p - q),
            (x * y, |p, q| p * q),
            (x / y, |p, q| p / q),
        ];
        for (lanes, op) in ops {
            let want: [u64; 8] = std::array::from_fn(|l| op(a[l], b[l]).to_bits());
            assert_eq!(lanes_of(lanes), want);
        }
        let root = lanes_of(y.sqrt());
        assert_eq!(root, b.map(|b| b.sqrt().to_bits()));
        let below = lanes_of(x.where_below(y, F64x8::splat(cap, 1.0), F64x8::splat(cap, 2.0)));
        assert_eq!(
            below,
            std::array::from_fn(|l| if a[l] < b[l] { 1.0f64 } else { 2.0 }.to_bits())
        );
        let keep = lanes_of(x.zero_where_non_negative(y));
        let want: [u64; 8] =
            std::array::from_fn(|l| if a[l] >= 0.0 { 0.0 } else { b[l] }.to_bits());
        assert_eq!(keep, want);
        let mut acc = F64x8::zero(cap);
        acc += F64x8::splat(cap, 2.0);
        assert_eq!(lanes_of(acc), [2.0f64.to_bits(); 8]);
        // Vectors stored lane by lane, x then y, bit for bit.
        let mut pairs = [DVec2::splat(9.0); 9];
        F64x8::store_pairs(x, y, &mut pairs);
        for l in 0..8 {
            assert_eq!(pairs[l].x.to_bits(), a[l].to_bits(), "x of lane {l}");
            assert_eq!(pairs[l].y.to_bits(), b[l].to_bits(), "y of lane {l}");
        }
        assert_eq!(pairs[8], DVec2::splat(9.0));
        // Fused multiply–adds round once, as `f64::mul_add`.
        let c: [f64; 8] = [1.0, -0.0, 2.5, f64::INFINITY, 0.0, -1e300, 1e-300, 3.0];
        // SAFETY: `c` holds eight values.
        let z = unsafe { F64x8::load_unchecked(cap, &c, 0) };
        let fused = lanes_of(x.mul_add(y, z));
        let less = lanes_of(x.mul_sub(y, z));
        for l in 0..8 {
            assert_eq!(fused[l], a[l].mul_add(b[l], c[l]).to_bits(), "lane {l}");
            assert_eq!(less[l], a[l].mul_add(b[l], -c[l]).to_bits(), "lane {l}");
        }
    }

    #[target_feature(enable = "avx2")]
    fn check_four_lanes(cap: Avx2) {
        let (t, lanes, v) = table();
        let rows = Quads::new(cap, &t, &lanes, 2);
        assert_eq!(rows.len(), 1);
        // SAFETY: the block has a slot.
        let (slot, _, _) = unsafe { rows.slot(0) };
        // SAFETY: every neighbour is below 16.
        let got = unsafe { slot.load(&v) }.to_array();
        assert_eq!(got, [3, 0, 11, 5].map(|j| v[j]));
        // SAFETY: as above, for block 1 (two slots).
        let (slot, _, _) = unsafe { Quads::new(cap, &t, &lanes, 1).slot(0) };
        // SAFETY: as above.
        assert_eq!(
            unsafe { slot.load(&v) }.to_array(),
            [5, 6, 7, 8].map(|j| v[j])
        );
    }

    #[test]
    fn lanes_load_each_rows_neighbours_and_round_as_scalars() {
        if let Some(cap) = Avx2::detect() {
            // SAFETY: the processor has AVX2 and FMA (`cap`).
            unsafe { check_four_lanes(cap) };
        }
        if let Some(cap) = Avx512::detect() {
            // SAFETY: the processor has AVX2, FMA, AVX-512F and AVX-512VL
            // (`cap`).
            unsafe { check_eight_lanes(cap) };
        }
    }
}
