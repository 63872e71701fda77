//! The model options of the dam scenes: how damage degrades the stress,
//! how a bond follows its particles' damage, which strain drives damage,
//! and the plane condition. Two named sets: the seed paper's and the
//! engineering preset's.

use crate::bonds::BondDamageRule;
use crate::damage::{EquivalentStrain, StressSplit};
use crate::material::PlaneCondition;
use serde::{Deserialize, Serialize};

/// The model options a dam scene is run with (the scene's geometry,
/// materials and loads are the other fields of
/// [`KoynaDam`](super::KoynaDam)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamModel {
    /// How damage degrades the stress: in every direction (the seed's) or
    /// in tension only.
    pub stress_split: StressSplit,
    /// How a bond's damage follows its two particles' damage.
    pub bond_rule: BondDamageRule,
    /// The equivalent strain that drives the concrete's damage.
    pub equivalent_strain: EquivalentStrain,
    /// Plane strain (the seed's, a dam monolith) or plane stress.
    pub plane: PlaneCondition,
}

impl DamModel {
    /// The seed paper's options: isotropic degradation, the `Max` bond
    /// rule, the modified von Mises strain, plane strain.
    pub fn seed() -> Self {
        Self {
            stress_split: StressSplit::Isotropic,
            bond_rule: BondDamageRule::Max,
            equivalent_strain: EquivalentStrain::ModifiedVonMises,
            plane: PlaneCondition::Strain,
        }
    }

    /// The engineering preset's options (docs/crack_study.md): damage
    /// degrades tension only ([`StressSplit::Spectral`]) and a damaged
    /// bond carries compression in full, breaking only when fully damaged
    /// and stretched ten threshold strains ([`BondDamageRule::TENSILE`]);
    /// the seed's equivalent strain and plane strain.
    pub fn engineering() -> Self {
        Self {
            stress_split: StressSplit::Spectral,
            bond_rule: BondDamageRule::TENSILE,
            ..Self::seed()
        }
    }

    /// The name the examples and `summary.json` use for the plane
    /// condition (`strain`, `stress`).
    pub fn plane_name(&self) -> &'static str {
        match self.plane {
            PlaneCondition::Strain => "strain",
            PlaneCondition::Stress => "stress",
        }
    }
}

impl Default for DamModel {
    /// The seed's options.
    fn default() -> Self {
        Self::seed()
    }
}
