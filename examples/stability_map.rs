//! Where leapfrog fails, for each formulation: a free block with energy in
//! its highest modes, stepped at multiples of the predicted stable step and
//! with stiffness damping β from none to ζ = 2 at the highest frequency.
//! Writes `stability_map.csv` (every trial), `critical_step.csv` (the
//! largest stable step found by bisection) and a chart of it against ζ,
//! next to the prediction, as PNG and SVG.
//!
//! Run: `cargo run --release --example stability_map` (`--help`).

#[macro_use]
#[path = "common/mod.rs"]
mod common;

use common::write_text_csv;
use sph_fracture::formulation::FormulationSpec;
use sph_fracture::output::{ensure_dir, Axis, LineChart, Series};
use sph_fracture::scenes::StabilityProbe;
use std::path::PathBuf;

/// Where leapfrog fails, for each formulation, against the predicted stable step.
#[derive(clap::Parser)]
#[command(name = "stability_map")]
struct Cli {
    /// Output folder.
    #[arg(long, default_value = "out/stability_map")]
    out: PathBuf,
    /// Fewer damping levels and factors.
    #[arg(long)]
    quick: bool,
}

/// Trials and bisections of one run.
#[derive(Default)]
struct Map {
    trials: Vec<Vec<String>>,
    critical: Vec<Vec<String>>,
    /// Per formulation: label and points (ζ, Δt* / (2/ω_max)).
    curves: Vec<(String, Vec<(f64, f64)>)>,
}

fn main() {
    common::main_with(run);
}

fn run(a: Cli) -> Result<(), Box<dyn std::error::Error>> {
    let (quick, out) = (a.quick, a.out);
    ensure_dir(&out)?;
    let zetas: &[f64] = if quick {
        &[0.0, 0.5]
    } else {
        &[0.0, 0.1, 0.25, 0.5, 1.0, 2.0]
    };
    let factors: &[f64] = if quick {
        &[0.9, 2.0]
    } else {
        &[0.5, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0]
    };
    let mut map = Map::default();
    println!("free block 16 x 12, rock, 400 leapfrog steps per trial");
    println!(
        "{:<30} {:>6} {:>11} {:>11} {:>13} {:>13}",
        "formulation", "zeta", "limit (s)", "dt* (s)", "dt*/limit", "dt*/(2/w)"
    );
    for_each_formulation!(one, zetas, factors, &mut map);
    write_text_csv(
        &out.join("stability_map.csv"),
        &[
            "formulation",
            "zeta",
            "beta_s",
            "dt_over_limit",
            "dt_s",
            "stable",
        ],
        &map.trials,
    )?;
    write_text_csv(
        &out.join("critical_step.csv"),
        &[
            "formulation",
            "zeta",
            "beta_s",
            "predicted_limit_s",
            "critical_dt_s",
            "critical_over_predicted",
            "critical_over_undamped",
            "predicted_over_undamped",
        ],
        &map.critical,
    )?;
    let mut series: Vec<Series> = Vec::new();
    for (label, undamped) in &map.curves {
        series.push(Series::line(label, undamped.clone()).with_markers());
    }
    let theory: Vec<(f64, f64)> = (0..=40)
        .map(|k| {
            let z = zetas.last().copied().unwrap_or(1.0) * k as f64 / 40.0;
            (z, (1.0 + z * z).sqrt() - z)
        })
        .collect();
    series.push(Series::line(
        "predicted, from beta alone: sqrt(1+z^2) - z",
        theory,
    ));
    let chart = LineChart {
        title: "Largest stable leapfrog step against stiffness damping".into(),
        x: Axis::linear("damping ratio at the highest frequency, zeta = beta w_max / 2"),
        y: Axis::linear("largest stable dt / (2 / w_max)"),
        series,
    };
    chart.write_png(&out.join("critical_step.png"), (900, 600))?;
    chart.write_svg(&out.join("critical_step.svg"), (900, 600))?;
    println!("wrote {}", out.display());
    Ok(())
}

fn one<Fs: FormulationSpec>(
    key: &str,
    label: &str,
    spec: Fs,
    h_ratio: f64,
    zetas: &[f64],
    factors: &[f64],
    map: &mut Map,
) -> Result<(), Box<dyn std::error::Error>> {
    let probe = StabilityProbe::rock_block(h_ratio);
    let omega = probe.predicted(spec.clone(), 0.0)?.omega_max;
    let mut undamped_pts = Vec::new();
    for &zeta in zetas {
        let beta = 2.0 * zeta / omega;
        for &f in factors {
            let t = probe.trial(spec.clone(), beta, f)?;
            map.trials.push(vec![
                key.into(),
                format!("{zeta}"),
                format!("{beta:e}"),
                format!("{f}"),
                format!("{:e}", t.dt),
                format!("{}", t.stable),
            ]);
        }
        let limit = probe.predicted(spec.clone(), beta)?;
        let c = probe.critical_factor(spec.clone(), beta, 0.3, 4.0, 0.005)?;
        let undamped = 2.0 / omega;
        println!(
            "{label:<30} {zeta:>6.2} {:>11.3e} {:>11.3e} {:>13.3} {:>13.3}",
            limit.limit,
            c * limit.limit,
            c,
            c * limit.limit / undamped
        );
        map.critical.push(vec![
            key.into(),
            format!("{zeta}"),
            format!("{beta:e}"),
            format!("{:e}", limit.limit),
            format!("{:e}", c * limit.limit),
            format!("{c}"),
            format!("{}", c * limit.limit / undamped),
            format!("{}", limit.limit / undamped),
        ]);
        undamped_pts.push((zeta, c * limit.limit / undamped));
    }
    map.curves.push((label.into(), undamped_pts));
    Ok(())
}
