//! The one error type of the library.

use thiserror::Error;

/// Everything that can go wrong when a scene is built or run.
///
/// Every variant carries a message a user can act on: which parameter, what
/// value it had and what is allowed. The library never panics on user input;
/// it returns one of these instead.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is outside its allowed range (non-positive spacing,
    /// non-finite value, ...).
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Name of the parameter as it appears in the API.
        name: &'static str,
        /// The offending value, formatted.
        value: String,
        /// What the parameter must satisfy.
        reason: String,
    },

    /// A part the simulation cannot run without was not given to the builder.
    #[error("missing part: {part} (call `SimulationBuilder::{setter}` before `build`)")]
    MissingPart {
        /// What is missing, in words.
        part: &'static str,
        /// The builder method that supplies it.
        setter: &'static str,
    },

    /// Two parts that are valid on their own cannot be used together.
    #[error("incompatible parts: {0}")]
    IncompatibleParts(String),

    /// The particle set is empty, has arrays of different lengths, or holds a
    /// non-finite or non-physical value.
    #[error("invalid particle set: {0}")]
    InvalidParticles(String),

    /// A geometric description (polygon, rectangle, lattice) cannot be used.
    #[error("invalid geometry: {0}")]
    InvalidGeometry(String),

    /// Reading or writing a file failed.
    #[error("I/O error on `{path}`: {message}")]
    Io {
        /// The file or folder.
        path: String,
        /// What went wrong.
        message: String,
    },

    /// A picture or chart could not be drawn.
    #[error("could not draw `{path}`: {message}")]
    Drawing {
        /// The file being drawn.
        path: String,
        /// What went wrong.
        message: String,
    },

    /// A fixed time step above the predicted stable limit was asked for.
    #[error(
        "time step {dt:e} s exceeds the predicted stable limit {limit:e} s ({governing} limit): \
         use TimeStep::StableFraction, a step below the limit, or \
         SimulationBuilder::allow_unstable_time_step for a stability study"
    )]
    TimeStepAboveLimit {
        /// The requested step (s).
        dt: f64,
        /// The predicted stable limit (s).
        limit: f64,
        /// Which limit governs (`"damped"`, `"force"`).
        governing: &'static str,
    },

    /// The run became unstable: a value went non-finite or ran away.
    #[error(
        "unstable run at step {step} (t = {time:e} s): particle {particle} has {quantity} = \
         {value:e}; reduce the time step or add damping"
    )]
    Unstable {
        /// Step at which the instability was found.
        step: u64,
        /// Simulated time (s).
        time: f64,
        /// Index of the first offending particle.
        particle: usize,
        /// The quantity that failed (`"velocity"`, `"speed"`, `"stress"`, ...).
        quantity: &'static str,
        /// Its value (SI units of the quantity).
        value: f64,
    },

    /// The run was stopped on request (an observer of
    /// [`crate::Simulation::run_until`] returned it, e.g. on Ctrl-C).
    #[error("the run was interrupted on request")]
    Interrupted,
}

/// Shorthand for `std::result::Result<T, sph_fracture::Error>`.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Builds an [`Error::InvalidParameter`] from anything printable.
    pub(crate) fn invalid(
        name: &'static str,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            name,
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Wraps an I/O error with the path it concerns.
pub(crate) fn io_error(path: &std::path::Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn require_positive(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            name,
            value,
            "must be a finite number greater than zero",
        ))
    }
}

/// Checks that Poisson's ratio lies strictly between -1 and 0.5.
pub(crate) fn require_poisson(nu: f64) -> Result<f64> {
    if nu.is_finite() && nu > -1.0 && nu < 0.5 {
        Ok(nu)
    } else {
        Err(Error::invalid(
            "poisson_ratio",
            nu,
            "must lie strictly between -1 and 0.5",
        ))
    }
}
