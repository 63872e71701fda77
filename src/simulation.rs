//! Assembling a simulation from its parts, with every part checked first.

use crate::error::{require_positive, Error, Result};
use crate::kernel::{CubicSpline, Kernel};
use crate::neighbour::{CellGrid, NeighbourList, NeighbourSearch};
use crate::particles::Particles;

/// Collects the parts of a simulation and checks them together in
/// [`SimulationBuilder::build`].
///
/// The type parameters are the kernel and the neighbour search; they are
/// replaced by the setters, so the hot loops are compiled for the parts the
/// scene chose. A part that was never set is an [`Error::MissingPart`], not a
/// default picked behind the user's back.
///
/// ```
/// use glam::DVec2;
/// use sph_fracture::geometry::{Lattice, Rectangle, Shape};
/// use sph_fracture::kernel::{CubicSpline, Dimension};
/// use sph_fracture::neighbour::CellGrid;
/// use sph_fracture::{ParticleFlags, Particles, SimulationBuilder};
///
/// let dx = 0.1;
/// let block = Rectangle::new(DVec2::ZERO, DVec2::new(2.0, 1.0))?;
/// let mut particles = Particles::new();
/// particles.add_sites(&Lattice::new(dx, DVec2::ZERO)?.fill(&block)?, 2400.0, 0, ParticleFlags::NONE)?;
/// let sim = SimulationBuilder::new()
///     .particles(particles)
///     .spacing(dx)
///     .kernel(CubicSpline::new(1.3 * dx, Dimension::Two)?)
///     .neighbour_search(CellGrid::new())
///     .build()?;
/// assert_eq!(sim.particles().len(), 21 * 11);
/// # Ok::<(), sph_fracture::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct SimulationBuilder<K = CubicSpline, N = CellGrid> {
    particles: Option<Particles>,
    spacing: Option<f64>,
    kernel: Option<K>,
    search: Option<N>,
}

impl Default for SimulationBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl SimulationBuilder {
    /// A builder with no part set.
    pub fn new() -> Self {
        Self {
            particles: None,
            spacing: None,
            kernel: None,
            search: None,
        }
    }
}

impl<K: Kernel, N: NeighbourSearch> SimulationBuilder<K, N> {
    /// The particles of the scene.
    pub fn particles(mut self, particles: Particles) -> Self {
        self.particles = Some(particles);
        self
    }

    /// The initial particle spacing `dx` (m) the scene was filled with.
    pub fn spacing(mut self, dx: f64) -> Self {
        self.spacing = Some(dx);
        self
    }

    /// The smoothing kernel; its smoothing length fixes `h`.
    pub fn kernel<K2: Kernel>(self, kernel: K2) -> SimulationBuilder<K2, N> {
        SimulationBuilder {
            particles: self.particles,
            spacing: self.spacing,
            kernel: Some(kernel),
            search: self.search,
        }
    }

    /// The neighbour search.
    pub fn neighbour_search<N2: NeighbourSearch>(self, search: N2) -> SimulationBuilder<K, N2> {
        SimulationBuilder {
            particles: self.particles,
            spacing: self.spacing,
            kernel: self.kernel,
            search: Some(search),
        }
    }

    /// Checks every part and their combination, finds the initial
    /// neighbours, and returns the simulation.
    ///
    /// Errors: a missing part ([`Error::MissingPart`]); a non-positive or
    /// non-finite spacing or smoothing length ([`Error::InvalidParameter`]);
    /// an empty or non-finite particle set ([`Error::InvalidParticles`]); a
    /// kernel whose support is smaller than the spacing, so that particles
    /// would not see each other ([`Error::IncompatibleParts`]).
    pub fn build(self) -> Result<Simulation<K, N>> {
        let particles = self.particles.ok_or(Error::MissingPart {
            part: "particles",
            setter: "particles",
        })?;
        let dx = self.spacing.ok_or(Error::MissingPart {
            part: "particle spacing dx",
            setter: "spacing",
        })?;
        let kernel = self.kernel.ok_or(Error::MissingPart {
            part: "smoothing kernel",
            setter: "kernel",
        })?;
        let mut search = self.search.ok_or(Error::MissingPart {
            part: "neighbour search",
            setter: "neighbour_search",
        })?;
        require_positive("dx", dx)?;
        let h = require_positive("h", kernel.smoothing_length())?;
        let support = require_positive("support radius", kernel.support_radius())?;
        if support <= dx {
            return Err(Error::IncompatibleParts(format!(
                "the kernel's support radius {support} m (h = {h} m) does not reach the nearest \
                 neighbour at dx = {dx} m: raise h above {} m or refine the spacing",
                dx / (support / h)
            )));
        }
        particles.validate()?;
        let mut neighbours = NeighbourList::default();
        search.search(&particles.position, support, &mut neighbours)?;
        Ok(Simulation {
            particles,
            dx,
            kernel,
            search,
            neighbours,
            time: 0.0,
            steps: 0,
        })
    }
}

/// A simulation whose parts have been checked together.
#[derive(Debug, Clone)]
pub struct Simulation<K, N> {
    particles: Particles,
    dx: f64,
    kernel: K,
    search: N,
    neighbours: NeighbourList,
    time: f64,
    steps: u64,
}

impl<K: Kernel, N: NeighbourSearch> Simulation<K, N> {
    /// The particle state.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The smoothing kernel.
    pub fn kernel(&self) -> &K {
        &self.kernel
    }

    /// The initial particle spacing (m).
    pub fn spacing(&self) -> f64 {
        self.dx
    }

    /// The current neighbour lists (within the kernel's support).
    pub fn neighbours(&self) -> &NeighbourList {
        &self.neighbours
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Number of steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Searches the neighbours again for the current positions.
    pub fn refresh_neighbours(&mut self) -> Result<()> {
        self.search.search(
            &self.particles.position,
            self.kernel.support_radius(),
            &mut self.neighbours,
        )
    }
}
