//! The cubic B-spline kernel (Monaghan & Lattanzio 1985), the seed paper's.

use super::{Dimension, Kernel};
use crate::error::{require_positive, Result};
use serde::{Deserialize, Serialize};

/// Cubic B-spline with support `2h`:
/// `W = α (1 - 1.5 q² + 0.75 q³)` for `q = r/h < 1`,
/// `W = α 0.25 (2 - q)³` for `1 ≤ q < 2`, zero beyond;
/// `α = 2/(3h)`, `10/(7π h²)`, `1/(π h³)` in 1D, 2D, 3D.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CubicSpline {
    h: f64,
    inv_h: f64,
    norm: f64,
    dimension: Dimension,
}

impl CubicSpline {
    /// A cubic spline of smoothing length `h` (m) normalised in `dimension`.
    pub fn new(h: f64, dimension: Dimension) -> Result<Self> {
        require_positive("h", h)?;
        let norm = match dimension {
            Dimension::One => 2.0 / (3.0 * h),
            Dimension::Two => 10.0 / (7.0 * std::f64::consts::PI * h * h),
            Dimension::Three => 1.0 / (std::f64::consts::PI * h * h * h),
        };
        Ok(Self {
            h,
            inv_h: 1.0 / h,
            norm,
            dimension,
        })
    }

    /// The dimension the kernel is normalised for.
    pub fn dimension(&self) -> Dimension {
        self.dimension
    }
}

impl Kernel for CubicSpline {
    #[inline]
    fn smoothing_length(&self) -> f64 {
        self.h
    }

    #[inline]
    fn support_radius(&self) -> f64 {
        2.0 * self.h
    }

    #[inline]
    fn value(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 1.0 {
            self.norm * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            self.norm * 0.25 * t * t * t
        } else {
            0.0
        }
    }

    #[inline]
    fn derivative(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 1.0 {
            self.norm * self.inv_h * (-3.0 * q + 2.25 * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            -self.norm * self.inv_h * 0.75 * t * t
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::tests_common::check_kernel;

    #[test]
    fn normalised_compact_and_consistent_in_every_dimension() {
        for dim in [Dimension::One, Dimension::Two, Dimension::Three] {
            for h in [0.45, 1.0, 2.6e-3] {
                check_kernel(&CubicSpline::new(h, dim).unwrap(), dim);
            }
        }
    }

    #[test]
    fn rejects_bad_h() {
        assert!(CubicSpline::new(0.0, Dimension::Two).is_err());
        assert!(CubicSpline::new(f64::NAN, Dimension::Two).is_err());
    }
}
