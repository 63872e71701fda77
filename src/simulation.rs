//! Assembling a simulation from its parts, with every part checked first,
//! and running it.

use crate::error::{require_positive, Error, Result};
use crate::formulation::{Formulation, FormulationSpec};
use crate::integrator::{StabilityLimit, System, TimeIntegrator};
use crate::neighbour::NeighbourList;
use crate::particles::Particles;
use crate::tensor::SymTensor2;
use glam::DVec2;

mod builder;
mod checkpoint;
pub use builder::SimulationBuilder;
pub use checkpoint::{content_digest, CHECKPOINT_FORMAT};

/// The simulation a builder with these parts builds.
pub type Built<Fs, K, C, N, D, I> = Simulation<<Fs as FormulationSpec>::Solver<K, C, N, D>, I>;

pub use crate::bonds::DEFAULT_CRITICAL_DAMAGE;

/// A simulation whose parts have been checked together.
#[derive(Debug)]
pub struct Simulation<F, I> {
    system: System<F>,
    integrator: I,
    dt: f64,
    limit: StabilityLimit,
    steps: u64,
    speed_limit: f64,
}

impl<F: Formulation, I: TimeIntegrator> Simulation<F, I> {
    /// The particle state.
    pub fn particles(&self) -> &Particles {
        &self.system.particles
    }

    /// The formulation and its internal state.
    pub fn formulation(&self) -> &F {
        &self.system.formulation
    }

    /// The integrator.
    pub fn integrator(&self) -> &I {
        &self.integrator
    }

    /// The neighbour lists the formulation uses now.
    pub fn neighbours(&self) -> &NeighbourList {
        self.system.formulation.neighbours()
    }

    /// Cauchy stress (Pa) of each particle at the last force evaluation.
    pub fn stress(&self) -> &[SymTensor2] {
        self.system.formulation.stress()
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.system.time
    }

    /// Number of steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The predicted stable limit and its parts.
    pub fn stability_limit(&self) -> &StabilityLimit {
        &self.limit
    }

    /// Kinetic energy (J per metre of thickness).
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.system.particles;
        crate::parallel::sum_of(p.len(), |i| {
            0.5 * p.mass[i] * p.velocity[i].length_squared()
        })
    }

    /// Elastic strain energy (J per metre of thickness).
    pub fn strain_energy(&self) -> f64 {
        self.system
            .formulation
            .strain_energy(&self.system.particles)
    }

    /// Force (N per metre of thickness) the supports apply to the fixed
    /// and driven particles at the last force evaluation: at static
    /// equilibrium under gravity, the structure's weight.
    pub fn base_reaction(&self) -> DVec2 {
        self.system.reaction
    }

    /// Brings the scene to static equilibrium under its loads by dynamic
    /// relaxation: steps with mass damping `alpha` (1/s; near twice the
    /// fundamental angular frequency is fastest), without stiffness damping
    /// and at half the step that then allows, until the kinetic energy has
    /// fallen below `tolerance` times its peak, or `max_steps` pass. Then velocities are zeroed and the clock reset to
    /// zero, so shaking starts from the static state. `observe(self, steps,
    /// kinetic energy / peak)` is called every 500 steps, for progress
    /// reports. Returns the steps taken.
    ///
    /// Errors: [`Error::Unstable`] as in [`Simulation::step`], or
    /// [`Error::InvalidParameter`] if it did not converge.
    pub fn relax<O>(
        &mut self,
        alpha: f64,
        tolerance: f64,
        max_steps: u64,
        mut observe: O,
    ) -> Result<u64>
    where
        O: FnMut(&Self, u64, f64),
    {
        require_positive("relaxation damping", alpha)?;
        require_positive("relaxation tolerance", tolerance)?;
        let saved_alpha = self.system.loads.mass_damping;
        self.system.loads.mass_damping = alpha;
        let saved_beta = self.system.formulation.stiffness_damping();
        let saved_dt = self.dt;
        let l = &self.limit;
        if saved_beta > 0.0 && l.omega_max > 0.0 {
            // ζ without the stiffness part, and the step it allows.
            let zeta = (l.zeta - saved_beta * l.omega_max / 2.0).max(0.0);
            let undamped = (2.0 / l.omega_max) * ((1.0 + zeta * zeta).sqrt() - zeta);
            self.system.formulation.set_stiffness_damping(0.0);
            self.dt = (0.5 * undamped.min(l.force)).max(saved_dt);
        }
        let saved_motion = self.system.loads.motion.take();
        let saved_base = self.system.loads.base_acceleration.take();
        let mut peak_ke = 0.0_f64;
        let mut steps = 0;
        let mut converged = false;
        let mut failure = None;
        while steps < max_steps {
            if let Err(e) = self.step() {
                failure = Some(e);
                break;
            }
            steps += 1;
            let ke = self.kinetic_energy();
            peak_ke = peak_ke.max(ke);
            if steps % 500 == 0 {
                observe(self, steps, if peak_ke > 0.0 { ke / peak_ke } else { 0.0 });
            }
            if steps > 10 && ke <= tolerance * peak_ke {
                converged = true;
                break;
            }
        }
        self.system.loads.mass_damping = saved_alpha;
        self.system.loads.motion = saved_motion;
        self.system.loads.base_acceleration = saved_base;
        self.system.formulation.set_stiffness_damping(saved_beta);
        self.dt = saved_dt;
        if let Some(e) = failure {
            return Err(e);
        }
        if !converged {
            return Err(Error::invalid(
                "relaxation",
                steps,
                format!("did not reach static equilibrium to {tolerance} in {max_steps} steps; allow more steps or adjust alpha"),
            ));
        }
        self.system
            .particles
            .velocity
            .iter_mut()
            .for_each(|v| *v = DVec2::ZERO);
        self.system.time = 0.0;
        self.steps = 0;
        self.system.acc_valid = false;
        Ok(steps)
    }

    /// Frees the supported (fixed or driven) particles `which` and holds
    /// each from now on with the force (N/m) its support carried at the
    /// current state, as a constant load: the static state stays in
    /// equilibrium, and the base can move. This is how a compliant base
    /// starts: relax with the bottom fixed, then release it to its
    /// dashpots ([`crate::integrator::AbsorbingBoundary`]). Returns the
    /// loads it added (their sum is the support's share of the reaction).
    ///
    /// Errors: an index that is not a supported particle
    /// ([`Error::InvalidParameter`]), or a force evaluation that fails.
    pub fn release_supports(&mut self, which: &[usize]) -> Result<crate::loads::ParticleLoads> {
        let sys = &mut self.system;
        let n = sys.particles.len();
        let mut release = vec![false; n];
        for &i in which {
            if i >= n || sys.particles.flags[i].is_free() {
                return Err(Error::invalid(
                    "released particle",
                    i,
                    "is not a fixed or driven particle of the scene",
                ));
            }
            release[i] = true;
        }
        sys.discard_lent_columns();
        sys.formulation.compute_rates(&sys.particles)?;
        let (g, _, _) = sys.internal_forces(sys.time);
        let mut loads = crate::loads::ParticleLoads::new();
        for i in (0..n).filter(|&i| release[i]) {
            loads.add(i, -(sys.acc[i] + g) * sys.particles.mass[i]);
        }
        sys.hold_released(&loads);
        Ok(loads)
    }

    /// Total linear momentum (kg·m/s per metre of thickness).
    pub fn linear_momentum(&self) -> DVec2 {
        let p = &self.system.particles;
        (0..p.len()).map(|i| p.velocity[i] * p.mass[i]).sum()
    }

    /// Advances one step and checks the state: a non-finite value, or a
    /// particle faster than the P-wave speed, ends the run with
    /// [`Error::Unstable`].
    pub fn step(&mut self) -> Result<()> {
        // The whole step runs on one of rayon's worker threads: its
        // parallel passes then start without handing work over from a
        // thread outside the pool, once per pass.
        self.steps_in_pool(1, f64::INFINITY)
    }

    /// Up to `max` steps, while the time is short of `t_end` (s) by more
    /// than half a step, all on one of rayon's workers (see
    /// [`Self::step`]); stops at the first error.
    ///
    /// Where another step follows at once, the integrator may open it in
    /// the pass that closes the step before (the leapfrog does: its
    /// closing kick, the check's screen and the next opening kick and
    /// drift are one pass). The results are bitwise those of single steps.
    fn steps_in_pool(&mut self, max: u64, t_end: f64) -> Result<()> {
        run_in_pool(|| self.steps_here(max, t_end))
    }

    /// [`Self::steps_in_pool`] on the calling thread.
    fn steps_here(&mut self, max: u64, t_end: f64) -> Result<()> {
        let mut done = Ok(());
        for k in 0..max {
            if self.time() + 0.5 * self.dt >= t_end {
                break;
            }
            // The time after this step, as the integrator sets it.
            let next = self.time() + self.dt;
            self.system.open_next = k + 1 < max && next + 0.5 * self.dt < t_end;
            self.system.screened = None;
            done = self.integrator.step(&mut self.system, self.dt);
            if done.is_err() {
                break;
            }
            self.steps += 1;
            done = self.check();
            if done.is_err() {
                break;
            }
        }
        // A step that stopped with an error after its opening leaves the
        // state a single step would have left; the next call opens anew.
        self.system.open_next = false;
        self.system.opened = false;
        self.system.discard_lent_columns();
        done
    }

    /// Steps until the time reaches `t_end` (s), calling `observe` after
    /// every `every` steps (and after the last). The observer may stop the
    /// run by returning an error, which is passed on.
    ///
    /// The whole run, the observer's calls included, runs on one of rayon's
    /// workers (see [`Self::step`]), so that an observer called often does
    /// not hand the steps over to the pool each time; hence `Send`.
    pub fn run_until<O>(&mut self, t_end: f64, every: u64, mut observe: O) -> Result<()>
    where
        O: FnMut(&Self) -> Result<()> + Send,
    {
        let every = every.max(1);
        run_in_pool(|| {
            while self.time() + 0.5 * self.dt < t_end {
                // The steps up to the next observation run in one go.
                self.steps_here(every - self.steps % every, t_end)?;
                if self.steps.is_multiple_of(every) {
                    observe(self)?;
                }
            }
            if !self.steps.is_multiple_of(every) {
                observe(self)?;
            }
            Ok(())
        })
    }

    fn check(&self) -> Result<()> {
        use rayon::prelude::*;
        let p = &self.system.particles;
        let formulation = &self.system.formulation;
        // Where the formulation screened its stresses itself, they are
        // not read here (it may compute them only on request).
        let screened = formulation.stress_is_finite();
        let stress = crate::integrator::stress_to_screen(formulation);
        // A branch-free screen in parallel, folded into the step's last
        // kick where the integrator ends with one; only when it fires is
        // the first failing particle (in index order) looked for, serially.
        // The screen's speed test is a little stricter than the exact one,
        // so it never passes a particle that the exact test would stop.
        let limit2 = screen_limit2(self.speed_limit);
        let suspect = |i: usize| {
            let (v, x, rho) = (p.velocity[i], p.position[i], p.density[i]);
            crate::integrator::suspect(v, x, rho, stress.get(i), limit2)
        };
        let any_suspect = screened == Some(false)
            || self.system.screened.unwrap_or_else(|| {
                (0..p.len())
                    .into_par_iter()
                    .with_min_len(crate::parallel::MIN_LEN)
                    .fold(|| false, |acc, i| acc | suspect(i))
                    .reduce(|| false, |a, b| a | b)
            });
        if !any_suspect {
            return Ok(());
        }
        let stress = formulation.stress();
        let failure = (0..p.len()).find_map(|i| {
            let v = p.velocity[i];
            if !v.is_finite() {
                return Some((i, "velocity", if v.x.is_finite() { v.y } else { v.x }));
            }
            let x = p.position[i];
            if !x.is_finite() {
                return Some((i, "position", if x.x.is_finite() { x.y } else { x.x }));
            }
            if !(p.density[i].is_finite() && p.density[i] > 0.0) {
                return Some((i, "density", p.density[i]));
            }
            let speed = v.length();
            if speed > self.speed_limit {
                return Some((i, "speed (above the P-wave speed)", speed));
            }
            match stress.get(i) {
                Some(s) if !s.is_finite() => Some((i, "stress", s.xx + s.yy + s.xy)),
                _ => None,
            }
        });
        match failure {
            None => Ok(()),
            Some((particle, quantity, value)) => Err(Error::Unstable {
                step: self.steps,
                time: self.system.time,
                particle,
                quantity,
                value,
            }),
        }
    }
}

/// Runs `f` on one of rayon's worker threads (the calling thread, if it is
/// one already) and returns its result.
fn run_in_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| f())
}

/// The square of the speed (m²/s²) from which the screen after each step
/// flags a particle: a little below `speed_limit` (m/s), so that the screen
/// never passes a particle that the exact test would stop.
fn screen_limit2(speed_limit: f64) -> f64 {
    speed_limit * speed_limit * (1.0 - 1e-9)
}
