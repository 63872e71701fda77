//! Deterministic synthetic accelerograms: filtered noise under an envelope.

use super::{Record, TwoComponent, G};
use crate::error::{require_positive, Error, Result};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// How to generate one synthetic component (docs/physics.md §8): white noise
/// through a Kanai–Tajimi filter (ground frequency `omega_g`, damping
/// `zeta_g`), times a Jennings envelope rising as `(t/t1)²`, flat to `t2`,
/// then `exp(-decay (t - t2))`; baseline-corrected, then scaled to
/// `peak_g`. The same `seed` always gives the same record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SyntheticSpec {
    /// Peak ground acceleration (g).
    pub peak_g: f64,
    /// Duration (s).
    pub duration: f64,
    /// Sample step (s).
    pub dt: f64,
    /// Kanai–Tajimi ground frequency (rad/s).
    pub omega_g: f64,
    /// Kanai–Tajimi ground damping ratio.
    pub zeta_g: f64,
    /// End of the rise (s).
    pub t1: f64,
    /// End of the strong phase (s).
    pub t2: f64,
    /// Decay rate after `t2` (1/s).
    pub decay: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl SyntheticSpec {
    /// A firm-ground record of `duration` s scaled to `peak_g`: `ω_g = 15
    /// rad/s`, `ζ_g = 0.6`, envelope `t1 = 0.15 T`, `t2 = 0.55 T`, decaying to
    /// 5 % at the end, 200 samples per second.
    pub fn firm_ground(peak_g: f64, duration: f64, seed: u64) -> Self {
        let (t1, t2) = (0.15 * duration, 0.55 * duration);
        Self {
            peak_g,
            duration,
            dt: 0.005,
            omega_g: 15.0,
            zeta_g: 0.6,
            t1,
            t2,
            decay: (1.0f64 / 0.05).ln() / (duration - t2),
            seed,
        }
    }

    fn validate(&self) -> Result<()> {
        require_positive("peak_g", self.peak_g)?;
        require_positive("duration", self.duration)?;
        require_positive("dt", self.dt)?;
        require_positive("omega_g", self.omega_g)?;
        require_positive("zeta_g", self.zeta_g)?;
        require_positive("t1", self.t1)?;
        require_positive("decay", self.decay)?;
        if !(self.t1 <= self.t2 && self.t2 <= self.duration) {
            return Err(Error::invalid(
                "t2",
                self.t2,
                format!(
                    "the envelope needs t1 ({}) <= t2 <= duration ({})",
                    self.t1, self.duration
                ),
            ));
        }
        if self.dt * 20.0 > std::f64::consts::TAU / self.omega_g {
            return Err(Error::invalid(
                "dt",
                self.dt,
                "must resolve the ground period with 20 samples",
            ));
        }
        Ok(())
    }

    fn envelope(&self, t: f64) -> f64 {
        if t < self.t1 {
            (t / self.t1).powi(2)
        } else if t <= self.t2 {
            1.0
        } else {
            (-self.decay * (t - self.t2)).exp()
        }
    }

    /// Generates the component along `direction`.
    pub fn generate(&self, direction: DVec2) -> Result<Record> {
        self.validate()?;
        let n = (self.duration / self.dt).round() as usize + 1;
        let mut rng = crate::random::SplitMix64(self.seed);
        let (w, z) = (self.omega_g, self.zeta_g);
        let (mut x, mut v) = (0.0_f64, 0.0_f64);
        let mut acc = Vec::with_capacity(n);
        // Noise held constant over a step; the filter advanced by RK4.
        let rhs = |x: f64, v: f64, f: f64| (v, -2.0 * z * w * v - w * w * x - f);
        for k in 0..n {
            let t = k as f64 * self.dt;
            acc.push(self.envelope(t) * (2.0 * z * w * v + w * w * x));
            let f = rng.normal() / self.dt.sqrt();
            let h = self.dt;
            let (k1x, k1v) = rhs(x, v, f);
            let (k2x, k2v) = rhs(x + 0.5 * h * k1x, v + 0.5 * h * k1v, f);
            let (k3x, k3v) = rhs(x + 0.5 * h * k2x, v + 0.5 * h * k2v, f);
            let (k4x, k4v) = rhs(x + h * k3x, v + h * k3v, f);
            x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        let name = format!(
            "Kanai-Tajimi noise (omega_g {} rad/s, zeta_g {}, seed {}), peak {} g, {} s",
            self.omega_g, self.zeta_g, self.seed, self.peak_g, self.duration
        );
        Ok(Record::from_samples(&name, self.dt, acc, direction)?
            .scaled_to_peak(self.peak_g * G)?
            .mark_synthetic())
    }
}

/// Ready-made synthetic records.
#[derive(Debug, Clone, Copy)]
pub struct SyntheticRecord;

impl SyntheticRecord {
    /// A synthetic stand-in for the Koyna 11 December 1967 record: 10 s,
    /// 0.474 g horizontal and 0.312 g vertical (the widely quoted peaks),
    /// firm ground. No public digital copy of the real record is available
    /// here; outputs made with this one must say it is synthetic.
    pub fn koyna_1967(seed: u64) -> Result<TwoComponent<Record, Record>> {
        Ok(TwoComponent {
            horizontal: SyntheticSpec::firm_ground(0.474, 10.0, seed).generate(DVec2::X)?,
            vertical: SyntheticSpec::firm_ground(0.312, 10.0, seed.wrapping_add(0x9E37_79B9))
                .generate(DVec2::Y)?,
        })
    }
}
