//! Assembling a simulation from its parts, with every part checked first,
//! and running it.

use crate::bonds::BondDamageRule;
use crate::damage::{DamageLaw, NoDamage};
use crate::error::{require_positive, Error, Result};
use crate::formulation::{Formulation, FormulationSpec, SolverParts, UpdatedLagrangian};
use crate::integrator::{
    predict_stability_limit, AbsorbingBoundary, Leapfrog, Loads, StabilityLimit, System,
    TimeIntegrator, TimeStep,
};
use crate::kernel::{CubicSpline, Kernel};
use crate::loads::{PrescribedMotion, RayleighDamping};
use crate::material::{Constitutive, LinearElastic};
use crate::neighbour::{CellGrid, NeighbourList, NeighbourSearch};
use crate::particles::Particles;
use crate::tensor::SymTensor2;
use glam::DVec2;

mod checkpoint;
pub use checkpoint::{content_digest, CHECKPOINT_FORMAT};

/// Collects the parts of a simulation and checks them together in
/// [`SimulationBuilder::build`].
///
/// The type parameters are the kernel `K`, neighbour search `N`,
/// constitutive model `C`, formulation `Fs` and integrator `I`; the setters
/// replace them, so the hot loops are compiled for exactly the parts the
/// scene chose. Particles, spacing, kernel, neighbour search, material and
/// formulation must be given: one that is not is an [`Error::MissingPart`],
/// not a default picked behind the user's back. The integrator defaults to
/// [`Leapfrog`], the time step to half the predicted stable limit, and there
/// is no damping, gravity or prescribed motion unless set.
///
/// ```
/// use glam::DVec2;
/// use sph_fracture::formulation::TotalLagrangian;
/// use sph_fracture::geometry::{Lattice, Rectangle};
/// use sph_fracture::kernel::{CubicSpline, Dimension};
/// use sph_fracture::material::{ElasticMaterial, LinearElastic};
/// use sph_fracture::neighbour::CellGrid;
/// use sph_fracture::{ParticleFlags, Particles, SimulationBuilder};
///
/// let dx = 0.1;
/// let block = Rectangle::new(DVec2::ZERO, DVec2::new(2.0, 1.0))?;
/// let mut particles = Particles::new();
/// particles.add_sites(&Lattice::new(dx, DVec2::ZERO)?.fill(&block)?, 2400.0, 0, ParticleFlags::NONE)?;
/// let concrete = ElasticMaterial { young_modulus: 30e9, poisson_ratio: 0.2, density: 2400.0 };
/// let mut sim = SimulationBuilder::new()
///     .particles(particles)
///     .spacing(dx)
///     .kernel(CubicSpline::new(1.3 * dx, Dimension::Two)?)
///     .neighbour_search(CellGrid::new())
///     .material(LinearElastic::plane_strain(concrete)?)
///     .formulation(TotalLagrangian::st_venant_kirchhoff())
///     .build()?;
/// sim.step()?;
/// assert_eq!(sim.particles().len(), 21 * 11);
/// # Ok::<(), sph_fracture::Error>(())
/// ```
#[derive(Debug)]
pub struct SimulationBuilder<
    K = CubicSpline,
    N = CellGrid,
    C = LinearElastic,
    Fs = UpdatedLagrangian,
    I = Leapfrog,
    D = NoDamage,
> {
    common: Common,
    kernel: Option<K>,
    search: Option<N>,
    material: Option<C>,
    formulation: Option<Fs>,
    integrator: I,
    damage: D,
}

/// The builder's settings that do not change its type.
#[derive(Debug, Default)]
struct Common {
    particles: Option<Particles>,
    spacing: Option<f64>,
    time_step: TimeStep,
    allow_unstable: bool,
    damping: RayleighDamping,
    gravity: DVec2,
    motion: Option<Box<dyn PrescribedMotion>>,
    bond_rule: Option<BondDamageRule>,
    critical_damage: Option<f64>,
    pre_cracks: Vec<(DVec2, DVec2)>,
    base_acceleration: Option<Box<dyn PrescribedMotion>>,
    absorbing: Option<AbsorbingBoundary>,
    undamaged_regions: Vec<u32>,
}

impl Default for SimulationBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl SimulationBuilder {
    /// A builder with no part set.
    pub fn new() -> Self {
        Self {
            common: Common::default(),
            kernel: None,
            search: None,
            material: None,
            formulation: None,
            integrator: Leapfrog,
            damage: NoDamage,
        }
    }
}

macro_rules! swap_part {
    ($self:ident, $k:expr, $n:expr, $c:expr, $f:expr, $i:expr) => {
        swap_part!($self, $k, $n, $c, $f, $i, $self.damage)
    };
    ($self:ident, $k:expr, $n:expr, $c:expr, $f:expr, $i:expr, $d:expr) => {
        SimulationBuilder {
            common: $self.common,
            kernel: $k,
            search: $n,
            material: $c,
            formulation: $f,
            integrator: $i,
            damage: $d,
        }
    };
}

impl<K, N, C, Fs, I, D> SimulationBuilder<K, N, C, Fs, I, D>
where
    K: Kernel,
    N: NeighbourSearch,
    C: Constitutive,
    Fs: FormulationSpec,
    I: TimeIntegrator,
    D: DamageLaw,
{
    /// The particles of the scene.
    pub fn particles(mut self, particles: Particles) -> Self {
        self.common.particles = Some(particles);
        self
    }

    /// The initial particle spacing `dx` (m) the scene was filled with.
    pub fn spacing(mut self, dx: f64) -> Self {
        self.common.spacing = Some(dx);
        self
    }

    /// The smoothing kernel; its smoothing length fixes `h`.
    pub fn kernel<K2: Kernel>(self, kernel: K2) -> SimulationBuilder<K2, N, C, Fs, I, D> {
        swap_part!(
            self,
            Some(kernel),
            self.search,
            self.material,
            self.formulation,
            self.integrator
        )
    }

    /// The neighbour search.
    pub fn neighbour_search<N2: NeighbourSearch>(
        self,
        search: N2,
    ) -> SimulationBuilder<K, N2, C, Fs, I, D> {
        swap_part!(
            self,
            self.kernel,
            Some(search),
            self.material,
            self.formulation,
            self.integrator
        )
    }

    /// The constitutive model (with its density and elastic constants).
    pub fn material<C2: Constitutive>(self, material: C2) -> SimulationBuilder<K, N, C2, Fs, I, D> {
        swap_part!(
            self,
            self.kernel,
            self.search,
            Some(material),
            self.formulation,
            self.integrator
        )
    }

    /// The SPH formulation and its options.
    pub fn formulation<F2: FormulationSpec>(
        self,
        formulation: F2,
    ) -> SimulationBuilder<K, N, C, F2, I, D> {
        swap_part!(
            self,
            self.kernel,
            self.search,
            self.material,
            Some(formulation),
            self.integrator
        )
    }

    /// The time integrator (default [`Leapfrog`]).
    pub fn integrator<I2: TimeIntegrator>(
        self,
        integrator: I2,
    ) -> SimulationBuilder<K, N, C, Fs, I2, D> {
        swap_part!(
            self,
            self.kernel,
            self.search,
            self.material,
            self.formulation,
            integrator
        )
    }

    /// The damage law (default [`NoDamage`]). Its crack-band width is set
    /// to the particle spacing at build time; a law that would snap back
    /// there is refused.
    pub fn damage<D2: DamageLaw>(self, law: D2) -> SimulationBuilder<K, N, C, Fs, I, D2> {
        swap_part!(
            self,
            self.kernel,
            self.search,
            self.material,
            self.formulation,
            self.integrator,
            law
        )
    }

    /// How a bond's damage follows from its particles' damage (default
    /// [`BondDamageRule::Max`]) and the bond damage at which it breaks
    /// (default [`DEFAULT_CRITICAL_DAMAGE`]).
    pub fn bonds(mut self, rule: BondDamageRule, critical_damage: f64) -> Self {
        self.common.bond_rule = Some(rule);
        self.common.critical_damage = Some(critical_damage);
        self
    }

    /// Rigid-base (relative) excitation: the body force `-a_g(t)` of the
    /// ground acceleration on every free particle; fix the base particles.
    /// Displacements are then relative to the ground.
    pub fn rigid_base_excitation(mut self, ground: impl PrescribedMotion + 'static) -> Self {
        self.common.base_acceleration = Some(Box::new(ground));
        self
    }

    /// Particles of `region` never damage (foundation rock, say), whatever
    /// the damage law.
    pub fn undamaged_region(mut self, region: u32) -> Self {
        self.common.undamaged_regions.push(region);
        self
    }

    /// Lysmer–Kuhlemeyer dashpots on boundary particles.
    pub fn absorbing_boundary(mut self, boundary: AbsorbingBoundary) -> Self {
        self.common.absorbing = Some(boundary);
        self
    }

    /// Cuts every bond crossing the segment from `a` to `b` (m) before the
    /// start: a pre-existing crack (needs bonds, i.e. any formulation; the
    /// cut pairs never interact except through crack closure).
    pub fn pre_crack(mut self, a: DVec2, b: DVec2) -> Self {
        self.common.pre_cracks.push((a, b));
        self
    }

    /// How the time step is chosen (default: half the stable limit).
    pub fn time_step(mut self, time_step: TimeStep) -> Self {
        self.common.time_step = time_step;
        self
    }

    /// Accept a fixed time step above the predicted stable limit (for
    /// stability studies). The run will most likely end in
    /// [`Error::Unstable`].
    pub fn allow_unstable_time_step(mut self) -> Self {
        self.common.allow_unstable = true;
        self
    }

    /// Rayleigh damping `C = αM + βK`.
    pub fn damping(mut self, damping: RayleighDamping) -> Self {
        self.common.damping = damping;
        self
    }

    /// Body acceleration (m/s²), e.g. `DVec2::new(0.0, -9.81)`.
    pub fn gravity(mut self, g: DVec2) -> Self {
        self.common.gravity = g;
        self
    }

    /// Motion of the particles flagged [`crate::ParticleFlags::DRIVEN`].
    pub fn prescribed_motion(mut self, motion: impl PrescribedMotion + 'static) -> Self {
        self.common.motion = Some(Box::new(motion));
        self
    }

    /// Checks every part and their combination, builds the formulation for
    /// the initial state, predicts the stable time step, and returns the
    /// simulation.
    ///
    /// Errors: a missing part ([`Error::MissingPart`]); a non-positive or
    /// non-finite spacing, smoothing length, damping or time step
    /// ([`Error::InvalidParameter`]); an empty or non-finite particle set
    /// ([`Error::InvalidParticles`]); a kernel whose support does not reach
    /// the nearest neighbour ([`Error::IncompatibleParts`]); a fixed time
    /// step above the stable limit ([`Error::TimeStepAboveLimit`]).
    pub fn build(self) -> Result<Built<Fs, K, C, N, D, I>> {
        let common = self.common;
        let particles = common.particles.ok_or(Error::MissingPart {
            part: "particles",
            setter: "particles",
        })?;
        let dx = common.spacing.ok_or(Error::MissingPart {
            part: "particle spacing dx",
            setter: "spacing",
        })?;
        let kernel = self.kernel.ok_or(Error::MissingPart {
            part: "smoothing kernel",
            setter: "kernel",
        })?;
        let search = self.search.ok_or(Error::MissingPart {
            part: "neighbour search",
            setter: "neighbour_search",
        })?;
        let material = self.material.ok_or(Error::MissingPart {
            part: "constitutive model",
            setter: "material",
        })?;
        let spec = self.formulation.ok_or(Error::MissingPart {
            part: "SPH formulation",
            setter: "formulation",
        })?;
        require_positive("dx", dx)?;
        let h = require_positive("h", kernel.smoothing_length())?;
        let support = require_positive("support radius", kernel.support_radius())?;
        if support <= dx {
            return Err(Error::IncompatibleParts(format!(
                "the kernel's support radius {support} m (h = {h} m) does not reach the nearest \
                 neighbour at dx = {dx} m: raise h above {} m or refine the spacing",
                dx / (support / h)
            )));
        }
        for (name, v) in [
            ("damping alpha", common.damping.alpha),
            ("damping beta", common.damping.beta),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(name, v, "must be finite and non-negative"));
            }
        }
        if !common.gravity.is_finite() {
            return Err(Error::invalid(
                "gravity",
                format!("{:?}", common.gravity),
                "must be finite",
            ));
        }
        particles.validate()?;
        check_densities(&particles, material.density())?;
        if let Some((young, poisson)) = self.damage.elastic_constants() {
            check_damage_constants(&material, young, poisson)?;
        }
        if let Some(b) = &common.absorbing {
            let n = b.particles.len();
            if b.normals.len() != n || b.length.len() != n {
                return Err(Error::invalid(
                    "absorbing boundary",
                    format!(
                        "{n} particles, {} normals, {} lengths",
                        b.normals.len(),
                        b.length.len()
                    ),
                    "needs one normal and one length per particle",
                ));
            }
            if let Some(&i) = b.particles.iter().find(|&&i| i >= particles.len()) {
                return Err(Error::invalid(
                    "absorbing boundary particle",
                    i,
                    "is not a particle index",
                ));
            }
            for (name, v) in [
                ("density", b.density),
                ("p_wave_speed", b.p_wave_speed),
                ("s_wave_speed", b.s_wave_speed),
            ] {
                require_positive(name, v)?;
            }
        }
        let mut formulation = spec.into_solver(
            SolverParts {
                kernel,
                material,
                search,
                dx,
                stiffness_damping: common.damping.beta,
                damage: self.damage.with_band_width(dx)?,
                bond_rule: common.bond_rule.unwrap_or(BondDamageRule::Max),
                critical_damage: common.critical_damage.unwrap_or(DEFAULT_CRITICAL_DAMAGE),
                pre_cracks: common.pre_cracks,
                can_damage: (!common.undamaged_regions.is_empty()).then(|| {
                    particles
                        .region
                        .iter()
                        .map(|r| !common.undamaged_regions.contains(r))
                        .collect()
                }),
            },
            &particles,
        )?;
        let limit = predict_stability_limit(
            &mut formulation,
            &particles,
            common.damping.alpha,
            common.gravity.length(),
        )?;
        let dt = match common.time_step {
            TimeStep::Fixed(dt) => {
                require_positive("time step", dt)?;
                if dt > limit.limit && !common.allow_unstable {
                    return Err(Error::TimeStepAboveLimit {
                        dt,
                        limit: limit.limit,
                        governing: limit.governing,
                    });
                }
                dt
            }
            TimeStep::StableFraction(f) => {
                if !(f.is_finite() && f > 0.0 && f <= 1.0) {
                    return Err(Error::invalid(
                        "time step fraction",
                        f,
                        "must lie in (0, 1] of the stable limit",
                    ));
                }
                f * limit.limit
            }
        };
        if !dt.is_finite() {
            return Err(Error::IncompatibleParts(
                "no particle is free to move and no time step was fixed: give TimeStep::Fixed"
                    .into(),
            ));
        }
        if dt <= 0.0 {
            return Err(Error::invalid(
                "time step",
                dt,
                format!(
                    "must be positive (the predicted stable limit is {:e} s)",
                    limit.limit
                ),
            ));
        }
        let speed_limit = material.p_wave_speed();
        let loads = Loads {
            gravity: common.gravity,
            mass_damping: common.damping.alpha,
            motion: common.motion,
            base_acceleration: common.base_acceleration,
            absorbing: common.absorbing,
        };
        let mut system = System::new(particles, formulation, loads);
        system.screen_limit2 = screen_limit2(speed_limit);
        Ok(Simulation {
            system,
            integrator: self.integrator,
            dt,
            limit,
            steps: 0,
            speed_limit,
        })
    }
}

/// The square of the speed (m²/s²) from which the screen after each step
/// flags a particle: a little below `speed_limit` (m/s), so that the screen
/// never passes a particle that the exact test would stop.
fn screen_limit2(speed_limit: f64) -> f64 {
    speed_limit * speed_limit * (1.0 - 1e-9)
}

/// Refuses particles whose density (kg/m³) is not the constitutive model's
/// `density` to a relative 1e-9: the solver's stiffness and wave speed are
/// the model's, so a region of another density would move with the wrong
/// inertia for its stiffness, silently.
fn check_densities(particles: &Particles, density: f64) -> Result<()> {
    let off = |rho: f64| (rho - density).abs() > 1e-9 * density;
    match particles.density.iter().position(|&rho| off(rho)) {
        Some(i) => Err(Error::IncompatibleParts(format!(
            "particle {i} has density {} kg/m³ but the constitutive model {density} kg/m³: \
             one model describes every particle, so give the particles its density",
            particles.density[i]
        ))),
        None => Ok(()),
    }
}

/// Refuses a damage law whose Young's modulus (Pa) or Poisson's ratio
/// differ from the constitutive model's by more than a relative 1e-9 (the
/// law's strain threshold would then stand for another strength).
fn check_damage_constants<C: Constitutive>(material: &C, young: f64, poisson: f64) -> Result<()> {
    let (k, g) = (material.bulk_modulus(), material.shear_modulus());
    let e = 9.0 * k * g / (3.0 * k + g);
    let nu = (3.0 * k - 2.0 * g) / (2.0 * (3.0 * k + g));
    if (e - young).abs() > 1e-9 * e || (nu - poisson).abs() > 1e-9 {
        return Err(Error::IncompatibleParts(format!(
            "the damage law assumes E = {young:e} Pa, ν = {poisson} but the constitutive model \
             has E = {e:e} Pa, ν = {nu}: build both from the same material"
        )));
    }
    Ok(())
}

/// The simulation a builder with these parts builds.
pub type Built<Fs, K, C, N, D, I> = Simulation<<Fs as FormulationSpec>::Solver<K, C, N, D>, I>;

/// Bond damage at which a pseudo-spring breaks, unless set: the damage
/// cap itself, so that a crack band dissipates its whole softening curve
/// (breaking at 0.99 cut a third of the energy of a 1 m notched plate at
/// dx = 12.5 mm, where `h ≪ ℓ_ch` makes the softening tail long).
pub const DEFAULT_CRITICAL_DAMAGE: f64 = crate::damage::D_MAX;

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
