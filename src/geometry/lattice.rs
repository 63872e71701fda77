//! Square lattices and the particles they place in a shape.

use super::Shape;
use crate::error::{require_positive, Error, Result};
use crate::particles::{ParticleFlags, ParticleInit, Particles};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Relative tolerance (in units of `dx`) within which a node counts as lying
/// on a shape's boundary.
pub const BOUNDARY_TOLERANCE: f64 = 1e-9;

/// The 8 lattice neighbours, edge neighbours first so that they win ties.
const NEIGHBOUR_OFFSETS: [(i64, i64); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, 1),
    (1, -1),
    (-1, -1),
];

/// A square lattice: nodes at `origin + (i, j) · dx` for all integers `i, j`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lattice {
    /// Node spacing (m).
    pub dx: f64,
    /// One node of the lattice (m).
    pub origin: DVec2,
}

/// One lattice node inside a shape, with the area it represents.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LatticeSite {
    /// Node position (m).
    pub position: DVec2,
    /// Area (m²) the node represents: the part of its `dx × dx` cell inside
    /// the shape, plus inside slivers of adjacent cells whose nodes are
    /// outside (see [`Lattice::fill`]).
    pub area: f64,
}

impl Lattice {
    /// A lattice of spacing `dx` (m) through `origin` (m).
    pub fn new(dx: f64, origin: DVec2) -> Result<Self> {
        require_positive("dx", dx)?;
        if !origin.is_finite() {
            return Err(Error::invalid(
                "origin",
                format!("{origin:?}"),
                "must be finite",
            ));
        }
        Ok(Self { dx, origin })
    }

    /// Every node inside `shape` or on its boundary, row by row from the
    /// bottom (y), left to right (x) within a row.
    ///
    /// Each site carries the area of its lattice cell that lies inside the
    /// shape (`dx²` in the interior, less on the boundary), plus the inside
    /// part of any cell whose node lies just outside the shape and has this
    /// site as its nearest included neighbour. The areas therefore add up to
    /// the shape's area, so that masses are right along slanted faces.
    pub fn fill(&self, shape: &impl Shape) -> Result<Vec<LatticeSite>> {
        let (lo, hi) = shape.bounding_box();
        let tol = BOUNDARY_TOLERANCE * self.dx;
        let i0 = ((lo.x - self.origin.x) / self.dx - BOUNDARY_TOLERANCE).ceil() as i64;
        let i1 = ((hi.x - self.origin.x) / self.dx + BOUNDARY_TOLERANCE).floor() as i64;
        let j0 = ((lo.y - self.origin.y) / self.dx - BOUNDARY_TOLERANCE).ceil() as i64;
        let j1 = ((hi.y - self.origin.y) / self.dx + BOUNDARY_TOLERANCE).floor() as i64;
        let count = (i1 - i0 + 1).max(0) as u128 * (j1 - j0 + 1).max(0) as u128;
        if count > u32::MAX as u128 {
            return Err(Error::InvalidGeometry(format!(
                "a lattice of dx = {} m over this shape would test {count} nodes; use a coarser dx",
                self.dx
            )));
        }
        // Nodes one cell beyond the box can still have part of their cell
        // inside the shape (along slanted faces); that area goes to the
        // nearest included neighbour so that the volumes tile the shape.
        let (ni, nj) = ((i1 - i0 + 3) as usize, (j1 - j0 + 3) as usize);
        let node = |i: i64, j: i64| self.origin + DVec2::new(i as f64, j as f64) * self.dx;
        let mut slot: Vec<Option<u32>> = vec![None; ni * nj];
        let at = |i: i64, j: i64| (j - j0 + 1) as usize * ni + (i - i0 + 1) as usize;
        let mut sites = Vec::new();
        for j in j0..=j1 {
            for i in i0..=i1 {
                let p = node(i, j);
                if shape.contains(p, tol) {
                    let area = shape.area_in_square(p, self.dx);
                    if area > 0.0 {
                        slot[at(i, j)] = Some(sites.len() as u32);
                        sites.push(LatticeSite { position: p, area });
                    }
                }
            }
        }
        for j in (j0 - 1)..=(j1 + 1) {
            for i in (i0 - 1)..=(i1 + 1) {
                if slot[at(i, j)].is_some() {
                    continue;
                }
                let p = node(i, j);
                let area = shape.area_in_square(p, self.dx);
                if area <= 0.0 {
                    continue;
                }
                let mut best: Option<(f64, u32)> = None;
                for (di, dj) in NEIGHBOUR_OFFSETS {
                    let (a, b) = (i + di, j + dj);
                    if a < i0 - 1 || a > i1 + 1 || b < j0 - 1 || b > j1 + 1 {
                        continue;
                    }
                    if let Some(k) = slot[at(a, b)] {
                        let d = (sites[k as usize].position - p).length_squared();
                        if best.is_none_or(|(bd, _)| d < bd) {
                            best = Some((d, k));
                        }
                    }
                }
                if let Some((_, k)) = best {
                    sites[k as usize].area += area;
                }
            }
        }
        if sites.is_empty() {
            return Err(Error::InvalidGeometry(format!(
                "no lattice node of spacing {} m falls inside the shape",
                self.dx
            )));
        }
        Ok(sites)
    }
}

impl Particles {
    /// Appends one particle per site, at rest, with the site's area as its
    /// volume, the given density (kg/m³), region id and flags. Returns the
    /// index range of the new particles.
    pub fn add_sites(
        &mut self,
        sites: &[LatticeSite],
        density: f64,
        region: u32,
        flags: ParticleFlags,
    ) -> Result<std::ops::Range<usize>> {
        require_positive("density", density)?;
        let start = self.len();
        for s in sites {
            self.push(ParticleInit {
                position: s.position,
                velocity: DVec2::ZERO,
                volume: s.area,
                density,
                region,
                flags,
            });
        }
        Ok(start..self.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Rectangle;
    use approx::assert_relative_eq;

    #[test]
    fn rectangle_fill_counts_boundary_nodes_and_tiles_area() {
        let r = Rectangle::new(DVec2::ZERO, DVec2::new(2.0, 1.0)).unwrap();
        let sites = Lattice::new(0.5, DVec2::ZERO).unwrap().fill(&r).unwrap();
        assert_eq!(sites.len(), 5 * 3);
        let area: f64 = sites.iter().map(|s| s.area).sum();
        assert_relative_eq!(area, 2.0, epsilon = 1e-12);
        assert_eq!(sites[0].area, 0.0625); // corner: a quarter cell
    }

    #[test]
    fn cell_centred_fill_gives_full_cells() {
        let r = Rectangle::new(DVec2::ZERO, DVec2::new(1.0, 0.2)).unwrap();
        let sites = Lattice::new(0.1, DVec2::splat(0.05))
            .unwrap()
            .fill(&r)
            .unwrap();
        assert_eq!(sites.len(), 20);
        assert!(sites.iter().all(|s| (s.area - 0.01).abs() < 1e-15));
    }

    #[test]
    fn bad_lattices_are_errors() {
        assert!(Lattice::new(0.0, DVec2::ZERO).is_err());
        assert!(Lattice::new(-1.0, DVec2::ZERO).is_err());
        assert!(Lattice::new(f64::NAN, DVec2::ZERO).is_err());
        let tiny = Rectangle::new(DVec2::splat(0.1), DVec2::splat(0.2)).unwrap();
        assert!(Lattice::new(1.0, DVec2::ZERO).unwrap().fill(&tiny).is_err());
    }
}
