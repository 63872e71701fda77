//! Recorded accelerograms: PEER NGA `.AT2` and two-column text/CSV files.

use super::{GroundMotion, G};
use crate::error::{require_positive, Error, Result};
use crate::loads::PrescribedMotion;
use glam::DVec2;
use std::path::Path;

/// One component of ground acceleration sampled at a uniform step,
/// baseline-corrected so that the ground velocity and displacement return
/// to zero at the end, and integrated exactly for piecewise-linear
/// acceleration.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    name: String,
    dt: f64,
    acc: Vec<f64>,
    vel: Vec<f64>,
    disp: Vec<f64>,
    direction: DVec2,
    synthetic: bool,
}

fn parse_error(path: &str, line: usize, message: impl Into<String>) -> Error {
    Error::Io {
        path: path.to_string(),
        message: format!("line {line}: {}", message.into()),
    }
}

impl Record {
    /// A record from samples of acceleration (m/s²) at step `dt` (s),
    /// acting along `direction` (normalised), baseline-corrected.
    pub fn from_samples(
        name: &str,
        dt: f64,
        acceleration: Vec<f64>,
        direction: DVec2,
    ) -> Result<Self> {
        require_positive("record time step", dt)?;
        if acceleration.len() < 2 {
            return Err(Error::invalid(
                "record",
                acceleration.len(),
                "needs at least 2 samples",
            ));
        }
        if let Some(k) = acceleration.iter().position(|a| !a.is_finite()) {
            return Err(Error::invalid("record sample", k, "is not finite"));
        }
        let dir = direction.try_normalize().ok_or_else(|| {
            Error::invalid("direction", format!("{direction:?}"), "must be non-zero")
        })?;
        let mut r = Self {
            name: name.into(),
            dt,
            acc: acceleration,
            vel: Vec::new(),
            disp: Vec::new(),
            direction: dir,
            synthetic: false,
        };
        r.baseline_correct();
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(&r.acc) && finite(&r.vel) && finite(&r.disp)) {
            return Err(Error::invalid(
                "record",
                name,
                format!(
                    "its baseline correction is not finite ({} samples at dt = {dt:e} s): \
                     the step or the values are out of range",
                    r.acc.len()
                ),
            ));
        }
        Ok(r)
    }

    /// Reads a PEER NGA `.AT2` file: four header lines, the fourth with the
    /// sample count and step as `NPTS= 5990, DT= .0050 SEC` or
    /// `5990 0.0050 NPTS, DT`, then the samples in g, several per line.
    pub fn read_at2(path: &Path, direction: DVec2) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| crate::error::io_error(path, e))?;
        Self::parse_at2(&path.display().to_string(), &bytes, direction)
    }

    /// Parses the contents of a PEER NGA `.AT2` file (see
    /// [`Self::read_at2`]); `name` labels the record and its errors. The
    /// text may start with a UTF-8 byte-order mark, and text that is not
    /// UTF-8 is read as Latin-1 (header lines are free text).
    pub fn parse_at2(name: &str, contents: &[u8], direction: DVec2) -> Result<Self> {
        let (dt, acc) = parse_at2(&decode(contents), name)?;
        Self::from_samples_in_g(name, dt, acc, direction)
    }

    /// Reads two columns, time (s) and acceleration (g), separated by
    /// commas, semicolons or white space; lines starting with `#` or `%`,
    /// blank lines and a non-numeric header line are skipped. Times must
    /// increase; the record is resampled at the smallest step it has.
    pub fn read_two_column(path: &Path, direction: DVec2) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| crate::error::io_error(path, e))?;
        Self::parse_two_column(&path.display().to_string(), &bytes, direction)
    }

    /// Parses the contents of a two-column file (see
    /// [`Self::read_two_column`]); `name` labels the record and its errors.
    /// A byte-order mark and Latin-1 text are accepted as for
    /// [`Self::parse_at2`].
    pub fn parse_two_column(name: &str, contents: &[u8], direction: DVec2) -> Result<Self> {
        let (dt, acc) = parse_two_column(&decode(contents), name)?;
        Self::from_samples_in_g(name, dt, acc, direction)
    }

    /// [`Self::from_samples`] from samples in g, refusing any that is not
    /// finite in m/s².
    fn from_samples_in_g(name: &str, dt: f64, acc: Vec<f64>, direction: DVec2) -> Result<Self> {
        let acc: Vec<f64> = acc.into_iter().map(|a| a * G).collect();
        if let Some(k) = acc.iter().position(|a| !a.is_finite()) {
            return Err(Error::Io {
                path: name.to_string(),
                message: format!("sample {k} is too large to be an acceleration in g"),
            });
        }
        Self::from_samples(name, dt, acc, direction).map_err(|e| match e {
            Error::Io { .. } => e,
            other => Error::Io {
                path: name.to_string(),
                message: other.to_string(),
            },
        })
    }

    /// Marks the record as synthetic (for labels).
    pub(crate) fn mark_synthetic(mut self) -> Self {
        self.synthetic = true;
        self
    }

    /// Scales the acceleration so that its largest magnitude is `peak`
    /// (m/s²), keeping the baseline correction.
    pub fn scaled_to_peak(mut self, peak: f64) -> Result<Self> {
        require_positive("peak acceleration", peak)?;
        let m = self.peak_acceleration();
        if m <= 0.0 {
            return Err(Error::invalid(
                "record",
                &self.name,
                "is zero everywhere; it cannot be scaled",
            ));
        }
        let f = peak / m;
        for v in [&mut self.acc, &mut self.vel, &mut self.disp] {
            v.iter_mut().for_each(|x| *x *= f);
        }
        Ok(self)
    }

    /// Largest |acceleration| (m/s²).
    pub fn peak_acceleration(&self) -> f64 {
        self.acc.iter().fold(0.0, |m, a| m.max(a.abs()))
    }

    /// Sample step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Samples of acceleration (m/s²).
    pub fn samples(&self) -> &[f64] {
        &self.acc
    }

    /// Ground velocity and displacement at the end (m/s, m): zero to
    /// round-off after the baseline correction.
    pub fn final_velocity_displacement(&self) -> (f64, f64) {
        (
            *self.vel.last().unwrap_or(&0.0),
            *self.disp.last().unwrap_or(&0.0),
        )
    }

    /// Subtracts `c0 + c1 t` from the acceleration so that velocity and
    /// displacement both end at zero, then integrates.
    fn baseline_correct(&mut self) {
        let n = self.acc.len();
        let t_end = (n - 1) as f64 * self.dt;
        // Velocity and displacement at the end caused by a unit constant
        // and a unit ramp, and by the record itself (trapezoid-exact for
        // piecewise-linear acceleration).
        let (v, u) = integrate(&self.acc, self.dt);
        let (v_end, u_end) = (v[n - 1], u[n - 1]);
        let (v0, u0) = (t_end, 0.5 * t_end * t_end);
        let (v1, u1) = (0.5 * t_end * t_end, t_end.powi(3) / 6.0);
        let det = v0 * u1 - v1 * u0;
        let c0 = (v_end * u1 - v1 * u_end) / det;
        let c1 = (v0 * u_end - u0 * v_end) / det;
        for (k, a) in self.acc.iter_mut().enumerate() {
            *a -= c0 + c1 * k as f64 * self.dt;
        }
        let (v, u) = integrate(&self.acc, self.dt);
        self.vel = v;
        self.disp = u;
    }

    fn locate(&self, t: f64) -> Option<(usize, f64)> {
        if t <= 0.0 {
            return None;
        }
        // In floating point first: `t / dt` may exceed any index.
        let k = (t / self.dt).floor();
        if k + 1.0 >= self.acc.len() as f64 || k.is_nan() {
            return None;
        }
        let k = k as usize;
        Some((k, t - k as f64 * self.dt))
    }

    fn scalar_acc(&self, t: f64) -> f64 {
        match self.locate(t) {
            Some((k, tau)) => self.acc[k] + (self.acc[k + 1] - self.acc[k]) * tau / self.dt,
            None => 0.0,
        }
    }

    fn scalar_vel(&self, t: f64) -> f64 {
        match self.locate(t) {
            Some((k, tau)) => {
                let j = (self.acc[k + 1] - self.acc[k]) / self.dt;
                self.vel[k] + self.acc[k] * tau + 0.5 * j * tau * tau
            }
            None if t <= 0.0 => 0.0,
            None => *self.vel.last().unwrap_or(&0.0),
        }
    }

    fn scalar_disp(&self, t: f64) -> f64 {
        match self.locate(t) {
            Some((k, tau)) => {
                let j = (self.acc[k + 1] - self.acc[k]) / self.dt;
                self.disp[k]
                    + self.vel[k] * tau
                    + 0.5 * self.acc[k] * tau * tau
                    + j * tau.powi(3) / 6.0
            }
            None if t <= 0.0 => 0.0,
            None => {
                let t_end = (self.acc.len() - 1) as f64 * self.dt;
                *self.disp.last().unwrap_or(&0.0) + *self.vel.last().unwrap_or(&0.0) * (t - t_end)
            }
        }
    }
}

/// Exact integrals of a piecewise-linear signal from rest.
fn integrate(acc: &[f64], dt: f64) -> (Vec<f64>, Vec<f64>) {
    let n = acc.len();
    let (mut v, mut u) = (vec![0.0; n], vec![0.0; n]);
    for k in 1..n {
        v[k] = v[k - 1] + 0.5 * (acc[k - 1] + acc[k]) * dt;
        u[k] = u[k - 1] + v[k - 1] * dt + (2.0 * acc[k - 1] + acc[k]) * dt * dt / 6.0;
    }
    (v, u)
}

/// The most samples a two-column record may gain by resampling at its
/// smallest step, as a multiple of the samples in the file.
pub const MAX_RESAMPLING: usize = 64;

/// Text of a record file: UTF-8 without its byte-order mark, or, where the
/// bytes are not UTF-8, Latin-1 (one character per byte).
fn decode(bytes: &[u8]) -> String {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(s) => s.to_string(),
        Err(_) => bytes.iter().map(|&b| char::from(b)).collect(),
    }
}

fn parse_at2(text: &str, name: &str) -> Result<(f64, Vec<f64>)> {
    let lines: Vec<&str> = text.lines().collect();
    if lines.len() < 4 {
        return Err(parse_error(
            name,
            lines.len(),
            "an AT2 file has four header lines before the samples",
        ));
    }
    let header = lines[3];
    let upper = header.to_ascii_uppercase();
    let numbers: Vec<f64> = upper
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+' || c == 'E'))
        .filter_map(|s| s.trim_matches('E').parse::<f64>().ok())
        .collect();
    let (npts, dt) = if upper.contains("NPTS=") || upper.contains("NPTS =") {
        // `NPTS=  5990, DT=   .0050 SEC`
        let after = |key: &str| -> Option<f64> {
            let i = upper.find(key)? + key.len();
            upper[i..]
                .trim_start_matches(|c: char| c == '=' || c.is_whitespace())
                .split(|c: char| c == ',' || c.is_whitespace())
                .next()?
                .parse()
                .ok()
        };
        (after("NPTS"), after("DT"))
    } else if upper.contains("NPTS") && numbers.len() >= 2 {
        // `5990    0.0050    NPTS, DT`
        (Some(numbers[0]), Some(numbers[1]))
    } else {
        (None, None)
    };
    let (npts, dt) = match (npts, dt) {
        (Some(n), Some(d))
            if n >= 1.0
                && n.fract() == 0.0
                && n <= usize::MAX as f64
                && d.is_finite()
                && d > 0.0 =>
        {
            (n as usize, d)
        }
        _ => {
            return Err(parse_error(
                name,
                4,
                format!("expected `NPTS= N, DT= STEP SEC` or `N STEP NPTS, DT`, found `{header}`"),
            ))
        }
    };
    // Each sample takes at least two bytes of text: never reserve more
    // than the file can hold, whatever its header announces.
    let mut acc = Vec::with_capacity(npts.min(text.len() / 2 + 1));
    for (k, line) in lines.iter().enumerate().skip(4) {
        for word in line.split_whitespace() {
            let v: f64 = word
                .parse()
                .map_err(|_| parse_error(name, k + 1, format!("`{word}` is not a number")))?;
            if !v.is_finite() {
                return Err(parse_error(name, k + 1, format!("`{word}` is not finite")));
            }
            acc.push(v);
        }
    }
    if acc.len() != npts {
        return Err(parse_error(
            name,
            lines.len(),
            format!(
                "the header announces NPTS = {npts} samples but the file holds {}",
                acc.len()
            ),
        ));
    }
    Ok((dt, acc))
}

fn parse_two_column(text: &str, name: &str) -> Result<(f64, Vec<f64>)> {
    let mut t = Vec::new();
    let mut a = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let s = line.trim();
        if s.is_empty() || s.starts_with('#') || s.starts_with('%') {
            continue;
        }
        let cols: Vec<&str> = s
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|c| !c.is_empty())
            .collect();
        let parsed: Vec<Option<f64>> = cols.iter().map(|c| c.parse().ok()).collect();
        if t.is_empty() && a.is_empty() && parsed.iter().all(|p| p.is_none()) {
            continue; // a header line
        }
        if cols.len() != 2 {
            return Err(parse_error(
                name,
                k + 1,
                format!(
                    "expected 2 columns (time s, acceleration g), found {}",
                    cols.len()
                ),
            ));
        }
        let (Some(ti), Some(ai)) = (parsed[0], parsed[1]) else {
            return Err(parse_error(
                name,
                k + 1,
                format!("`{s}` is not two numbers"),
            ));
        };
        if !(ti.is_finite() && ai.is_finite()) {
            return Err(parse_error(name, k + 1, "values must be finite"));
        }
        if let Some(&prev) = t.last() {
            if ti <= prev {
                return Err(parse_error(
                    name,
                    k + 1,
                    format!("time {ti} s does not increase (previous {prev} s)"),
                ));
            }
        }
        t.push(ti);
        a.push(ai);
    }
    if t.len() < 2 {
        return Err(parse_error(
            name,
            text.lines().count(),
            "fewer than 2 samples",
        ));
    }
    let dt = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let span = t[t.len() - 1] - t[0];
    let n = (span / dt).round() + 1.0;
    // Resampling at the smallest step may add samples, but not more than
    // `MAX_RESAMPLING` times what the file holds.
    let cap = (MAX_RESAMPLING * t.len()) as f64;
    if !(n.is_finite() && n <= cap) {
        return Err(parse_error(
            name,
            text.lines().count(),
            format!(
                "resampling {} samples over {span} s at their smallest step {dt:e} s would \
                 make {n:.3e} samples (more than {MAX_RESAMPLING} times the file's): \
                 resample the record uniformly first",
                t.len()
            ),
        ));
    }
    let n = n as usize;
    // Linear resampling at the smallest step, from the first time.
    let mut out = Vec::with_capacity(n);
    let mut j = 0;
    for k in 0..n {
        let tk = t[0] + k as f64 * dt;
        while j + 1 < t.len() - 1 && t[j + 1] < tk {
            j += 1;
        }
        let s = ((tk - t[j]) / (t[j + 1] - t[j])).clamp(0.0, 1.0);
        out.push(a[j] + (a[j + 1] - a[j]) * s);
    }
    Ok((dt, out))
}

impl PrescribedMotion for Record {
    fn displacement(&self, t: f64) -> DVec2 {
        self.direction * self.scalar_disp(t)
    }
    fn velocity(&self, t: f64) -> DVec2 {
        self.direction * self.scalar_vel(t)
    }
    fn acceleration(&self, t: f64) -> DVec2 {
        self.direction * self.scalar_acc(t)
    }
}

impl GroundMotion for Record {
    fn describe(&self) -> String {
        let kind = if self.synthetic {
            "SYNTHETIC record"
        } else {
            "record"
        };
        format!(
            "{kind} {} ({} samples at {} s, peak {:.3} g)",
            self.name,
            self.acc.len(),
            self.dt,
            self.peak_acceleration() / G
        )
    }
    fn is_synthetic(&self) -> bool {
        self.synthetic
    }
    fn duration(&self) -> f64 {
        (self.acc.len() - 1) as f64 * self.dt
    }
}

/// A horizontal and a vertical component applied together.
#[derive(Debug, Clone)]
pub struct TwoComponent<H, V> {
    /// Horizontal component.
    pub horizontal: H,
    /// Vertical component.
    pub vertical: V,
}

impl<H: GroundMotion, V: GroundMotion> PrescribedMotion for TwoComponent<H, V> {
    fn displacement(&self, t: f64) -> DVec2 {
        self.horizontal.displacement(t) + self.vertical.displacement(t)
    }
    fn velocity(&self, t: f64) -> DVec2 {
        self.horizontal.velocity(t) + self.vertical.velocity(t)
    }
    fn acceleration(&self, t: f64) -> DVec2 {
        self.horizontal.acceleration(t) + self.vertical.acceleration(t)
    }
}

impl<H: GroundMotion, V: GroundMotion> GroundMotion for TwoComponent<H, V> {
    fn describe(&self) -> String {
        format!(
            "horizontal: {}; vertical: {}",
            self.horizontal.describe(),
            self.vertical.describe()
        )
    }
    fn is_synthetic(&self) -> bool {
        self.horizontal.is_synthetic() || self.vertical.is_synthetic()
    }
    fn duration(&self) -> f64 {
        self.horizontal.duration().max(self.vertical.duration())
    }
}
