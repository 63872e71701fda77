//! Two elastic rings colliding (Swegle 1995; Gray, Monaghan & Swift 2001):
//! the stability test where the tensile instability shows.

use crate::error::{require_positive, Result};
use crate::material::ElasticMaterial;
use crate::particles::{ParticleFlags, ParticleInit, Particles};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// The colliding-rings case (docs/validation.md, "Cases with known answers").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CollidingRings {
    /// Inner radius (m).
    pub inner_radius: f64,
    /// Outer radius (m).
    pub outer_radius: f64,
    /// Distance between the centres (m).
    pub centre_distance: f64,
    /// Material.
    pub material: ElasticMaterial,
    /// Speed of each ring towards the other, as a fraction of
    /// `c0 = sqrt(K/ρ)`.
    pub speed_factor: f64,
    /// Particle spacing (m).
    pub dx: f64,
}

impl CollidingRings {
    /// docs/validation.md, "Cases with known answers": `r = 0.03–0.04 m`, centres 0.082 m apart,
    /// `E = 1e7 Pa`, `ν = 0.3975`, `ρ = 1 kg/m³`, `±0.059 c0`, spacing `dx`.
    pub fn gray(dx: f64) -> Self {
        Self {
            inner_radius: 0.03,
            outer_radius: 0.04,
            centre_distance: 0.082,
            material: ElasticMaterial {
                young_modulus: 1e7,
                poisson_ratio: 0.3975,
                density: 1.0,
            },
            speed_factor: 0.059,
            dx,
        }
    }

    /// Speed of each ring (m/s).
    pub fn speed(&self) -> f64 {
        self.speed_factor * (self.material.bulk_modulus() / self.material.density).sqrt()
    }

    /// Time (s) at which the rings first touch.
    pub fn contact_time(&self) -> f64 {
        (self.centre_distance - 2.0 * self.outer_radius) / (2.0 * self.speed())
    }

    /// The particles: lattice nodes with `r_in ≤ r ≤ r_out` from each
    /// centre, volume `dx²`; region 0 is the left ring (moving right),
    /// region 1 the right one.
    pub fn particles(&self) -> Result<Particles> {
        self.material.validate()?;
        require_positive("dx", self.dx)?;
        let n = (self.outer_radius / self.dx).ceil() as i64;
        let v = self.speed();
        let mut p = Particles::new();
        for (region, sign) in [(0u32, -1.0), (1u32, 1.0)] {
            let centre = DVec2::new(sign * 0.5 * self.centre_distance, 0.0);
            for j in -n..=n {
                for i in -n..=n {
                    let d = DVec2::new(i as f64, j as f64) * self.dx;
                    let r = d.length();
                    if r >= self.inner_radius - 1e-12 && r <= self.outer_radius + 1e-12 {
                        p.push(ParticleInit {
                            position: centre + d,
                            velocity: DVec2::new(-sign * v, 0.0),
                            volume: self.dx * self.dx,
                            density: self.material.density,
                            region,
                            flags: ParticleFlags::NONE,
                        });
                    }
                }
            }
        }
        Ok(p)
    }
}

/// Number of clusters of particles linked by distances below `link` (m):
/// one per intact body; more when a body has torn or fragmented.
pub fn count_clusters(positions: &[DVec2], link: f64) -> Result<usize> {
    let labels = cluster_labels(positions, link)?;
    Ok(labels.iter().enumerate().filter(|(i, &l)| *i == l).count())
}

/// The cluster of each particle, for clusters of particles linked by
/// distances below `link` (m): `labels[i]` is the lowest index in `i`'s
/// cluster.
pub fn cluster_labels(positions: &[DVec2], link: f64) -> Result<Vec<usize>> {
    use crate::neighbour::{CellGrid, NeighbourList, NeighbourSearch};
    let mut list = NeighbourList::default();
    CellGrid::new().search(positions, link, &mut list)?;
    let n = positions.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for i in 0..n {
        for &j in list.neighbours(i) {
            let (a, b) = (find(&mut parent, i), find(&mut parent, j as usize));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    Ok((0..n).map(|i| find(&mut parent, i)).collect())
}
