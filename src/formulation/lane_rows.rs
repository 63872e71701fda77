//! The rows a pass computes at once, as lanes: [`LaneRows`] gives a pass
//! its rows' pairs slot by slot, [`Neighbours`] loads a slot's neighbours'
//! values. [`Row`] is one row of a neighbour list as one lane, the
//! portable form of every pass; the wide forms, over the lane tables, are
//! in the `lane_width` module.

use crate::columns::VectorColumns;
use crate::neighbour::NeighbourList;
use crate::simd::Lanes;
use glam::DVec2;

/// The neighbours of one slot's lanes, which load their values from
/// per-particle arrays.
pub(crate) trait Neighbours: Copy {
    /// The lanes loaded.
    type V: Lanes;

    /// The lanes' neighbours' entries of `v`, without bounds checks.
    ///
    /// # Safety
    /// Every neighbour is below `v.len()` (consecutive neighbours end at
    /// the first plus `N - 1`).
    unsafe fn load(&self, v: &[f64]) -> Self::V;

    /// [`Self::load`] of the x and y columns of `c`.
    ///
    /// # Safety
    /// As for [`Self::load`], with `c.len()`.
    #[inline(always)]
    unsafe fn load_columns(&self, c: &VectorColumns) -> (Self::V, Self::V) {
        // SAFETY: the caller's contract.
        unsafe { (self.load(&c.x), self.load(&c.y)) }
    }

    /// The lanes' neighbours' x and y components of `v`, without bounds
    /// checks.
    ///
    /// # Safety
    /// As for [`Self::load`], with `v.len()`; every neighbour is below
    /// 2³⁰.
    unsafe fn load_pairs(&self, v: &[DVec2]) -> (Self::V, Self::V);
}

/// The slots of the rows a lane pass computes at once, with one per-pair
/// vector field in their layout.
pub(crate) trait LaneRows: Copy {
    /// The lanes, one per row.
    type V: Lanes;
    /// A slot's neighbours.
    type Slot: Neighbours<V = Self::V>;

    /// The capability the rows' lanes are made with.
    fn cap(&self) -> <Self::V as Lanes>::Cap;

    /// Number of slots.
    fn len(&self) -> usize;

    /// Slot `s`: its neighbours and the field's x and y lanes, without
    /// bounds checks (which cost as much as the pair arithmetic they
    /// guard).
    ///
    /// # Safety
    /// `s < self.len()`.
    unsafe fn slot(&self, s: usize) -> (Self::Slot, Self::V, Self::V);
}

/// One lane's neighbour: a particle index. Its loads check their bounds.
#[derive(Clone, Copy, Debug)]
pub(crate) struct One(usize);

impl Neighbours for One {
    type V = f64;

    #[inline(always)]
    unsafe fn load(&self, v: &[f64]) -> f64 {
        v[self.0]
    }

    #[inline(always)]
    unsafe fn load_pairs(&self, v: &[DVec2]) -> (f64, f64) {
        (v[self.0].x, v[self.0].y)
    }
}

/// One row of a neighbour list as one lane: slot `s` is the row's `s`-th
/// pair, with a per-pair vector field read at that pair's index.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Row<'a> {
    /// The row's neighbours.
    j: &'a [u32],
    /// The field's entries of the row's pairs.
    field: &'a [DVec2],
}

impl<'a> Row<'a> {
    /// Row `i` of `list`, with `field` indexed by pair.
    #[inline(always)]
    pub(crate) fn new(list: &'a NeighbourList, field: &'a [DVec2], i: usize) -> Self {
        let r = list.offsets[i]..list.offsets[i + 1];
        Self {
            j: &list.indices[r.clone()],
            field: &field[r],
        }
    }
}

impl LaneRows for Row<'_> {
    type V = f64;
    type Slot = One;

    #[inline(always)]
    fn cap(&self) {}

    #[inline(always)]
    fn len(&self) -> usize {
        self.j.len()
    }

    #[inline(always)]
    unsafe fn slot(&self, s: usize) -> (One, f64, f64) {
        let g = self.field[s];
        (One(self.j[s] as usize), g.x, g.y)
    }
}
