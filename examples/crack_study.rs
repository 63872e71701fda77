//! The crack study: a matrix of model options on the Koyna and Niwa dam
//! runs, each run a command line of `koyna_earthquake` or
//! `niwa_sinusoidal`, with one table of every option and crack measure
//! (`crack_study.csv`) and one sheet of the damage maps side by side
//! (`crack_study_sheet.png`). docs/crack_study.md explains the matrix and
//! what it found.
//!
//! Run: `cargo run --release --example crack_study` (the default matrix,
//! `examples/crack_study_matrix.json`, about an hour on one core), or
//! `-- --matrix FILE` for another one (`--help`).

#[path = "common/mod.rs"]
mod common;

#[path = "common/dam.rs"]
mod dam;

#[path = "common/dam_report.rs"]
mod dam_report;

#[path = "common/run_folder.rs"]
mod run_folder;

#[path = "common/study_matrix.rs"]
mod study_matrix;

use clap::Parser;
use sph_fracture::output::{ImageSheet, SheetPanel};
use std::path::PathBuf;
use std::time::Instant;
use study_matrix::{CrackClass, Matrix, StudyRow};

/// The default matrix, compiled in.
const DEFAULT_MATRIX: &str = include_str!("crack_study_matrix.json");

/// Runs a matrix of dam runs and tabulates their cracks.
#[derive(Parser, Debug)]
#[command(name = "crack_study")]
struct Cli {
    /// The matrix (JSON: title, common flags, runs with a label, an
    /// example and its flags); default: the built-in one
    /// (examples/crack_study_matrix.json).
    #[arg(long, value_name = "FILE")]
    matrix: Option<PathBuf>,
    /// Output folder: one folder per run (named after its label), the
    /// table and the sheet; default out/crack_study.
    #[arg(long, value_name = "DIR", default_value = "out/crack_study")]
    out: PathBuf,
    /// Run every run again, deleting its files first. Without it a run
    /// whose folder holds a completed run of the same configuration is
    /// read back, not run (so a study that stopped goes on where it
    /// stopped), and an incomplete one is run again.
    #[arg(long)]
    overwrite: bool,
    /// Run only the runs whose label contains this text (the table and the
    /// sheet then hold those).
    #[arg(long, value_name = "TEXT")]
    only: Option<String>,
    /// Every run at 2 m spacing for 0.3 s: exercises the matrix in a
    /// minute.
    #[arg(long)]
    quick: bool,
    /// Damage maps in a row of the sheet.
    #[arg(long, value_name = "N", default_value_t = 6)]
    columns: usize,
}

fn main() {
    common::exit_on_error(study(Cli::parse()));
}

fn study(cli: Cli) -> Result<(), Box<dyn std::error::Error>> {
    let text = match &cli.matrix {
        Some(p) => std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?,
        None => DEFAULT_MATRIX.to_string(),
    };
    let name = cli
        .matrix
        .as_ref()
        .map_or("the built-in matrix".into(), |p| p.display().to_string());
    let mut matrix = Matrix::parse(&text).map_err(|e| format!("{name}: {e}"))?;
    if cli.quick {
        matrix.title = format!("{} (--quick: 2 m, 0.3 s)", matrix.title);
    }
    // Every command line is checked before the first run starts.
    let mut plans = matrix.plans(&cli.out, cli.quick)?;
    if let Some(only) = &cli.only {
        plans.retain(|p| p.label.contains(only.as_str()));
        if plans.is_empty() {
            return Err(format!("no run's label contains `{only}`").into());
        }
    }
    std::fs::create_dir_all(&cli.out).map_err(|e| format!("{}: {e}", cli.out.display()))?;
    let started = Instant::now();
    let n = plans.len();
    println!("{}: {n} runs into {}", matrix.title, cli.out.display());
    let mut rows = Vec::with_capacity(n);
    for (k, plan) in plans.into_iter().enumerate() {
        let tag = format!("[{}/{n}] {}", k + 1, plan.label);
        let reused = !cli.overwrite && plan.completed_before()?;
        if reused {
            println!("{tag}: read back from {}", plan.folder.display());
        } else {
            println!("{tag}: {}", plan.command_line());
            let outcome = plan.run();
            if let Err(e) = &outcome {
                // A run that went wrong is a row of the study; one that
                // could not start is the study's error.
                if !plan.folder.join("summary.json").exists() {
                    return Err(format!("{tag}: {e}").into());
                }
                println!("{tag}: {e}");
            }
        }
        let row = StudyRow::read(&plan)?;
        println!(
            "{tag}: {}; {:.0} s of wall time; {:.0} s into the study",
            row.class.describe(),
            row.wall_time_s,
            started.elapsed().as_secs_f64()
        );
        rows.push(row);
        if run_folder::interrupted() {
            println!("interrupted: the table and the sheet hold the runs done so far");
            break;
        }
    }
    let csv = cli.out.join("crack_study.csv");
    study_matrix::write_table(&csv, &rows)?;
    let sheet = cli.out.join("crack_study_sheet.png");
    ImageSheet {
        title: format!(
            "{}: damage at the end of each run.\nN neck cut through, B base crack, \
             S vertical split, F a particle moved > 1 m; neck / base: elevations (m) \
             where the cracks meet the faces",
            matrix.title
        ),
        panels: rows
            .iter()
            .map(|r| SheetPanel {
                title: format!("{}\n{}", r.label, r.brief),
                image: r.folder.join("damage.png"),
            })
            .collect(),
        columns: cli.columns.max(1),
        panel_width: 240,
    }
    .write_png(&sheet)?;
    println!(
        "{} runs in {:.0} s; wrote {} and {}",
        rows.len(),
        started.elapsed().as_secs_f64(),
        csv.display(),
        sheet.display()
    );
    let standing = rows
        .iter()
        .filter(|r| r.class == CrackClass::PUBLISHED)
        .count();
    println!(
        "{standing} of {} runs crack like the published studies (neck cut through, a base \
         crack, no vertical split, standing)",
        rows.len()
    );
    Ok(())
}
