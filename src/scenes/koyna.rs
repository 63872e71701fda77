//! The Koyna dam of the seed paper: every number it uses, named.

use super::dam_model::DamModel;
use super::reservoir::{Reservoir, ReservoirLoads};
use crate::damage::FractureMaterial;
use crate::error::Result;
use crate::excitation::Sinusoid;
use crate::formulation::ArtificialViscosity;
use crate::geometry::{GravityDamSection, Lattice, Polygon};
use crate::integrator::{AbsorbingBoundary, FreeField};
use crate::loads::RayleighDamping;
use crate::material::ElasticMaterial;
use crate::particles::{ParticleFlags, Particles};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Region id of the dam's particles.
pub const DAM: u32 = 0;
/// Region id of the foundation's particles.
pub const FOUNDATION: u32 = 1;

/// What the dam stands on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Foundation {
    /// The seed's elastic rock block, `foundation_width` by
    /// `foundation_depth`, flush with the base, free sides, its bottom row
    /// driven by the ground motion ([`KoynaDam::dam_and_foundation`]).
    #[default]
    Flush,
    /// No rock: the dam's base row fixed, the ground motion applied as the
    /// body force `-a_g(t)` on the dam ([`KoynaDam::dam_on_rigid_base`],
    /// `SimulationBuilder::rigid_base_excitation`).
    Rigid,
    /// A block of the rock `width` (m) wide and `foundation_depth` deep,
    /// centred under the dam, with Lysmer–Kuhlemeyer dashpots on its sides
    /// and bottom ([`KoynaDam::foundation_dashpots`]): the record enters
    /// through the bottom as an incident wave of half the surface motion
    /// and the waves the dam sends down leave ([`KoynaDam::dam_on_wide_block`]).
    Wide {
        /// Width of the block (m); [`Foundation::wide`] takes three times
        /// the dam's base.
        width: f64,
    },
}

impl Foundation {
    /// The name the examples and `summary.json` use (`flush`, `rigid`,
    /// `wide`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Flush => "flush",
            Self::Rigid => "rigid",
            Self::Wide { .. } => "wide",
        }
    }

    /// The wide block for `section`: three times its base wide.
    pub fn wide(section: &GravityDamSection) -> Self {
        Self::Wide {
            width: 3.0 * section.base_width,
        }
    }
}

/// The Koyna dam–foundation scene with the seed paper's numbers
/// (docs/validation.md, "The Koyna dam"). Every field is documented and can be changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KoynaDam {
    /// The dam section (Koyna: 103 m high, 70 m base, neck at 66.5 m).
    pub section: GravityDamSection,
    /// Particle spacing (m); the seed's 0.5 m.
    pub dx: f64,
    /// Smoothing length over spacing; the seed's 0.45 m on 0.5 m = 0.9.
    pub h_ratio: f64,
    /// Foundation block width (m), centred under the dam's base; the
    /// seed's 70 m (8 601 particles with the 30 m depth at 0.5 m).
    pub foundation_width: f64,
    /// Foundation depth (m); 30 m.
    pub foundation_depth: f64,
    /// Concrete fracture properties (E 31.03 GPa, ν 0.2, f_t 3.19 MPa,
    /// f_c 31.9 MPa, G_f 100 N/m).
    pub concrete: FractureMaterial,
    /// Concrete density (kg/m³); 2643, the standard Koyna value (the seed
    /// does not state it).
    pub density: f64,
    /// Foundation rock: the concrete's elastic constants, no damage (the
    /// seed does not give the rock's).
    pub rock: ElasticMaterial,
    /// Artificial viscosity, the seed's `η1 = 1, η2 = 2`.
    pub viscosity: ArtificialViscosity,
    /// Rayleigh damping, the seed's `α = 1.616 1/s`, `β = 0.0008 s`.
    pub damping: RayleighDamping,
    /// The seed's fixed time step (s), 5e-6.
    pub dt: f64,
    /// Simulated time (s), 10.
    pub duration: f64,
    /// Seeded jitter of the lattice, as a fraction of `dx` in `[0, 0.5)`:
    /// each particle but the driven bottom row moves by up to half this
    /// times `dx` in x and in y (0, the seed's regular lattice), to test a
    /// crack path for the lattice's bias.
    #[serde(default)]
    pub lattice_jitter: f64,
    /// Seed of the jitter.
    #[serde(default)]
    pub jitter_seed: u64,
    /// Rotation (degrees, counter-clockwise) of the lattice the dam and
    /// its foundation are filled with (0, the seed's axis-aligned
    /// lattice), to test a crack path for the lattice's bias.
    #[serde(default)]
    pub lattice_rotation_deg: f64,
    /// What the dam stands on: the seed's flush rock block (the default)
    /// or a rigid base.
    #[serde(default)]
    pub foundation: Foundation,
    /// The reservoir against the upstream face (none in the seed: the
    /// seed's analyses run with an empty reservoir).
    #[serde(default)]
    pub reservoir: Reservoir,
    /// The model options: the seed's (the default) or the engineering
    /// preset's ([`DamModel`]).
    #[serde(default)]
    pub model: DamModel,
    /// Strength of the dam–rock interface relative to the concrete's
    /// (1, the seed's monolithic base): the dam's particles less than
    /// 1.5 dx above the rock's surface (its bottom row) get this factor
    /// on their strength ([`Self::strength_factors`]), so their tensile
    /// strength is this times `f_t` and their fracture energy its square
    /// times `G_f`.
    #[serde(
        default = "KoynaDam::monolithic",
        skip_serializing_if = "KoynaDam::is_monolithic"
    )]
    pub interface_strength: f64,
}

impl KoynaDam {
    /// The seed paper's scene.
    pub fn seed_paper() -> Self {
        let concrete = FractureMaterial::koyna_concrete();
        Self {
            section: GravityDamSection::koyna(),
            dx: 0.5,
            h_ratio: 0.9,
            foundation_width: 70.0,
            foundation_depth: 30.0,
            concrete,
            density: 2643.0,
            rock: concrete.elastic(2643.0),
            viscosity: ArtificialViscosity::seed(),
            damping: RayleighDamping::seed(),
            dt: 5e-6,
            duration: 10.0,
            lattice_jitter: 0.0,
            jitter_seed: 0,
            lattice_rotation_deg: 0.0,
            foundation: Foundation::Flush,
            reservoir: Reservoir::empty(),
            model: DamModel::seed(),
            interface_strength: 1.0,
        }
    }

    /// The interface strength of a monolithic base: 1.
    fn monolithic() -> f64 {
        1.0
    }

    /// Whether `factor` is the monolithic base's (1).
    fn is_monolithic(factor: &f64) -> bool {
        *factor == 1.0
    }

    /// The strength factor of each of `particles` (this scene's, from
    /// [`Self::particles`]), for
    /// [`LocalStrength`](crate::damage::LocalStrength):
    /// [`Self::interface_strength`] for the dam's particles less than
    /// 1.5 dx above the rock's surface (y = 0 m), 1 for the others; empty
    /// when the interface is as strong as the concrete.
    pub fn strength_factors(&self, particles: &Particles) -> Vec<f64> {
        if Self::is_monolithic(&self.interface_strength) {
            return Vec::new();
        }
        (0..particles.len())
            .map(|i| {
                let bottom = particles.position[i].y < 1.5 * self.dx;
                if particles.region[i] == DAM && bottom {
                    self.interface_strength
                } else {
                    1.0
                }
            })
            .collect()
    }

    /// The engineering preset (docs/crack_study.md): the seed's dam,
    /// spacing and materials, with damage that degrades tension only and
    /// bonds that carry compression ([`DamModel::engineering`]), the
    /// reservoir full to the 1967 level (91.75 m, hydrostatic, no
    /// Westergaard mass, no uplift), and the wide foundation with
    /// absorbing sides and bottom ([`Foundation::wide`]). The crack study
    /// ran it with the time step at half the stable limit.
    pub fn engineering() -> Self {
        let seed = Self::seed_paper();
        Self {
            foundation: Foundation::wide(&seed.section),
            reservoir: Reservoir::hydrostatic(Reservoir::KOYNA_LEVEL_M),
            model: DamModel::engineering(),
            ..seed
        }
    }

    /// The seed's sinusoidal test (Niwa & Clough): 0.1 g, 0.3 s, 10 s.
    pub fn niwa_motion(&self) -> Sinusoid {
        Sinusoid::niwa()
    }

    /// Elastic constants of the concrete.
    pub fn concrete_elastic(&self) -> ElasticMaterial {
        self.concrete.elastic(self.density)
    }

    /// Checks every number of the scene before anything is built: the
    /// section, spacing, smoothing ratio, foundation size, densities, time
    /// step and duration finite and positive, and the materials valid.
    pub fn validate(&self) -> Result<()> {
        self.section.validate()?;
        for (name, v) in [
            ("dx", self.dx),
            ("h_ratio", self.h_ratio),
            ("foundation_width", self.foundation_width),
            ("foundation_depth", self.foundation_depth),
            ("density", self.density),
            ("rock density", self.rock.density),
            ("dt", self.dt),
            ("duration", self.duration),
        ] {
            crate::error::require_positive(name, v)?;
        }
        self.concrete.validate()?;
        if !(self.interface_strength.is_finite() && self.interface_strength > 0.0) {
            return Err(crate::error::Error::invalid(
                "interface_strength",
                self.interface_strength,
                "must be finite and positive (a factor on the concrete's strength)",
            ));
        }
        if !self.lattice_rotation_deg.is_finite() {
            return Err(crate::error::Error::invalid(
                "lattice_rotation_deg",
                self.lattice_rotation_deg,
                "must be finite",
            ));
        }
        if !(0.0..0.5).contains(&self.lattice_jitter) {
            return Err(crate::error::Error::invalid(
                "lattice_jitter",
                self.lattice_jitter,
                "must lie in [0, 0.5) (a fraction of dx)",
            ));
        }
        if let Foundation::Wide { width } = self.foundation {
            if !(width.is_finite() && width > self.section.base_width) {
                return Err(crate::error::Error::invalid(
                    "wide foundation width",
                    width,
                    format!(
                        "must be finite and wider than the dam's base ({} m)",
                        self.section.base_width
                    ),
                ));
            }
        }
        self.reservoir.validate(&self.section)
    }

    /// The reservoir's loads on `particles` (this scene's, from
    /// [`Self::particles`]) under gravity `g` (m/s²); empty without a
    /// reservoir.
    pub fn reservoir_loads(&self, particles: &Particles, g: f64) -> Result<ReservoirLoads> {
        self.reservoir
            .loads(particles, DAM, &self.section, self.dx, g)
    }

    /// The number of particles of the dam and its foundation at this
    /// spacing (area over `dx²`, before any is made), to refuse a scene too
    /// large for the machine before allocating it.
    pub fn estimated_particles(&self) -> Result<f64> {
        self.validate()?;
        let area = self.section.area() + self.foundation_width * self.foundation_depth;
        Ok(area / (self.dx * self.dx))
    }

    /// The particles of the scene on its [`Foundation`]:
    /// [`Self::dam_and_foundation`] or [`Self::dam_on_rigid_base`].
    pub fn particles(&self) -> Result<Particles> {
        match self.foundation {
            Foundation::Flush => self.dam_and_foundation(),
            Foundation::Rigid => self.dam_on_rigid_base(),
            Foundation::Wide { width } => self.dam_on_wide_block(width),
        }
    }

    /// The dam on a rock block `width` (m) wide and `foundation_depth`
    /// deep, centred under it: the scene of [`Foundation::Wide`], whose
    /// dashpots are [`Self::foundation_dashpots`]. The block's bottom row
    /// is fixed, to carry the static state; a run then hands it to the
    /// dashpots with [`crate::Simulation::release_supports`].
    pub fn dam_on_wide_block(&self, width: f64) -> Result<Particles> {
        self.dam_on_block(width, ParticleFlags::FIXED)
    }

    /// The Lysmer–Kuhlemeyer dashpots of a [`Foundation::Wide`] scene's
    /// `particles`: on the rock's sides and bottom, with the rock's
    /// density and plane-strain wave speeds, the sides' acting relative to
    /// the free field of the layer ([`FreeField`]). `None` for another
    /// foundation.
    pub fn foundation_dashpots(&self, particles: &Particles) -> Option<AbsorbingBoundary> {
        let Foundation::Wide { width } = self.foundation else {
            return None;
        };
        let x0 = 0.5 * (self.section.base_width - width);
        let r = &self.rock;
        let (g, lambda) = (r.shear_modulus(), r.lame_lambda());
        let mut b = AbsorbingBoundary::block_sides_and_bottom(
            particles,
            |i| particles.region[i] == FOUNDATION,
            x0,
            x0 + width,
            -self.foundation_depth,
            self.dx,
            r.density,
            ((lambda + 2.0 * g) / r.density).sqrt(),
            (g / r.density).sqrt(),
        );
        b.free_field = Some(FreeField {
            surface_y: 0.0,
            bottom_y: -self.foundation_depth,
        });
        Some(b)
    }

    /// The dam alone on a rigid base: particles of the section, the base
    /// row (y = 0) fixed. On a rotated lattice (`lattice_rotation_deg`) the
    /// particles within dx of the base are fixed (about one row's worth);
    /// a jitter moves the others.
    pub fn dam_on_rigid_base(&self) -> Result<Particles> {
        self.validate()?;
        let sites = self.fill(&self.section.polygon()?)?;
        let mut p = Particles::new();
        p.add_sites(&sites, self.density, DAM, ParticleFlags::NONE)?;
        let fixed = if self.lattice_rotation_deg == 0.0 {
            0.25 * self.dx
        } else {
            self.dx
        };
        for i in 0..p.len() {
            if p.position[i].y < fixed {
                p.flags[i] = ParticleFlags::FIXED;
            } else if self.lattice_jitter > 0.0 {
                p.position[i] += self.jitter(i);
            }
        }
        Ok(p)
    }

    /// Dam and foundation on one lattice: the interface row belongs to the
    /// foundation, whose bottom row is driven (base excitation). On a
    /// rotated lattice (`lattice_rotation_deg`) the particles within 0.25
    /// dx above the interface belong to the foundation, and those within
    /// dx of its bottom are driven (about one row's worth).
    pub fn dam_and_foundation(&self) -> Result<Particles> {
        self.dam_on_block(self.foundation_width, ParticleFlags::DRIVEN)
    }

    /// The dam on a rock block `width` (m) wide, its bottom row flagged
    /// `bottom`.
    fn dam_on_block(&self, width: f64, bottom: ParticleFlags) -> Result<Particles> {
        self.validate()?;
        crate::error::require_positive("foundation width", width)?;
        let s = &self.section;
        let x0 = 0.5 * (s.base_width - width);
        let x1 = x0 + width;
        let d = -self.foundation_depth;
        let mut outline = vec![DVec2::new(x0, d), DVec2::new(x1, d)];
        if x1 > s.base_width {
            outline.push(DVec2::new(x1, 0.0));
        }
        outline.extend_from_slice(&s.polygon()?.vertices()[1..]);
        if x0 < 0.0 {
            // The heel, then the rock's surface upstream of it.
            outline.push(DVec2::ZERO);
            outline.push(DVec2::new(x0, 0.0));
        }
        let system = Polygon::new(outline)?;
        let sites = self.fill(&system)?;
        let (rock, dam): (Vec<_>, Vec<_>) = sites
            .into_iter()
            .partition(|s| s.position.y <= 0.25 * self.dx);
        let mut p = Particles::new();
        p.add_sites(&rock, self.rock.density, FOUNDATION, ParticleFlags::NONE)?;
        p.add_sites(&dam, self.density, DAM, ParticleFlags::NONE)?;
        let driven = if self.lattice_rotation_deg == 0.0 {
            0.25 * self.dx
        } else {
            self.dx
        };
        for i in 0..p.len() {
            if p.position[i].y < d + driven {
                p.flags[i] = bottom;
            } else if self.lattice_jitter > 0.0 {
                p.position[i] += self.jitter(i);
            }
        }
        Ok(p)
    }

    /// The lattice sites of `shape`, on the lattice rotated by
    /// `lattice_rotation_deg`: the shape turned back, filled on the
    /// axis-aligned lattice, and its sites turned forward (their areas
    /// are unchanged by the rotation).
    fn fill(&self, shape: &Polygon) -> Result<Vec<crate::geometry::LatticeSite>> {
        let lattice = Lattice::new(self.dx, DVec2::ZERO)?;
        if self.lattice_rotation_deg == 0.0 {
            return lattice.fill(shape);
        }
        let turn = DVec2::from_angle(self.lattice_rotation_deg.to_radians());
        let back = DVec2::new(turn.x, -turn.y);
        let turned = Polygon::new(shape.vertices().iter().map(|v| back.rotate(*v)).collect())?;
        let mut sites = lattice.fill(&turned)?;
        for s in &mut sites {
            s.position = turn.rotate(s.position);
        }
        Ok(sites)
    }

    /// The jitter (m) of particle `i`: each component uniform in
    /// `±lattice_jitter dx / 2`, from `jitter_seed` and `i` alone.
    fn jitter(&self, i: usize) -> DVec2 {
        // SplitMix64 of the seed and the index, one draw per component.
        let draw = |k: u64| {
            use crate::random::{mix64, unit, GOLDEN};
            let z = self
                .jitter_seed
                .wrapping_add((2 * i as u64 + k).wrapping_mul(GOLDEN));
            unit(mix64(z)) - 0.5
        };
        DVec2::new(draw(0), draw(1)) * (self.lattice_jitter * self.dx)
    }

    /// Natural frequencies of the dam on a rigid base, empty reservoir,
    /// from an independent plane-strain finite-element model (docs/validation.md,
    /// "The Koyna dam"): 3.069, 8.108, 11.075, 15.932 Hz.
    pub const FE_FREQUENCIES_HZ: [f64; 4] = [3.069, 8.108, 11.075, 15.932];
}
