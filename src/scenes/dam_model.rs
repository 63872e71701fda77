//! The model options of the dam scenes: the damage law, how damage
//! degrades the stress, how a bond follows its particles' damage, which
//! strain drives damage, and the plane condition. Two named sets: the seed paper's and the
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
    /// The concrete's damage law (the seed's Kurumatani law unless set;
    /// left out of a configuration file, it is that).
    #[serde(default, skip_serializing_if = "DamDamageLaw::is_kurumatani")]
    pub damage_law: DamDamageLaw,
}

/// The damage law of a dam's concrete.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum DamDamageLaw {
    /// Kurumatani et al. (2016), the seed's
    /// ([`Kurumatani`](crate::damage::Kurumatani)).
    #[default]
    Kurumatani,
    /// Oliver (1996), energy-exact ([`Oliver`](crate::damage::Oliver));
    /// only for spacings below twice the characteristic length (0.61 m for
    /// the Koyna concrete).
    Oliver,
    /// Grady–Kipp with seeded flaws
    /// ([`GradyKipp::calibrated`](crate::damage::GradyKipp::calibrated)):
    /// a volume `reference_volume_m3` (m³) holds, with probability ½, a
    /// flaw below `f_t / E`; needs the spectral stress split.
    GradyKipp {
        /// Weibull modulus `m`.
        weibull_m: f64,
        /// The volume (m³) the calibration refers to.
        reference_volume_m3: f64,
        /// Seed of the flaws.
        flaw_seed: u64,
    },
}

impl DamDamageLaw {
    /// Grady–Kipp with Weibull modulus 9, calibrated on 1 m³, flaws from
    /// `flaw_seed`.
    pub fn grady_kipp(flaw_seed: u64) -> Self {
        Self::GradyKipp {
            weibull_m: 9.0,
            reference_volume_m3: 1.0,
            flaw_seed,
        }
    }

    /// The name the examples and `summary.json` use (`kurumatani`,
    /// `oliver`, `grady-kipp`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Kurumatani => "kurumatani",
            Self::Oliver => "oliver",
            Self::GradyKipp { .. } => "grady-kipp",
        }
    }

    /// Whether this is the seed's law.
    pub fn is_kurumatani(&self) -> bool {
        matches!(self, Self::Kurumatani)
    }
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
            damage_law: DamDamageLaw::Kurumatani,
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
