//! The traits whose methods a user calls on the library's parts, for one
//! glob import: `use sph_fracture::prelude::*;`.
//!
//! A solver's methods live in three traits ([`Forces`], [`StateIo`],
//! [`Diagnostics`]); calling, say, `sim.formulation().damage()` needs
//! [`Diagnostics`] in scope, and the prelude brings it with the rest.

pub use crate::bonds::BondStore;
pub use crate::damage::DamageLaw;
pub use crate::formulation::{Diagnostics, Forces, Formulation, FormulationSpec, StateIo};
pub use crate::integrator::TimeIntegrator;
pub use crate::kernel::Kernel;
pub use crate::material::{Constitutive, EquationOfState};
pub use crate::neighbour::NeighbourSearch;
