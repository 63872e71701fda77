//! Speed against accuracy: each formulation at several resolutions on two
//! free-vibration cases with known answers, the oscillating plate
//! (continuum period 0.2552 s on the cell-centred lattice) and the Koyna
//! dam on a rigid base (fundamental frequency 3.069 Hz by finite
//! elements). Writes `accuracy_vs_speed.csv` and, per case, a log–log
//! chart of the error against the wall time (PNG and SVG), and prints the
//! table.
//!
//! Run: `cargo run --release --example accuracy_vs_speed` (`--help`).

#[macro_use]
#[path = "common/mod.rs"]
mod common;

use common::write_text_csv;
use sph_fracture::formulation::FormulationSpec;
use sph_fracture::output::{ensure_dir, Axis, LineChart, Series};
use sph_fracture::scenes::{FreeVibration, KoynaDam, OscillatingPlate, PlateLattice};
use std::path::{Path, PathBuf};

/// Speed against accuracy of each formulation on two free-vibration cases.
#[derive(clap::Parser)]
#[command(name = "accuracy_vs_speed")]
struct Cli {
    /// plate, dam or both.
    #[arg(long, default_value = "both", value_parser = ["plate", "dam", "both"])]
    case: String,
    /// Output folder.
    #[arg(long, default_value = "out/accuracy_vs_speed")]
    out: PathBuf,
    /// One coarse resolution per case, short runs.
    #[arg(long)]
    quick: bool,
}

/// The resolutions and durations of a sweep.
struct Sweep {
    plate_rows: Vec<usize>,
    plate_periods: f64,
    dam_dx: Vec<f64>,
    dam_duration: f64,
    cases: Vec<&'static str>,
}

/// One measured point.
struct Point {
    case: &'static str,
    key: String,
    label: String,
    resolution: String,
    run: Result<FreeVibration, String>,
    reference: f64,
    /// Measured value (s for the plate's period, Hz for the dam).
    value: Option<f64>,
}

impl Point {
    fn error(&self) -> Option<f64> {
        self.value.map(|v| (v / self.reference - 1.0).abs())
    }
}

fn main() {
    common::main_with(run);
}

fn run(a: Cli) -> Result<(), Box<dyn std::error::Error>> {
    let (quick, case, out) = (a.quick, a.case, a.out);
    let cases = match case.as_str() {
        "both" => vec!["plate", "dam"],
        "plate" => vec!["plate"],
        "dam" => vec!["dam"],
        other => return Err(format!("--case {other}: use plate, dam or both").into()),
    };
    let sweep = if quick {
        Sweep {
            plate_rows: vec![4],
            plate_periods: 1.6,
            dam_dx: vec![4.0],
            dam_duration: 2.5 / 3.069,
            cases,
        }
    } else {
        Sweep {
            plate_rows: vec![6, 10, 14, 20],
            plate_periods: 1.25,
            dam_dx: vec![4.0, 2.0, 1.0, 0.5],
            dam_duration: 4.0 * 0.326,
            cases,
        }
    };
    ensure_dir(&out)?;
    let mut points = Vec::new();
    for_each_formulation!(measure, &sweep, &mut points);
    write_table(&out.join("accuracy_vs_speed.csv"), &points)?;
    for case in &sweep.cases {
        chart(&out, case, &points)?;
    }
    println!("wrote {}", out.display());
    Ok(())
}

fn measure<Fs: FormulationSpec>(
    key: &str,
    label: &str,
    spec: Fs,
    h_ratio: f64,
    sweep: &Sweep,
    points: &mut Vec<Point>,
) -> Result<(), Box<dyn std::error::Error>> {
    if sweep.cases.contains(&"plate") {
        for &rows in &sweep.plate_rows {
            let plate = OscillatingPlate::gray(rows, PlateLattice::CellCentred);
            let run = plate
                .measure_period(spec.clone(), h_ratio, sweep.plate_periods)
                .map_err(|e| e.to_string());
            let value = run.as_ref().ok().and_then(|r| r.period_s);
            report(
                Point {
                    case: "plate",
                    key: key.into(),
                    label: label.into(),
                    resolution: format!("H/{rows}"),
                    run,
                    reference: OscillatingPlate::CONTINUUM_PERIOD,
                    value,
                },
                points,
            );
        }
    }
    if sweep.cases.contains(&"dam") {
        for &dx in &sweep.dam_dx {
            let mut dam = KoynaDam::seed_paper();
            dam.dx = dx;
            let run = dam
                .measure_fundamental(spec.clone(), h_ratio, sweep.dam_duration)
                .map_err(|e| e.to_string());
            let value = run.as_ref().ok().and_then(|r| r.frequency_hz());
            report(
                Point {
                    case: "dam",
                    key: key.into(),
                    label: label.into(),
                    resolution: format!("{dx} m"),
                    run,
                    reference: KoynaDam::FE_FREQUENCIES_HZ[0],
                    value,
                },
                points,
            );
        }
    }
    Ok(())
}

/// Prints one row of the table and keeps the point.
fn report(p: Point, points: &mut Vec<Point>) {
    match (&p.run, p.error()) {
        (Ok(r), Some(e)) => println!(
            "{:<6} {:<30} {:>7} {:>7} particles {:>9} steps {:>9.2} s  value {:.4}  error {:>7.3} %",
            p.case,
            p.label,
            p.resolution,
            r.particles,
            r.steps,
            r.wall_time_s,
            p.value.unwrap_or(f64::NAN),
            100.0 * e
        ),
        (Ok(r), None) => println!(
            "{:<6} {:<30} {:>7} {:>7} particles: no full swing in {} steps",
            p.case, p.label, p.resolution, r.particles, r.steps
        ),
        (Err(e), _) => println!("{:<6} {:<30} {:>7} failed: {e}", p.case, p.label, p.resolution),
    }
    points.push(p);
}

fn write_table(path: &Path, points: &[Point]) -> Result<(), Box<dyn std::error::Error>> {
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            let (particles, steps, dt, wall, drift) = match &p.run {
                Ok(r) => (
                    r.particles.to_string(),
                    r.steps.to_string(),
                    format!("{:e}", r.dt_s),
                    format!("{:.4}", r.wall_time_s),
                    format!("{:e}", r.energy_drift),
                ),
                Err(_) => Default::default(),
            };
            let fmt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:e}"));
            vec![
                p.case.into(),
                p.key.clone(),
                p.resolution.replace(' ', ""),
                particles,
                steps,
                dt,
                wall,
                fmt(p.value),
                format!("{}", p.reference),
                fmt(p.error()),
                drift,
                match &p.run {
                    Ok(_) if p.value.is_some() => "ok".into(),
                    Ok(_) => "no full swing".into(),
                    Err(e) => format!("\"{}\"", e.replace('"', "'")),
                },
            ]
        })
        .collect();
    write_text_csv(
        path,
        &[
            "case",
            "formulation",
            "resolution",
            "particles",
            "steps",
            "dt_s",
            "wall_time_s",
            "value",
            "reference",
            "relative_error",
            "energy_drift",
            "status",
        ],
        &rows,
    )
}

fn chart(out: &Path, case: &str, points: &[Point]) -> Result<(), Box<dyn std::error::Error>> {
    let mut series: Vec<Series> = Vec::new();
    let mut labels: Vec<&str> = Vec::new();
    for p in points.iter().filter(|p| p.case == case) {
        if !labels.contains(&p.label.as_str()) {
            labels.push(&p.label);
        }
    }
    for label in labels {
        let pts: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.case == case && p.label == label)
            .filter_map(|p| Some((p.run.as_ref().ok()?.wall_time_s, p.error()?)))
            .collect();
        if !pts.is_empty() {
            series.push(Series::line(label, pts).with_markers());
        }
    }
    if series.is_empty() {
        return Err(format!("{case}: no formulation gave a result to chart").into());
    }
    let (title, y) = match case {
        "plate" => (
            "Oscillating plate: period error against cost",
            "|T / 0.2552 s - 1|",
        ),
        _ => (
            "Koyna dam on a rigid base: frequency error against cost",
            "|f1 / 3.069 Hz - 1|",
        ),
    };
    let chart = LineChart {
        title: title.into(),
        x: Axis::log("wall time (s)"),
        y: Axis::log(y),
        series,
    };
    chart.write_png(&out.join(format!("{case}_error_vs_time.png")), (900, 600))?;
    chart.write_svg(&out.join(format!("{case}_error_vs_time.svg")), (900, 600))?;
    Ok(())
}
