//! Validation scenes with known answers, built from the public API, shared
//! by the examples, the tests and users who want to reproduce them.

mod bar;
mod dam_cracks;
mod dam_model;
mod koyna;
mod measure;
mod notched;
mod plate;
mod probes;
mod reservoir;
mod rings;
mod stability;

pub use bar::{pull_bar, softening_work, BarResult, StrainPath};
pub use dam_cracks::{
    displaced_beyond, largest_displacement, overlapping, BondDirections, DamCracks, CUT_THROUGH_M,
    INTERIOR_M, NECK_BAND_M,
};
pub use dam_model::{DamDamageLaw, DamModel};
pub use koyna::{Foundation, KoynaDam, DAM, FOUNDATION};
pub use measure::FreeVibration;
pub use notched::NotchedPlate;
pub use plate::{OscillatingPlate, PlateLattice};
pub use probes::period_from_crossings;
pub use reservoir::{Reservoir, ReservoirLoads};
pub use rings::{cluster_labels, count_clusters, CollidingRings};
pub use stability::{StabilityProbe, StabilityTrial};
