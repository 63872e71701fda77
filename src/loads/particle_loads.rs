//! Dead loads on chosen particles and a horizontal added mass: what a
//! reservoir does to the face it wets.

use crate::error::{Error, Result};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Constant forces on chosen particles (N per metre of thickness), applied
/// at every force evaluation on top of the internal forces and the body
/// acceleration: a dead load such as a reservoir's hydrostatic pressure,
/// integrated over each particle's share of the face it acts on. A
/// particle may appear more than once; its forces add. A load on a fixed
/// or driven particle goes to the support reaction.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ParticleLoads {
    /// Indices of the loaded particles.
    pub particles: Vec<usize>,
    /// Force on each (N/m), in the order of `particles`.
    pub forces: Vec<DVec2>,
}

impl ParticleLoads {
    /// No loads.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the force `force` (N/m) on particle `i`.
    pub fn add(&mut self, i: usize, force: DVec2) {
        self.particles.push(i);
        self.forces.push(force);
    }

    /// Appends every load of `other`.
    pub fn extend(&mut self, other: &ParticleLoads) {
        self.particles.extend_from_slice(&other.particles);
        self.forces.extend_from_slice(&other.forces);
    }

    /// Whether there is no load.
    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }

    /// The resultant force (N/m).
    pub fn total(&self) -> DVec2 {
        self.forces.iter().sum()
    }

    /// The resultant moment (N·m/m, counter-clockwise positive) about the
    /// point `origin` (m), with the particles at `positions` (m).
    pub fn moment_about(&self, positions: &[DVec2], origin: DVec2) -> f64 {
        self.particles
            .iter()
            .zip(&self.forces)
            .map(|(&i, f)| (positions[i] - origin).perp_dot(*f))
            .sum()
    }

    /// Checks the loads against a scene of `n` particles: one force per
    /// particle index, every index a particle, every force finite.
    pub fn check(&self, n: usize) -> Result<()> {
        if self.forces.len() != self.particles.len() {
            return Err(Error::invalid(
                "particle loads",
                format!(
                    "{} particles, {} forces",
                    self.particles.len(),
                    self.forces.len()
                ),
                "needs one force per particle",
            ));
        }
        if let Some(&i) = self.particles.iter().find(|&&i| i >= n) {
            return Err(Error::invalid(
                "particle load index",
                i,
                format!("is not a particle index (the scene has {n})"),
            ));
        }
        if let Some(f) = self.forces.iter().find(|f| !f.is_finite()) {
            return Err(Error::invalid(
                "particle load",
                format!("{f:?}"),
                "must be finite",
            ));
        }
        Ok(())
    }
}

/// Mass (kg per metre of thickness) that moves with chosen particles in
/// the horizontal direction only: the Westergaard added mass of a
/// reservoir, the water that a dam's face drags along when it moves
/// upstream and downstream. A particle of mass `m` carrying added mass
/// `m_a` has the horizontal acceleration `g_x - α v_x + m a_x / (m + m_a)`
/// for internal and applied forces `m a_x`, body acceleration `g_x` and
/// mass damping `α` (which thus acts on the whole moving mass); its
/// vertical motion is unchanged. The kinetic energy the simulation reports
/// leaves the added mass out.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HorizontalAddedMass {
    /// Indices of the particles, each at most once.
    pub particles: Vec<usize>,
    /// Added mass of each (kg/m), in the order of `particles`.
    pub mass: Vec<f64>,
}

impl HorizontalAddedMass {
    /// The resultant added mass (kg/m).
    pub fn total(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Checks the added mass against a scene of `n` particles: one mass
    /// per particle index, every index a particle and listed once, every
    /// mass finite and non-negative.
    pub fn check(&self, n: usize) -> Result<()> {
        if self.mass.len() != self.particles.len() {
            return Err(Error::invalid(
                "added mass",
                format!(
                    "{} particles, {} masses",
                    self.particles.len(),
                    self.mass.len()
                ),
                "needs one mass per particle",
            ));
        }
        if let Some(&i) = self.particles.iter().find(|&&i| i >= n) {
            return Err(Error::invalid(
                "added mass particle",
                i,
                format!("is not a particle index (the scene has {n})"),
            ));
        }
        let mut seen = vec![false; n];
        for &i in &self.particles {
            if std::mem::replace(&mut seen[i], true) {
                return Err(Error::invalid(
                    "added mass particle",
                    i,
                    "is listed twice: give each particle its whole added mass once",
                ));
            }
        }
        if let Some(m) = self.mass.iter().find(|m| !(m.is_finite() && **m >= 0.0)) {
            return Err(Error::invalid(
                "added mass",
                m,
                "must be finite and non-negative (kg/m)",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loads_sum_and_turn_and_refuse_what_is_not_a_load() {
        let mut l = ParticleLoads::new();
        l.add(0, DVec2::new(2.0, 0.0));
        l.add(1, DVec2::new(1.0, -1.0));
        assert_eq!(l.total(), DVec2::new(3.0, -1.0));
        let x = [DVec2::new(0.0, 3.0), DVec2::new(1.0, 0.0)];
        // 2 N at height 3 m pushing +x turns clockwise: -6; the second
        // (1, -1) at (1, 0): 1·(-1) - 0·1 = -1.
        assert_eq!(l.moment_about(&x, DVec2::ZERO), -7.0);
        assert!(l.check(2).is_ok());
        assert!(l.check(1).is_err());
        let mut bad = l.clone();
        bad.forces[0].x = f64::NAN;
        assert!(bad.check(2).is_err());
        bad.forces.pop();
        assert!(bad.check(2).is_err());
    }

    #[test]
    fn added_mass_refuses_repeats_negatives_and_strangers() {
        let ok = HorizontalAddedMass {
            particles: vec![0, 2],
            mass: vec![1.0, 0.0],
        };
        assert!(ok.check(3).is_ok());
        assert_eq!(ok.total(), 1.0);
        assert!(ok.check(2).is_err());
        let twice = HorizontalAddedMass {
            particles: vec![1, 1],
            mass: vec![1.0, 1.0],
        };
        assert!(twice.check(3).unwrap_err().to_string().contains("twice"));
        let negative = HorizontalAddedMass {
            particles: vec![1],
            mass: vec![-1.0],
        };
        assert!(negative.check(3).is_err());
    }
}
