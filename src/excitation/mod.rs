//! Ground motions: the base excitation of a dam–foundation scene.
//!
//! A [`GroundMotion`] gives the ground's acceleration, velocity and
//! displacement (SI units) at any time. [`Sinusoid`] is the shaking-table
//! test; [`Record`] reads a real accelerogram (PEER NGA `.AT2`, or two
//! columns of time and acceleration in g) and baseline-corrects it;
//! [`SyntheticRecord`] generates a deterministic, clearly labelled synthetic
//! accelerogram; [`TwoComponent`] combines a horizontal and a vertical
//! component. Every ground motion is also a
//! [`crate::loads::PrescribedMotion`], so it can drive a scene's base.

mod record;
mod sinusoid;
mod synthetic;

pub use record::{Record, TwoComponent, MAX_RESAMPLING};
pub use sinusoid::Sinusoid;
pub use synthetic::{SyntheticRecord, SyntheticSpec};

use crate::loads::PrescribedMotion;

/// Standard gravity (m/s²), to convert accelerations given in g.
pub const G: f64 = 9.806_65;

/// A ground motion.
pub trait GroundMotion: PrescribedMotion {
    /// A short description for reports (`"sinusoid 0.1 g, 0.3 s"`,
    /// `"record koyna_h.AT2"`, `"SYNTHETIC Kanai-Tajimi ..."`).
    fn describe(&self) -> String;

    /// True for a generated (not recorded) motion; outputs must say so.
    fn is_synthetic(&self) -> bool;

    /// Duration of the motion (s); after it the ground is at rest.
    fn duration(&self) -> f64;
}
