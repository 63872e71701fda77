//! Neighbour search: which particles lie within a radius of each other.
//!
//! Every search fills the same [`NeighbourList`]: for each particle `i`, the
//! indices `j ≠ i` with `|x_i - x_j|² < r²`, sorted ascending. The answer is
//! therefore canonical: two searches agree exactly or one of them is wrong.

mod brute_force;
mod cell_grid;

pub use brute_force::BruteForce;
pub use cell_grid::CellGrid;

use crate::error::Result;
use glam::DVec2;

/// The pair test every search uses, so that all of them agree to the bit.
#[inline]
pub fn within(a: DVec2, b: DVec2, radius_squared: f64) -> bool {
    (a - b).length_squared() < radius_squared
}

/// Neighbour lists in compressed sparse row form.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct NeighbourList {
    /// `offsets[i]..offsets[i + 1]` indexes `indices` for particle `i`;
    /// `offsets.len() == n + 1`.
    pub offsets: Vec<usize>,
    /// Neighbour indices, ascending within each particle's range.
    pub indices: Vec<u32>,
}

impl NeighbourList {
    /// Number of particles the list was built for.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True when the list covers no particle.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Neighbours of particle `i` (excluding `i` itself).
    #[inline]
    pub fn neighbours(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Total number of (directed) pairs: each unordered pair counts twice.
    pub fn pair_count(&self) -> usize {
        self.indices.len()
    }

    /// Whether this is a well-formed list of `n` particles: `n + 1`
    /// offsets running from 0, never decreasing, to the pair count, and
    /// every index below `n` (and the pair count below `u32::MAX`). The
    /// solvers' vector passes read particle data at these indices without
    /// bounds checks, so they refuse a list that is not.
    pub fn is_list_of(&self, n: usize) -> bool {
        self.offsets.len() == n + 1
            && self.offsets.first() == Some(&0)
            && self.offsets.windows(2).all(|w| w[0] <= w[1])
            && self.offsets[n] == self.indices.len()
            && self.indices.len() < u32::MAX as usize
            && self.indices.iter().all(|&j| (j as usize) < n)
    }

    /// Mean number of neighbours per particle.
    pub fn mean_neighbours(&self) -> f64 {
        if self.is_empty() {
            0.0
        } else {
            self.pair_count() as f64 / self.len() as f64
        }
    }
}

/// A method that finds all neighbours within a radius.
pub trait NeighbourSearch: Send + Sync {
    /// Fills `list` with, for each position, the indices of the other
    /// positions closer than `radius` (m), ascending. Reuses `list`'s memory.
    ///
    /// Errors: a non-positive or non-finite radius, a non-finite position, or
    /// more than `u32::MAX` particles.
    fn search(&mut self, positions: &[DVec2], radius: f64, list: &mut NeighbourList) -> Result<()>;
}

/// Checks the arguments every search takes.
pub(crate) fn check_input(positions: &[DVec2], radius: f64) -> Result<()> {
    crate::error::require_positive("radius", radius)?;
    if positions.len() >= u32::MAX as usize {
        return Err(crate::error::Error::InvalidParticles(format!(
            "{} particles exceed the u32 index range of the neighbour list",
            positions.len()
        )));
    }
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(crate::error::Error::InvalidParticles(format!(
            "particle {i} has a non-finite position {:?}",
            positions[i]
        )));
    }
    Ok(())
}

/// Appends to `out` the `candidates` `j ≠ i` whose positions, given in
/// the same order by `at`, lie [`within`] `r2` of `xi`, in the order
/// given. Each candidate is written and then kept or overwritten by the
/// next, without a branch on the test: about a third of a cell grid's
/// candidates pass it, in no order a branch predictor can learn.
#[inline]
pub(crate) fn append_within<I, P>(
    out: &mut Vec<u32>,
    candidates: I,
    i: usize,
    xi: DVec2,
    at: P,
    r2: f64,
) where
    I: ExactSizeIterator<Item = u32>,
    P: Iterator<Item = DVec2>,
{
    out.reserve(candidates.len());
    let spare = out.spare_capacity_mut();
    let mut kept = 0;
    for (j, xj) in candidates.zip(at) {
        spare[kept].write(j);
        kept += usize::from(j as usize != i && within(xi, xj, r2));
    }
    // SAFETY: the first `kept` spare elements were written just above, and
    // `kept` is at most the reserved room.
    unsafe { out.set_len(out.len() + kept) };
}

/// Sorts a row of neighbour indices ascending: by insertion where it is
/// short, by `sort_unstable` where it is long. A cell grid's row is a few
/// ascending runs, one per cell, and on rows of 20 to 40 such pairs
/// insertion takes less time than `sort_unstable`.
#[inline]
pub(crate) fn sort_row(row: &mut [u32]) {
    const SHORT: usize = 48;
    if row.len() > SHORT {
        row.sort_unstable();
        return;
    }
    for k in 1..row.len() {
        let x = row[k];
        let mut m = k;
        while m > 0 && row[m - 1] > x {
            row[m] = row[m - 1];
            m -= 1;
        }
        row[m] = x;
    }
}

/// Particles per parallel work item when lists are built in chunks.
pub(crate) const CHUNK: usize = 2048;

/// Builds a CSR list from a per-particle gather in parallel chunks.
/// `gather` appends the neighbours of `i` to the vector it is given; they
/// are then sorted ascending.
pub(crate) fn build_chunked<F>(n: usize, list: &mut NeighbourList, gather: F)
where
    F: Fn(usize, &mut Vec<u32>) + Sync,
{
    use rayon::prelude::*;
    // Room for as many pairs per particle as the list held before, plus a
    // margin, so that the chunks rarely grow.
    let per_particle = list.indices.len() / list.len().max(1) + 4;
    let chunks: Vec<(Vec<usize>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let start = c * CHUNK;
            let end = (start + CHUNK).min(n);
            let mut counts = Vec::with_capacity(end - start);
            let mut idx = Vec::with_capacity((end - start) * per_particle);
            for i in start..end {
                let before = idx.len();
                gather(i, &mut idx);
                sort_row(&mut idx[before..]);
                counts.push(idx.len() - before);
            }
            (counts, idx)
        })
        .collect();
    list.offsets.clear();
    list.offsets.reserve(n + 1);
    list.offsets.push(0);
    let mut total = 0;
    for (counts, _) in &chunks {
        for c in counts {
            total += c;
            list.offsets.push(total);
        }
    }
    // The chunks' pairs are copied into place in parallel.
    list.indices.resize(total, 0);
    let mut rest = list.indices.as_mut_slice();
    let mut parts = Vec::with_capacity(chunks.len());
    for (_, idx) in &chunks {
        let (part, tail) = rest.split_at_mut(idx.len());
        parts.push((part, idx));
        rest = tail;
    }
    parts
        .into_par_iter()
        .for_each(|(part, idx)| part.copy_from_slice(idx));
}

#[cfg(test)]
mod tests {
    use super::sort_row;

    #[test]
    fn rows_of_every_length_sort_as_sort_unstable_sorts_them() {
        let mut seed = 0x2545_F491_4F6C_DD1D_u64;
        for len in (0..120).chain([500]) {
            for runs in [1, 3, 9] {
                // `runs` interleaved ascending runs, as cells give them,
                // with a little noise on top.
                let row: Vec<u32> = (0..len)
                    .map(|k| {
                        seed ^= seed << 13;
                        seed ^= seed >> 7;
                        seed ^= seed << 17;
                        ((k % runs) * 1000 + k / runs) as u32 + (seed % 3) as u32
                    })
                    .collect();
                let mut want = row.clone();
                want.sort_unstable();
                let mut got = row;
                sort_row(&mut got);
                assert_eq!(got, want, "length {len}, {runs} runs");
            }
        }
    }
}
