//! The oscillating plate of Gray, Monaghan & Swift (2001): a cantilever
//! released with the velocity profile of its first bending mode.

use crate::error::{require_positive, Result};
use crate::material::ElasticMaterial;
use crate::particles::{ParticleFlags, ParticleInit, Particles};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// How the plate's particles are laid out across its thickness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PlateLattice {
    /// Each particle is the centre of a `dx × dx` cell: `H/dx` rows that
    /// tile the plate exactly. Use it to measure convergence.
    CellCentred,
    /// PySPH's layout: particles on grid nodes including both faces
    /// (`H/dx + 1` rows), each with volume `dx²`, so the plate carries one
    /// extra row of thickness and mass. Use it to compare with PySPH.
    Nodes,
}

/// The oscillating-plate validation case (docs/validation.md, "Cases with known answers").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OscillatingPlate {
    /// Free length `L` (m).
    pub length: f64,
    /// Thickness `H` (m).
    pub thickness: f64,
    /// Material (plane strain).
    pub material: ElasticMaterial,
    /// Tip velocity factor `V_f` (dimensionless): the initial velocity scale
    /// is `V_f c0`, `c0 = sqrt(K/ρ)`.
    pub velocity_factor: f64,
    /// Particles across the thickness: `dx = H / rows`.
    pub rows: usize,
    /// Lattice layout.
    pub lattice: PlateLattice,
}

/// `kL` of the first cantilever bending mode.
pub const FIRST_MODE_KL: f64 = 1.875;

impl OscillatingPlate {
    /// docs/validation.md, "Cases with known answers": `L = 0.2 m`, `H = 0.02 m`, `ρ = 1000`, `E = 2 MPa`,
    /// `ν = 0.3975`, `V_f = 0.05`, with `rows` particles across.
    pub fn gray(rows: usize, lattice: PlateLattice) -> Self {
        Self {
            length: 0.2,
            thickness: 0.02,
            material: ElasticMaterial {
                young_modulus: 2.0e6,
                poisson_ratio: 0.3975,
                density: 1000.0,
            },
            velocity_factor: 0.05,
            rows,
            lattice,
        }
    }

    /// Particle spacing `dx = H / rows` (m).
    pub fn dx(&self) -> f64 {
        self.thickness / self.rows as f64
    }

    /// Thin-plate theory period (s): `ω² = E H² k⁴ / (12 ρ (1 - ν²))`
    /// (0.2541 s for the reference plate).
    pub fn thin_plate_period(&self) -> f64 {
        let m = &self.material;
        let k = FIRST_MODE_KL / self.length;
        let w2 = m.young_modulus * self.thickness.powi(2) * k.powi(4)
            / (12.0 * m.density * (1.0 - m.poisson_ratio.powi(2)));
        std::f64::consts::TAU / w2.sqrt()
    }

    /// Period of the 2D plane-strain continuum, from converged finite
    /// elements (docs/validation.md, "Cases with known answers"): 0.2552 s for the reference plate.
    pub const CONTINUUM_PERIOD: f64 = 0.2552;

    /// Initial velocity `v_y(x)` (m/s) of the first bending mode at distance
    /// `x` (m) from the clamp.
    pub fn initial_velocity(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        let kl = FIRST_MODE_KL;
        let k = kl / self.length;
        let (m, n) = (kl.sin() + kl.sinh(), kl.cos() + kl.cosh());
        let q = 2.0 * (kl.cos() * kl.sinh() - kl.sin() * kl.cosh());
        let c0 = (self.material.bulk_modulus() / self.material.density).sqrt();
        let kx = k * x;
        self.velocity_factor * c0 * (m * (kx.cos() - kx.cosh()) - n * (kx.sin() - kx.sinh())) / q
    }

    /// The particles: the clamp `-L/4 ≤ x < 0` is fixed, the free part moves
    /// with the first-mode velocity. Returns the particles and the index of
    /// the tip probe (the particle nearest `(L, 0)`).
    pub fn particles(&self) -> Result<(Particles, usize)> {
        self.material.validate()?;
        require_positive("length", self.length)?;
        require_positive("thickness", self.thickness)?;
        if self.rows < 2 {
            return Err(crate::Error::invalid(
                "rows",
                self.rows,
                "need at least 2 rows",
            ));
        }
        let dx = self.dx();
        let (xs, ys): (Vec<f64>, Vec<f64>) = match self.lattice {
            PlateLattice::CellCentred => {
                let nx = ((1.25 * self.length) / dx).round() as usize;
                (
                    (0..nx)
                        .map(|i| -0.25 * self.length + (i as f64 + 0.5) * dx)
                        .collect(),
                    (0..self.rows)
                        .map(|j| -0.5 * self.thickness + (j as f64 + 0.5) * dx)
                        .collect(),
                )
            }
            PlateLattice::Nodes => {
                let nx = ((1.25 * self.length) / dx).round() as usize + 1;
                (
                    (0..nx)
                        .map(|i| -0.25 * self.length + i as f64 * dx)
                        .collect(),
                    (0..=self.rows)
                        .map(|j| -0.5 * self.thickness + j as f64 * dx)
                        .collect(),
                )
            }
        };
        let mut p = Particles::with_capacity(xs.len() * ys.len());
        let tip_target = DVec2::new(self.length, 0.0);
        let mut tip = (f64::INFINITY, 0);
        for &y in &ys {
            for &x in &xs {
                let pos = DVec2::new(x, y);
                let i = p.push(ParticleInit {
                    position: pos,
                    velocity: DVec2::new(0.0, self.initial_velocity(x)),
                    volume: dx * dx,
                    density: self.material.density,
                    region: 0,
                    flags: if x < 0.0 {
                        ParticleFlags::FIXED
                    } else {
                        ParticleFlags::NONE
                    },
                });
                let d = (pos - tip_target).length_squared();
                if d < tip.0 {
                    tip = (d, i);
                }
            }
        }
        Ok((p, tip.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thin_plate_period_is_the_published_value() {
        let p = OscillatingPlate::gray(10, PlateLattice::CellCentred);
        assert!(
            (p.thin_plate_period() - 0.2541).abs() < 1e-4,
            "{}",
            p.thin_plate_period()
        );
    }

    #[test]
    fn layouts_have_the_documented_rows() {
        let (c, _) = OscillatingPlate::gray(10, PlateLattice::CellCentred)
            .particles()
            .unwrap();
        let (n, tip) = OscillatingPlate::gray(10, PlateLattice::Nodes)
            .particles()
            .unwrap();
        assert_eq!(c.len(), 125 * 10);
        assert_eq!(n.len(), 126 * 11);
        assert!((n.position[tip] - DVec2::new(0.2, 0.0)).length() < 1e-12);
        // The node lattice carries 10 % more mass per unit length.
        let per_len = |p: &Particles| p.total_mass();
        assert!((per_len(&n) / per_len(&c) - 1.1 * 126.0 / 125.0).abs() < 1e-9);
    }

    #[test]
    fn initial_velocity_is_zero_at_clamp_and_largest_at_tip() {
        let p = OscillatingPlate::gray(10, PlateLattice::CellCentred);
        assert_eq!(p.initial_velocity(0.0), 0.0);
        assert!(p.initial_velocity(0.2).abs() > p.initial_velocity(0.1).abs());
    }
}
