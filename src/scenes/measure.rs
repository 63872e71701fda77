//! Free-vibration measurements with known answers, for any formulation:
//! the oscillating plate's period and the Koyna dam's fundamental
//! frequency on a rigid base. Shared by the tests, the accuracy-against-
//! speed example and users comparing their own formulations.

use super::koyna::{KoynaDam, DAM};
use super::plate::OscillatingPlate;
use super::probes::period_from_crossings;
use crate::error::{require_positive, Result};
use crate::formulation::FormulationSpec;
use crate::integrator::TimeStep;
use crate::kernel::{CubicSpline, Dimension};
use crate::loads::HorizontalAddedMass;
use crate::material::LinearElastic;
use crate::neighbour::CellGrid;
use crate::simulation::SimulationBuilder;
use glam::DVec2;
use std::time::Instant;

/// What one free-vibration run measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeVibration {
    /// Mean period from the probe's upward zero crossings (s); `None` if
    /// it did not swing through a full period.
    pub period_s: Option<f64>,
    /// Relative change of kinetic plus strain energy over the run.
    pub energy_drift: f64,
    /// Particles.
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Time step (s).
    pub dt_s: f64,
    /// Wall time of the whole run, building included (s).
    pub wall_time_s: f64,
}

impl FreeVibration {
    /// `1 / period` (Hz).
    pub fn frequency_hz(&self) -> Option<f64> {
        self.period_s.map(|t| 1.0 / t)
    }
}

/// Builds a free-vibration run of `particles` (plane strain, cubic spline
/// `h = h_ratio dx`, half the predicted stable step), steps it to `t_end`
/// (s) and reads the period of `probe(position) - probe(initial)`.
#[allow(clippy::too_many_arguments)]
fn free_vibration<Fs: FormulationSpec>(
    spec: Fs,
    particles: crate::particles::Particles,
    dx: f64,
    h_ratio: f64,
    material: crate::material::ElasticMaterial,
    t_end: f64,
    probe: impl Fn(DVec2) -> f64 + Sync,
    index: usize,
    added_mass: Option<HorizontalAddedMass>,
) -> Result<FreeVibration> {
    require_positive("h / dx", h_ratio)?;
    require_positive("duration", t_end)?;
    let started = Instant::now();
    let mut builder = SimulationBuilder::new()
        .particles(particles)
        .spacing(dx)
        .kernel(CubicSpline::new(h_ratio * dx, Dimension::Two)?)
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(material)?)
        .formulation(spec)
        .time_step(TimeStep::StableFraction(0.5));
    if let Some(m) = added_mass {
        builder = builder.horizontal_added_mass(m);
    }
    let mut sim = builder.build()?;
    let y0 = probe(sim.particles().position[index]);
    let (mut t, mut y) = (vec![0.0], vec![0.0]);
    let e0 = sim.kinetic_energy() + sim.strain_energy();
    sim.run_until(t_end, 5, |s| {
        t.push(s.time());
        y.push(probe(s.particles().position[index]) - y0);
        Ok(())
    })?;
    let e1 = sim.kinetic_energy() + sim.strain_energy();
    Ok(FreeVibration {
        period_s: period_from_crossings(&t, &y, true),
        energy_drift: (e1 - e0) / e0,
        particles: sim.particles().len(),
        steps: sim.steps(),
        dt_s: sim.dt(),
        wall_time_s: started.elapsed().as_secs_f64(),
    })
}

impl OscillatingPlate {
    /// Releases the plate and measures the tip's period over `periods`
    /// continuum periods, with `spec` and `h = h_ratio dx`.
    pub fn measure_period<Fs: FormulationSpec>(
        &self,
        spec: Fs,
        h_ratio: f64,
        periods: f64,
    ) -> Result<FreeVibration> {
        let (particles, tip) = self.particles()?;
        free_vibration(
            spec,
            particles,
            self.dx(),
            h_ratio,
            self.material,
            periods * Self::CONTINUUM_PERIOD,
            |x| x.y,
            tip,
            None,
        )
    }
}

impl KoynaDam {
    /// The dam alone on a rigid base, released from the first-mode-like
    /// velocity `v_x = 0.01 (y/H)²` m/s, without gravity or damping;
    /// measures the crest's period over `duration` (s) with `spec` and
    /// `h = h_ratio dx`. Its inverse is the fundamental frequency
    /// (3.069 Hz by finite elements, [`KoynaDam::FE_FREQUENCIES_HZ`]).
    pub fn measure_fundamental<Fs: FormulationSpec>(
        &self,
        spec: Fs,
        h_ratio: f64,
        duration: f64,
    ) -> Result<FreeVibration> {
        let p = self.dam_on_rigid_base()?;
        self.release_and_measure(spec, p, None, h_ratio, duration)
    }

    /// [`Self::measure_fundamental`] for the scene as it stands: on its
    /// [`super::Foundation`] (the flush block's bottom row held still, its
    /// rock at rest), with the reservoir's Westergaard added mass where it
    /// has one, released from `v_x = 0.01 (y/H)²` m/s in the dam. The
    /// reported energy drift leaves the added mass's kinetic energy out.
    pub fn measure_scene_fundamental<Fs: FormulationSpec>(
        &self,
        spec: Fs,
        h_ratio: f64,
        duration: f64,
    ) -> Result<FreeVibration> {
        let p = self.particles()?;
        let added = match self.reservoir.westergaard {
            true => self.reservoir_loads(&p, 9.81)?.added_mass,
            false => None,
        };
        self.release_and_measure(spec, p, added, h_ratio, duration)
    }

    /// Releases the dam of `p` from `v_x = 0.01 (y/H)²` m/s (its free
    /// particles above the base), with the `added` horizontal mass, and
    /// measures its crest's period.
    fn release_and_measure<Fs: FormulationSpec>(
        &self,
        spec: Fs,
        mut p: crate::particles::Particles,
        added: Option<HorizontalAddedMass>,
        h_ratio: f64,
        duration: f64,
    ) -> Result<FreeVibration> {
        let h = self.section.height;
        for i in 0..p.len() {
            let y = p.position[i].y / h;
            if p.flags[i].is_free() && p.region[i] == DAM && y > 0.0 {
                p.velocity[i] = DVec2::new(0.01 * y * y, 0.0);
            }
        }
        let crest = (0..p.len())
            .filter(|&i| p.region[i] == DAM)
            .max_by(|&a, &b| {
                (p.position[a].y + 1e-3 * p.position[a].x)
                    .total_cmp(&(p.position[b].y + 1e-3 * p.position[b].x))
            })
            .ok_or_else(|| crate::Error::InvalidGeometry("the dam has no particle".into()))?;
        free_vibration(
            spec,
            p,
            self.dx,
            h_ratio,
            self.concrete_elastic(),
            duration,
            |x| x.x,
            crest,
            added,
        )
    }
}
