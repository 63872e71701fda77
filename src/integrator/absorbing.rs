//! Lysmer–Kuhlemeyer dashpots on a truncated domain's boundary, and the
//! free field their side dashpots may follow.

use crate::particles::Particles;
use glam::DVec2;

/// Viscous boundary (Lysmer & Kuhlemeyer 1969) that absorbs waves leaving
/// a truncated domain: tractions `-ρ c_p v_n` and `-ρ c_s v_s` on the
/// velocity relative to the ground, over each boundary particle's length.
#[derive(Debug, Clone, PartialEq)]
pub struct AbsorbingBoundary {
    /// Boundary particles.
    pub particles: Vec<usize>,
    /// Outward unit normal at each.
    pub normals: Vec<DVec2>,
    /// Boundary length each represents (m).
    pub length: Vec<f64>,
    /// Density (kg/m³), P- and S-wave speeds (m/s) of the material.
    pub density: f64,
    /// P-wave speed (m/s).
    pub p_wave_speed: f64,
    /// S-wave speed (m/s).
    pub s_wave_speed: f64,
    /// Where the dashpots on the sides (normals along ±x) take the motion
    /// of the free field of a vertically incident wave as their ground
    /// instead of `v_g` itself (`None`: every dashpot acts on `v − v_g`).
    pub free_field: Option<FreeField>,
}

/// The one-dimensional free field of a layer between a bottom at
/// `bottom_y` (m), where the ground motion `v_g(t)` enters as an incident
/// wave of half its amplitude, and a free surface at `surface_y` (m),
/// which reflects it: at height `y`, `½ v_g(t − (y − y_b)/c) +
/// ½ v_g(t − (2 y_s − y_b − y)/c)`, with `c` the P-wave speed for the
/// vertical component and the S-wave speed for the horizontal one. The
/// down-going wave leaves through the bottom. Dashpots on the sides that
/// act on the velocity relative to it let a vertically incident wave pass
/// them as if the rock went on (the free field's stress is not applied).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeField {
    /// Height of the free surface (m).
    pub surface_y: f64,
    /// Height of the bottom, where the wave enters (m).
    pub bottom_y: f64,
}

impl FreeField {
    /// The free field's velocity (m/s) at height `y` (m) and time `t` (s)
    /// for the ground velocity `v_g` and wave speeds `c_p`, `c_s` (m/s).
    pub fn velocity(
        &self,
        v_g: &dyn Fn(f64) -> DVec2,
        y: f64,
        t: f64,
        c_p: f64,
        c_s: f64,
    ) -> DVec2 {
        let up = y - self.bottom_y;
        let down = 2.0 * self.surface_y - self.bottom_y - y;
        // Nothing arrives before the motion starts.
        let v = |t: f64| if t < 0.0 { DVec2::ZERO } else { v_g(t) };
        let at = |c: f64| (v(t - up / c) + v(t - down / c)) * 0.5;
        DVec2::new(at(c_s).x, at(c_p).y)
    }
}

impl AbsorbingBoundary {
    /// Dashpots on the sides and bottom of a block of `particles` (those
    /// for which `member` holds) spanning `x_min..x_max` (m) above
    /// `y_min` (m): every such particle within `dx / 2` (m) of the left,
    /// right or bottom edge, with the outward normal of that edge and its
    /// share of the edge's length, `min(dx, 2 V / dx)` for a particle of
    /// area `V` (m²): `dx` for a lattice site on the edge (half a cell),
    /// `dx / 2` on each edge for a corner site (a quarter cell). A corner
    /// sits on two edges, once for each. For a material of density
    /// `density` (kg/m³) and wave speeds `p_wave_speed`, `s_wave_speed`
    /// (m/s). The dashpots act on the
    /// velocity relative to the prescribed ground motion `v_g`, so that
    /// on the bottom the traction `ρ c (v_g − v)` brings in an incident
    /// wave of half the ground motion (a free surface above doubles it
    /// back to `v_g`) and lets the waves coming down leave.
    #[allow(clippy::too_many_arguments)]
    pub fn block_sides_and_bottom(
        particles: &Particles,
        member: impl Fn(usize) -> bool,
        x_min: f64,
        x_max: f64,
        y_min: f64,
        dx: f64,
        density: f64,
        p_wave_speed: f64,
        s_wave_speed: f64,
    ) -> Self {
        let mut b = Self {
            particles: Vec::new(),
            normals: Vec::new(),
            length: Vec::new(),
            density,
            p_wave_speed,
            s_wave_speed,
            free_field: None,
        };
        for (i, x) in particles.position.iter().enumerate() {
            if !member(i) {
                continue;
            }
            for (on, n) in [
                (x.x < x_min + 0.5 * dx, DVec2::NEG_X),
                (x.x > x_max - 0.5 * dx, DVec2::X),
                (x.y < y_min + 0.5 * dx, DVec2::NEG_Y),
            ] {
                if on {
                    b.particles.push(i);
                    b.normals.push(n);
                    b.length.push((2.0 * particles.volume[i] / dx).min(dx));
                }
            }
        }
        b
    }
}
