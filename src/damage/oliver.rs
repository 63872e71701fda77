//! Oliver's (1996) energy-exact exponential softening.

use super::{DamageLaw, EquivalentStrain, FractureMaterial, D_MAX};
use crate::error::{require_positive, Error, Result};
use crate::tensor::SymTensor2;
use serde::{Deserialize, Serialize};

/// `D(κ) = 1 - (κ0/κ) exp(A (1 - κ/κ0))`, `A = (E G_f / (h f_t²) - ½)⁻¹`:
/// exactly `G_f` per unit crack area for a crack band of width `h`. Valid
/// only for `h < 2 ℓ_ch`; beyond it the softening would snap back, and the
/// builder refuses it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Oliver {
    material: FractureMaterial,
    /// The equivalent strain that drives the history.
    #[serde(default)]
    measure: EquivalentStrain,
    a: f64,
}

impl Oliver {
    /// The law for `material`; the crack-band width is set by the builder.
    pub fn new(material: FractureMaterial) -> Result<Self> {
        material.validate()?;
        Ok(Self {
            material,
            measure: EquivalentStrain::ModifiedVonMises,
            a: f64::NAN,
        })
    }

    /// The fracture properties.
    pub fn material(&self) -> &FractureMaterial {
        &self.material
    }

    /// The same law driven by another equivalent strain (the softening
    /// curve and threshold unchanged).
    pub fn with_equivalent_strain(mut self, measure: EquivalentStrain) -> Self {
        self.measure = measure;
        self
    }

    /// The equivalent strain that drives the law.
    pub fn equivalent_strain_measure(&self) -> EquivalentStrain {
        self.measure
    }
}

impl DamageLaw for Oliver {
    const ACTIVE: bool = true;

    fn elastic_constants(&self) -> Option<(f64, f64)> {
        Some((self.material.young_modulus, self.material.poisson_ratio))
    }

    fn name(&self) -> &'static str {
        "oliver"
    }

    fn with_band_width(mut self, h: f64) -> Result<Self> {
        require_positive("crack-band width", h)?;
        let m = &self.material;
        let lch = m.characteristic_length();
        if h >= 2.0 * lch {
            return Err(Error::IncompatibleParts(format!(
                "Oliver's energy-exact law snaps back for a crack band h = {h} m wider than \
                 2 ℓ_ch = {:.3} m (ℓ_ch = E G_f / f_t² with E = {:.4e} Pa, G_f = {} N/m, f_t = {:.4e} Pa): \
                 refine the spacing below {:.3} m, or lower the tensile strength below {:.4e} Pa",
                2.0 * lch,
                m.young_modulus,
                m.fracture_energy,
                m.tensile_strength,
                2.0 * lch,
                (m.young_modulus * m.fracture_energy * 2.0 / h).sqrt()
            )));
        }
        self.a = 1.0 / (lch / h - 0.5);
        Ok(self)
    }

    #[inline]
    fn equivalent_strain(&self, strain: &SymTensor2) -> f64 {
        self.material.equivalent_strain_by(self.measure, strain)
    }

    #[inline]
    fn exceeds(&self, strain: &SymTensor2, kappa: f64) -> bool {
        self.material.exceeds_by(self.measure, strain, kappa)
    }

    #[inline(always)]
    fn exceeds_x4(&self, strain: [[f64; 4]; 4], kappa: [f64; 4]) -> [bool; 4] {
        self.material.exceeds_x4_by(self.measure, strain, kappa)
    }

    #[inline]
    fn damage(&self, kappa: f64) -> f64 {
        let k0 = self.material.threshold();
        if kappa <= k0 || self.a.is_nan() {
            return 0.0;
        }
        let d = 1.0 - (k0 / kappa) * (self.a * (1.0 - kappa / k0)).exp();
        d.min(D_MAX)
    }

    fn threshold(&self) -> f64 {
        self.material.threshold()
    }
}
