//! Kick–drift–kick leapfrog (velocity Verlet).

use super::{System, TimeIntegrator};
use crate::error::Result;
use crate::formulation::Formulation;
use serde::{Deserialize, Serialize};

/// Kick–drift–kick leapfrog: `v += ½dt a; x += dt v; rates(x, v); advance
/// state; a(x, v); v += ½dt a`. Second order, symplectic for conservative
/// forces, one force evaluation per step, stable for `ω_max Δt ≤ 2`. The
/// internal state (strain, density) advances with the rates of the
/// half-step velocity, the central value for the step, evaluated on the new
/// positions so that both passes of a step share one geometry. The XSPH
/// drift correction is the one of the previous evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Leapfrog;

impl TimeIntegrator for Leapfrog {
    fn name(&self) -> &'static str {
        "leapfrog"
    }

    fn evaluations_per_step(&self) -> u32 {
        1
    }

    fn step<F: Formulation>(&mut self, sys: &mut System<F>, dt: f64) -> Result<()> {
        let t0 = sys.time;
        if !sys.acc_valid {
            sys.formulation.compute_rates(&sys.particles)?;
            sys.forces(t0);
        }
        if sys.opened {
            // The previous step's last pass kicked and drifted already.
            sys.opened = false;
        } else {
            sys.kick_drift(0.5 * dt, t0 + 0.5 * dt, dt, t0 + dt);
        }
        sys.formulation.compute_rates(&sys.particles)?;
        sys.formulation.advance(dt, &mut sys.particles);
        if sys.open_next {
            sys.forces_kick_and_open(t0 + dt, dt);
        } else {
            sys.forces_and_kick(t0 + dt, 0.5 * dt);
        }
        sys.time = t0 + dt;
        Ok(())
    }
}
