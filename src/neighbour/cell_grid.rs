//! Uniform cell grid with a counting sort: the production neighbour search.

use super::{append_within, build_chunked, check_input, NeighbourList, NeighbourSearch};
use crate::error::{Error, Result};
use glam::DVec2;
use rayon::prelude::*;

/// Cells per particle above which the grid switches from a dense array of
/// cells to a sorted list of occupied cells (a scene whose particles are far
/// apart, such as fragments thrown off a body).
const MAX_DENSE_CELLS_PER_PARTICLE: usize = 8;

/// Cell side as a multiple of the search radius: a hair over 1, so that the
/// rounding of `(x - x_min) / cell` can never put two particles closer than
/// the radius two cells apart.
const CELL_SAFETY: f64 = 1.0 + 1e-9;

/// Neighbour search on a uniform grid of square cells whose side is the
/// search radius. Particles are sorted into cells by a counting sort (CSR of
/// cells); each particle then scans its own and the 8 adjacent cells.
/// Building costs `O(n)`, and the list is the same for any thread count.
///
/// The grid's memory is kept between calls.
#[derive(Debug, Clone, Default)]
pub struct CellGrid {
    cell_of: Vec<u64>,
    cell_start: Vec<usize>,
    sorted: Vec<u32>,
    /// `positions[sorted[k]]`: each cell's positions side by side, so that
    /// a particle's candidates are read in order, not gathered.
    sorted_position: Vec<DVec2>,
    sparse_keys: Vec<(u64, u32)>,
}

/// Geometry of the grid for one search.
#[derive(Debug, Clone, Copy)]
struct GridFrame {
    lo: DVec2,
    inv_cell: f64,
    nx: u64,
    ny: u64,
}

impl GridFrame {
    #[inline]
    fn cell_coords(&self, p: DVec2) -> (u64, u64) {
        let c = (p - self.lo) * self.inv_cell;
        // Positions are finite and >= lo, so these are non-negative; the
        // `min` guards the far edge against rounding.
        ((c.x as u64).min(self.nx - 1), (c.y as u64).min(self.ny - 1))
    }
}

impl CellGrid {
    /// An empty grid; memory is allocated on the first search.
    pub fn new() -> Self {
        Self::default()
    }

    fn frame(positions: &[DVec2], radius: f64) -> Result<GridFrame> {
        let (lo, hi) = positions
            .par_iter()
            .fold(
                || (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                |(lo, hi), p| (lo.min(*p), hi.max(*p)),
            )
            .reduce(
                || (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        let cell = radius * CELL_SAFETY;
        let extent = (hi - lo) / cell;
        let limit = (u32::MAX - 2) as f64;
        if extent.x >= limit || extent.y >= limit {
            return Err(Error::InvalidParticles(format!(
                "particles span {:?} m, over 4e9 search radii of {radius} m: a particle has \
                 probably flown off; check the scene for instability",
                hi - lo
            )));
        }
        Ok(GridFrame {
            lo,
            inv_cell: 1.0 / cell,
            nx: extent.x as u64 + 1,
            ny: extent.y as u64 + 1,
        })
    }

    fn search_dense(
        &mut self,
        positions: &[DVec2],
        r2: f64,
        f: GridFrame,
        list: &mut NeighbourList,
    ) {
        let n = positions.len();
        let ncell = (f.nx * f.ny) as usize;
        positions
            .par_iter()
            .map(|p| {
                let (cx, cy) = f.cell_coords(*p);
                cy * f.nx + cx
            })
            .collect_into_vec(&mut self.cell_of);
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.sorted.clear();
        self.sorted.resize(n, 0);
        let mut fill = self.cell_start.clone();
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut fill[c as usize];
            self.sorted[*slot] = i as u32;
            *slot += 1;
        }
        self.sorted
            .par_iter()
            .map(|&i| positions[i as usize])
            .collect_into_vec(&mut self.sorted_position);
        let (start, sorted) = (&self.cell_start, &self.sorted);
        let sorted_position = &self.sorted_position;
        build_chunked(n, list, |i, out| {
            let xi = positions[i];
            let (cx, cy) = f.cell_coords(xi);
            for y in cy.saturating_sub(1)..=(cy + 1).min(f.ny - 1) {
                let row = y * f.nx;
                let c0 = (row + cx.saturating_sub(1)) as usize;
                let c1 = (row + (cx + 1).min(f.nx - 1)) as usize;
                // Cells of one row are contiguous in the CSR.
                let cells = start[c0]..start[c1 + 1];
                let candidates = sorted[cells.clone()].iter().copied();
                let at = sorted_position[cells].iter().copied();
                append_within(out, candidates, i, xi, at, r2);
            }
        });
    }

    fn search_sparse(
        &mut self,
        positions: &[DVec2],
        r2: f64,
        f: GridFrame,
        list: &mut NeighbourList,
    ) {
        let key = |cx: u64, cy: u64| (cy << 32) | cx;
        positions
            .par_iter()
            .enumerate()
            .map(|(i, p)| {
                let (cx, cy) = f.cell_coords(*p);
                (key(cx, cy), i as u32)
            })
            .collect_into_vec(&mut self.sparse_keys);
        self.sparse_keys.par_sort_unstable();
        let keys = &self.sparse_keys;
        build_chunked(positions.len(), list, |i, out| {
            let xi = positions[i];
            let (cx, cy) = f.cell_coords(xi);
            for y in cy.saturating_sub(1)..=(cy + 1).min(f.ny - 1) {
                let k0 = key(cx.saturating_sub(1), y);
                let k1 = key((cx + 1).min(f.nx - 1), y);
                let a = keys.partition_point(|e| e.0 < k0);
                let b = keys.partition_point(|e| e.0 <= k1);
                let row = keys[a..b].iter().map(|&(_, j)| j);
                let at = row.clone().map(|j| positions[j as usize]);
                append_within(out, row, i, xi, at, r2);
            }
        });
    }
}

impl NeighbourSearch for CellGrid {
    fn search(&mut self, positions: &[DVec2], radius: f64, list: &mut NeighbourList) -> Result<()> {
        check_input(positions, radius)?;
        if positions.is_empty() {
            list.offsets.clear();
            list.offsets.push(0);
            list.indices.clear();
            return Ok(());
        }
        let frame = Self::frame(positions, radius)?;
        let r2 = radius * radius;
        let cells = frame.nx.saturating_mul(frame.ny);
        let dense_limit = (MAX_DENSE_CELLS_PER_PARTICLE * positions.len()).max(4096) as u64;
        if cells <= dense_limit {
            self.search_dense(positions, r2, frame, list);
        } else {
            self.search_sparse(positions, r2, frame, list);
        }
        Ok(())
    }
}
