//! SPH formulations of elastic solid dynamics.
//!
//! A formulation turns particle positions and velocities into accelerations
//! and owns whatever internal state it needs to do so (strain, deviatoric
//! stress, the reference configuration). Two are provided:
//!
//! - [`UpdatedLagrangian`]: the seed paper's equations (4)–(6) — continuity,
//!   momentum with stress and Monaghan viscosity, optional energy — with
//!   artificial stress, kernel-gradient correction and XSPH as options;
//! - [`TotalLagrangian`]: corrected gradients in the reference
//!   configuration, deformation gradient, first Piola–Kirchhoff stress, and
//!   hourglass control.
//!
//! The builder turns a *spec* ([`FormulationSpec`], the options a user
//! chooses) plus the kernel, constitutive model and neighbour search into a
//! *solver* ([`Formulation`]: its [`Forces`], [`StateIo`] and
//! [`Diagnostics`]) compiled for exactly those parts.

mod displacement_columns;
mod lane_rows;
#[cfg(target_arch = "x86_64")]
mod lane_width;
mod lanes;
mod pair_terms;
mod solver;
#[cfg(test)]
mod test_block;
mod total;
mod updated;

pub use displacement_columns::DisplacementColumns;
pub use pair_terms::{ArtificialStress, ArtificialViscosity};
pub use solver::{Diagnostics, Forces, Formulation, StateIo};
pub use total::{StrainMeasure, TotalLagrangian, TotalLagrangianSolver};
pub use updated::{UlStress, UpdatedLagrangian, UpdatedLagrangianSolver};

use crate::bonds::{BondDamageRule, BondStore};
use crate::damage::{DamageLaw, StressSplit};
use crate::error::{Error, Result};
use crate::kernel::Kernel;
use crate::material::Constitutive;
use crate::neighbour::{NeighbourList, NeighbourSearch};
use crate::particles::Particles;
use crate::simd::Lanes;
use glam::DVec2;

/// The parts a formulation is assembled from.
#[derive(Debug, Clone)]
pub struct SolverParts<K, C, S, D> {
    /// Smoothing kernel.
    pub kernel: K,
    /// Constitutive model.
    pub material: C,
    /// Neighbour search.
    pub search: S,
    /// Initial particle spacing (m).
    pub dx: f64,
    /// Stiffness-proportional Rayleigh damping `β` (s): a viscous stress
    /// `β C : ε̇` is added to the elastic stress.
    pub stiffness_damping: f64,
    /// Damage law, with its crack-band width set.
    pub damage: D,
    /// How damage degrades the stress.
    pub stress_split: StressSplit,
    /// How bond damage follows from the particles' damage.
    pub bond_rule: BondDamageRule,
    /// Bond damage at which a bond breaks for good.
    pub critical_damage: f64,
    /// Segments `(a, b)` (m) across which bonds are cut before the start.
    pub pre_cracks: Vec<(DVec2, DVec2)>,
    /// Which particles may damage (`None`: all).
    pub can_damage: Option<Vec<bool>>,
}

impl<K, C, S> SolverParts<K, C, S, crate::damage::NoDamage> {
    /// Parts for an elastic solid without damping, damage or bonds:
    /// `kernel`, `material`, `search` and spacing `dx` (m). For building a
    /// solver directly with [`FormulationSpec::into_solver`], as the
    /// builder does.
    pub fn elastic(kernel: K, material: C, search: S, dx: f64) -> Self {
        Self {
            kernel,
            material,
            search,
            dx,
            stiffness_damping: 0.0,
            damage: crate::damage::NoDamage,
            stress_split: StressSplit::Isotropic,
            bond_rule: BondDamageRule::Max,
            critical_damage: crate::bonds::DEFAULT_CRITICAL_DAMAGE,
            pre_cracks: Vec::new(),
            can_damage: None,
        }
    }
}

/// What a user chooses: a formulation and its options. The builder calls
/// [`FormulationSpec::into_solver`] with the other parts.
pub trait FormulationSpec: Clone + std::fmt::Debug {
    /// The solver this spec builds for a kernel, material and search.
    type Solver<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw>: Formulation;

    /// Checks the options against the parts and builds the solver for the
    /// particles' initial state.
    fn into_solver<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw>(
        self,
        parts: SolverParts<K, C, S, D>,
        particles: &Particles,
    ) -> Result<Self::Solver<K, C, S, D>>;
}

/// Checks the bonds read from a checkpoint against the simulation's own:
/// both absent, or the same bonds in a valid state.
pub(crate) fn check_springs_state<B: BondStore>(read: Option<&B>, built: Option<&B>) -> Result<()> {
    match (read, built) {
        (None, None) => Ok(()),
        (Some(r), Some(b)) => r.check_state_of(b),
        (Some(_), None) => Err(Error::IncompatibleParts(
            "the checkpoint has bonds and this simulation none".into(),
        )),
        (None, Some(_)) => Err(Error::IncompatibleParts(
            "the checkpoint has no bonds and this simulation has".into(),
        )),
    }
}

/// Deserialises a checkpoint part, with the part named in the error.
pub(crate) fn from_checkpoint<T: serde::de::DeserializeOwned>(
    state: &serde_json::Value,
    key: &str,
) -> Result<T> {
    let part = state.get(key).ok_or_else(|| crate::error::Error::Io {
        path: "checkpoint".into(),
        message: format!("missing `{key}`"),
    })?;
    serde_json::from_value(part.clone()).map_err(|e| crate::error::Error::Io {
        path: "checkpoint".into(),
        message: format!("`{key}`: {e}"),
    })
}

/// The bond store of a damaging solver: the reference neighbours frozen
/// into pseudo-springs, with the pre-cut cracks applied.
pub(crate) fn build_bonds<B: BondStore>(
    rule: BondDamageRule,
    critical_damage: f64,
    pre_cracks: &[(DVec2, DVec2)],
    list: &NeighbourList,
    x0: &[DVec2],
) -> Result<B> {
    let mut springs = B::from_pairs(list, x0, rule, critical_damage)?;
    for (a, b) in pre_cracks {
        springs.cut(x0, *a, *b);
    }
    Ok(springs)
}

/// Acceleration (m/s²) of particle `i` from crack closure: a bond that is
/// damaged (`f < 1`) or broken and pushed shorter than its reference
/// length `r0` carries the compression the damaged material no longer
/// does, as a spring of stiffness `(1 - f) M dx / r0` per unit thickness
/// (`M` the P-wave modulus), so that closed crack faces transmit
/// compression and never interpenetrate. Tension is never transmitted.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn closure_acceleration<B: BondStore>(
    springs: &B,
    i: usize,
    x: &[DVec2],
    mass_i: f64,
    modulus: f64,
    dx: f64,
) -> DVec2 {
    let list = springs.bonds();
    let mut a = DVec2::ZERO;
    for c in list.offsets[i]..list.offsets[i + 1] {
        let f = springs.factor(c);
        if f >= 1.0 {
            continue;
        }
        let j = list.indices[c] as usize;
        a += closure_pair(x[i] - x[j], f, springs.reference_length(c), modulus, dx);
    }
    a * (0.5 / mass_i)
}

/// The crack-closure force of one bond (N/m, times 2) with separation
/// `x_ij` (m), factor `f`, reference length `r0` (m), P-wave modulus
/// `modulus` (Pa) and spacing `dx` (m): zero unless the bond is shorter
/// than `r0`. [`closure_acceleration`] sums it over a particle's bonds;
/// [`closure_force`] is its arithmetic.
#[inline]
pub(crate) fn closure_pair(x_ij: DVec2, f: f64, r0: f64, modulus: f64, dx: f64) -> DVec2 {
    let (x, y) = closure_force(x_ij.x, x_ij.y, (1.0 - f) * modulus * dx, r0);
    DVec2::new(x, y)
}

/// The crack-closure force (N/m, times 2) of bonds in lanes, from their
/// separations `(x, y)` (m), stiffness factors `c = (1 - f) M dx` (N/m)
/// and reference lengths `r0` (m): `x_ij c (r0 - r) / (r0 r)` where
/// `0 < r < r0`, zero elsewhere (NaN included). The one definition of the
/// closure force, for both formulations.
#[inline(always)]
pub(crate) fn closure_force<V: Lanes>(x: V, y: V, c: V, r0: V) -> (V, V) {
    let z = V::zero(x.cap());
    let r = (x * x + y * y).sqrt();
    let f = c * (r0 - r) / (r0 * r);
    let (fx, fy) = (r.where_below(r0, x * f, z), r.where_below(r0, y * f, z));
    (z.where_below(r, fx, z), z.where_below(r, fy, z))
}
