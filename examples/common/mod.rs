//! Small helpers shared by the examples: running a command line parsed by
//! clap, and progress on stderr with indicatif.

#![allow(dead_code)]

use glam::DVec2;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sph_fracture::integrator::TimeIntegrator;
use sph_fracture::output::{PointField, PvdSeries};
use sph_fracture::prelude::*;
use sph_fracture::Simulation;
use std::time::Instant;

/// Parses the command line into `A` (clap prints `--help` and refuses
/// unknown flags, missing values and a flag given as a value), runs `body`,
/// and ends the process as in [`exit_on_error`].
pub fn main_with<A: clap::Parser>(body: impl FnOnce(A) -> Result<(), Box<dyn std::error::Error>>) {
    exit_on_error(body(A::parse()));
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
/// one, region id, velocity (m/s) and, where the formulation has a kernel
/// correction, its gain `correction_gain` (its largest singular value:
/// about 1 in whole material, large where a particle is nearly cut).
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
    let gain: Option<Vec<f64>> = s
        .formulation()
        .kernel_corrections()
        .map(|b| b.iter().map(|&m| largest_singular_value(m)).collect());
    let mut fields = vec![
        PointField::Scalar("damage", d),
        PointField::Scalar("sigma_1_pa", &s1),
        PointField::Scalar("sigma_2_pa", &s2),
        PointField::Vector("sigma_1_direction", &dir1),
        PointField::Scalar("region", &region),
        PointField::Vector("velocity", &p.velocity),
    ];
    if let Some(g) = &gain {
        fields.push(PointField::Scalar("correction_gain", g));
    }
    series.write_frame(s.time(), &p.position, &fields)?;
    Ok(())
}

/// Progress of a run on stderr: an indicatif bar (fraction of the
/// simulated time, simulated time, steps per second, time left) when stderr
/// is a terminal; otherwise one plain line after the first second and then
/// every [`PLAIN_EVERY_S`] seconds, so that a log file stays readable.
pub struct Progress {
    bar: ProgressBar,
    start: Instant,
    last_line: Option<Instant>,
    label: String,
    total: f64,
    /// The simulated time (s) and step count at which this timing began
    /// (not zero for a resumed run).
    from: (f64, u64),
}

/// Seconds between two plain progress lines when stderr is not a terminal.
pub const PLAIN_EVERY_S: f64 = 10.0;

/// Resolution of the bar: thousandths of the run.
const BAR_LENGTH: u64 = 1000;

impl Progress {
    /// Starts timing a run of `total` simulated seconds.
    pub fn new(label: &str, total: f64) -> Self {
        let bar =
            ProgressBar::with_draw_target(Some(BAR_LENGTH), ProgressDrawTarget::stderr_with_hz(4));
        let style =
            ProgressStyle::with_template("{prefix} [{bar:30}] {percent:>3}%  {msg}  ETA {eta}")
                .expect("the template is valid")
                .progress_chars("#>-");
        bar.set_style(style);
        bar.set_prefix(label.to_string());
        Self {
            bar,
            start: Instant::now(),
            last_line: None,
            label: label.into(),
            total,
            from: (0.0, 0),
        }
    }

    /// The same bar for a run that resumes at `done` simulated seconds
    /// after `steps` steps: its rate and time left count only what this
    /// process runs.
    pub fn resuming_at(self, done: f64, steps: u64) -> Self {
        let frac = (done / self.total).clamp(0.0, 1.0);
        self.bar.set_position((frac * BAR_LENGTH as f64) as u64);
        self.bar.reset_eta();
        Self {
            from: (done, steps),
            ..self
        }
    }

    /// Starts a spinner for a phase of unknown length (the relaxation under
    /// gravity); [`Self::message`] updates it.
    pub fn spinner(label: &str) -> Self {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr_with_hz(4));
        let style = ProgressStyle::with_template("{prefix} {spinner} {msg}")
            .expect("the template is valid");
        bar.set_style(style);
        bar.set_prefix(label.to_string());
        Self {
            bar,
            start: Instant::now(),
            last_line: None,
            label: label.into(),
            total: f64::NAN,
            from: (0.0, 0),
        }
    }

    /// Whether a plain line is due (stderr not a terminal).
    fn plain_line_due(&mut self) -> bool {
        if !self.bar.is_hidden() {
            return false;
        }
        let now = Instant::now();
        let due = match self.last_line {
            None => now.duration_since(self.start).as_secs_f64() >= 1.0,
            Some(last) => now.duration_since(last).as_secs_f64() >= PLAIN_EVERY_S,
        };
        if due {
            self.last_line = Some(now);
        }
        due
    }

    /// Shows `text` next to the spinner (or as a plain line when due).
    pub fn message(&mut self, text: String) {
        if self.plain_line_due() {
            eprintln!("{}: {text}", self.label);
        }
        self.bar.set_message(text);
        self.bar.tick();
    }

    /// Reports `done` simulated seconds after `steps` steps.
    pub fn update(&mut self, done: f64, steps: u64) {
        let elapsed = self.start.elapsed().as_secs_f64();
        let frac = (done / self.total).clamp(0.0, 1.0);
        let (rate, eta) = rate_and_time_left(elapsed, self.from, (done, steps), self.total);
        let text = format!("t = {done:.4} s  {rate:.0} steps/s");
        if self.plain_line_due() {
            eprintln!(
                "{}: {:5.1} %  {text}  ETA {}",
                self.label,
                100.0 * frac,
                format_duration(eta)
            );
        }
        self.bar.set_message(text);
        self.bar.set_position((frac * BAR_LENGTH as f64) as u64);
    }

    /// Clears the bar and returns the wall time (s).
    pub fn finish(&self) -> f64 {
        self.bar.finish_and_clear();
        self.start.elapsed().as_secs_f64()
    }
}

/// Steps per second and wall seconds left of a run of `total` simulated
/// seconds that went from `from` to `now` (simulated s, steps) in
/// `elapsed` wall seconds; the time left is NaN before any progress.
fn rate_and_time_left(elapsed: f64, from: (f64, u64), now: (f64, u64), total: f64) -> (f64, f64) {
    let elapsed = elapsed.max(1e-9);
    let rate = now.1.saturating_sub(from.1) as f64 / elapsed;
    let done = now.0 - from.0;
    let left = if done > 0.0 {
        elapsed * (total - now.0).max(0.0) / done
    } else {
        f64::NAN
    };
    (rate, left)
}

/// The largest singular value of `m`: how much it stretches a vector at
/// most.
pub fn largest_singular_value(m: glam::DMat2) -> f64 {
    let frob = m.x_axis.length_squared() + m.y_axis.length_squared();
    let det = m.determinant();
    (0.5 * (frob + (frob * frob - 4.0 * det * det).max(0.0).sqrt())).sqrt()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fresh_run_is_timed_from_its_start() {
        // 1 000 steps and 1 of 10 simulated seconds in 10 s of wall time.
        let (rate, left) = rate_and_time_left(10.0, (0.0, 0), (1.0, 1000), 10.0);
        assert_eq!(rate, 100.0);
        assert_eq!(left, 90.0);
    }

    #[test]
    fn a_resumed_run_counts_only_what_it_ran() {
        // Resumed at 5 s after 50 000 steps; 1 000 steps and 0.1 s later,
        // 10 s of wall time on: 100 steps/s and 49 s of simulated time
        // left at 0.1 s per 10 s.
        let (rate, left) = rate_and_time_left(10.0, (5.0, 50_000), (5.1, 51_000), 10.0);
        assert_eq!(rate, 100.0);
        assert!((left - 490.0).abs() < 1e-9, "{left}");
        assert!(rate_and_time_left(1.0, (5.0, 50_000), (5.0, 50_000), 10.0)
            .1
            .is_nan());
    }

    #[test]
    fn the_largest_singular_value_is_the_largest_stretch() {
        use glam::DMat2;
        let d = DMat2::from_diagonal(DVec2::new(0.5, -3.0));
        assert!((largest_singular_value(d) - 3.0).abs() < 1e-12);
        // A rotation does not change it.
        let r = DMat2::from_angle(0.7);
        assert!((largest_singular_value(r * d * r.transpose()) - 3.0).abs() < 1e-12);
        // The correction of a particle with one nearly cut direction.
        let weak = DMat2::from_cols(DVec2::new(0.6, 0.0), DVec2::new(0.0, 5e-4));
        assert!((largest_singular_value(weak.inverse()) - 2000.0).abs() < 1e-9);
        assert!((largest_singular_value(DMat2::IDENTITY) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn durations_read_as_hours_minutes_or_seconds() {
        assert_eq!(format_duration(3720.0), "1h02m");
        assert_eq!(format_duration(185.0), "3m05s");
        assert_eq!(format_duration(12.0), "12s");
        assert_eq!(format_duration(f64::NAN), "--");
    }
}
