//! The builder: collects a simulation's parts and checks them together.

use super::{screen_limit2, Built, Simulation, DEFAULT_CRITICAL_DAMAGE};
use crate::bonds::BondDamageRule;
use crate::damage::{DamageLaw, NoDamage, StressSplit};
use crate::error::{require_positive, Error, Result};
use crate::formulation::{FormulationSpec, SolverParts, UpdatedLagrangian};
use crate::integrator::{
    predict_stability_limit, AbsorbingBoundary, Leapfrog, Loads, System, TimeIntegrator, TimeStep,
};
use crate::kernel::{CubicSpline, Kernel};
use crate::loads::{HorizontalAddedMass, ParticleLoads, PrescribedMotion, RayleighDamping};
use crate::material::{Constitutive, LinearElastic};
use crate::neighbour::{CellGrid, NeighbourSearch};
use crate::particles::Particles;
use glam::DVec2;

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
    stress_split: StressSplit,
    pre_cracks: Vec<(DVec2, DVec2)>,
    base_acceleration: Option<Box<dyn PrescribedMotion>>,
    absorbing: Option<AbsorbingBoundary>,
    particle_loads: Option<ParticleLoads>,
    added_mass: Option<HorizontalAddedMass>,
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

    /// How damage degrades the stress (default [`StressSplit::Isotropic`]);
    /// a split other than the default needs a damage law.
    pub fn stress_split(mut self, split: StressSplit) -> Self {
        self.common.stress_split = split;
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

    /// Constant forces on chosen particles (N/m), e.g. a reservoir's
    /// hydrostatic pressure ([`crate::scenes::Reservoir`]); loads given
    /// twice add up.
    pub fn particle_loads(mut self, loads: ParticleLoads) -> Self {
        match &mut self.common.particle_loads {
            Some(l) => l.extend(&loads),
            None => self.common.particle_loads = Some(loads),
        }
        self
    }

    /// Mass (kg/m) that moves with chosen particles horizontally only,
    /// e.g. a reservoir's Westergaard added mass.
    pub fn horizontal_added_mass(mut self, mass: HorizontalAddedMass) -> Self {
        self.common.added_mass = Some(mass);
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
    /// ([`Error::InvalidParticles`]); particle loads or added mass naming
    /// a particle that is not there, a non-finite load, a negative added
    /// mass or one given twice ([`Error::InvalidParameter`]); a kernel
    /// whose support does not reach
    /// the nearest neighbour, or a stress split without a damage law
    /// ([`Error::IncompatibleParts`]); a fixed time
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
        if let Some(l) = &common.particle_loads {
            l.check(particles.len())?;
        }
        if let Some(m) = &common.added_mass {
            m.check(particles.len())?;
        }
        if self.damage.degrades_tension_only() && common.stress_split != StressSplit::Spectral {
            return Err(Error::IncompatibleParts(format!(
                "the {} damage law degrades tension only: set \
                 `stress_split(StressSplit::Spectral)` (this simulation has the {} split)",
                self.damage.name(),
                common.stress_split.name()
            )));
        }
        if self.damage.is_rate_law() && self.integrator.evaluations_per_step() != 1 {
            return Err(Error::IncompatibleParts(format!(
                "the {} damage law grows damage with time, once per step, and the {} \
                 integrator evaluates the forces {} times a step: use Leapfrog",
                self.damage.name(),
                self.integrator.name(),
                self.integrator.evaluations_per_step()
            )));
        }
        common.stress_split.validate()?;
        if common.stress_split.friction().is_some() && self.integrator.evaluations_per_step() != 1 {
            return Err(Error::IncompatibleParts(format!(
                "the frictional stress split moves its slip at every force evaluation, and \
                 the {} integrator evaluates the forces {} times a step (a predicted state \
                 would slip for good): use Leapfrog",
                self.integrator.name(),
                self.integrator.evaluations_per_step()
            )));
        }
        if common.stress_split != StressSplit::Isotropic && !D::ACTIVE {
            return Err(Error::IncompatibleParts(format!(
                "the {} stress split degrades stress by damage, and this simulation has no \
                 damage law: set one with `damage`",
                common.stress_split.name()
            )));
        }
        let mut formulation = spec.into_solver(
            SolverParts {
                kernel,
                material,
                search,
                dx,
                stiffness_damping: common.damping.beta,
                damage: self.damage.with_band_width(dx)?,
                stress_split: common.stress_split,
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
        // The dashpots damp their particles like a mass damping of rate
        // `Σ ρ c_p L / m` (1/s), on top of the Rayleigh `α`.
        let dashpot_rate = common.absorbing.as_ref().map_or(0.0, |b| {
            let mut rate = vec![0.0; particles.len()];
            for (&i, &l) in b.particles.iter().zip(&b.length) {
                rate[i] += b.density * b.p_wave_speed * l / particles.mass[i];
            }
            rate.into_iter().fold(0.0, f64::max)
        });
        let limit = predict_stability_limit(
            &mut formulation,
            &particles,
            common.damping.alpha,
            dashpot_rate,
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
            particle_loads: common.particle_loads.filter(|l| !l.is_empty()),
            added_mass: common.added_mass,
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
