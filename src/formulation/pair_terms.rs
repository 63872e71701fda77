//! Pair terms shared by the formulations: Monaghan's artificial viscosity
//! and the Monaghan–Gray artificial stress.

use crate::error::{Error, Result};
use crate::tensor::SymTensor2;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Monaghan artificial viscosity, active between approaching particles:
/// `Π_ij = (-α c̄ μ + β μ²) / ρ̄` with `μ = h v_ij·x_ij / (r² + 0.01 h²)`.
/// The seed paper's `η1 = 1, η2 = 2` are `alpha` and `beta`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArtificialViscosity {
    /// Linear coefficient `α` (dimensionless).
    pub alpha: f64,
    /// Quadratic coefficient `β` (dimensionless).
    pub beta: f64,
}

impl ArtificialViscosity {
    /// The seed paper's coefficients, `η1 = 1`, `η2 = 2`.
    pub fn seed() -> Self {
        Self {
            alpha: 1.0,
            beta: 2.0,
        }
    }

    /// Checks that both coefficients are finite and non-negative.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("viscosity alpha", self.alpha),
            ("viscosity beta", self.beta),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(name, v, "must be finite and non-negative"));
            }
        }
        Ok(())
    }

    /// `Π_ij` (m²/s² per kg/m³, i.e. the unit of `σ/ρ²`), zero for receding
    /// pairs.
    #[inline]
    pub fn pi(&self, v_ij: DVec2, x_ij: DVec2, h: f64, c_mean: f64, rho_mean: f64) -> f64 {
        let vx = v_ij.dot(x_ij);
        if vx >= 0.0 {
            return 0.0;
        }
        // μ = h v·x / q with q = r² + 0.01 h²; Π = (-α c μ + β μ²) / ρ̄,
        // written over one common denominator (one division, not two).
        let q = x_ij.length_squared() + 0.01 * h * h;
        let hv = h * vx;
        hv * (self.beta * hv - self.alpha * c_mean * q) / (q * q * rho_mean)
    }

    /// [`Self::pi`] with `v·x`, `r²` and the numerator's difference each
    /// rounded once (fused multiply–adds), as the lane passes of both
    /// formulations compute it (the unit tests' reference); the same units.
    #[cfg(test)]
    pub(crate) fn pi_fused(
        &self,
        v_ij: DVec2,
        x_ij: DVec2,
        h: f64,
        c_mean: f64,
        rho_mean: f64,
    ) -> f64 {
        let vx = v_ij.x.mul_add(x_ij.x, v_ij.y * x_ij.y);
        if vx >= 0.0 {
            return 0.0;
        }
        let q = x_ij.x.mul_add(x_ij.x, x_ij.y * x_ij.y) + 0.01 * h * h;
        let hv = h * vx;
        hv * self.beta.mul_add(hv, -(self.alpha * c_mean * q)) / (q * q * rho_mean)
    }
}

/// Artificial stress against the tensile instability (Monaghan 2000, Gray,
/// Monaghan & Swift 2001): a repulsive pair term `f^n (R_i + R_j)` with
/// `f = W(r) / W(dx)`, where `R` is `-ε σ_aa / ρ²` along each tensile
/// principal direction of the stress and zero along compressive ones.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArtificialStress {
    /// Strength `ε` (dimensionless), 0.3 in the literature.
    pub epsilon: f64,
    /// Exponent `n` of the pair factor, 4 in the literature.
    pub exponent: i32,
}

impl Default for ArtificialStress {
    fn default() -> Self {
        Self {
            epsilon: 0.3,
            exponent: 4,
        }
    }
}

impl ArtificialStress {
    /// Checks `ε ≥ 0` and `n ≥ 1`.
    pub fn validate(&self) -> Result<()> {
        if !(self.epsilon.is_finite() && self.epsilon >= 0.0) {
            return Err(Error::invalid(
                "artificial stress epsilon",
                self.epsilon,
                "must be finite and non-negative",
            ));
        }
        if self.exponent < 1 {
            return Err(Error::invalid(
                "artificial stress exponent",
                self.exponent,
                "must be at least 1",
            ));
        }
        Ok(())
    }

    /// The particle term `R` (unit of `σ/ρ²`) for stress `sigma` (Pa) at
    /// density `rho` (kg/m³): eigen-decompose the in-plane stress, keep
    /// `-ε σ_aa / ρ²` for the tensile principal values, rotate back.
    #[inline]
    pub fn particle_term(&self, sigma: &SymTensor2, rho: f64) -> SymTensor2 {
        let k = -self.epsilon / (rho * rho);
        sigma.map_principal(|s| if s > 0.0 { k * s } else { 0.0 }, 0.0)
    }

    /// The pair factor `f^n = (W(r) / W(dx))^n`, given `W(r)` and
    /// `1 / W(dx)`.
    #[inline]
    pub fn pair_factor(&self, w: f64, inv_w_dx: f64) -> f64 {
        let f = w * inv_w_dx;
        if self.exponent == 4 {
            let f2 = f * f;
            f2 * f2
        } else {
            f.powi(self.exponent)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viscosity_acts_only_on_approach() {
        let av = ArtificialViscosity::seed();
        let x = DVec2::new(1.0, 0.0);
        assert_eq!(av.pi(DVec2::new(1.0, 0.0), x, 1.0, 10.0, 1.0), 0.0);
        let pi = av.pi(DVec2::new(-1.0, 0.0), x, 1.0, 10.0, 1.0);
        let mu = -1.0 / 1.01;
        assert!((pi - (10.0 * -mu + 2.0 * mu * mu)).abs() < 1e-12);
    }

    #[test]
    fn artificial_stress_only_on_tensile_directions() {
        let a = ArtificialStress::default();
        // Principal stresses +2 along 30°, -5 along 120°.
        let s = SymTensor2::from_principal(2.0, -5.0, 30f64.to_radians(), 0.0);
        let r = a.particle_term(&s, 2.0);
        let p = r.principal();
        // Only the tensile value survives, as -ε σ/ρ² = -0.15, same axes.
        assert!((p.min + 0.15).abs() < 1e-12 && p.max.abs() < 1e-12);
        assert!((p.min_direction().dot(DVec2::from_angle(30f64.to_radians()))).abs() > 1.0 - 1e-12);
        let c = a.particle_term(&SymTensor2::new(-1.0, -2.0, 0.3, 0.0), 1.0);
        assert_eq!(c, SymTensor2::ZERO);
    }
}
