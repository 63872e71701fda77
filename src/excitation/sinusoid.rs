//! Harmonic base shaking.

use super::{GroundMotion, G};
use crate::error::{require_positive, Result};
use crate::loads::PrescribedMotion;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Harmonic ground acceleration `a(t) = A sin(2π t / T)` along a direction,
/// starting at rest: velocity `A T/(2π) (1 - cos)`, so the ground drifts at
/// the mean velocity `A T/(2π)` — as on a shaking table driven in
/// acceleration. Use [`Sinusoid::centred`] for a motion whose velocity
/// oscillates about zero.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sinusoid {
    /// Peak acceleration (m/s²) and direction.
    pub amplitude: DVec2,
    /// Period (s).
    pub period: f64,
    /// Duration (s); the ground stops accelerating after it.
    pub duration: f64,
    /// Subtract the mean velocity, so the ground oscillates about its
    /// initial position.
    pub centred: bool,
}

impl Sinusoid {
    /// Horizontal shaking of `peak_g` (in g) and period `period` (s) for
    /// `duration` (s), starting from rest.
    pub fn horizontal(peak_g: f64, period: f64, duration: f64) -> Result<Self> {
        require_positive("period", period)?;
        require_positive("duration", duration)?;
        Ok(Self {
            amplitude: DVec2::new(peak_g * G, 0.0),
            period,
            duration,
            centred: false,
        })
    }

    /// The Niwa & Clough shaking-table test as the seed paper runs it:
    /// 0.1 g horizontal, period 0.3 s, 10 s, from rest.
    pub fn niwa() -> Self {
        Self {
            amplitude: DVec2::new(0.1 * G, 0.0),
            period: 0.3,
            duration: 10.0,
            centred: false,
        }
    }

    /// The same motion with its mean velocity removed (it then starts with
    /// velocity `-A T / 2π`).
    pub fn centred(mut self) -> Self {
        self.centred = true;
        self
    }

    fn omega(&self) -> f64 {
        std::f64::consts::TAU / self.period
    }
}

impl PrescribedMotion for Sinusoid {
    fn acceleration(&self, t: f64) -> DVec2 {
        if t < 0.0 || t > self.duration {
            return DVec2::ZERO;
        }
        self.amplitude * (self.omega() * t).sin()
    }

    fn velocity(&self, t: f64) -> DVec2 {
        let w = self.omega();
        let t = t.clamp(0.0, self.duration);
        let v = self.amplitude * ((1.0 - (w * t).cos()) / w);
        if self.centred {
            v - self.amplitude / w
        } else {
            v
        }
    }

    fn displacement(&self, t: f64) -> DVec2 {
        let w = self.omega();
        let tc = t.clamp(0.0, self.duration);
        let u = self.amplitude * ((tc - (w * tc).sin() / w) / w);
        let mean_v = self.amplitude / w;
        let after = (t - tc).max(0.0);
        if self.centred {
            // Centred: u = -A/w² sin(wt); the velocity -A/w cos(wt).
            u - mean_v * tc + self.velocity(self.duration) * after
        } else {
            u + self.velocity(self.duration) * after
        }
    }
}

impl GroundMotion for Sinusoid {
    fn describe(&self) -> String {
        format!(
            "sinusoid {:.3} g, period {} s, {} s",
            self.amplitude.length() / G,
            self.period,
            self.duration
        )
    }

    fn is_synthetic(&self) -> bool {
        false
    }

    fn duration(&self) -> f64 {
        self.duration
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_are_consistent_and_centred() {
        for s in [Sinusoid::niwa(), Sinusoid::niwa().centred()] {
            check(&s);
        }
        let c = Sinusoid::niwa().centred();
        assert!(c.displacement(3.0).length() < 1e-12);
        let r = Sinusoid::niwa();
        assert_eq!(r.velocity(0.0), DVec2::ZERO);
        assert_eq!(r.displacement(0.0), DVec2::ZERO);
    }

    fn check(s: &Sinusoid) {
        let e = 1e-6;
        for t in [0.01, 0.2, 1.37, 5.0] {
            let v = (s.displacement(t + e) - s.displacement(t - e)) / (2.0 * e);
            let a = (s.velocity(t + e) - s.velocity(t - e)) / (2.0 * e);
            assert!((v - s.velocity(t)).length() < 1e-7, "t {t}");
            assert!((a - s.acceleration(t)).length() < 1e-5, "t {t}");
        }
        assert!((s.acceleration(0.075).x - 0.1 * G).abs() < 1e-12);
    }
}
