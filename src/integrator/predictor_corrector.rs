//! Monaghan's predictor–corrector.

use super::{System, TimeIntegrator};
use crate::error::Result;
use crate::formulation::Formulation;
use glam::DVec2;

/// Predictor–corrector (Monaghan 1989), two force evaluations per step:
/// predict to the half step with the rates at `t_n`
/// (`x* = x + ½dt v`, `v* = v + ½dt a`, state `+ ½dt` rate), evaluate there,
/// then `v_{n+1} = v_n + dt a*`, `x_{n+1} = x_n + dt (v_n + ½dt a*)`, state
/// `+ dt` rate*. For a linear oscillator its amplification matrix has unit
/// determinant and it is stable for `ω Δt ≤ 2`, like leapfrog, at twice the
/// cost per step.
#[derive(Debug, Clone, Default)]
pub struct PredictorCorrector {
    x0: Vec<DVec2>,
    v0: Vec<DVec2>,
    v_mid: Vec<DVec2>,
}

impl PredictorCorrector {
    /// A predictor–corrector with empty work buffers.
    pub fn new() -> Self {
        Self::default()
    }
}

impl TimeIntegrator for PredictorCorrector {
    fn name(&self) -> &'static str {
        "predictor-corrector"
    }

    fn evaluations_per_step(&self) -> u32 {
        2
    }

    fn step<F: Formulation>(&mut self, sys: &mut System<F>, dt: f64) -> Result<()> {
        let t0 = sys.time;
        let th = t0 + 0.5 * dt;
        // Evaluate at t_n.
        sys.formulation.compute_rates(&sys.particles)?;
        sys.forces(t0);
        let saved = sys.formulation.save(&sys.particles);
        self.x0.clone_from(&sys.particles.position);
        self.v0.clone_from(&sys.particles.velocity);
        // Predict to the half step.
        sys.drift(None, None, 0.5 * dt, th);
        sys.kick(0.5 * dt, th);
        sys.formulation.advance(0.5 * dt, &mut sys.particles);
        // Evaluate at the half step.
        sys.formulation.compute_rates(&sys.particles)?;
        sys.forces(th);
        // Correct from t_n with the half-step rates.
        sys.formulation.restore(&saved, &mut sys.particles);
        sys.formulation.advance(dt, &mut sys.particles);
        self.v_mid.clear();
        self.v_mid.extend(
            self.v0
                .iter()
                .zip(&sys.acc)
                .map(|(v, a)| *v + *a * (0.5 * dt)),
        );
        sys.drift(Some(&self.x0), Some(&self.v_mid), dt, t0 + dt);
        sys.particles.velocity.clone_from(&self.v0);
        sys.kick(dt, t0 + dt);
        sys.time = t0 + dt;
        // The accelerations held are the half step's, not the new state's.
        sys.acc_valid = false;
        Ok(())
    }
}
