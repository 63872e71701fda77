//! Materials: the equation of state and the constitutive (stress–strain)
//! model.

mod elastic;
mod eos;
mod jaumann;

pub use elastic::{ElasticMaterial, LinearElastic, PlaneCondition};
pub use eos::{EquationOfState, LinearEos};
pub use jaumann::{jaumann_rate, spin_rate};

use crate::tensor::SymTensor2;

/// A constitutive model: Cauchy stress from the total small strain.
///
/// In-plane components come from the in-plane strain; the out-of-plane
/// strain and stress follow from the plane condition. Implementations must be
/// cheap to copy, since the hot loops take them by value.
pub trait Constitutive: Copy + Send + Sync + std::fmt::Debug {
    /// Cauchy stress (Pa) for the small strain `strain` (dimensionless);
    /// `strain.zz` is ignored and derived from the plane condition.
    fn stress(&self, strain: &SymTensor2) -> SymTensor2;

    /// Reference density `ρ0` (kg/m³).
    fn density(&self) -> f64;

    /// Shear modulus `G` (Pa).
    fn shear_modulus(&self) -> f64;

    /// Bulk modulus `K` (Pa).
    fn bulk_modulus(&self) -> f64;

    /// Modulus of in-plane longitudinal waves (Pa): `λ + 2G` in plane strain,
    /// `E / (1 - ν²)` in plane stress.
    fn p_wave_modulus(&self) -> f64;

    /// Plane strain or plane stress.
    fn plane(&self) -> PlaneCondition;

    /// Speed of in-plane longitudinal (P) waves (m/s).
    fn p_wave_speed(&self) -> f64 {
        (self.p_wave_modulus() / self.density()).sqrt()
    }

    /// Speed of shear (S) waves (m/s).
    fn shear_wave_speed(&self) -> f64 {
        (self.shear_modulus() / self.density()).sqrt()
    }

    /// Bulk sound speed `c0 = sqrt(K / ρ0)` (m/s), used by the equation of
    /// state and by the artificial viscosity.
    fn bulk_sound_speed(&self) -> f64 {
        (self.bulk_modulus() / self.density()).sqrt()
    }

    /// Elastic strain energy density `½ σ : ε` (J/m³) at `strain`.
    fn energy_density(&self, strain: &SymTensor2) -> f64 {
        let s = self.stress(strain);
        let e = self.full_strain(strain);
        0.5 * s.double_dot(&e)
    }

    /// The strain with its out-of-plane component set by the plane
    /// condition (zero in plane strain).
    fn full_strain(&self, strain: &SymTensor2) -> SymTensor2;

    /// In-plane stresses (Pa) of four strains at once, component by
    /// component: `[xx, yy, xy]` in, each an array over the four strains
    /// (dimensionless; `zz` taken as zero), and the in-plane stresses
    /// `[xx, yy, xy]` out. The total-Lagrangian formulation updates four
    /// particles at a time through it. Each of the four must be exactly
    /// the in-plane part of [`Constitutive::stress`] of its strain, bit for
    /// bit; the default calls `stress` four times. A model overrides it
    /// only to compute the four together, written as plain loops over the
    /// four entries, which the compiler turns into vector instructions.
    #[inline(always)]
    fn in_plane_stress_x4(&self, strain: [[f64; 4]; 3]) -> [[f64; 4]; 3] {
        let [xx, yy, xy] = strain;
        let s: [SymTensor2; 4] =
            std::array::from_fn(|l| self.stress(&SymTensor2::new(xx[l], yy[l], xy[l], 0.0)));
        [s.map(|s| s.xx), s.map(|s| s.yy), s.map(|s| s.xy)]
    }

    /// [`Constitutive::full_strain`] of four in-plane strains at once,
    /// component by component: `[xx, yy, xy]` in (each an array over the
    /// four; `zz` taken as zero), `[xx, yy, xy, zz]` out. Each of the four
    /// must be exactly `full_strain` of its strain, bit for bit; the
    /// default calls it four times. A model overrides it only to compute
    /// the four together, as plain loops over the four entries.
    #[inline(always)]
    fn full_strain_x4(&self, strain: [[f64; 4]; 3]) -> [[f64; 4]; 4] {
        let [xx, yy, xy] = strain;
        let e: [SymTensor2; 4] =
            std::array::from_fn(|l| self.full_strain(&SymTensor2::new(xx[l], yy[l], xy[l], 0.0)));
        [
            e.map(|e| e.xx),
            e.map(|e| e.yy),
            e.map(|e| e.xy),
            e.map(|e| e.zz),
        ]
    }
}
