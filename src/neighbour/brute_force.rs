//! All-pairs neighbour search: slow, obviously right, the reference for tests.

use super::{build_chunked, check_input, within, NeighbourList, NeighbourSearch};
use crate::error::Result;
use glam::DVec2;

/// Tests every pair: `O(n²)`. Use it to check other searches, or for a few
/// hundred particles.
#[derive(Debug, Clone, Copy, Default)]
pub struct BruteForce;

impl NeighbourSearch for BruteForce {
    fn search(&mut self, positions: &[DVec2], radius: f64, list: &mut NeighbourList) -> Result<()> {
        check_input(positions, radius)?;
        let r2 = radius * radius;
        build_chunked(positions.len(), list, |i, out| {
            let xi = positions[i];
            for (j, &xj) in positions.iter().enumerate() {
                if j != i && within(xi, xj, r2) {
                    out.push(j as u32);
                }
            }
        });
        Ok(())
    }
}
