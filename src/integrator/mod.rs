//! Time integration: the state that moves, the integrators that move it,
//! and the stable time step.

mod absorbing;
mod leapfrog;
mod predictor_corrector;
mod time_step;

pub use absorbing::{AbsorbingBoundary, FreeField};
pub use leapfrog::Leapfrog;
pub use predictor_corrector::PredictorCorrector;
pub use time_step::{predict_stability_limit, StabilityLimit, TimeStep};

use crate::error::Result;
use crate::formulation::{DisplacementColumns, Formulation};
use crate::loads::{HorizontalAddedMass, ParticleLoads, PrescribedMotion};
use crate::particles::{ParticleFlags, Particles};
use crate::tensor::SymTensor2;
use glam::DVec2;
use rayon::prelude::*;
use std::iter::repeat;
use std::sync::Arc;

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
    /// Constant forces on chosen particles (a reservoir's pressure).
    pub particle_loads: Option<ParticleLoads>,
    /// Mass that moves with chosen particles horizontally (Westergaard).
    pub added_mass: Option<HorizontalAddedMass>,
}

/// The moving state: particles, the formulation's internal state, the last
/// accelerations and the time.
#[derive(Debug)]
pub struct System<F> {
    pub(crate) particles: Particles,
    pub(crate) formulation: F,
    pub(crate) acc: Vec<DVec2>,
    /// The particles' initial positions (m); the same allocation as the
    /// reference of the formulation's displacement columns where it lends
    /// them, so that the pass that fills them reads one array.
    pub(crate) reference: Arc<[DVec2]>,
    pub(crate) time: f64,
    pub(crate) loads: Loads,
    pub(crate) acc_valid: bool,
    /// Force the supports apply to the fixed and driven particles (N/m).
    pub(crate) reaction: DVec2,
    /// The fixed and driven particles, in index order.
    pub(crate) supported: Vec<usize>,
    /// The loads that hold the particles `Simulation::release_supports`
    /// freed (also in `loads.particle_loads`); a checkpoint carries them.
    pub(crate) released: ParticleLoads,
    /// Square of the speed (m²/s²) from which [`suspect`] flags a
    /// particle; infinite (no speed screen) unless the simulation sets it.
    pub(crate) screen_limit2: f64,
    /// What the screen folded into the last [`Self::forces_and_kick`] or
    /// [`Self::forces_kick_and_open`] found: whether any particle is
    /// [`suspect`] (in the closed state). Only a pass that
    /// changes particles after it may run in the same step, and each such
    /// pass here resets it to `None` (not screened).
    pub(crate) screened: Option<bool>,
    /// Set by the caller before a step: another step of the same `dt`
    /// follows at once, with nothing in between that reads the state, so
    /// the integrator may open it in the pass that closes this one (see
    /// [`Self::forces_kick_and_open`]).
    pub(crate) open_next: bool,
    /// Whether the opening kick and drift of the step that starts at
    /// [`Self::time`] have been applied already: the particles then hold
    /// the state after them, not the one at `time`. Only ever set by
    /// [`Self::forces_kick_and_open`], and consumed by the next step.
    pub(crate) opened: bool,
    /// Buffers the opened step's velocities and positions are written to
    /// before they are swapped in (so that the screen can still refuse
    /// them).
    spare_velocity: Vec<DVec2>,
    spare_position: Vec<DVec2>,
    /// The formulation's displacement columns, filled with the opened
    /// state by [`Self::forces_kick_and_open`] and held until the next
    /// force evaluation, which hands them back as current; any other
    /// change to the particles before it hands them back as stale.
    lent_columns: Option<DisplacementColumns>,
}

impl<F: Formulation> System<F> {
    /// Frees the particles `holding` loads and holds each with its load
    /// from now on: the second half of `Simulation::release_supports`, and
    /// what a resumed checkpoint of a released run does again.
    pub(crate) fn hold_released(&mut self, holding: &ParticleLoads) {
        let mut freed = vec![false; self.particles.len()];
        for &i in &holding.particles {
            self.particles.flags[i] = ParticleFlags::NONE;
            freed[i] = true;
        }
        self.supported.retain(|&i| !freed[i]);
        match &mut self.loads.particle_loads {
            Some(l) => l.extend(holding),
            None => self.loads.particle_loads = Some(holding.clone()),
        }
        self.released.extend(holding);
        self.acc_valid = false;
    }

    pub(crate) fn new(particles: Particles, mut formulation: F, loads: Loads) -> Self {
        let n = particles.len();
        let mut reference: Arc<[DVec2]> = particles.position.as_slice().into();
        if let Some(c) = formulation.lend_displacement_columns() {
            // Bit for bit: a zero's sign changes a displacement's.
            let same = |a: &DVec2, b: &DVec2| {
                (a.x.to_bits(), a.y.to_bits()) == (b.x.to_bits(), b.y.to_bits())
            };
            let (a, b) = (c.reference(), &reference);
            if a.len() == b.len() && a.iter().zip(b.iter()).all(|(a, b)| same(a, b)) {
                reference = c.reference().clone();
            }
            formulation.return_displacement_columns(c, false);
        }
        let supported = (0..n).filter(|&i| !particles.flags[i].is_free()).collect();
        Self {
            supported,
            released: ParticleLoads::new(),
            particles,
            formulation,
            acc: vec![DVec2::ZERO; n],
            reference,
            time: 0.0,
            loads,
            acc_valid: false,
            reaction: DVec2::ZERO,
            screen_limit2: f64::INFINITY,
            screened: None,
            open_next: false,
            opened: false,
            spare_velocity: Vec::new(),
            spare_position: Vec::new(),
            lent_columns: None,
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
    pub(crate) fn internal_forces(&mut self, t: f64) -> (DVec2, f64, DVec2) {
        if let Some(c) = self.lent_columns.take() {
            self.formulation.return_displacement_columns(c, true);
        }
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
            let motion = &self.loads.motion;
            let ground = |t: f64| motion.as_ref().map_or(DVec2::ZERO, |m| m.velocity(t));
            for (k, &i) in b.particles.iter().enumerate() {
                let n = b.normals[k];
                let v = match &b.free_field {
                    Some(ff) if n.x != 0.0 => {
                        let y = self.reference[i].y;
                        let v_ff = ff.velocity(&ground, y, t, b.p_wave_speed, b.s_wave_speed);
                        p.velocity[i] - v_ff
                    }
                    _ => p.velocity[i] - vg,
                };
                let vn = n * v.dot(n);
                let traction = -(vn * b.p_wave_speed + (v - vn) * b.s_wave_speed) * b.density;
                self.acc[i] += traction * (b.length[k] / p.mass[i]);
            }
        }
        if let Some(l) = &self.loads.particle_loads {
            for (&i, f) in l.particles.iter().zip(&l.forces) {
                self.acc[i] += *f / p.mass[i];
            }
        }
        // The support supplies what keeps a supported particle on its path:
        // summed in index order, before those accelerations are zeroed.
        let mut reaction = DVec2::ZERO;
        for &i in &self.supported {
            reaction -= (self.acc[i] + g) * p.mass[i];
        }
        self.reaction = reaction;
        if let Some(m) = &self.loads.added_mass {
            for (&i, &ma) in m.particles.iter().zip(&m.mass) {
                self.acc[i].x *= p.mass[i] / (p.mass[i] + ma);
            }
        }
        self.acc_valid = true;
        (g, alpha, vg)
    }

    /// Hands displacement columns still held back to the formulation as stale:
    /// for every change to the particles other than the next force
    /// evaluation.
    pub(crate) fn discard_lent_columns(&mut self) {
        if let Some(c) = self.lent_columns.take() {
            self.formulation.return_displacement_columns(c, false);
        }
    }

    /// Pass B plus loads: accelerations at the current state and time `t`.
    pub(crate) fn forces(&mut self, t: f64) {
        self.screened = None;
        let (g, alpha, vg) = self.internal_forces(t);
        let p = &self.particles;
        crate::parallel::for_each_mut(&mut self.acc, |i, a| {
            *a = loaded(p.flags[i], *a, p.velocity[i], (g, alpha, vg));
        });
    }

    /// [`Self::forces`] at `t` followed by [`Self::kick`] by `dt` to the
    /// same time, in one pass over the particles; the same pass screens
    /// the new state (see [`Self::screened`]).
    pub(crate) fn forces_and_kick(&mut self, t: f64, dt: f64) {
        let (g, alpha, vg) = self.internal_forces(t);
        let p = &mut self.particles;
        let (flags, x, rho) = (&p.flags, &p.position, &p.density);
        let stress = stress_to_screen(&self.formulation);
        let limit2 = self.screen_limit2;
        const CHUNK: usize = crate::parallel::CHUNK;
        let any = (
            self.acc.par_chunks_mut(CHUNK),
            p.velocity.par_chunks_mut(CHUNK),
        )
            .into_par_iter()
            .enumerate()
            .map(|(c, (acc, vel))| {
                let first = c * CHUNK;
                let (flags, x, rho) = (&flags[first..], &x[first..], &rho[first..]);
                let stress = stress.get(first..).unwrap_or(&[]);
                let mut any = false;
                for (r, (a, v)) in acc.iter_mut().zip(vel.iter_mut()).enumerate() {
                    let f = flags[r];
                    *a = loaded(f, *a, *v, (g, alpha, vg));
                    *v = kicked(f, *v, *a, dt, vg);
                    any |= suspect(*v, x[r], rho[r], stress.get(r), limit2);
                }
                any
            })
            .reduce(|| false, |a, b| a | b);
        self.screened = Some(any);
    }

    /// [`Self::forces_and_kick`] at `t` by `dt / 2`, and in the same pass
    /// the opening of the next step of `dt`, which starts at `t`:
    /// [`Self::kick_drift`] by `dt / 2` to `t + dt / 2` and by `dt` to
    /// `t + dt`, bitwise as those passes would do it. The opened velocities
    /// and positions go to spare buffers and are swapped in only if the
    /// screen of the closed state finds nothing; otherwise (and where the
    /// formulation found a stress not finite) the state is left closed, as
    /// [`Self::forces_and_kick`] leaves it, for the exact check.
    pub(crate) fn forces_kick_and_open(&mut self, t: f64, dt: f64) {
        let half = 0.5 * dt;
        if self.formulation.stress_is_finite() == Some(false) {
            self.forces_and_kick(t, half);
            return;
        }
        let (g, alpha, vg) = self.internal_forces(t);
        let next = KickDrift {
            kick_dt: half,
            drift_dt: dt,
            vg: self.ground_velocity(t + half),
            ug: self.ground_displacement(t + dt),
        };
        let n = self.particles.len();
        self.spare_velocity.resize(n, DVec2::ZERO);
        self.spare_position.resize(n, DVec2::ZERO);
        // The formulation's displacement columns take the opened state in
        // the same pass, so it need not compute them before the next
        // evaluation: `x - X` with the `X` the drift reads, where the two
        // share their reference positions (as `System::new` arranges).
        let mut columns = self.formulation.lend_displacement_columns();
        let shared = |c: &&mut DisplacementColumns| Arc::ptr_eq(c.reference(), &self.reference);
        let writer = columns.as_mut().filter(shared).and_then(|c| c.writer(n));
        let p = &self.particles;
        let (flags, x, rho, vel) = (&p.flags, &p.position, &p.density, &p.velocity);
        let stress = stress_to_screen(&self.formulation);
        let corr = self.formulation.drift_correction();
        let reference = &self.reference;
        let limit2 = self.screen_limit2;
        const CHUNK: usize = crate::parallel::CHUNK;
        let (acc_s, new_v_s, new_x_s) = (
            crate::parallel::SharedSlice::new(&mut self.acc),
            crate::parallel::SharedSlice::new(&mut self.spare_velocity),
            crate::parallel::SharedSlice::new(&mut self.spare_position),
        );
        let any = crate::parallel::map_reduce_ranges(
            n,
            CHUNK,
            false,
            |at| {
                // SAFETY: each chunk index is visited once, and the
                // chunks' ranges are disjoint.
                let (acc, new_v, new_x) = unsafe {
                    (
                        acc_s.range_mut(at.clone()),
                        new_v_s.range_mut(at.clone()),
                        new_x_s.range_mut(at.clone()),
                    )
                };
                let (flags, x, rho, vel, x0) = (
                    &flags[at.clone()],
                    &x[at.clone()],
                    &rho[at.clone()],
                    &vel[at.clone()],
                    &reference[at.clone()],
                );
                let stress = stress.get(at.clone()).unwrap_or(&[]);
                let close = CloseOpen {
                    half,
                    g,
                    alpha,
                    vg,
                    limit2,
                    next,
                };
                let state = (flags, x, rho, vel, x0);
                // SAFETY: as above, the chunk's rows are this task's.
                let u = writer.as_ref().map(|w| unsafe { w.rows_mut(at.clone()) });
                // Without a correction, the drift adds a zero one, as in
                // `kick_drift`.
                let out = (acc, new_v, new_x);
                match (corr, u) {
                    (Some(c), Some(u)) => close.rows(out, state, stress, c[at].iter().copied(), u),
                    (Some(c), None) => close.rows(out, state, stress, c[at].iter().copied(), ()),
                    (None, Some(u)) => close.rows(out, state, stress, repeat(DVec2::ZERO), u),
                    (None, None) => close.rows(out, state, stress, repeat(DVec2::ZERO), ()),
                }
            },
            |a, b| a | b,
        );
        // Held for the next evaluation only if they hold the opened state
        // and it is swapped in below.
        let filled = writer.is_some();
        match columns {
            Some(c) if filled && !any => self.lent_columns = Some(c),
            Some(c) => self.formulation.return_displacement_columns(c, false),
            None => {}
        }
        if any {
            // The closed state, for the exact check: the accelerations
            // already hold the loads.
            self.kick(half, t);
            self.screened = Some(true);
        } else {
            let p = &mut self.particles;
            std::mem::swap(&mut p.velocity, &mut self.spare_velocity);
            std::mem::swap(&mut p.position, &mut self.spare_position);
            self.screened = Some(false);
            self.opened = true;
        }
    }

    /// [`Self::kick`] by `kick_dt` to `t_kick`, then [`Self::drift`] of the
    /// current positions with the new velocities by `drift_dt` to
    /// `t_drift`, in one pass over the particles.
    pub(crate) fn kick_drift(&mut self, kick_dt: f64, t_kick: f64, drift_dt: f64, t_drift: f64) {
        self.discard_lent_columns();
        self.screened = None;
        let vg = self.ground_velocity(t_kick);
        let ug = self.ground_displacement(t_drift);
        let corr = self.formulation.drift_correction();
        let p = &mut self.particles;
        let (flags, acc, reference) = (&p.flags, &self.acc, &self.reference);
        const CHUNK: usize = crate::parallel::CHUNK;
        (
            p.velocity.par_chunks_mut(CHUNK),
            p.position.par_chunks_mut(CHUNK),
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(c, (vel, pos))| {
                let at = c * CHUNK..c * CHUNK + vel.len();
                let (flags, acc, x0) =
                    (&flags[at.clone()], &acc[at.clone()], &reference[at.clone()]);
                let pass = KickDrift {
                    kick_dt,
                    drift_dt,
                    vg,
                    ug,
                };
                // Without a correction, the drift adds a zero one all the
                // same (`+ 0` turns -0 into +0).
                match corr {
                    Some(c) => pass.rows(vel, pos, flags, acc, x0, c[at].iter().copied()),
                    None => pass.rows(vel, pos, flags, acc, x0, std::iter::repeat(DVec2::ZERO)),
                }
            });
    }

    /// `v += dt a` for free particles; driven ones take the prescribed
    /// velocity at `t`.
    pub(crate) fn kick(&mut self, dt: f64, t: f64) {
        self.discard_lent_columns();
        self.screened = None;
        let vg = self.ground_velocity(t);
        let p = &mut self.particles;
        let (flags, acc) = (&p.flags, &self.acc);
        crate::parallel::for_each_mut(&mut p.velocity, |i, v| {
            *v = kicked(flags[i], *v, acc[i], dt, vg);
        });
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
        self.discard_lent_columns();
        self.screened = None;
        let ug = self.ground_displacement(t_new);
        let corr = self.formulation.drift_correction();
        let p = &mut self.particles;
        let (flags, velocity, reference) = (&p.flags, &p.velocity, &self.reference);
        crate::parallel::for_each_mut(&mut p.position, |i, x| {
            let c = corr.map_or(DVec2::ZERO, |c| c[i]);
            let x0 = base.map_or(*x, |b| b[i]);
            let v = vel.map_or(velocity[i], |v| v[i]);
            *x = drifted(flags[i], *x, x0, v + c, dt, reference[i] + ug);
        });
    }
}

/// The state a [`TimeIntegrator`] steps, as another crate sees it: the
/// particles, the accelerations and the time, and the operations a scheme
/// is built from. Each operation applies the loads (gravity, Rayleigh
/// damping, prescribed and driven motion, absorbing boundaries) as the
/// built-in integrators do, and the simulation checks the state after
/// every step whichever integrator made it.
impl<F: Formulation> System<F> {
    /// Simulated time (s) of the state held.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Sets the simulated time (s): a step ends by setting the time it
    /// reached.
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    /// The particles (positions in m, velocities in m/s, ...).
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The formulation (its stress, damage and diagnostics).
    pub fn formulation(&self) -> &F {
        &self.formulation
    }

    /// Accelerations (m/s²) of the last force evaluation.
    pub fn accelerations(&self) -> &[DVec2] {
        &self.acc
    }

    /// Whether [`Self::accelerations`] belong to the state held: true after
    /// [`Self::evaluate_forces`], false once a public operation below has
    /// changed the state since.
    pub fn accelerations_are_current(&self) -> bool {
        self.acc_valid
    }

    /// The formulation's rates (velocity gradient or deformation rate,
    /// density rate) at the current positions and velocities; the
    /// neighbour list is refreshed where the formulation needs it.
    pub fn evaluate_rates(&mut self) -> Result<()> {
        self.discard_lent_columns();
        self.formulation.compute_rates(&self.particles)
    }

    /// Advances the formulation's internal state (strain or stress,
    /// density, damage and bonds) by `dt` (s) with the rates of the last
    /// [`Self::evaluate_rates`].
    pub fn advance_internal_state(&mut self, dt: f64) {
        self.discard_lent_columns();
        self.formulation.advance(dt, &mut self.particles);
        self.acc_valid = false;
    }

    /// Accelerations (m/s²) at the current state and time `t` (s): the
    /// internal forces and the loads. Call [`Self::evaluate_rates`] first
    /// where the positions or velocities changed.
    pub fn evaluate_forces(&mut self, t: f64) {
        self.forces(t);
    }

    /// `v += dt a` (s) for free particles; driven particles take the
    /// prescribed velocity at `t` (s), fixed ones stay at rest.
    pub fn kick_velocities(&mut self, dt: f64, t: f64) {
        self.kick(dt, t);
        self.acc_valid = false;
    }

    /// `x += dt v` (s) for free particles (plus the formulation's drift
    /// correction, where it has one); driven particles go to their
    /// prescribed place at `t_new` (s), fixed ones stay.
    pub fn drift_positions(&mut self, dt: f64, t_new: f64) {
        self.drift(None, None, dt, t_new);
        self.acc_valid = false;
    }
}

/// The per-particle work of [`System::kick_drift`].
#[derive(Debug, Clone, Copy)]
struct KickDrift {
    /// Kick (s).
    kick_dt: f64,
    /// Drift (s).
    drift_dt: f64,
    /// Ground velocity at the kick's time (m/s).
    vg: DVec2,
    /// Ground displacement at the drift's time (m).
    ug: DVec2,
}

impl KickDrift {
    /// Kicks the velocities `vel` of one chunk of particles with their
    /// accelerations `acc`, then drifts their positions `pos` with the new
    /// velocities plus the corrections `corr` (reference positions `x0`).
    #[inline(always)]
    fn rows(
        self,
        vel: &mut [DVec2],
        pos: &mut [DVec2],
        flags: &[ParticleFlags],
        acc: &[DVec2],
        x0: &[DVec2],
        corr: impl Iterator<Item = DVec2>,
    ) {
        let rows = vel.iter_mut().zip(pos.iter_mut()).zip(flags).zip(acc);
        for ((((v, x), &f), &a), (&x0, c)) in rows.zip(x0.iter().zip(corr)) {
            *v = kicked(f, *v, a, self.kick_dt, self.vg);
            *x = drifted(f, *x, *x, *v + c, self.drift_dt, x0 + self.ug);
        }
    }
}

/// The per-particle work of [`System::forces_kick_and_open`].
#[derive(Debug, Clone, Copy)]
struct CloseOpen {
    /// The closing kick (s).
    half: f64,
    /// Body acceleration (m/s²).
    g: DVec2,
    /// Mass-damping coefficient (1/s).
    alpha: f64,
    /// Ground velocity at the closing kick's time (m/s).
    vg: DVec2,
    /// The screen's squared speed (m²/s²).
    limit2: f64,
    /// The next step's opening kick and drift.
    next: KickDrift,
}

impl CloseOpen {
    /// One chunk: the loads added to `acc`, the closing kick screened, and
    /// the opened velocities and positions written to `new_v` and `new_x`
    /// (`out`) from the particles' `(flags, position, density, velocity,
    /// reference position)`, their stresses (empty: not screened) and drift
    /// corrections; the opened displacements `x - X` go to `u`. Returns
    /// whether any particle is [`suspect`] after the closing kick.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn rows(
        self,
        (acc, new_v, new_x): (&mut [DVec2], &mut [DVec2], &mut [DVec2]),
        (flags, x, rho, vel, x0): (&[ParticleFlags], &[DVec2], &[f64], &[DVec2], &[DVec2]),
        stress: &[SymTensor2],
        corr: impl Iterator<Item = DVec2>,
        mut u: impl DisplacementSink,
    ) -> bool {
        let mut any = false;
        let rows = acc.iter_mut().zip(new_v.iter_mut()).zip(new_x.iter_mut());
        let state = flags
            .iter()
            .zip(x)
            .zip(rho.iter().zip(vel))
            .zip(x0.iter().zip(corr));
        for (r, (((a, nv), nx), (((&f, &x), (&rho, &v)), (&x0, c)))) in rows.zip(state).enumerate()
        {
            *a = loaded(f, *a, v, (self.g, self.alpha, self.vg));
            let closed = kicked(f, v, *a, self.half, self.vg);
            any |= suspect(closed, x, rho, stress.get(r), self.limit2);
            let k = self.next;
            *nv = kicked(f, closed, *a, k.kick_dt, k.vg);
            *nx = drifted(f, x, x, *nv + c, k.drift_dt, x0 + k.ug);
            u.put(r, *nx - x0);
        }
        any
    }
}

/// Where [`CloseOpen::rows`] puts the opened displacements: nowhere
/// (`()`), or the x and y columns of the chunk.
trait DisplacementSink {
    /// Row `r`'s displacement `u` (m).
    fn put(&mut self, r: usize, u: DVec2);
}

impl DisplacementSink for () {
    #[inline(always)]
    fn put(&mut self, _r: usize, _u: DVec2) {}
}

impl DisplacementSink for (&mut [f64], &mut [f64]) {
    #[inline(always)]
    fn put(&mut self, r: usize, u: DVec2) {
        (self.0[r], self.1[r]) = (u.x, u.y);
    }
}

/// The stresses (Pa) the screens read: none where the formulation screens
/// its stresses itself (it may compute them only on request), else all.
pub(crate) fn stress_to_screen<F: Formulation>(formulation: &F) -> &[SymTensor2] {
    match formulation.stress_is_finite() {
        Some(_) => &[],
        None => formulation.stress(),
    }
}

/// Whether a particle needs the exact check after a step: its speed
/// squared is not at most `limit2` (m²/s²; NaN fails), its position `x`
/// (m) is not finite, its density `rho` (kg/m³) is not finite and
/// positive, or its stress (Pa), where given, is not finite. Branch-free,
/// for the parallel screens.
#[inline]
pub(crate) fn suspect(
    v: DVec2,
    x: DVec2,
    rho: f64,
    stress: Option<&SymTensor2>,
    limit2: f64,
) -> bool {
    let stress_ok = stress.is_none_or(|s| s.is_finite());
    !(v.length_squared() <= limit2 && x.is_finite() && rho > 0.0 && rho.is_finite()) | !stress_ok
}

/// One particle's acceleration `a` (m/s²) with the loads added, as
/// [`System::internal_forces`] returns them: `a + g - α (v - vg)` if free
/// (body acceleration `g`, mass damping `α` on the velocity `v` relative to
/// the ground's `vg`), zero otherwise.
#[inline]
fn loaded(f: ParticleFlags, a: DVec2, v: DVec2, (g, alpha, vg): (DVec2, f64, DVec2)) -> DVec2 {
    if f.is_free() {
        a + (g - (v - vg) * alpha)
    } else {
        DVec2::ZERO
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

/// A time-stepping scheme. Another crate implements one with the public
/// operations of [`System`] ([`System::evaluate_rates`],
/// [`System::advance_internal_state`], [`System::evaluate_forces`],
/// [`System::kick_velocities`], [`System::drift_positions`],
/// [`System::set_time`]); the built-in [`Leapfrog`] also fuses passes
/// through crate-internal ones, with the same results.
pub trait TimeIntegrator: Send + Sync + std::fmt::Debug + Clone {
    /// Short name for reports.
    fn name(&self) -> &'static str;

    /// Force evaluations (pass A + pass B) per step: the cost of a step
    /// relative to leapfrog's.
    fn evaluations_per_step(&self) -> u32;

    /// Advances the system by `dt` (s).
    fn step<F: Formulation>(&mut self, sys: &mut System<F>, dt: f64) -> Result<()>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screen_flags_every_kind_of_bad_state_and_passes_a_good_one() {
        let (v, x, rho, s) = (DVec2::new(3.0, 4.0), DVec2::ONE, 2000.0, SymTensor2::ZERO);
        let limit2 = 25.0;
        assert!(!suspect(v, x, rho, Some(&s), limit2));
        assert!(!suspect(v, x, rho, None, limit2));
        // Speed: exactly at the limit passes, above it or NaN does not.
        assert!(suspect(v * 1.000001, x, rho, None, limit2));
        assert!(suspect(DVec2::new(f64::NAN, 0.0), x, rho, None, limit2));
        assert!(suspect(
            v,
            DVec2::new(0.0, f64::INFINITY),
            rho,
            None,
            limit2
        ));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(suspect(v, x, bad, None, limit2), "density {bad}");
        }
        let nan = SymTensor2::new(0.0, f64::NAN, 0.0, 0.0);
        assert!(suspect(v, x, rho, Some(&nan), limit2));
    }
}
