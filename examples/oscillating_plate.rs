//! The oscillating plate of Gray, Monaghan & Swift (2001): a clamped plate
//! released with its first bending mode's velocity. Prints the measured
//! period next to thin-plate theory (0.2541 s) and the plane-strain
//! continuum (0.2552 s), and writes the tip history (CSV, PNG, SVG), a VTK
//! series for ParaView and `summary.json`.
//!
//! Run: `cargo run --release --example oscillating_plate -- --formulation total-lagrangian`
//! (`--help` lists the options).

#[path = "common/mod.rs"]
mod common;

use common::Progress;
use serde::Serialize;
use sph_fracture::formulation::{FormulationSpec, TotalLagrangian, UpdatedLagrangian};
use sph_fracture::integrator::{Leapfrog, PredictorCorrector, TimeIntegrator, TimeStep};
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::material::LinearElastic;
use sph_fracture::neighbour::CellGrid;
use sph_fracture::output::{
    ensure_dir, write_csv, write_json, Axis, LineChart, PointField, PvdSeries, Series,
};
use sph_fracture::prelude::*;
use sph_fracture::scenes::{period_from_crossings, OscillatingPlate, PlateLattice};
use sph_fracture::{Simulation, SimulationBuilder};
use std::path::PathBuf;

/// The oscillating plate of Gray, Monaghan & Swift (2001): measured period
/// against thin-plate theory and the plane-strain continuum.
#[derive(clap::Parser)]
#[command(name = "oscillating_plate")]
struct Cli {
    /// total-lagrangian; updated-lagrangian (Gray et al.: EOS, artificial
    /// stress, XSPH); ul-corrected (the same with kernel correction);
    /// ul-seed (the seed paper's scheme); ul-no-stress (without artificial
    /// stress: the tensile instability).
    #[arg(long, default_value = "total-lagrangian", value_parser = ["total-lagrangian", "updated-lagrangian", "ul-corrected", "ul-seed", "ul-no-stress"])]
    formulation: String,
    /// Particles across the thickness (default 10, dx = H/10; 6 with --quick).
    #[arg(long)]
    rows: Option<usize>,
    /// Smoothing length over spacing, h / dx (the seed paper uses 0.9).
    #[arg(long, default_value_t = 1.3)]
    h_ratio: f64,
    /// cell (cell-centred) or nodes (PySPH's layout).
    #[arg(long, default_value = "cell", value_parser = ["cell", "nodes"])]
    lattice: String,
    /// leapfrog or predictor-corrector.
    #[arg(long, default_value = "leapfrog", value_parser = ["leapfrog", "predictor-corrector"])]
    integrator: String,
    /// Simulated time in continuum periods (default 1.25; 1.3 with --quick).
    #[arg(long)]
    periods: Option<f64>,
    /// Output folder.
    #[arg(long, default_value = "out/oscillating_plate")]
    out: PathBuf,
    /// Coarse and short: 6 rows, 1.3 periods.
    #[arg(long)]
    quick: bool,
}

#[derive(Serialize)]
struct Summary {
    formulation: String,
    integrator: String,
    lattice: String,
    rows: usize,
    dx_m: f64,
    h_m: f64,
    particles: usize,
    steps: u64,
    dt_s: f64,
    stable_dt_limit_s: f64,
    wall_time_s: f64,
    particle_steps_per_s: f64,
    period_s: Option<f64>,
    analytical_period_s: f64,
    continuum_period_s: f64,
    relative_error: Option<f64>,
    relative_error_thin_plate: Option<f64>,
    tip_amplitude_m: f64,
    energy_initial_j_per_m: f64,
    energy_final_j_per_m: f64,
    energy_drift: f64,
}

struct Config {
    formulation: String,
    integrator: String,
    rows: usize,
    h_ratio: f64,
    lattice: PlateLattice,
    periods: f64,
    out: PathBuf,
}

fn main() {
    common::main_with(run);
}

fn run(a: Cli) -> Result<(), Box<dyn std::error::Error>> {
    let cfg = Config {
        formulation: a.formulation,
        integrator: a.integrator,
        rows: a.rows.unwrap_or(if a.quick { 6 } else { 10 }),
        h_ratio: a.h_ratio,
        lattice: match a.lattice.as_str() {
            "nodes" => PlateLattice::Nodes,
            _ => PlateLattice::CellCentred,
        },
        periods: a.periods.unwrap_or(if a.quick { 1.3 } else { 1.25 }),
        out: a.out,
    };
    match cfg.formulation.as_str() {
        "total-lagrangian" => with_integrator(&cfg, TotalLagrangian::st_venant_kirchhoff()),
        "updated-lagrangian" => with_integrator(&cfg, UpdatedLagrangian::gray()),
        "ul-corrected" => with_integrator(&cfg, UpdatedLagrangian::gray().with_kernel_correction()),
        "ul-seed" => with_integrator(&cfg, UpdatedLagrangian::seed()),
        "ul-no-stress" => {
            with_integrator(&cfg, UpdatedLagrangian::gray().without_artificial_stress())
        }
        other => Err(format!("unknown formulation `{other}` (try --help)").into()),
    }
}

fn with_integrator<Fs: FormulationSpec>(
    cfg: &Config,
    spec: Fs,
) -> Result<(), Box<dyn std::error::Error>> {
    match cfg.integrator.as_str() {
        "leapfrog" => simulate(cfg, spec, Leapfrog),
        "predictor-corrector" => simulate(cfg, spec, PredictorCorrector::new()),
        other => Err(format!("unknown integrator `{other}` (try --help)").into()),
    }
}

fn simulate<Fs: FormulationSpec, I: TimeIntegrator>(
    cfg: &Config,
    spec: Fs,
    integrator: I,
) -> Result<(), Box<dyn std::error::Error>> {
    let plate = OscillatingPlate::gray(cfg.rows, cfg.lattice);
    let (particles, tip) = plate.particles()?;
    let dx = plate.dx();
    let h = cfg.h_ratio * dx;
    let mut sim: Simulation<_, I> = SimulationBuilder::new()
        .particles(particles)
        .spacing(dx)
        .kernel(CubicSpline::new(h, Dimension::Two)?)
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(plate.material)?)
        .formulation(spec)
        .integrator(integrator)
        .time_step(TimeStep::StableFraction(0.5))
        .build()?;
    ensure_dir(&cfg.out)?;
    let t_end = cfg.periods * OscillatingPlate::CONTINUUM_PERIOD;
    println!(
        "oscillating plate: {} with {}, {} particles, dx = {dx:.2e} m, h = {h:.2e} m, dt = {:.3e} s (stable limit {:.3e} s), {:.3} s",
        sim.formulation().name(),
        sim.integrator().name(),
        sim.particles().len(),
        sim.dt(),
        sim.stability_limit().limit,
        t_end
    );
    let steps_total = (t_end / sim.dt()).ceil() as u64;
    let every = (steps_total / 2000).max(1);
    let frame_every = (steps_total / 20).max(1);
    let mut series = PvdSeries::new(&cfg.out, "plate");
    let mut history: Vec<Vec<f64>> = Vec::new();
    let e0 = sim.kinetic_energy() + sim.strain_energy();
    let tip0 = sim.particles().position[tip];
    let record = |s: &Simulation<_, I>, history: &mut Vec<Vec<f64>>| {
        let x = s.particles().position[tip] - tip0;
        history.push(vec![
            s.time(),
            x.x,
            x.y,
            s.kinetic_energy(),
            s.strain_energy(),
        ]);
    };
    record(&sim, &mut history);
    write_frame(&mut series, &sim)?;
    let mut progress = Progress::new("plate", t_end);
    let mut frame_error = None;
    sim.run_until(t_end, every, |s| {
        record(s, &mut history);
        if s.steps() % frame_every < every {
            if let Err(e) = write_frame(&mut series, s) {
                frame_error = Some(e);
            }
        }
        progress.update(s.time(), s.steps());
        Ok(())
    })?;
    let wall = progress.finish();
    if let Some(e) = frame_error {
        return Err(e.into());
    }
    let times: Vec<f64> = history.iter().map(|r| r[0]).collect();
    let tip_y: Vec<f64> = history.iter().map(|r| r[2]).collect();
    let period = period_from_crossings(&times, &tip_y, true);
    let e1 = sim.kinetic_energy() + sim.strain_energy();
    write_csv(
        &cfg.out.join("tip.csv"),
        &[
            "time_s",
            "tip_dx_m",
            "tip_dy_m",
            "kinetic_j_per_m",
            "strain_j_per_m",
        ],
        &history,
    )?;
    let chart = LineChart {
        title: format!(
            "Plate tip, {} ({} rows, h = {} dx)",
            sim.formulation().name(),
            cfg.rows,
            cfg.h_ratio
        ),
        x: Axis::linear("time (s)"),
        y: Axis::linear("tip deflection (m)"),
        series: vec![Series::line(
            "tip y",
            times.iter().copied().zip(tip_y.iter().copied()).collect(),
        )],
    };
    chart.write_png(&cfg.out.join("tip.png"), (900, 500))?;
    chart.write_svg(&cfg.out.join("tip.svg"), (900, 500))?;
    let summary = Summary {
        formulation: sim.formulation().name().into(),
        integrator: sim.integrator().name().into(),
        lattice: format!("{:?}", cfg.lattice),
        rows: cfg.rows,
        dx_m: dx,
        h_m: h,
        particles: sim.particles().len(),
        steps: sim.steps(),
        dt_s: sim.dt(),
        stable_dt_limit_s: sim.stability_limit().limit,
        wall_time_s: wall,
        particle_steps_per_s: sim.particles().len() as f64 * sim.steps() as f64 / wall,
        period_s: period,
        analytical_period_s: plate.thin_plate_period(),
        continuum_period_s: OscillatingPlate::CONTINUUM_PERIOD,
        relative_error: period.map(|p| p / OscillatingPlate::CONTINUUM_PERIOD - 1.0),
        relative_error_thin_plate: period.map(|p| p / plate.thin_plate_period() - 1.0),
        tip_amplitude_m: tip_y.iter().fold(0.0_f64, |m, y| m.max(y.abs())),
        energy_initial_j_per_m: e0,
        energy_final_j_per_m: e1,
        energy_drift: (e1 - e0) / e0,
    };
    write_json(&cfg.out.join("summary.json"), &summary)?;
    match period {
        Some(p) => println!(
            "period {p:.4} s  (thin-plate theory {:.4} s: {:+.1} %; 2D continuum {:.4} s: {:+.1} %)",
            plate.thin_plate_period(),
            100.0 * (p / plate.thin_plate_period() - 1.0),
            OscillatingPlate::CONTINUUM_PERIOD,
            100.0 * (p / OscillatingPlate::CONTINUUM_PERIOD - 1.0)
        ),
        None => println!(
            "period: no full swing within {t_end:.3} s (thin-plate theory {:.4} s); run longer with --periods",
            plate.thin_plate_period()
        ),
    }
    println!(
        "energy drift {:+.3} %, {} steps in {:.1} s; wrote {}",
        100.0 * summary.energy_drift,
        sim.steps(),
        wall,
        cfg.out.display()
    );
    Ok(())
}

fn write_frame<F: Formulation, I: TimeIntegrator>(
    series: &mut PvdSeries,
    sim: &Simulation<F, I>,
) -> sph_fracture::Result<()> {
    let p = sim.particles();
    let stress = sim.stress();
    let sxx: Vec<f64> = stress.iter().map(|s| s.xx).collect();
    let syy: Vec<f64> = stress.iter().map(|s| s.yy).collect();
    let sxy: Vec<f64> = stress.iter().map(|s| s.xy).collect();
    series.write_frame(
        sim.time(),
        &p.position,
        &[
            PointField::Vector("velocity", &p.velocity),
            PointField::Scalar("density", &p.density),
            PointField::Scalar("stress_xx", &sxx),
            PointField::Scalar("stress_yy", &syy),
            PointField::Scalar("stress_xy", &sxy),
        ],
    )?;
    Ok(())
}
