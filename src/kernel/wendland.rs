//! The Wendland C2 kernel (Wendland 1995; Dehnen & Aly 2012 normalisation).

use super::{Dimension, Kernel};
use crate::error::{require_positive, Result};
use serde::{Deserialize, Serialize};

/// Wendland C2 with support `2h` (`q = r/h`, `s = q/2`):
/// 1D `W = 5/(8h) (1 - s)³ (1 + 3s)`;
/// 2D `W = 7/(4π h²) (1 - s)⁴ (1 + 4s)`;
/// 3D `W = 21/(16π h³) (1 - s)⁴ (1 + 4s)`.
/// Positive Fourier transform: no pairing instability with many neighbours.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WendlandC2 {
    h: f64,
    inv_h: f64,
    norm: f64,
    dimension: Dimension,
}

impl WendlandC2 {
    /// A Wendland C2 kernel of smoothing length `h` (m) normalised in
    /// `dimension`.
    pub fn new(h: f64, dimension: Dimension) -> Result<Self> {
        require_positive("h", h)?;
        let pi = std::f64::consts::PI;
        let norm = match dimension {
            Dimension::One => 5.0 / (8.0 * h),
            Dimension::Two => 7.0 / (4.0 * pi * h * h),
            Dimension::Three => 21.0 / (16.0 * pi * h * h * h),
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

impl Kernel for WendlandC2 {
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
        let s = 0.5 * r * self.inv_h;
        if s >= 1.0 {
            return 0.0;
        }
        let t = 1.0 - s;
        match self.dimension {
            Dimension::One => self.norm * t * t * t * (1.0 + 3.0 * s),
            _ => self.norm * t * t * t * t * (1.0 + 4.0 * s),
        }
    }

    #[inline]
    fn derivative(&self, r: f64) -> f64 {
        let s = 0.5 * r * self.inv_h;
        if s >= 1.0 {
            return 0.0;
        }
        let t = 1.0 - s;
        // d/ds of the polynomial, times ds/dr = 1/(2h).
        let dpoly = match self.dimension {
            Dimension::One => -12.0 * s * t * t,
            _ => -20.0 * s * t * t * t,
        };
        self.norm * dpoly * 0.5 * self.inv_h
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
                check_kernel(&WendlandC2::new(h, dim).unwrap(), dim);
            }
        }
    }
}
