//! Crack measurements of a gravity-dam section, robust enough to compare
//! runs: where the neck crack meets each face, whether it cuts the
//! section, where the base crack runs, how deep a crack splits the dam
//! below the neck, and in which directions bonds broke.
//!
//! Every measure works on the reference positions of the dam's particles
//! and a cracked flag per particle (damage at or above a level the caller
//! chooses), so that the crack pattern is read where the material was,
//! whatever the displacements. Cracked particles closer than 1.5 dx are
//! one crack ([`cluster_labels`]); a particle is *at* a face when it lies
//! within 1.5 dx of it (the lattice's outermost particles sit dx/2 inside
//! the boundary).

use super::cluster_labels;
use crate::bonds::BondStore;
use crate::error::{Error, Result};
use crate::geometry::GravityDamSection;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Half-height (m) of the band about the neck elevation in which a crack
/// counts as the neck crack (it must meet the downstream face there).
pub const NECK_BAND_M: f64 = 12.0;

/// Distance (m) from the upstream face within which the neck crack counts
/// as having cut through the section.
pub const CUT_THROUGH_M: f64 = 1.0;

/// Distance (m) from every face beyond which a cracked particle is
/// interior (for [`DamCracks::vertical_split_depth_m`]).
pub const INTERIOR_M: f64 = 3.0;

/// Where the cracks of a dam section run, in the reference configuration
/// (m; heel at the origin, x downstream, y up). A measure that does not
/// apply (no base crack, a crack that does not reach a face) is `None`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DamCracks {
    /// Whether the neck crack, the largest crack that meets the downstream
    /// face within [`NECK_BAND_M`] of the neck elevation, reaches to
    /// within [`CUT_THROUGH_M`] of the upstream face, in the same band.
    pub neck_cut_through: bool,
    /// Elevation (m) at which the neck crack meets the downstream face:
    /// the median y of its particles at that face within the neck band.
    pub neck_crack_downstream_y_m: Option<f64>,
    /// Elevation (m) at which the neck crack meets the upstream face: the
    /// median y of its particles within [`CUT_THROUGH_M`] of it in the
    /// neck band.
    pub neck_crack_upstream_y_m: Option<f64>,
    /// Where the base crack starts (m): the smallest x of its particles at
    /// the dam–foundation interface. The base crack is the crack with the
    /// most particles at the interface.
    pub base_crack_start_x_m: Option<f64>,
    /// Length (m) of the base crack along the interface: the number of
    /// lattice columns its interface particles occupy, times dx.
    pub base_crack_interface_length_m: Option<f64>,
    /// Elevation (m) at which the base crack first meets the downstream
    /// face: the lowest y of its particles at that face above the
    /// interface (the same crack may run on to the neck through a split).
    pub base_crack_downstream_y_m: Option<f64>,
    /// Depth (m) below the neck elevation of the lowest interior cracked
    /// particle (more than [`INTERIOR_M`] from every face) of a crack that
    /// reaches the neck band: a vertical split shows as a depth of tens of
    /// metres, a neck crack alone as a few.
    pub vertical_split_depth_m: Option<f64>,
}

impl DamCracks {
    /// Measures the cracks of `section` from the reference positions `x0`
    /// (m) of its particles, which of them are cracked (`cracked`, one
    /// flag per particle) and the lattice spacing `dx` (m).
    pub fn measure(
        section: &GravityDamSection,
        x0: &[DVec2],
        cracked: &[bool],
        dx: f64,
    ) -> Result<Self> {
        section.validate()?;
        crate::error::require_positive("dx", dx)?;
        if cracked.len() != x0.len() {
            return Err(Error::IncompatibleParts(format!(
                "{} cracked flags for {} particles",
                cracked.len(),
                x0.len()
            )));
        }
        let pts: Vec<DVec2> = (0..x0.len())
            .filter(|&i| cracked[i])
            .map(|i| x0[i])
            .collect();
        let labels = cluster_labels(&pts, 1.5 * dx)?;
        let faces = Faces::of(section);
        let at = 1.5 * dx;
        let neck_y = section.neck_height;
        let in_band = |p: DVec2| (p.y - neck_y).abs() <= NECK_BAND_M;
        let downstream = |p: DVec2| faces.downstream_distance(p) <= at;
        let upstream = |p: DVec2| p.x <= CUT_THROUGH_M.max(0.5 * dx) + 1e-9;
        let interface = |p: DVec2| p.y <= at;
        // Clusters by label, in order of their lowest member.
        let mut members: std::collections::BTreeMap<usize, Vec<DVec2>> = Default::default();
        for (p, &l) in pts.iter().zip(&labels) {
            members.entry(l).or_default().push(*p);
        }
        let count = |c: &[DVec2], f: &dyn Fn(DVec2) -> bool| c.iter().filter(|p| f(**p)).count();
        // The neck crack: the largest cluster at the downstream face in
        // the band (ties: the last in the order of their lowest member).
        let neck = members
            .values()
            .filter(|c| count(c, &|p| downstream(p) && in_band(p)) > 0)
            .max_by_key(|c| c.len());
        let neck_down = neck.and_then(|c| median_y(c, |p| downstream(p) && in_band(p)));
        let neck_up = neck.and_then(|c| median_y(c, |p| upstream(p) && in_band(p)));
        // The base crack: the cluster with the most interface particles.
        let base = members
            .values()
            .filter(|c| count(c, &interface) > 0)
            .max_by_key(|c| count(c, &interface));
        let base_on_interface: Vec<DVec2> = base
            .map(|c| c.iter().copied().filter(|p| interface(*p)).collect())
            .unwrap_or_default();
        let columns: std::collections::BTreeSet<i64> = base_on_interface
            .iter()
            .map(|p| (p.x / dx).floor() as i64)
            .collect();
        // Where it first meets the downstream face going up: the base crack
        // may be one cluster with cracks higher up (a split to the neck).
        let base_down = base.and_then(|c| {
            c.iter()
                .filter(|p| downstream(**p) && !interface(**p))
                .map(|p| p.y)
                .reduce(f64::min)
        });
        // The deepest interior particle of the cracks that reach the band.
        let interior = |p: DVec2| {
            p.x > INTERIOR_M
                && p.y > INTERIOR_M
                && faces.downstream_distance(p) > INTERIOR_M
                && p.y < section.height - INTERIOR_M
        };
        let lowest = members
            .values()
            .filter(|c| c.iter().any(|p| in_band(*p)))
            .flat_map(|c| c.iter().copied().filter(|p| interior(*p)))
            .map(|p| p.y)
            .fold(None, |m: Option<f64>, y| Some(m.map_or(y, |m| m.min(y))));
        Ok(Self {
            neck_cut_through: neck_up.is_some(),
            neck_crack_downstream_y_m: neck_down,
            neck_crack_upstream_y_m: neck_up,
            base_crack_start_x_m: base_on_interface.iter().map(|p| p.x).reduce(f64::min),
            base_crack_interface_length_m: base.map(|_| columns.len() as f64 * dx),
            base_crack_downstream_y_m: base_down,
            vertical_split_depth_m: lowest.map(|y| (neck_y - y).max(0.0)),
        })
    }
}

/// The median elevation (m) of the points of `c` that pass `keep`; `None`
/// if none does.
fn median_y(c: &[DVec2], keep: impl Fn(DVec2) -> bool) -> Option<f64> {
    let mut y: Vec<f64> = c
        .iter()
        .copied()
        .filter(|p| keep(*p))
        .map(|p| p.y)
        .collect();
    if y.is_empty() {
        return None;
    }
    y.sort_by(f64::total_cmp);
    let n = y.len();
    Some(if n % 2 == 1 {
        y[n / 2]
    } else {
        0.5 * (y[n / 2 - 1] + y[n / 2])
    })
}

/// The downstream face of a section: toe to neck to crest.
struct Faces {
    toe: DVec2,
    neck: DVec2,
    crest: DVec2,
}

impl Faces {
    fn of(s: &GravityDamSection) -> Self {
        Self {
            toe: DVec2::new(s.base_width, 0.0),
            neck: s.neck(),
            crest: DVec2::new(s.crest_width, s.height),
        }
    }

    /// Distance (m) from `p` to the downstream face.
    fn downstream_distance(&self, p: DVec2) -> f64 {
        segment_distance(p, self.toe, self.neck).min(segment_distance(p, self.neck, self.crest))
    }
}

/// Distance (m) from `p` to the segment from `a` to `b`.
fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).length()
}

/// Broken bonds counted by their direction in the reference
/// configuration, each bond once: within 5° of horizontal, of a diagonal
/// (45° or 135°), of vertical, or none of these. On the square lattice the
/// first three are the only directions of the nearest and next-nearest
/// bonds, so the counts show how far a crack path follows the lattice.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BondDirections {
    /// Bonds within 5° of horizontal.
    pub deg_0: usize,
    /// Bonds within 5° of 45° or 135°.
    pub deg_45: usize,
    /// Bonds within 5° of vertical.
    pub deg_90: usize,
    /// Every other broken bond.
    pub other: usize,
}

impl BondDirections {
    /// Counts the broken bonds of `bonds` between two particles that
    /// `include` accepts, directions from the reference positions `x0`
    /// (m).
    pub fn of_broken<B: BondStore>(
        bonds: &B,
        x0: &[DVec2],
        include: impl Fn(usize) -> bool,
    ) -> Result<Self> {
        let list = bonds.bonds();
        if list.len() != x0.len() {
            return Err(Error::IncompatibleParts(format!(
                "bonds of {} particles for {} positions",
                list.len(),
                x0.len()
            )));
        }
        let mut out = Self::default();
        for i in 0..list.len() {
            for c in list.offsets[i]..list.offsets[i + 1] {
                let j = list.indices[c] as usize;
                if j <= i || !bonds.is_broken(c) || !include(i) || !include(j) {
                    continue;
                }
                let d = x0[j] - x0[i];
                out.add(d.y.atan2(d.x).to_degrees());
            }
        }
        Ok(out)
    }

    /// Counts one bond of direction `deg` (degrees, any range).
    fn add(&mut self, deg: f64) {
        let a = deg.rem_euclid(180.0);
        let near = |t: f64| (a - t).abs() <= 5.0;
        if near(0.0) || near(180.0) {
            self.deg_0 += 1;
        } else if near(45.0) || near(135.0) {
            self.deg_45 += 1;
        } else if near(90.0) {
            self.deg_90 += 1;
        } else {
            self.other += 1;
        }
    }
}

/// Largest displacement (m) of the points `x` from their reference
/// positions `x0`, relative to a base that moved by `base` (m); `None` if
/// any position is not finite (a run that went wrong).
pub fn largest_displacement(x: &[DVec2], x0: &[DVec2], base: DVec2) -> Option<f64> {
    let mut m = 0.0_f64;
    for (x, x0) in x.iter().zip(x0) {
        if !x.is_finite() {
            return None;
        }
        m = m.max((*x - *x0 - base).length());
    }
    Some(m)
}

/// How many of the points `x` moved more than `limit` (m) from their
/// reference positions `x0`, relative to a base that moved by `base` (m):
/// a few loose fragments, or a block. A point that is not finite counts.
pub fn displaced_beyond(x: &[DVec2], x0: &[DVec2], base: DVec2, limit: f64) -> usize {
    x.iter()
        .zip(x0)
        .filter(|(x, x0)| !x.is_finite() || (**x - **x0 - base).length() > limit)
        .count()
}

/// How many of the particles `of` (indices into `x`) end closer than
/// `distance` (m) to another particle of `x`: matter passing through
/// matter. On a lattice of spacing `dx` the particles of a solid stay
/// about `dx` apart, cracked or not, while a particle that lost every
/// bond and meets no contact force passes through the rest, always within
/// `dx/√2` of one of its sites. Errors: a
/// distance that is not positive and finite, a position that is not
/// finite, or an index out of range.
pub fn overlapping(x: &[DVec2], of: &[usize], distance: f64) -> Result<usize> {
    use crate::neighbour::{CellGrid, NeighbourList, NeighbourSearch};
    if let Some(&i) = of.iter().find(|&&i| i >= x.len()) {
        return Err(Error::invalid(
            "particle index",
            i,
            format!("must be below the particle count {}", x.len()),
        ));
    }
    let mut list = NeighbourList::default();
    CellGrid::new().search(x, distance, &mut list)?;
    Ok(of
        .iter()
        .filter(|&&i| !list.neighbours(i).is_empty())
        .count())
}

#[cfg(test)]
mod tests;
