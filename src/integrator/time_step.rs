//! The stable time step of explicit integration.

use crate::error::{require_positive, Result};
use crate::formulation::Formulation;
use crate::particles::Particles;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// How the time step is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TimeStep {
    /// This step (s). Above the predicted stable limit it is refused at
    /// build time unless the builder is told to allow it.
    Fixed(f64),
    /// This fraction (0, 1] of the predicted stable limit.
    StableFraction(f64),
}

impl Default for TimeStep {
    fn default() -> Self {
        TimeStep::StableFraction(0.5)
    }
}

/// The predicted stable time step and the limits it is the least of.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StabilityLimit {
    /// Highest natural angular frequency of the discrete elastic system
    /// (rad/s), by power iteration on its stiffness operator.
    pub omega_max: f64,
    /// Damping ratio at `omega_max` from stiffness-proportional damping,
    /// mass damping, the linear part of the artificial viscosity and the
    /// dashpots of an absorbing boundary (their largest rate
    /// `Σ ρ c_p L / m` at one particle, as a mass damping).
    pub zeta: f64,
    /// Undamped central-difference limit `2 / ω_max` (s).
    pub undamped: f64,
    /// Damped limit `(2/ω)(sqrt(1 + ζ²) - ζ) = 2 / (ω (sqrt(1 + ζ²) + ζ))`
    /// (s), computed in the second form (docs/physics.md §7).
    pub damped: f64,
    /// Force limit `0.25 sqrt(h / |a|max)` (s) for the initial loads
    /// (infinite when nothing accelerates).
    pub force: f64,
    /// The stable limit: the least of the above (s).
    pub limit: f64,
    /// Which limit governs: `"damped"` or `"force"`.
    pub governing: &'static str,
}

/// Iterations of the power method for `ω_max`.
const POWER_ITERATIONS: usize = 300;
/// Relative change of the Rayleigh quotient at which the power method stops.
const POWER_TOLERANCE: f64 = 1e-6;

/// Predicts the stable time step of leapfrog-type integration for the
/// formulation at its current (reference) state.
///
/// `ω_max` comes from the power method on the linearised elastic operator
/// (the formulation's `stiffness_action`), with fixed and driven particles
/// held. Damping lowers the limit: `ζ = β ω/2 + (α + γ)/(2ω) + ζ_av`,
/// with `γ = dashpot_rate` (1/s) the largest damping rate of an absorbing
/// boundary's dashpots at one particle (0 without one), and where the
/// linear artificial viscosity acts like a kinematic viscosity
/// `α_av h c / 8` (Monaghan's 2D estimate, taken with `c = c_p`, an upper
/// bound), i.e. a stiffness-proportional coefficient `α_av h / (8 c_p)`.
pub fn predict_stability_limit<F: Formulation>(
    formulation: &mut F,
    particles: &Particles,
    mass_damping: f64,
    dashpot_rate: f64,
    initial_accel: f64,
) -> Result<StabilityLimit> {
    let n = particles.len();
    let free: Vec<bool> = particles.flags.iter().map(|f| f.is_free()).collect();
    // A deterministic, rough start vector with a component on every mode.
    let mut u: Vec<DVec2> = (0..n)
        .map(|i| {
            if free[i] {
                let a = hash01(2 * i as u64) - 0.5;
                let b = hash01(2 * i as u64 + 1) - 0.5;
                DVec2::new(a, b)
            } else {
                DVec2::ZERO
            }
        })
        .collect();
    let mut acc = vec![DVec2::ZERO; n];
    let mass_norm = |u: &[DVec2]| -> f64 {
        (0..n)
            .map(|i| particles.mass[i] * u[i].length_squared())
            .sum::<f64>()
            .sqrt()
    };
    let scale = 1e-9 * formulation.smoothing_length();
    let norm = mass_norm(&u);
    if norm.is_nan() || norm <= 0.0 {
        // Nothing is free to move: no limit from elasticity.
        return Ok(StabilityLimit {
            omega_max: 0.0,
            zeta: 0.0,
            undamped: f64::INFINITY,
            damped: f64::INFINITY,
            force: f64::INFINITY,
            limit: f64::INFINITY,
            governing: "none",
        });
    }
    u.iter_mut().for_each(|x| *x *= scale / norm);
    let mut lambda = 0.0;
    for _ in 0..POWER_ITERATIONS {
        formulation.stiffness_action(particles, &u, &mut acc);
        // Rayleigh quotient in the mass inner product: λ = (u, K u)/(u, M u).
        let num: f64 = (0..n)
            .filter(|&i| free[i])
            .map(|i| -particles.mass[i] * u[i].dot(acc[i]))
            .sum();
        let den: f64 = (0..n)
            .map(|i| particles.mass[i] * u[i].length_squared())
            .sum();
        let new = num / den;
        for i in 0..n {
            u[i] = if free[i] { -acc[i] } else { DVec2::ZERO };
        }
        let norm = mass_norm(&u);
        if !norm.is_finite() || norm <= 0.0 {
            break;
        }
        u.iter_mut().for_each(|x| *x *= scale / norm);
        let done = (new - lambda).abs() <= POWER_TOLERANCE * new.abs();
        lambda = new;
        if done {
            break;
        }
    }
    let omega = lambda.max(0.0).sqrt();
    require_positive("highest natural frequency", omega)?;
    let h = formulation.smoothing_length();
    let c_p = formulation.wave_speed();
    let beta_av = formulation
        .viscosity()
        .map_or(0.0, |v| v.alpha * h / (8.0 * c_p));
    let mut zeta =
        (formulation.stiffness_damping() + beta_av) * omega / 2.0 + mass_damping / (2.0 * omega);
    if dashpot_rate > 0.0 {
        zeta += dashpot_rate / (2.0 * omega);
    }
    let undamped = 2.0 / omega;
    // `(2/ω)(sqrt(1 + ζ²) - ζ)` without its cancellation for large ζ.
    let damped = 2.0 / (omega * ((1.0 + zeta * zeta).sqrt() + zeta));
    let force = if initial_accel > 0.0 {
        0.25 * (h / initial_accel).sqrt()
    } else {
        f64::INFINITY
    };
    let (limit, governing) = if force < damped {
        (force, "force")
    } else {
        (damped, "damped")
    };
    Ok(StabilityLimit {
        omega_max: omega,
        zeta,
        undamped,
        damped,
        force,
        limit,
        governing,
    })
}

/// A number in [0, 1) from an integer (SplitMix64).
fn hash01(x: u64) -> f64 {
    use crate::random::{mix64, unit, GOLDEN};
    unit(mix64(x.wrapping_add(GOLDEN)))
}
