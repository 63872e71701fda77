//! # sph-fracture
//!
//! Smoothed particle hydrodynamics (SPH) for elastic solids that crack, with
//! pseudo-spring bonds, built first for concrete gravity dams under
//! earthquakes (the Koyna dam, India, 1967).
//!
//! All quantities are SI: metres, seconds, kilograms, pascals. Scenes are
//! two-dimensional (plane strain or plane stress); a "volume" is an area per
//! metre of thickness (m²) and a "mass" a mass per metre of thickness (kg/m).
//!
//! The parts a simulation is built from are traits, so that a scene picks
//! its kernel and neighbour search (and, as the library grows, its
//! constitutive and damage models, bond store and time integrator) and the
//! hot loops are compiled for exactly that choice:
//!
//! - kernels ([`kernel::Kernel`]): [`kernel::CubicSpline`],
//!   [`kernel::WendlandC2`];
//! - neighbour searches ([`neighbour::NeighbourSearch`]):
//!   [`neighbour::CellGrid`], [`neighbour::BruteForce`];
//! - geometry: [`geometry::Lattice`] fills a [`geometry::Polygon`], a
//!   [`geometry::Rectangle`] or a [`geometry::GravityDamSection`];
//! - [`SimulationBuilder`] checks the parts and their combination and
//!   returns an [`Error`] a user can act on, before any step is taken.

// Pair loops walk CSR ranges and index several arrays with the same pair
// index; an iterator chain there would hide the data layout.
#![allow(clippy::needless_range_loop)]

pub mod bonds;
pub(crate) mod columns;
pub mod damage;
pub mod error;
pub mod excitation;
pub mod formulation;
pub mod geometry;
pub mod integrator;
pub mod kernel;
pub mod loads;
pub mod material;
pub mod neighbour;
pub mod output;
pub(crate) mod parallel;
pub mod particles;
pub mod prelude;
pub(crate) mod random;
pub mod scenes;
pub(crate) mod simd;
pub mod simulation;
pub mod tensor;

/// The vector and matrix types the API takes (`DVec2`, `DMat2`), so that a
/// user's crate needs no dependency of its own on `glam`.
pub use glam;

pub use error::{Error, Result};
pub use particles::{ParticleFlags, ParticleInit, Particles};
pub use simulation::{Simulation, SimulationBuilder};
pub use tensor::{Principal2, SymTensor2};

/// The README's usage example, compiled and run as a doc-test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
