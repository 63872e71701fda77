//! A concrete plate with an edge notch pulled apart: the crack runs from
//! the notch tip across the plate. Writes a damage map (PNG, SVG), the
//! crack path (broken bonds, CSV), the load history (CSV, PNG), a VTK
//! series and `summary.json`.
//!
//! Run: `cargo run --release --example notched_plate` (`--help` for options).

#[path = "common/mod.rs"]
mod common;

use common::{write_fracture_frame, Progress};
use glam::DVec2;
use serde::Serialize;
use sph_fracture::bonds::BondStore;
use sph_fracture::damage::Kurumatani;
use sph_fracture::formulation::{FormulationSpec, TotalLagrangian, UpdatedLagrangian};
use sph_fracture::integrator::Leapfrog;
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::loads::ConstantVelocity;
use sph_fracture::material::LinearElastic;
use sph_fracture::neighbour::CellGrid;
use sph_fracture::output::{
    ensure_dir, write_csv, write_json, Axis, ColourScale, FieldMap, LineChart, PvdSeries, Series,
};
use sph_fracture::prelude::*;
use sph_fracture::scenes::NotchedPlate;
use sph_fracture::{Simulation, SimulationBuilder};
use std::path::PathBuf;

/// A concrete plate with an edge notch pulled apart: where the crack runs.
#[derive(clap::Parser)]
#[command(name = "notched_plate")]
struct Cli {
    /// total-lagrangian or updated-lagrangian (the seed's scheme).
    #[arg(long, default_value = "total-lagrangian", value_parser = ["total-lagrangian", "updated-lagrangian"])]
    formulation: String,
    /// Particles along a side (default 81; 41 with --quick).
    #[arg(long)]
    n: Option<usize>,
    /// Smoothing length over spacing, h / dx (0.9: the seed's neighbourhood).
    #[arg(long, default_value_t = 0.9)]
    h_ratio: f64,
    /// Simulated time (s).
    #[arg(long, default_value_t = 0.008)]
    duration: f64,
    /// Output folder.
    #[arg(long, default_value = "out/notched_plate")]
    out: PathBuf,
    /// 41 particles a side.
    #[arg(long)]
    quick: bool,
}

#[derive(Serialize)]
struct Summary {
    formulation: String,
    particles: usize,
    dx_m: f64,
    h_m: f64,
    steps: u64,
    dt_s: f64,
    wall_time_s: f64,
    notch_tip_m: [f64; 2],
    crack_reach_x_m: f64,
    crack_max_offset_dx: f64,
    broken_bond_fraction: f64,
    dissipated_energy_j_per_m: f64,
    expected_energy_j_per_m: f64,
    max_damage: f64,
}

fn main() {
    common::main_with(run);
}

fn run(a: Cli) -> Result<(), Box<dyn std::error::Error>> {
    let n = a.n.unwrap_or(if a.quick { 41 } else { 81 });
    let (ratio, duration, out) = (a.h_ratio, a.duration, a.out);
    match a.formulation.as_str() {
        "total-lagrangian" => simulate(
            TotalLagrangian::st_venant_kirchhoff(),
            n,
            ratio,
            duration,
            &out,
        ),
        "updated-lagrangian" => simulate(UpdatedLagrangian::seed(), n, ratio, duration, &out),
        other => Err(format!("unknown formulation `{other}` (try --help)").into()),
    }
}

type Sim<Fs> = Simulation<
    <Fs as FormulationSpec>::Solver<CubicSpline, LinearElastic, CellGrid, Kurumatani>,
    Leapfrog,
>;

fn simulate<Fs: FormulationSpec>(
    spec: Fs,
    n: usize,
    ratio: f64,
    duration: f64,
    out: &std::path::Path,
) -> Result<(), Box<dyn std::error::Error>> {
    ensure_dir(out)?;
    let scene = NotchedPlate::concrete(n);
    let m = scene.material;
    let (a, b) = scene.notch();
    let mut sim: Sim<Fs> = SimulationBuilder::new()
        .particles(scene.particles()?)
        .spacing(scene.dx)
        .kernel(CubicSpline::new(ratio * scene.dx, Dimension::Two)?)
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(m.elastic(scene.density))?)
        .formulation(spec)
        .damage(Kurumatani::new(m)?)
        .pre_crack(a, b)
        .prescribed_motion(ConstantVelocity {
            velocity: DVec2::new(0.0, scene.pull_speed),
        })
        .build()?;
    println!(
        "notched plate: {} with Kurumatani damage, {} particles, dx = {:.4} m, h = {:.4} m, dt = {:.3e} s, {duration} s",
        sim.formulation().name(),
        sim.particles().len(),
        scene.dx,
        ratio * scene.dx,
        sim.dt()
    );
    let x0 = sim.particles().position.clone();
    let top: Vec<usize> = (0..x0.len())
        .filter(|&i| x0[i].y > scene.size - 0.5 * scene.dx)
        .collect();
    let steps_total = (duration / sim.dt()).ceil() as u64;
    let every = (steps_total / 400).max(1);
    let frame_every = (steps_total / 16).max(1);
    let mut series = PvdSeries::new(out, "plate");
    let mut history = Vec::new();
    let mut progress = Progress::new("notched plate", duration);
    let mut failure = None;
    sim.run_until(duration, every, |s| {
        // Load: the vertical force the top row's neighbours exert, from
        // the stress of the row below it.
        let stress: f64 = top.iter().map(|&i| s.stress()[i - n].yy).sum::<f64>() * scene.dx;
        let dmg = s
            .formulation()
            .damage()
            .map_or(0.0, |d| d.total_dissipated());
        history.push(vec![s.time(), scene.pull_speed * s.time(), stress, dmg]);
        if s.steps() % frame_every < every {
            if let Err(e) = write_fracture_frame(&mut series, s) {
                failure = Some(e);
            }
        }
        progress.update(s.time(), s.steps());
        Ok(())
    })?;
    let wall = progress.finish();
    if let Some(e) = failure {
        return Err(e.into());
    }
    let p = sim.particles();
    let damage = sim.formulation().damage().ok_or("no damage state")?;
    let bonds = sim.formulation().bonds().ok_or("no bonds")?;
    let tip = scene.notch_tip();
    let (mut reach, mut offset): (f64, f64) = (tip.x, 0.0);
    for (x, d) in x0.iter().zip(&damage.damage) {
        if *d >= 0.9 && x.x > tip.x {
            reach = reach.max(x.x);
            offset = offset.max((x.y - tip.y).abs() / scene.dx);
        }
    }
    let crack: Vec<Vec<f64>> = bonds
        .broken_pairs(&x0)
        .into_iter()
        .map(|(i, j, mid)| vec![i as f64, j as f64, mid.x, mid.y])
        .collect();
    write_csv(
        &out.join("crack_bonds.csv"),
        &["i", "j", "x_m", "y_m"],
        &crack,
    )?;
    write_csv(
        &out.join("history.csv"),
        &[
            "time_s",
            "top_displacement_m",
            "top_force_n_per_m",
            "dissipated_j_per_m",
        ],
        &history,
    )?;
    let map = FieldMap {
        title: format!(
            "Damage at t = {duration} s ({}, h = {ratio} dx)",
            sim.formulation().name()
        ),
        label: "damage D (-)".into(),
        positions: &p.position,
        values: &damage.damage,
        dx: scene.dx,
        scale: ColourScale::Heat,
        range: Some((0.0, 1.0)),
    };
    map.write_png(&out.join("damage.png"), 800)?;
    map.write_svg(&out.join("damage.svg"), 800)?;
    LineChart {
        title: "Load against opening".into(),
        x: Axis::linear("top displacement (m)"),
        y: Axis::linear("force on the top row (N/m)"),
        series: vec![Series::line(
            "force",
            history.iter().map(|r| (r[1], r[2])).collect(),
        )],
    }
    .write_png(&out.join("load.png"), (800, 450))?;
    let expected =
        (scene.size - tip.x) * m.fracture_energy * Kurumatani::new(m)?.energy_ratio(scene.dx);
    let summary = Summary {
        formulation: sim.formulation().name().into(),
        particles: p.len(),
        dx_m: scene.dx,
        h_m: ratio * scene.dx,
        steps: sim.steps(),
        dt_s: sim.dt(),
        wall_time_s: wall,
        notch_tip_m: [tip.x, tip.y],
        crack_reach_x_m: reach,
        crack_max_offset_dx: offset,
        broken_bond_fraction: bonds.broken_fraction(),
        dissipated_energy_j_per_m: damage.total_dissipated(),
        expected_energy_j_per_m: expected,
        max_damage: damage.damage.iter().cloned().fold(0.0, f64::max),
    };
    write_json(&out.join("summary.json"), &summary)?;
    println!(
        "crack from the notch tip ({:.3}, {:.3}) m to x = {:.3} m, within {:.1} dx of the notch line; {:.1} % of bonds broken",
        tip.x,
        tip.y,
        reach,
        offset,
        100.0 * bonds.broken_fraction()
    );
    println!(
        "dissipated {:.1} J/m; a straight crack of G_f with the crack-band factor would dissipate {:.1} J/m; wrote {}",
        summary.dissipated_energy_j_per_m,
        expected,
        out.display()
    );
    Ok(())
}
