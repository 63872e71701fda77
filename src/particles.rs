//! The particle store: structure of arrays, nothing but per-particle state.

use crate::error::{Error, Result};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Per-particle boolean properties, packed in one byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct ParticleFlags(u8);

impl ParticleFlags {
    /// No flag set: a free particle.
    pub const NONE: Self = Self(0);
    /// Held in place: its velocity stays zero.
    pub const FIXED: Self = Self(1);
    /// Its motion is prescribed (a shaken base, a moving clamp).
    pub const DRIVEN: Self = Self(1 << 1);

    /// True when every flag of `other` is set in `self`.
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// The union of two flag sets.
    pub const fn union(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }

    /// True when the particle moves under the forces on it (neither fixed nor
    /// driven).
    pub const fn is_free(self) -> bool {
        self.0 & (Self::FIXED.0 | Self::DRIVEN.0) == 0
    }
}

/// One particle's initial state, used to append to a [`Particles`] store.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ParticleInit {
    /// Position (m).
    pub position: DVec2,
    /// Velocity (m/s).
    pub velocity: DVec2,
    /// Reference volume (m³ per metre of thickness in 2D, i.e. m²).
    pub volume: f64,
    /// Reference density (kg/m³); the mass is `density · volume`.
    pub density: f64,
    /// Region or material id.
    pub region: u32,
    /// Flags (fixed, driven).
    pub flags: ParticleFlags,
}

/// Structure-of-arrays particle store.
///
/// All arrays have the same length; [`Particles::validate`] checks that and
/// that every value is finite and physical. In 2D the "volume" is an area per
/// unit thickness (m²) and the mass a mass per unit thickness (kg/m).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// Current positions (m).
    pub position: Vec<DVec2>,
    /// Current velocities (m/s).
    pub velocity: Vec<DVec2>,
    /// Masses (kg per metre of thickness).
    pub mass: Vec<f64>,
    /// Reference (initial) volumes (m² per metre of thickness).
    pub volume: Vec<f64>,
    /// Current densities (kg/m³).
    pub density: Vec<f64>,
    /// Region or material id of each particle.
    pub region: Vec<u32>,
    /// Flags of each particle.
    pub flags: Vec<ParticleFlags>,
}

impl Particles {
    /// An empty store.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty store with room for `n` particles.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            position: Vec::with_capacity(n),
            velocity: Vec::with_capacity(n),
            mass: Vec::with_capacity(n),
            volume: Vec::with_capacity(n),
            density: Vec::with_capacity(n),
            region: Vec::with_capacity(n),
            flags: Vec::with_capacity(n),
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when the store holds no particle.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends one particle and returns its index.
    pub fn push(&mut self, p: ParticleInit) -> usize {
        self.position.push(p.position);
        self.velocity.push(p.velocity);
        self.mass.push(p.density * p.volume);
        self.volume.push(p.volume);
        self.density.push(p.density);
        self.region.push(p.region);
        self.flags.push(p.flags);
        self.position.len() - 1
    }

    /// Total mass (kg per metre of thickness).
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Total reference volume (m² per metre of thickness).
    pub fn total_volume(&self) -> f64 {
        self.volume.iter().sum()
    }

    /// Indices of the particles of one region.
    pub fn indices_in_region(&self, region: u32) -> Vec<usize> {
        (0..self.len())
            .filter(|&i| self.region[i] == region)
            .collect()
    }

    /// Checks the invariants: non-empty, equal array lengths, finite
    /// positions and velocities, strictly positive finite mass, volume and
    /// density.
    pub fn validate(&self) -> Result<()> {
        let n = self.position.len();
        if n == 0 {
            return Err(Error::InvalidParticles(
                "the particle set is empty: fill a region before building".into(),
            ));
        }
        let lengths = [
            ("velocity", self.velocity.len()),
            ("mass", self.mass.len()),
            ("volume", self.volume.len()),
            ("density", self.density.len()),
            ("region", self.region.len()),
            ("flags", self.flags.len()),
        ];
        for (name, len) in lengths {
            if len != n {
                return Err(Error::InvalidParticles(format!(
                    "array `{name}` has {len} entries but `position` has {n}"
                )));
            }
        }
        for i in 0..n {
            if !self.position[i].is_finite() {
                return Err(Error::InvalidParticles(format!(
                    "particle {i} has a non-finite position {:?}",
                    self.position[i]
                )));
            }
            if !self.velocity[i].is_finite() {
                return Err(Error::InvalidParticles(format!(
                    "particle {i} has a non-finite velocity {:?}",
                    self.velocity[i]
                )));
            }
            for (name, v) in [
                ("mass", self.mass[i]),
                ("volume", self.volume[i]),
                ("density", self.density[i]),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::InvalidParticles(format!(
                        "particle {i} has {name} = {v}; it must be finite and greater than zero"
                    )));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one() -> ParticleInit {
        ParticleInit {
            position: DVec2::new(1.0, 2.0),
            velocity: DVec2::ZERO,
            volume: 0.25,
            density: 2000.0,
            region: 3,
            flags: ParticleFlags::NONE,
        }
    }

    #[test]
    fn push_sets_mass_from_density_and_volume() {
        let mut p = Particles::new();
        p.push(one());
        assert_eq!(p.mass[0], 500.0);
        assert_eq!(p.indices_in_region(3), vec![0]);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn validate_rejects_bad_sets() {
        assert!(Particles::new().validate().is_err());
        let mut p = Particles::new();
        p.push(one());
        p.velocity[0].x = f64::NAN;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("particle 0") && e.contains("velocity"), "{e}");
        let mut p = Particles::new();
        p.push(one());
        p.mass.push(1.0);
        assert!(p.validate().unwrap_err().to_string().contains("mass"));
        let mut p = Particles::new();
        p.push(one());
        p.density[0] = -1.0;
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("density = -1"));
    }

    #[test]
    fn flags_combine() {
        let f = ParticleFlags::FIXED.union(ParticleFlags::DRIVEN);
        assert!(f.contains(ParticleFlags::FIXED) && f.contains(ParticleFlags::DRIVEN));
        assert!(!f.is_free());
        assert!(ParticleFlags::NONE.is_free());
    }
}
