//! Damage: the laws that soften a material as it cracks, and the
//! equivalent strain they are driven by.
//!
//! A history law maps a history variable `κ` (the largest equivalent
//! strain a particle has seen) to a damage `D ∈ [0, D_MAX]`; a rate law
//! ([`GradyKipp`]) grows the damage with time while its flaws are active.
//! The stress is `σ = (1 - D) C : ε` (secant unloading, no healing), or its
//! tension-only form ([`StressSplit::Spectral`]). Laws are generic
//! parameters of the formulations: with [`NoDamage`] the damage work is
//! compiled away.

mod equivalent_strain;
mod grady_kipp;
pub(crate) mod history;
mod kurumatani;
mod local_strength;
mod no_damage;
mod oliver;
mod stress_split;

pub use equivalent_strain::{modified_von_mises, modified_von_mises_exceeds, EquivalentStrain};
pub use grady_kipp::GradyKipp;
pub use history::{advance_particle, step, DamageHistory};
pub use kurumatani::Kurumatani;
pub use local_strength::LocalStrength;
pub use no_damage::NoDamage;
pub use oliver::Oliver;
pub use stress_split::StressSplit;

use crate::error::{require_poisson, require_positive, Error, Result};
use crate::tensor::SymTensor2;
use serde::{Deserialize, Serialize};

/// Largest damage a particle reaches: just below 1, so that a fully
/// cracked particle keeps a trace of stiffness and the equations stay
/// regular.
pub const D_MAX: f64 = 0.999;

/// A damage law.
pub trait DamageLaw: Clone + Send + Sync + std::fmt::Debug {
    /// False for [`NoDamage`]: formulations then skip all damage work.
    const ACTIVE: bool;

    /// Short name for reports.
    fn name(&self) -> &'static str;

    /// The law for crack-band width `h` (m), the particle spacing, with the
    /// check that it can be used there (no snap-back).
    fn with_band_width(self, h: f64) -> Result<Self>;

    /// Equivalent strain (dimensionless) of a full strain tensor (with its
    /// out-of-plane component).
    fn equivalent_strain(&self, strain: &SymTensor2) -> f64;

    /// Whether the equivalent strain of `strain` exceeds `kappa`, the test
    /// that decides whether the history grows; a law may answer it more
    /// cheaply than by computing the equivalent strain.
    #[inline]
    fn exceeds(&self, strain: &SymTensor2, kappa: f64) -> bool {
        self.equivalent_strain(strain) > kappa
    }

    /// [`DamageLaw::exceeds`] for four full strains at once, given
    /// component by component (`[xx, yy, xy, zz]`, each an array over the
    /// four), with the four histories `kappa`. The total-Lagrangian
    /// formulation tests four particles at a time through it. Each answer
    /// must be exactly `exceeds` of its strain; the default calls `exceeds`
    /// four times. A law overrides it only to test the four together,
    /// written as plain branch-free loops over the four entries, which the
    /// compiler turns into vector instructions.
    #[inline(always)]
    fn exceeds_x4(&self, strain: [[f64; 4]; 4], kappa: [f64; 4]) -> [bool; 4] {
        let [xx, yy, xy, zz] = strain;
        std::array::from_fn(|l| {
            self.exceeds(&SymTensor2::new(xx[l], yy[l], xy[l], zz[l]), kappa[l])
        })
    }

    /// Damage of a history law for history variable `kappa`
    /// (dimensionless), in `[0, D_MAX]`. A rate law, whose damage is not a
    /// function of `κ`, returns NaN.
    fn damage(&self, kappa: f64) -> f64;

    /// One update of particle `particle`'s history `kappa` and damage
    /// `damage` for its full strain `strain` over a step of `dt` (s);
    /// returns the new `(κ, D)`, `D` never below `damage`. The formulations
    /// call it only where [`DamageLaw::exceeds`] holds. The default is the
    /// history law's: `κ ← max(κ, ε_eq)`, `D = max(D(κ), damage)`.
    #[inline]
    fn advance(
        &self,
        particle: usize,
        kappa: f64,
        damage: f64,
        strain: &SymTensor2,
        dt: f64,
    ) -> (f64, f64) {
        let _ = (particle, dt);
        let k = kappa.max(self.equivalent_strain(strain));
        (k, self.damage(k).max(damage))
    }

    /// The law prepared for the particles it acts on: their reference
    /// volumes `volume` (m², per metre of thickness) and which may damage
    /// (`None`: all). The formulations call it when they are built. The
    /// default returns the law unchanged.
    fn for_particles(self, volume: &[f64], can_damage: Option<&[bool]>) -> Result<Self> {
        let _ = (volume, can_damage);
        Ok(self)
    }

    /// The history variable `κ` particle `particle` starts with (the
    /// threshold unless the law says otherwise).
    fn initial_kappa(&self, particle: usize) -> f64 {
        let _ = particle;
        self.threshold()
    }

    /// Whether the damage grows with time at a fixed strain (a rate law):
    /// such a law needs an integrator with one force evaluation per step,
    /// which the builder checks. False unless the law says otherwise.
    fn is_rate_law(&self) -> bool {
        false
    }

    /// Whether the law is defined with tension-only degradation: the
    /// builder then refuses any stress split but
    /// [`StressSplit::Spectral`]. False unless the law says otherwise.
    fn degrades_tension_only(&self) -> bool {
        false
    }

    /// Damage threshold `κ0` (dimensionless).
    fn threshold(&self) -> f64;

    /// Young's modulus (Pa) and Poisson's ratio the law's threshold and
    /// equivalent strain assume, where it assumes any: the builder refuses
    /// a law whose constants differ from the constitutive model's (the
    /// strength would silently be another). `None` (the default) skips the
    /// check.
    fn elastic_constants(&self) -> Option<(f64, f64)> {
        None
    }
}

/// The fracture properties of a quasi-brittle material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FractureMaterial {
    /// Young's modulus `E` (Pa).
    pub young_modulus: f64,
    /// Poisson's ratio `ν`.
    pub poisson_ratio: f64,
    /// Tensile strength `f_t` (Pa).
    pub tensile_strength: f64,
    /// Compressive strength `f_c` (Pa).
    pub compressive_strength: f64,
    /// Fracture energy `G_f` (J/m², i.e. N/m).
    pub fracture_energy: f64,
}

impl FractureMaterial {
    /// The seed paper's concrete: `E = 31.03 GPa`, `ν = 0.2`,
    /// `f_t = 3.19 MPa`, `f_c = 31.9 MPa`, `G_f = 100 N/m`
    /// (`ε0 = f_t/E ≈ 1e-4`, `ℓ_ch = 0.305 m`).
    pub fn koyna_concrete() -> Self {
        Self {
            young_modulus: 31.03e9,
            poisson_ratio: 0.2,
            tensile_strength: 3.19e6,
            compressive_strength: 31.9e6,
            fracture_energy: 100.0,
        }
    }

    /// Checks every property is positive (and `ν` in `(-1, 0.5)`, `f_c ≥ f_t`).
    pub fn validate(&self) -> Result<()> {
        require_positive("young_modulus", self.young_modulus)?;
        require_positive("tensile_strength", self.tensile_strength)?;
        require_positive("compressive_strength", self.compressive_strength)?;
        require_positive("fracture_energy", self.fracture_energy)?;
        require_poisson(self.poisson_ratio)?;
        if self.compressive_strength < self.tensile_strength {
            return Err(Error::invalid(
                "compressive_strength",
                self.compressive_strength,
                format!(
                    "must not be below the tensile strength {} Pa",
                    self.tensile_strength
                ),
            ));
        }
        Ok(())
    }

    /// The elastic constants of this material at `density` (kg/m³).
    pub fn elastic(&self, density: f64) -> crate::material::ElasticMaterial {
        crate::material::ElasticMaterial {
            young_modulus: self.young_modulus,
            poisson_ratio: self.poisson_ratio,
            density,
        }
    }

    /// Damage threshold `κ0 = f_t / E`.
    pub fn threshold(&self) -> f64 {
        self.tensile_strength / self.young_modulus
    }

    /// Strength ratio `k = f_c / f_t`.
    pub fn strength_ratio(&self) -> f64 {
        self.compressive_strength / self.tensile_strength
    }

    /// The modified von Mises equivalent strain (dimensionless) of a full
    /// strain tensor with this material's `k = f_c / f_t` and `ν`.
    #[inline]
    pub fn equivalent_strain(&self, strain: &SymTensor2) -> f64 {
        modified_von_mises(strain, self.strength_ratio(), self.poisson_ratio)
    }

    /// [`FractureMaterial::equivalent_strain_exceeds`] for four strains at
    /// once (see [`DamageLaw::exceeds_x4`]).
    #[inline(always)]
    pub fn equivalent_strain_exceeds_x4(
        &self,
        strain: [[f64; 4]; 4],
        kappa: [f64; 4],
    ) -> [bool; 4] {
        equivalent_strain::modified_von_mises_exceeds_x4(
            strain,
            self.compressive_strength,
            self.tensile_strength,
            self.poisson_ratio,
            kappa,
        )
    }

    /// Whether [`Self::equivalent_strain`] of `strain` exceeds `kappa`,
    /// without a division or a square root.
    #[inline]
    pub fn equivalent_strain_exceeds(&self, strain: &SymTensor2, kappa: f64) -> bool {
        modified_von_mises_exceeds(
            strain,
            self.compressive_strength,
            self.tensile_strength,
            self.poisson_ratio,
            kappa,
        )
    }

    /// The equivalent strain `measure` of a full strain with this
    /// material's constants (dimensionless).
    #[inline]
    pub fn equivalent_strain_by(&self, measure: EquivalentStrain, strain: &SymTensor2) -> f64 {
        match measure.principal_measure(strain) {
            Some(e) => e,
            None => self.equivalent_strain(strain),
        }
    }

    /// Whether [`Self::equivalent_strain_by`] exceeds `kappa` (for the
    /// modified von Mises strain, without a division or a square root).
    #[inline]
    pub fn exceeds_by(&self, measure: EquivalentStrain, strain: &SymTensor2, kappa: f64) -> bool {
        match measure.principal_measure(strain) {
            Some(e) => e > kappa,
            None => self.equivalent_strain_exceeds(strain, kappa),
        }
    }

    /// [`Self::exceeds_by`] for four full strains at once (see
    /// [`DamageLaw::exceeds_x4`]).
    #[inline(always)]
    pub fn exceeds_x4_by(
        &self,
        measure: EquivalentStrain,
        strain: [[f64; 4]; 4],
        kappa: [f64; 4],
    ) -> [bool; 4] {
        if measure == EquivalentStrain::ModifiedVonMises {
            return self.equivalent_strain_exceeds_x4(strain, kappa);
        }
        let [xx, yy, xy, zz] = strain;
        std::array::from_fn(|l| {
            let e = SymTensor2::new(xx[l], yy[l], xy[l], zz[l]);
            self.exceeds_by(measure, &e, kappa[l])
        })
    }

    /// Characteristic length `ℓ_ch = E G_f / f_t²` (m).
    pub fn characteristic_length(&self) -> f64 {
        self.young_modulus * self.fracture_energy / (self.tensile_strength * self.tensile_strength)
    }
}
