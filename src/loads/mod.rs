//! Loads and constraints: gravity, Rayleigh mass damping, prescribed
//! motion, dead loads on chosen particles and horizontal added mass.

mod particle_loads;

pub use particle_loads::{HorizontalAddedMass, ParticleLoads};

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// A prescribed rigid motion of the driven particles (a shaken base, a
/// moving clamp): displacement from the reference position and velocity,
/// as functions of time.
pub trait PrescribedMotion: Send + Sync + std::fmt::Debug {
    /// Displacement (m) at time `t` (s).
    fn displacement(&self, t: f64) -> DVec2;
    /// Velocity (m/s) at time `t` (s).
    fn velocity(&self, t: f64) -> DVec2;
    /// Acceleration (m/s²) at time `t` (s).
    fn acceleration(&self, t: f64) -> DVec2;
}

/// Driven particles that do not move: the same as fixed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct AtRest;

impl PrescribedMotion for AtRest {
    fn displacement(&self, _t: f64) -> DVec2 {
        DVec2::ZERO
    }
    fn velocity(&self, _t: f64) -> DVec2 {
        DVec2::ZERO
    }
    fn acceleration(&self, _t: f64) -> DVec2 {
        DVec2::ZERO
    }
}

/// Motion at a constant velocity from `t = 0` (a piston, an impact).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConstantVelocity {
    /// Velocity (m/s).
    pub velocity: DVec2,
}

impl PrescribedMotion for ConstantVelocity {
    fn displacement(&self, t: f64) -> DVec2 {
        self.velocity * t
    }
    fn velocity(&self, _t: f64) -> DVec2 {
        self.velocity
    }
    fn acceleration(&self, _t: f64) -> DVec2 {
        DVec2::ZERO
    }
}

/// Harmonic motion `u(t) = A sin(2π t / T)` along a direction: the
/// displacement amplitude `amplitude` (m) and period `period` (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HarmonicMotion {
    /// Displacement amplitude vector (m).
    pub amplitude: DVec2,
    /// Period (s).
    pub period: f64,
}

impl PrescribedMotion for HarmonicMotion {
    fn displacement(&self, t: f64) -> DVec2 {
        let w = std::f64::consts::TAU / self.period;
        self.amplitude * (w * t).sin()
    }
    fn velocity(&self, t: f64) -> DVec2 {
        let w = std::f64::consts::TAU / self.period;
        self.amplitude * (w * (w * t).cos())
    }
    fn acceleration(&self, t: f64) -> DVec2 {
        let w = std::f64::consts::TAU / self.period;
        self.amplitude * (-w * w * (w * t).sin())
    }
}

/// Rayleigh damping `C = α M + β K`: the mass part acts on the velocity
/// relative to the ground, the stiffness part as a viscous stress
/// `β C : ε̇` inside the formulation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RayleighDamping {
    /// Mass-proportional coefficient `α` (1/s).
    pub alpha: f64,
    /// Stiffness-proportional coefficient `β` (s).
    pub beta: f64,
}

impl RayleighDamping {
    /// The seed paper's constants: `α = 1.616 s⁻¹`, `β = 0.0008 s` (5 % of
    /// critical at the Koyna dam's 1st and 4th modes).
    pub fn seed() -> Self {
        Self {
            alpha: 1.616,
            beta: 0.0008,
        }
    }

    /// The constants that give damping ratio `zeta` at the two angular
    /// frequencies `w1`, `w2` (rad/s): `α = 2ζ w1 w2 / (w1 + w2)`,
    /// `β = 2ζ / (w1 + w2)`.
    pub fn from_two_modes(zeta: f64, w1: f64, w2: f64) -> Self {
        Self {
            alpha: 2.0 * zeta * w1 * w2 / (w1 + w2),
            beta: 2.0 * zeta / (w1 + w2),
        }
    }

    /// Damping ratio at angular frequency `w` (rad/s): `α/(2w) + βw/2`.
    pub fn ratio_at(&self, w: f64) -> f64 {
        self.alpha / (2.0 * w) + self.beta * w / 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_rayleigh_constants_are_five_percent_at_koyna_modes() {
        // docs/validation.md, "The Koyna dam": 3.069 Hz and 15.932 Hz.
        let (w1, w4) = (
            std::f64::consts::TAU * 3.069,
            std::f64::consts::TAU * 15.932,
        );
        let r = RayleighDamping::from_two_modes(0.05, w1, w4);
        assert!((r.alpha - 1.618).abs() < 2e-3, "{}", r.alpha);
        assert!((r.beta - 0.00084).abs() < 1e-5, "{}", r.beta);
        let seed = RayleighDamping::seed();
        assert!((seed.ratio_at(w1) - 0.05).abs() < 3e-3);
    }

    #[test]
    fn harmonic_motion_derivatives_are_consistent() {
        let m = HarmonicMotion {
            amplitude: DVec2::new(0.01, 0.0),
            period: 0.3,
        };
        let t = 0.123;
        let e = 1e-6;
        let v = (m.displacement(t + e) - m.displacement(t - e)) / (2.0 * e);
        let a = (m.velocity(t + e) - m.velocity(t - e)) / (2.0 * e);
        assert!((v - m.velocity(t)).length() < 1e-8);
        assert!((a - m.acceleration(t)).length() < 1e-5);
    }
}
