//! The concrete block the solvers' unit tests run on.

use super::SolverParts;
use crate::bonds::BondDamageRule;
use crate::damage::FractureMaterial;
use crate::geometry::{Lattice, Rectangle};
use crate::kernel::{CubicSpline, Dimension};
use crate::material::LinearElastic;
use crate::particles::{ParticleFlags, Particles};
use glam::DVec2;

/// Density of the block's concrete (kg/m³).
const DENSITY: f64 = 2643.0;

/// Particles of concrete on a lattice of spacing `dx` (m) filling the
/// rectangle from the origin to `corner` (m).
pub(crate) fn concrete_block(dx: f64, corner: DVec2) -> Particles {
    let block = Rectangle::new(DVec2::ZERO, corner).unwrap();
    let sites = Lattice::new(dx, DVec2::ZERO).unwrap().fill(&block).unwrap();
    let mut p = Particles::new();
    p.add_sites(&sites, DENSITY, 0, ParticleFlags::NONE)
        .unwrap();
    p
}

/// Solver parts for such a block: a cubic spline with `h = ratio · dx`,
/// plane-strain Koyna concrete, `search` and `damage`, stiffness damping
/// `beta` (s), bonds broken by the larger damage at 0.9, no pre-cut
/// crack, every particle free to damage.
pub(crate) fn concrete_parts<S, D>(
    dx: f64,
    ratio: f64,
    search: S,
    damage: D,
    beta: f64,
) -> SolverParts<CubicSpline, LinearElastic, S, D> {
    let concrete = FractureMaterial::koyna_concrete();
    SolverParts {
        kernel: CubicSpline::new(ratio * dx, Dimension::Two).unwrap(),
        material: LinearElastic::plane_strain(concrete.elastic(DENSITY)).unwrap(),
        search,
        dx,
        stiffness_damping: beta,
        damage,
        stress_split: crate::damage::StressSplit::Isotropic,
        bond_rule: BondDamageRule::Max,
        critical_damage: 0.9,
        pre_cracks: vec![],
        can_damage: None,
    }
}
