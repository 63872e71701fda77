//! Where explicit time stepping fails: a free block with energy in its
//! highest modes, stepped at a chosen multiple of the predicted stable
//! step, to check that prediction (docs/physics.md §7) for any formulation.

use crate::damage::NoDamage;
use crate::error::{require_positive, Error, Result};
use crate::formulation::FormulationSpec;
use crate::geometry::{Lattice, Rectangle};
use crate::integrator::Leapfrog;
use crate::integrator::{StabilityLimit, TimeStep};
use crate::kernel::{CubicSpline, Dimension};
use crate::loads::RayleighDamping;
use crate::material::{ElasticMaterial, LinearElastic};
use crate::neighbour::CellGrid;
use crate::particles::{ParticleFlags, Particles};
use crate::simulation::{Built, SimulationBuilder};
use glam::DVec2;

/// A free rectangular block of `columns × rows` particles at spacing `dx`,
/// started with alternating velocities (the highest mode of the lattice),
/// stepped `steps` times with leapfrog. An unstable step grows that mode
/// by a factor of at least 1.3 per step a few per cent above the limit, so
/// a few hundred steps separate stable from unstable sharply.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityProbe {
    /// Particles along x.
    pub columns: usize,
    /// Particles along y.
    pub rows: usize,
    /// Spacing (m).
    pub dx: f64,
    /// `h / dx`.
    pub h_ratio: f64,
    /// Material (plane strain).
    pub material: ElasticMaterial,
    /// Steps per trial.
    pub steps: u64,
}

/// One trial of a probe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityTrial {
    /// The predicted limit with this trial's damping.
    pub limit: StabilityLimit,
    /// The step used (s).
    pub dt: f64,
    /// True if all steps passed without [`Error::Unstable`].
    pub stable: bool,
}

impl StabilityProbe {
    /// A 16 × 12 block of rock (E = 1 GPa, ν = 0.25, ρ = 2000 kg/m³) at
    /// dx = 0.05 m, h = `h_ratio` dx, 400 steps per trial.
    pub fn rock_block(h_ratio: f64) -> Self {
        Self {
            columns: 16,
            rows: 12,
            dx: 0.05,
            h_ratio,
            material: ElasticMaterial {
                young_modulus: 1.0e9,
                poisson_ratio: 0.25,
                density: 2000.0,
            },
            steps: 400,
        }
    }

    fn particles(&self) -> Result<Particles> {
        let w = self.columns as f64 * self.dx;
        let h = self.rows as f64 * self.dx;
        let shape = Rectangle::new(DVec2::ZERO, DVec2::new(w, h))?;
        let sites = Lattice::new(self.dx, DVec2::splat(0.5 * self.dx))?.fill(&shape)?;
        let mut p = Particles::new();
        p.add_sites(&sites, self.material.density, 0, ParticleFlags::NONE)?;
        for i in 0..p.len() {
            let x = p.position[i] / self.dx;
            let parity = (x.x.floor() + x.y.floor()) as i64 % 2;
            let s = if parity == 0 { 1.0 } else { -1.0 };
            p.velocity[i] = DVec2::new(1e-3 * s, -0.5e-3 * s);
        }
        Ok(p)
    }

    fn simulation<Fs: FormulationSpec>(
        &self,
        spec: Fs,
        beta: f64,
        step: TimeStep,
    ) -> Result<Built<Fs, CubicSpline, LinearElastic, CellGrid, NoDamage, Leapfrog>> {
        SimulationBuilder::new()
            .particles(self.particles()?)
            .spacing(self.dx)
            .kernel(CubicSpline::new(self.h_ratio * self.dx, Dimension::Two)?)
            .neighbour_search(CellGrid::new())
            .material(LinearElastic::plane_strain(self.material)?)
            .formulation(spec)
            .damping(RayleighDamping { alpha: 0.0, beta })
            .time_step(step)
            .allow_unstable_time_step()
            .build()
    }

    /// The predicted limit for `spec` with stiffness damping `beta` (s).
    pub fn predicted<Fs: FormulationSpec>(&self, spec: Fs, beta: f64) -> Result<StabilityLimit> {
        Ok(*self
            .simulation(spec, beta, TimeStep::StableFraction(1.0))?
            .stability_limit())
    }

    /// Steps the block at `factor` times the predicted limit with
    /// stiffness damping `beta` (s).
    pub fn trial<Fs: FormulationSpec>(
        &self,
        spec: Fs,
        beta: f64,
        factor: f64,
    ) -> Result<StabilityTrial> {
        require_positive("time-step factor", factor)?;
        let limit = self.predicted(spec.clone(), beta)?;
        let dt = factor * limit.limit;
        let mut sim = self.simulation(spec, beta, TimeStep::Fixed(dt))?;
        for _ in 0..self.steps {
            match sim.step() {
                Ok(()) => {}
                Err(Error::Unstable { .. }) => {
                    return Ok(StabilityTrial {
                        limit,
                        dt,
                        stable: false,
                    })
                }
                Err(e) => return Err(e),
            }
        }
        Ok(StabilityTrial {
            limit,
            dt,
            stable: true,
        })
    }

    /// The largest stable multiple of the predicted limit, by bisection
    /// between `lo` (stable) and `hi` (unstable) to a relative width
    /// `tolerance`. Errors with [`Error::InvalidParameter`] if `lo` is not
    /// stable or `hi` not unstable.
    pub fn critical_factor<Fs: FormulationSpec>(
        &self,
        spec: Fs,
        beta: f64,
        lo: f64,
        hi: f64,
        tolerance: f64,
    ) -> Result<f64> {
        require_positive("bisection tolerance", tolerance)?;
        if !(lo > 0.0 && hi > lo) {
            return Err(Error::invalid("bisection bracket", hi, "needs 0 < lo < hi"));
        }
        if !self.trial(spec.clone(), beta, lo)?.stable {
            return Err(Error::invalid(
                "bisection bracket lo",
                lo,
                "is not stable: lower it",
            ));
        }
        if self.trial(spec.clone(), beta, hi)?.stable {
            return Err(Error::invalid(
                "bisection bracket hi",
                hi,
                "is still stable: raise it",
            ));
        }
        let (mut a, mut b) = (lo, hi);
        while (b - a) > tolerance * a {
            let m = 0.5 * (a + b);
            if self.trial(spec.clone(), beta, m)?.stable {
                a = m;
            } else {
                b = m;
            }
        }
        Ok(a)
    }
}
