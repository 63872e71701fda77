//! Kurumatani et al. (2016), the seed paper's eq. (7).

use super::{DamageLaw, EquivalentStrain, FractureMaterial, D_MAX};
use crate::error::{require_positive, Result};
use crate::tensor::SymTensor2;
use serde::{Deserialize, Serialize};

/// `D(κ) = 1 - (κ0/κ) exp(-(E κ0 h / G_f)(κ - κ0))` for `κ > κ0`, else 0,
/// driven by the modified von Mises equivalent strain with `k = f_c/f_t`
/// unless another is chosen ([`Kurumatani::with_equivalent_strain`]).
///
/// With secant unloading it dissipates `G_f + h f_t²/(2E)` per unit crack
/// area: `1 + h/(2 ℓ_ch)` times `G_f` (1.82 for the seed's concrete at
/// `h = 0.5 m`). [`super::Oliver`] is the energy-exact alternative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Kurumatani {
    material: FractureMaterial,
    /// The equivalent strain that drives the history.
    #[serde(default)]
    measure: EquivalentStrain,
    band_width: Option<f64>,
}

impl Kurumatani {
    /// The law for `material`; the crack-band width is set by the builder
    /// (the particle spacing).
    pub fn new(material: FractureMaterial) -> Result<Self> {
        material.validate()?;
        Ok(Self {
            material,
            measure: EquivalentStrain::ModifiedVonMises,
            band_width: None,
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

    /// The crack-band width (m), once set.
    pub fn band_width(&self) -> Option<f64> {
        self.band_width
    }

    /// Dissipated energy per unit crack area over `G_f` predicted by
    /// crack-band theory: `1 + h / (2 ℓ_ch)`.
    pub fn energy_ratio(&self, h: f64) -> f64 {
        1.0 + h / (2.0 * self.material.characteristic_length())
    }
}

impl DamageLaw for Kurumatani {
    const ACTIVE: bool = true;

    fn elastic_constants(&self) -> Option<(f64, f64)> {
        Some((self.material.young_modulus, self.material.poisson_ratio))
    }

    fn name(&self) -> &'static str {
        "kurumatani"
    }

    fn with_band_width(mut self, h: f64) -> Result<Self> {
        require_positive("crack-band width", h)?;
        self.band_width = Some(h);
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
        if kappa <= k0 {
            return 0.0;
        }
        // Without a band width (not built yet) the law is not regularised;
        // the builder always sets it.
        let h = self.band_width.unwrap_or(0.0);
        let m = &self.material;
        let d = 1.0
            - (k0 / kappa) * (-(m.young_modulus * k0 * h / m.fracture_energy) * (kappa - k0)).exp();
        d.min(D_MAX)
    }

    fn threshold(&self) -> f64 {
        self.material.threshold()
    }
}
