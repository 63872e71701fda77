//! Time integration: the state that moves, the integrators that move it,
//! and the stable time step.

mod leapfrog;
mod predictor_corrector;
mod time_step;

pub use leapfrog::Leapfrog;
pub use predictor_corrector::PredictorCorrector;
pub use time_step::{predict_stability_limit, StabilityLimit, TimeStep};

use crate::error::Result;
use crate::formulation::Formulation;
use crate::loads::PrescribedMotion;
use crate::parallel::MIN_LEN;
use crate::particles::{ParticleFlags, Particles};
use glam::DVec2;
use rayon::prelude::*;

/// Loads applied to every particle on top of the internal forces.
#[derive(Debug, Default)]
pub struct Loads {
    /// Body acceleration (m/s²), e.g. gravity `(0, -9.81)`.
    pub gravity: DVec2,
    /// Mass-proportional Rayleigh damping `α` (1/s), acting on the velocity
    /// relative to the prescribed ground motion.
    pub mass_damping: f64,
    /// Motion of the driven particles (`None`: driven particles stay put).
    pub motion: Option<Box<dyn PrescribedMotion>>,
    /// Rigid-base (relative) excitation: the body force `-a_g(t)` on every
    /// free particle, with the base held fixed.
    pub base_acceleration: Option<Box<dyn PrescribedMotion>>,
    /// Lysmer–Kuhlemeyer dashpots on boundary particles.
    pub absorbing: Option<AbsorbingBoundary>,
}

/// Viscous boundary (Lysmer & Kuhlemeyer 1969) that absorbs waves leaving
/// a truncated domain: tractions `-ρ c_p v_n` and `-ρ c_s v_s` on the
/// velocity relative to the ground, over each boundary particle's length.
#[derive(Debug, Clone, PartialEq)]
pub struct AbsorbingBoundary {
    /// Boundary particles.
    pub particles: Vec<usize>,
    /// Outward unit normal at each.
    pub normals: Vec<DVec2>,
    /// Boundary length each represents (m).
    pub length: Vec<f64>,
    /// Density (kg/m³), P- and S-wave speeds (m/s) of the material.
    pub density: f64,
    /// P-wave speed (m/s).
    pub p_wave_speed: f64,
    /// S-wave speed (m/s).
    pub s_wave_speed: f64,
}

/// The moving state: particles, the formulation's internal state, the last
/// accelerations and the time.
#[derive(Debug)]
pub struct System<F> {
    pub(crate) particles: Particles,
    pub(crate) formulation: F,
    pub(crate) acc: Vec<DVec2>,
    pub(crate) reference: Vec<DVec2>,
    pub(crate) time: f64,
    pub(crate) loads: Loads,
    pub(crate) acc_valid: bool,
    /// Force the supports apply to the fixed and driven particles (N/m).
    pub(crate) reaction: DVec2,
    /// The fixed and driven particles, in index order.
    supported: Vec<usize>,
}

impl<F: Formulation> System<F> {
    pub(crate) fn new(particles: Particles, formulation: F, loads: Loads) -> Self {
        let n = particles.len();
        let reference = particles.position.clone();
        let supported = (0..n).filter(|&i| !particles.flags[i].is_free()).collect();
        Self {
            supported,
            particles,
            formulation,
            acc: vec![DVec2::ZERO; n],
            reference,
            time: 0.0,
            loads,
            acc_valid: false,
            reaction: DVec2::ZERO,
        }
    }

    fn ground_velocity(&self, t: f64) -> DVec2 {
        self.loads
            .motion
            .as_ref()
            .map_or(DVec2::ZERO, |m| m.velocity(t))
    }

    /// Displacement (m) of the prescribed ground motion at time `t` (s);
    /// zero without one.
    fn ground_displacement(&self, t: f64) -> DVec2 {
        self.loads
            .motion
            .as_ref()
            .map_or(DVec2::ZERO, |m| m.displacement(t))
    }

    /// The formulation's accelerations at time `t` plus the absorbing
    /// boundary's tractions, and the support reaction; returns the body
    /// acceleration, the mass-damping coefficient and the ground velocity
    /// that the per-particle loads still need.
    fn internal_forces(&mut self, t: f64) -> (DVec2, f64, DVec2) {
        self.formulation
            .accelerations(&self.particles, &mut self.acc);
        let inertial = self
            .loads
            .base_acceleration
            .as_ref()
            .map_or(DVec2::ZERO, |m| m.acceleration(t));
        let g = self.loads.gravity - inertial;
        let alpha = self.loads.mass_damping;
        let vg = self.ground_velocity(t);
        let p = &self.particles;
        if let Some(b) = &self.loads.absorbing {
            for (k, &i) in b.particles.iter().enumerate() {
                let n = b.normals[k];
                let v = p.velocity[i] - vg;
                let vn = n * v.dot(n);
                let traction = -(vn * b.p_wave_speed + (v - vn) * b.s_wave_speed) * b.density;
                self.acc[i] += traction * (b.length[k] / p.mass[i]);
            }
        }
        // The support supplies what keeps a supported particle on its path:
        // summed in index order, before those accelerations are zeroed.
        let mut reaction = DVec2::ZERO;
        for &i in &self.supported {
            reaction -= (self.acc[i] + g) * p.mass[i];
        }
        self.reaction = reaction;
        self.acc_valid = true;
        (g, alpha, vg)
    }

    /// Pass B plus loads: accelerations at the current state and time `t`.
    pub(crate) fn forces(&mut self, t: f64) {
        let (g, alpha, vg) = self.internal_forces(t);
        let p = &self.particles;
        self.acc
            .par_iter_mut()
            .with_min_len(MIN_LEN)
            .enumerate()
            .for_each(|(i, a)| {
                if p.flags[i].is_free() {
                    *a += g - (p.velocity[i] - vg) * alpha;
                } else {
                    *a = DVec2::ZERO;
                }
            });
    }

    /// [`Self::forces`] at `t` followed by [`Self::kick`] by `dt` to the
    /// same time, in one pass over the particles.
    pub(crate) fn forces_and_kick(&mut self, t: f64, dt: f64) {
        let (g, alpha, vg) = self.internal_forces(t);
        let p = &mut self.particles;
        let flags = &p.flags;
        (self.acc.par_iter_mut(), p.velocity.par_iter_mut())
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .enumerate()
            .for_each(|(i, (a, v))| {
                let f = flags[i];
                *a = if f.is_free() {
                    *a + (g - (*v - vg) * alpha)
                } else {
                    DVec2::ZERO
                };
                *v = kicked(f, *v, *a, dt, vg);
            });
    }

    /// [`Self::kick`] by `kick_dt` to `t_kick`, then [`Self::drift`] of the
    /// current positions with the new velocities by `drift_dt` to
    /// `t_drift`, in one pass over the particles.
    pub(crate) fn kick_drift(&mut self, kick_dt: f64, t_kick: f64, drift_dt: f64, t_drift: f64) {
        let vg = self.ground_velocity(t_kick);
        let ug = self.ground_displacement(t_drift);
        let corr = self.formulation.drift_correction();
        let p = &mut self.particles;
        let (flags, acc, reference) = (&p.flags, &self.acc, &self.reference);
        (p.velocity.par_iter_mut(), p.position.par_iter_mut())
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .enumerate()
            .for_each(|(i, (v, x))| {
                let f = flags[i];
                *v = kicked(f, *v, acc[i], kick_dt, vg);
                let c = corr.map_or(DVec2::ZERO, |c| c[i]);
                *x = drifted(f, *x, *x, *v + c, drift_dt, reference[i] + ug);
            });
    }

    /// `v += dt a` for free particles; driven ones take the prescribed
    /// velocity at `t`.
    pub(crate) fn kick(&mut self, dt: f64, t: f64) {
        let vg = self.ground_velocity(t);
        let p = &mut self.particles;
        let (flags, acc) = (&p.flags, &self.acc);
        p.velocity
            .par_iter_mut()
            .with_min_len(MIN_LEN)
            .enumerate()
            .for_each(|(i, v)| *v = kicked(flags[i], *v, acc[i], dt, vg));
    }

    /// Positions from `base` moved by `dt` times the velocities `vel` (plus
    /// the formulation's drift correction); driven particles go to their
    /// prescribed place at `t_new`, fixed ones stay. `base` and `vel` default
    /// to the current positions and velocities.
    pub(crate) fn drift(
        &mut self,
        base: Option<&[DVec2]>,
        vel: Option<&[DVec2]>,
        dt: f64,
        t_new: f64,
    ) {
        let ug = self.ground_displacement(t_new);
        let corr = self.formulation.drift_correction();
        let p = &mut self.particles;
        let (flags, velocity, reference) = (&p.flags, &p.velocity, &self.reference);
        p.position
            .par_iter_mut()
            .with_min_len(MIN_LEN)
            .enumerate()
            .for_each(|(i, x)| {
                let c = corr.map_or(DVec2::ZERO, |c| c[i]);
                let x0 = base.map_or(*x, |b| b[i]);
                let v = vel.map_or(velocity[i], |v| v[i]);
                *x = drifted(flags[i], *x, x0, v + c, dt, reference[i] + ug);
            });
    }
}

/// One particle's velocity after a kick by `dt` with acceleration `a`:
/// `v + a dt` if free, the ground velocity `vg` if driven, zero if fixed.
#[inline]
fn kicked(f: ParticleFlags, v: DVec2, a: DVec2, dt: f64, vg: DVec2) -> DVec2 {
    if f.is_free() {
        v + a * dt
    } else if f.contains(ParticleFlags::DRIVEN) {
        vg
    } else {
        DVec2::ZERO
    }
}

/// One particle's position after a drift by `dt`: `x0 + v dt` if free (`v`
/// with any drift correction), the prescribed place `driven_at` if driven,
/// its current place `x` if fixed.
#[inline]
fn drifted(f: ParticleFlags, x: DVec2, x0: DVec2, v: DVec2, dt: f64, driven_at: DVec2) -> DVec2 {
    if f.is_free() {
        x0 + v * dt
    } else if f.contains(ParticleFlags::DRIVEN) {
        driven_at
    } else {
        x
    }
}

/// A time-stepping scheme.
pub trait TimeIntegrator: Send + Sync + std::fmt::Debug + Clone {
    /// Short name for reports.
    fn name(&self) -> &'static str;

    /// Force evaluations (pass A + pass B) per step: the cost of a step
    /// relative to leapfrog's.
    fn evaluations_per_step(&self) -> u32;

    /// Advances the system by `dt` (s).
    fn step<F: Formulation>(&mut self, sys: &mut System<F>, dt: f64) -> Result<()>;
}
