//! No damage: the elastic path.

use super::DamageLaw;
use crate::error::Result;
use crate::tensor::SymTensor2;
use serde::{Deserialize, Serialize};

/// The material never softens. Formulations compiled with it do no damage
/// work at all.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct NoDamage;

impl DamageLaw for NoDamage {
    const ACTIVE: bool = false;

    fn name(&self) -> &'static str {
        "none"
    }

    fn with_band_width(self, _h: f64) -> Result<Self> {
        Ok(self)
    }

    fn equivalent_strain(&self, _strain: &SymTensor2) -> f64 {
        0.0
    }

    fn damage(&self, _kappa: f64) -> f64 {
        0.0
    }

    fn threshold(&self) -> f64 {
        f64::INFINITY
    }
}
