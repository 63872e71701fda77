//! A plate with an edge notch pulled apart: mode-I fracture from the notch
//! tip.

use crate::damage::FractureMaterial;
use crate::error::{require_positive, Error, Result};
use crate::particles::{ParticleFlags, ParticleInit, Particles};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// A square plate `size × size` (m) on a lattice of spacing `dx`, with a
/// horizontal edge notch from the left side at mid-height. The bottom row
/// is fixed; the top row is driven upward (a [`crate::loads::ConstantVelocity`]
/// of `pull_speed`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NotchedPlate {
    /// Side of the plate (m).
    pub size: f64,
    /// Particle spacing (m).
    pub dx: f64,
    /// Notch length as a fraction of the side.
    pub notch_fraction: f64,
    /// Speed of the top row (m/s).
    pub pull_speed: f64,
    /// Density (kg/m³).
    pub density: f64,
    /// Fracture properties (concrete by default).
    pub material: FractureMaterial,
}

impl NotchedPlate {
    /// A 1 m concrete plate with a 0.3 m notch, pulled at 0.02 m/s, with
    /// `n` particles along a side.
    pub fn concrete(n: usize) -> Self {
        Self {
            size: 1.0,
            dx: 1.0 / (n.max(2) - 1) as f64,
            notch_fraction: 0.3,
            pull_speed: 0.02,
            density: 2400.0,
            material: FractureMaterial::koyna_concrete(),
        }
    }

    /// Height of the notch (m).
    pub fn notch_height(&self) -> f64 {
        // Between two rows, so the notch cuts bonds and no particle sits on it.
        let rows = (self.size / self.dx).round();
        ((rows / 2.0).floor() + 0.5) * self.dx
    }

    /// The notch tip (m).
    pub fn notch_tip(&self) -> DVec2 {
        DVec2::new(self.notch_fraction * self.size, self.notch_height())
    }

    /// The notch as a segment (m), from outside the left edge to the tip:
    /// give it to [`crate::SimulationBuilder::pre_crack`].
    pub fn notch(&self) -> (DVec2, DVec2) {
        (DVec2::new(-self.dx, self.notch_height()), self.notch_tip())
    }

    /// The particles: bottom row fixed, top row driven.
    pub fn particles(&self) -> Result<Particles> {
        require_positive("size", self.size)?;
        require_positive("dx", self.dx)?;
        self.material.validate()?;
        if !(self.notch_fraction > 0.0 && self.notch_fraction < 1.0) {
            return Err(Error::invalid(
                "notch_fraction",
                self.notch_fraction,
                "must lie in (0, 1)",
            ));
        }
        let n = (self.size / self.dx).round() as usize + 1;
        let mut p = Particles::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                let flags = if j == 0 {
                    ParticleFlags::FIXED
                } else if j == n - 1 {
                    ParticleFlags::DRIVEN
                } else {
                    ParticleFlags::NONE
                };
                p.push(ParticleInit {
                    position: DVec2::new(i as f64, j as f64) * self.dx,
                    velocity: DVec2::ZERO,
                    volume: self.dx * self.dx,
                    density: self.density,
                    region: 0,
                    flags,
                });
            }
        }
        Ok(p)
    }
}
