//! Equations of state: pressure from density.

use crate::error::{require_positive, Error, Result};
use serde::{Deserialize, Serialize};

/// Pressure as a function of density.
pub trait EquationOfState: Copy + Send + Sync + std::fmt::Debug {
    /// Pressure (Pa) at density `rho` (kg/m³); positive in compression.
    fn pressure(&self, rho: f64) -> f64;

    /// Sound speed (m/s) at density `rho` (kg/m³).
    fn sound_speed(&self, rho: f64) -> f64;

    /// Reference density (kg/m³), at which the pressure vanishes.
    fn reference_density(&self) -> f64;

    /// The equation of state of a material of bulk modulus `bulk_modulus`
    /// (Pa) and density `density` (kg/m³), used where a formulation is
    /// given no equation of state of its own. The default refuses: an
    /// equation of state with constants beyond these two must be given
    /// explicitly.
    fn of_material(bulk_modulus: f64, density: f64) -> Result<Self>
    where
        Self: Sized,
    {
        let _ = (bulk_modulus, density);
        Err(Error::IncompatibleParts(format!(
            "{} cannot be made from a material's bulk modulus and density: give it explicitly",
            std::any::type_name::<Self>()
        )))
    }
}

/// The linear equation of state `p = c0² (ρ - ρ0)` of elastic SPH
/// (Gray, Monaghan & Swift 2001), with `c0² = K / ρ0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearEos {
    /// Bulk sound speed `c0` (m/s).
    pub sound_speed: f64,
    /// Reference density `ρ0` (kg/m³).
    pub reference_density: f64,
}

impl LinearEos {
    /// The equation of state of a material of bulk modulus `bulk_modulus`
    /// (Pa) and density `density` (kg/m³).
    pub fn from_bulk_modulus(bulk_modulus: f64, density: f64) -> Result<Self> {
        require_positive("bulk_modulus", bulk_modulus)?;
        require_positive("density", density)?;
        Ok(Self {
            sound_speed: (bulk_modulus / density).sqrt(),
            reference_density: density,
        })
    }
}

impl EquationOfState for LinearEos {
    #[inline]
    fn pressure(&self, rho: f64) -> f64 {
        self.sound_speed * self.sound_speed * (rho - self.reference_density)
    }

    #[inline]
    fn sound_speed(&self, _rho: f64) -> f64 {
        self.sound_speed
    }

    fn reference_density(&self) -> f64 {
        self.reference_density
    }

    fn of_material(bulk_modulus: f64, density: f64) -> Result<Self> {
        Self::from_bulk_modulus(bulk_modulus, density)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_is_bulk_modulus_times_volumetric_compression() {
        let eos = LinearEos::from_bulk_modulus(2.0e9, 1000.0).unwrap();
        // 0.1 % denser: p = K Δρ/ρ0.
        let p = eos.pressure(1001.0);
        assert!((p - 2.0e6).abs() < 1e-6);
        assert_eq!(eos.pressure(1000.0), 0.0);
        assert!(LinearEos::from_bulk_modulus(-1.0, 1.0).is_err());
    }
}
