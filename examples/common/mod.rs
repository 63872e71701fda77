//! Small helpers shared by the examples: argument parsing and a progress
//! line on stderr.

#![allow(dead_code)]

use glam::DVec2;
use sph_fracture::formulation::Formulation;
use sph_fracture::integrator::TimeIntegrator;
use sph_fracture::output::{PointField, PvdSeries};
use sph_fracture::Simulation;
use std::io::Write;
use std::time::Instant;

/// Runs `body` with the command line, or prints `help` for `--help`; an
/// error ends the process as in [`exit_on_error`].
pub fn main_with(help: &str, body: impl FnOnce(Args) -> Result<(), Box<dyn std::error::Error>>) {
    let mut args = Args::from_env();
    if args.flag("help") {
        println!("{help}");
        return;
    }
    exit_on_error(body(args));
}

/// Ends the process with the error on stderr and exit status 1, or
/// returns normally.
pub fn exit_on_error(result: Result<(), Box<dyn std::error::Error>>) {
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// Writes one VTK frame of a fracturing scene: damage (zero without a
/// damage law), principal stresses (Pa), the unit direction of the larger
/// one, region id and velocity (m/s).
pub fn write_fracture_frame<F: Formulation, I: TimeIntegrator>(
    series: &mut PvdSeries,
    s: &Simulation<F, I>,
) -> sph_fracture::Result<()> {
    let p = s.particles();
    let zero = vec![0.0; p.len()];
    let d = s.formulation().damage().map_or(&zero, |d| &d.damage);
    let principal: Vec<_> = s.stress().iter().map(|t| t.principal()).collect();
    let s1: Vec<f64> = principal.iter().map(|q| q.max).collect();
    let s2: Vec<f64> = principal.iter().map(|q| q.min).collect();
    let dir1: Vec<DVec2> = principal.iter().map(|q| q.max_direction()).collect();
    let region: Vec<f64> = p.region.iter().map(|r| *r as f64).collect();
    series.write_frame(
        s.time(),
        &p.position,
        &[
            PointField::Scalar("damage", d),
            PointField::Scalar("sigma_1_pa", &s1),
            PointField::Scalar("sigma_2_pa", &s2),
            PointField::Vector("sigma_1_direction", &dir1),
            PointField::Scalar("region", &region),
            PointField::Vector("velocity", &p.velocity),
        ],
    )?;
    Ok(())
}

/// Command-line arguments as `--name value` pairs and `--flag`s.
pub struct Args {
    items: Vec<String>,
    used: Vec<bool>,
}

impl Args {
    /// Reads the process arguments.
    pub fn from_env() -> Self {
        let items: Vec<String> = std::env::args().skip(1).collect();
        let used = vec![false; items.len()];
        Self { items, used }
    }

    /// True if `--name` is present.
    pub fn flag(&mut self, name: &str) -> bool {
        let key = format!("--{name}");
        match self.items.iter().position(|a| *a == key) {
            Some(k) => {
                self.used[k] = true;
                true
            }
            None => false,
        }
    }

    /// The value after `--name`, parsed, or `default`.
    pub fn value<T: std::str::FromStr>(&mut self, name: &str, default: T) -> Result<T, String>
    where
        T::Err: std::fmt::Display,
    {
        match self.text(name)? {
            Some(s) => s.parse().map_err(|e| format!("--{name} {s}: {e}")),
            None => Ok(default),
        }
    }

    /// The raw text after `--name`, if given.
    pub fn text(&mut self, name: &str) -> Result<Option<String>, String> {
        let key = format!("--{name}");
        match self.items.iter().position(|a| *a == key) {
            Some(k) => {
                self.used[k] = true;
                let v = self
                    .items
                    .get(k + 1)
                    .ok_or_else(|| format!("--{name} needs a value"))?;
                self.used[k + 1] = true;
                Ok(Some(v.clone()))
            }
            None => Ok(None),
        }
    }

    /// Fails on any argument no call asked for.
    pub fn finish(&self) -> Result<(), String> {
        match self.items.iter().zip(&self.used).find(|(_, u)| !**u) {
            Some((a, _)) => Err(format!("unknown argument `{a}` (try --help)")),
            None => Ok(()),
        }
    }
}

/// A one-line progress report on stderr: percentage, steps per second and
/// the estimated time left. Redrawn at most every half second.
pub struct Progress {
    start: Instant,
    last: Instant,
    label: String,
}

impl Progress {
    /// Starts timing.
    pub fn new(label: &str) -> Self {
        let now = Instant::now();
        Self {
            start: now,
            last: now,
            label: label.into(),
        }
    }

    /// Reports `done` of `total` simulated seconds after `steps` steps.
    pub fn update(&mut self, done: f64, total: f64, steps: u64) {
        let now = Instant::now();
        if now.duration_since(self.last).as_secs_f64() < 0.5 && done < total {
            return;
        }
        self.last = now;
        let elapsed = now.duration_since(self.start).as_secs_f64();
        let frac = (done / total).clamp(0.0, 1.0);
        let eta = if frac > 0.0 {
            elapsed * (1.0 - frac) / frac
        } else {
            f64::NAN
        };
        let width = 30;
        let filled = (frac * width as f64) as usize;
        eprint!(
            "\r{} [{}{}] {:5.1}%  t = {:.4} s  {:.0} steps/s  ETA {}   ",
            self.label,
            "#".repeat(filled),
            "-".repeat(width - filled),
            100.0 * frac,
            done,
            steps as f64 / elapsed.max(1e-9),
            format_duration(eta)
        );
        let _ = std::io::stderr().flush();
    }

    /// Ends the line and returns the wall time (s).
    pub fn finish(&self) -> f64 {
        eprintln!();
        self.start.elapsed().as_secs_f64()
    }
}

/// `1h02m`, `3m05s` or `12s`.
pub fn format_duration(s: f64) -> String {
    if !s.is_finite() {
        return "--".into();
    }
    let s = s.round() as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
}

/// Calls `$run(key, label, spec, h_ratio, args...)?` for each formulation
/// the comparisons chart: the seed's updated-Lagrangian scheme (h = 0.9 dx),
/// updated-Lagrangian with artificial stress (Gray et al.), the same with
/// kernel correction, and total-Lagrangian (h = 1.3 dx).
#[allow(unused_macros)]
macro_rules! for_each_formulation {
    ($run:ident $(, $arg:expr)*) => {{
        use sph_fracture::formulation::{TotalLagrangian, UpdatedLagrangian};
        $run("ul-seed", "UL, seed", UpdatedLagrangian::seed(), 0.9 $(, $arg)*)?;
        $run("ul-stress", "UL + artificial stress", UpdatedLagrangian::gray(), 1.3 $(, $arg)*)?;
        $run(
            "ul-corrected",
            "UL + AS + kernel correction",
            UpdatedLagrangian::gray().with_kernel_correction(),
            1.3
            $(, $arg)*
        )?;
        $run("tl", "TL (St Venant-Kirchhoff)", TotalLagrangian::st_venant_kirchhoff(), 1.3 $(, $arg)*)?;
    }};
}

/// Writes a CSV file of text cells (numbers already formatted).
pub fn write_text_csv(
    path: &std::path::Path,
    header: &[&str],
    rows: &[Vec<String>],
) -> Result<(), Box<dyn std::error::Error>> {
    let mut text = header.join(",");
    text.push('\n');
    for r in rows {
        text.push_str(&r.join(","));
        text.push('\n');
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()).into())
}
