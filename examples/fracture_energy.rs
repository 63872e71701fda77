//! The 1D crack-band bar (docs/validation.md, "Cases with known answers"): a 10 m concrete bar of N = 20,
//! 40, 80 particles in series, one 1 % weaker, pulled apart
//! quasi-statically. Prints and writes to `summary.json` the dissipated
//! energy over `G_f A` for Kurumatani's and Oliver's laws next to
//! crack-band theory, with a chart of the softening curves.
//!
//! Run: `cargo run --release --example fracture_energy`

#[path = "common/mod.rs"]
mod common;

use serde::Serialize;
use sph_fracture::damage::{FractureMaterial, Kurumatani, Oliver};
use sph_fracture::output::{ensure_dir, write_json, Axis, LineChart, Series};
use sph_fracture::scenes::pull_bar;
use std::path::PathBuf;

/// The 1D crack-band bar: dissipated energy over G_f A against crack-band theory.
#[derive(clap::Parser)]
#[command(name = "fracture_energy")]
struct Cli {
    /// Output folder.
    #[arg(long, default_value = "out/fracture_energy")]
    out: PathBuf,
    /// Fewer bar resolutions.
    #[arg(long)]
    quick: bool,
}

#[derive(Serialize)]
struct Row {
    law: String,
    particles: usize,
    band_width_m: f64,
    ratio: f64,
    theory: f64,
    relative_error: f64,
}

#[derive(Serialize)]
struct Summary {
    bar_length_m: f64,
    characteristic_length_m: f64,
    material: FractureMaterial,
    rows: Vec<Row>,
    unregularised_oliver: Vec<(usize, f64)>,
}

fn main() {
    common::main_with(run);
}

fn run(a: Cli) -> Result<(), Box<dyn std::error::Error>> {
    let (quick, out) = (a.quick, a.out);
    ensure_dir(&out)?;
    let m = FractureMaterial::koyna_concrete();
    let length = 10.0;
    let lch = m.characteristic_length();
    let ns: &[usize] = if quick { &[20, 40] } else { &[20, 40, 80] };
    let mut rows = Vec::new();
    let mut curves = Vec::new();
    println!("1D bar, {length} m of the seed's concrete (ℓ_ch = {lch:.3} m), dissipated energy / (G_f A):");
    println!(
        "{:>10} {:>4} {:>8} {:>9} {:>9} {:>8}",
        "law", "N", "dx (m)", "measured", "theory", "error"
    );
    for &n in ns {
        let k = pull_bar(m, Kurumatani::new, n, length, None)?;
        let o = pull_bar(m, Oliver::new, n, length, None)?;
        for (name, r, theory) in [
            ("kurumatani", &k, 1.0 + k.band_width / (2.0 * lch)),
            ("oliver", &o, 1.0),
        ] {
            println!(
                "{name:>10} {n:>4} {:>8.4} {:>9.4} {theory:>9.4} {:>+7.2}%",
                r.band_width,
                r.ratio,
                100.0 * (r.ratio / theory - 1.0)
            );
            rows.push(Row {
                law: name.into(),
                particles: n,
                band_width_m: r.band_width,
                ratio: r.ratio,
                theory,
                relative_error: r.ratio / theory - 1.0,
            });
            curves.push(Series::line(
                &format!("{name}, N = {n}"),
                r.curve.iter().map(|(u, s)| (u * 1e3, s / 1e6)).collect(),
            ));
        }
    }
    let unreg: Vec<(usize, f64)> = ns
        .iter()
        .map(|&n| {
            Ok((
                n,
                pull_bar(m, Oliver::new, n, length, Some(length / 20.0))?.ratio,
            ))
        })
        .collect::<sph_fracture::Result<_>>()?;
    println!(
        "without regularisation (band width fixed at 0.5 m), Oliver: {unreg:?} — falls as 1/N"
    );
    let chart = LineChart {
        title: "Bar stress against elongation".into(),
        x: Axis::linear("elongation (mm)"),
        y: Axis::linear("stress (MPa)"),
        series: curves,
    };
    chart.write_png(&out.join("softening.png"), (900, 550))?;
    chart.write_svg(&out.join("softening.svg"), (900, 550))?;
    let ratio_chart = LineChart {
        title: "Dissipated energy / (G_f A) against particles".into(),
        x: Axis::log("particles N"),
        y: Axis::linear("dissipated / G_f A"),
        series: ["kurumatani", "oliver"]
            .iter()
            .map(|law| {
                Series::line(
                    law,
                    rows.iter()
                        .filter(|r| r.law == *law)
                        .map(|r| (r.particles as f64, r.ratio))
                        .collect(),
                )
                .with_markers()
            })
            .chain(std::iter::once(
                Series::line(
                    "oliver, unregularised",
                    unreg.iter().map(|(n, r)| (*n as f64, *r)).collect(),
                )
                .with_markers(),
            ))
            .collect(),
    };
    ratio_chart.write_png(&out.join("energy_ratio.png"), (800, 500))?;
    ratio_chart.write_svg(&out.join("energy_ratio.svg"), (800, 500))?;
    write_json(
        &out.join("summary.json"),
        &Summary {
            bar_length_m: length,
            characteristic_length_m: lch,
            material: m,
            rows,
            unregularised_oliver: unreg,
        },
    )?;
    println!("wrote {}", out.display());
    Ok(())
}
