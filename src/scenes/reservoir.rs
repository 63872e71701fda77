//! The reservoir behind a gravity dam: hydrostatic pressure on the
//! upstream face, the Westergaard added mass and the uplift under the
//! base, as loads on the dam's particles.

use crate::error::{Error, Result};
use crate::geometry::GravityDamSection;
use crate::loads::{HorizontalAddedMass, ParticleLoads};
use crate::particles::Particles;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// A reservoir against a dam's vertical upstream face (`x = 0`, heel at
/// the origin, y up; see [`GravityDamSection`]), filled to `level` metres
/// above the base.
///
/// - **Hydrostatic pressure** `p(y) = ρ_w g (H - y)` on the face from the
///   base to the water level, pushing downstream (+x): resultant
///   `ρ_w g H² / 2` (N/m) at `H / 3`, moment `ρ_w g H³ / 6` (N·m/m) about
///   the base. A dead load, set before the shaking with the gravity state.
///   The pressure acts on the dam only: the foundation block's side is a
///   truncation of the rock, not a wetted face.
/// - **Westergaard added mass** (optional): `m_a(y) = (7/8) ρ_w √(H (H - y))`
///   per unit area of the face, moving with it horizontally only; in all
///   `(7/12) ρ_w H²` (kg/m). The hydrodynamic pressure of an incompressible
///   reservoir on a rigid vertical face, applied to the face's absolute
///   horizontal acceleration.
/// - **Uplift** (optional): the pore pressure under the base, the full
///   head `ρ_w g H` at the heel falling linearly to zero at the toe (no
///   tailwater, no drains), pushing the dam's lowest row up and the row
///   below it down by the same amount, so that the whole system's
///   reaction is unchanged.
///
/// Each particle takes the load of its share of the face (or base): the
/// face is split at the midpoints between neighbouring particles and the
/// pressure integrated exactly over each share, so the resultant force is
/// exact at any spacing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reservoir {
    /// Water level above the dam's base (m); 0: no reservoir. Koyna in
    /// 1967: 91.75 m ([`Reservoir::KOYNA_LEVEL_M`]).
    pub level: f64,
    /// Density of the water (kg/m³); 1000.
    pub water_density: f64,
    /// Whether the Westergaard added mass moves with the face.
    pub westergaard: bool,
    /// Whether the uplift acts under the base.
    pub uplift: bool,
}

impl Default for Reservoir {
    fn default() -> Self {
        Self::empty()
    }
}

/// The share of a face each of its particles takes: the particles'
/// coordinates along the face, and the span `[start, end]` (m) of the
/// face. Returns each particle's `(from, to)` (m), in the input order.
fn shares(coords: &[f64], start: f64, end: f64) -> Vec<(f64, f64)> {
    let mut order: Vec<usize> = (0..coords.len()).collect();
    order.sort_by(|&a, &b| coords[a].total_cmp(&coords[b]));
    let mut out = vec![(0.0, 0.0); coords.len()];
    for (k, &i) in order.iter().enumerate() {
        let from = match k {
            0 => start,
            _ => 0.5 * (coords[order[k - 1]] + coords[i]),
        };
        let to = match order.get(k + 1) {
            Some(&j) => 0.5 * (coords[i] + coords[j]),
            None => end,
        };
        out[i] = (from.clamp(start, end), to.clamp(start, end));
    }
    out
}

impl Reservoir {
    /// Koyna's reservoir level at the 1967 earthquake (m above the base).
    pub const KOYNA_LEVEL_M: f64 = 91.75;

    /// No water.
    pub fn empty() -> Self {
        Self {
            level: 0.0,
            water_density: 1000.0,
            westergaard: false,
            uplift: false,
        }
    }

    /// Hydrostatic pressure only, to `level` (m).
    pub fn hydrostatic(level: f64) -> Self {
        Self {
            level,
            ..Self::empty()
        }
    }

    /// Whether there is water (a level above zero).
    pub fn is_active(&self) -> bool {
        self.level > 0.0
    }

    /// Checks the numbers against the dam they act on: a finite level in
    /// `[0, height]` and a positive water density.
    pub fn validate(&self, section: &GravityDamSection) -> Result<()> {
        if !(self.level.is_finite() && self.level >= 0.0 && self.level <= section.height) {
            return Err(Error::invalid(
                "reservoir level",
                self.level,
                format!(
                    "must lie in [0, {}] m (0: no reservoir; up to the crest)",
                    section.height
                ),
            ));
        }
        crate::error::require_positive("water density", self.water_density)?;
        if !self.is_active() && (self.westergaard || self.uplift) {
            return Err(Error::IncompatibleParts(
                "the Westergaard added mass and the uplift act only with water: set the \
                 reservoir level above 0"
                    .into(),
            ));
        }
        Ok(())
    }

    /// Resultant hydrostatic force on the face (N/m) under gravity `g`
    /// (m/s²): `ρ_w g H² / 2`.
    pub fn hydrostatic_force(&self, g: f64) -> f64 {
        0.5 * self.water_density * g * self.level * self.level
    }

    /// Moment of the hydrostatic force about the heel (N·m/m):
    /// `ρ_w g H³ / 6`.
    pub fn hydrostatic_moment(&self, g: f64) -> f64 {
        self.water_density * g * self.level.powi(3) / 6.0
    }

    /// Total Westergaard added mass (kg/m): `(7/12) ρ_w H²`.
    pub fn westergaard_mass(&self) -> f64 {
        7.0 / 12.0 * self.water_density * self.level * self.level
    }

    /// Resultant uplift (N/m): `ρ_w g H B / 2` over a base `B` (m) wide.
    pub fn uplift_force(&self, g: f64, base_width: f64) -> f64 {
        0.5 * self.water_density * g * self.level * base_width
    }

    /// The loads on `particles` (reference positions, m) of the dam
    /// (`dam_region`) with section `section` at spacing `dx` (m), under
    /// gravity `g` (m/s²): the face is the dam's particles within `dx` of
    /// `x = 0`, the base the dam's free particles within `(dx/4, 5dx/4]`
    /// of `y = 0` and, below them, the particles within `(-3dx/4, dx/4]`
    /// under the base (the foundation's top row, or the fixed row of a
    /// rigid base).
    pub fn loads(
        &self,
        particles: &Particles,
        dam_region: u32,
        section: &GravityDamSection,
        dx: f64,
        g: f64,
    ) -> Result<ReservoirLoads> {
        self.validate(section)?;
        crate::error::require_positive("dx", dx)?;
        crate::error::require_positive("gravity", g)?;
        let mut out = ReservoirLoads::default();
        if !self.is_active() {
            return Ok(out);
        }
        let (rho, h) = (self.water_density, self.level);
        let x = &particles.position;
        let dam = |i: usize| particles.region[i] == dam_region;
        // ∫ p dy over [a, b] clipped at the level, and ∫ m_a dy likewise.
        let head = |y: f64| (h - y).max(0.0);
        let force = |a: f64, b: f64| rho * g * 0.5 * (head(a).powi(2) - head(b).powi(2));
        let added = |a: f64, b: f64| {
            7.0 / 8.0 * rho * h.sqrt() * (2.0 / 3.0) * (head(a).powf(1.5) - head(b).powf(1.5))
        };
        let face: Vec<usize> = (0..particles.len())
            .filter(|&i| dam(i) && x[i].x < dx)
            .collect();
        let ys: Vec<f64> = face.iter().map(|&i| x[i].y).collect();
        let mut added_mass = HorizontalAddedMass::default();
        for (&i, (a, b)) in face.iter().zip(shares(&ys, 0.0, section.height)) {
            if a < h {
                out.pressure.add(i, DVec2::new(force(a, b), 0.0));
                added_mass.particles.push(i);
                added_mass.mass.push(added(a, b));
            }
        }
        if out.pressure.is_empty() {
            return Err(Error::InvalidGeometry(format!(
                "no dam particle lies within dx = {dx} m of the upstream face x = 0 \
                 below the water level {h} m"
            )));
        }
        if self.westergaard {
            out.added_mass = Some(added_mass);
        }
        if self.uplift {
            let w = section.base_width;
            let strip = |lo: f64, hi: f64, upper: bool| -> Vec<usize> {
                (0..particles.len())
                    .filter(|&i| {
                        let p = x[i];
                        p.y > lo * dx
                            && p.y <= hi * dx
                            && (0.0..=w).contains(&p.x)
                            && (!upper || (dam(i) && particles.flags[i].is_free()))
                    })
                    .collect()
            };
            // ∫ ρ g H (1 - x / B) dx over [a, b].
            let lift = |a: f64, b: f64| rho * g * h * ((b - a) - (b * b - a * a) / (2.0 * w));
            for (rows, sign) in [
                (strip(0.25, 1.25, true), 1.0),
                (strip(-0.75, 0.25, false), -1.0),
            ] {
                if rows.is_empty() {
                    return Err(Error::InvalidGeometry(format!(
                        "no particle lies {} the dam's base for the uplift",
                        if sign > 0.0 { "on" } else { "under" }
                    )));
                }
                let xs: Vec<f64> = rows.iter().map(|&i| x[i].x).collect();
                for (&i, (a, b)) in rows.iter().zip(shares(&xs, 0.0, w)) {
                    out.uplift.add(i, DVec2::new(0.0, sign * lift(a, b)));
                }
            }
        }
        Ok(out)
    }
}

/// What a [`Reservoir`] does to a scene's particles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReservoirLoads {
    /// The hydrostatic pressure on the upstream face (N/m per particle).
    pub pressure: ParticleLoads,
    /// The uplift: up on the dam's lowest row, down on the row below
    /// (empty without uplift).
    pub uplift: ParticleLoads,
    /// The Westergaard added mass of the face (`None` without it).
    pub added_mass: Option<HorizontalAddedMass>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_split_at_midpoints_and_cover_the_span() {
        let s = shares(&[2.0, 0.5, 1.0], 0.0, 3.0);
        assert_eq!(s, vec![(1.5, 3.0), (0.0, 0.75), (0.75, 1.5)]);
    }
}
