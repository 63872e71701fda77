//! Bonds between particles: the pseudo-springs that carry the interaction
//! factor of each pair and break for good when the pair is damaged.

mod pseudo_springs;

pub use pseudo_springs::{BondDamageRule, PseudoSprings};

use crate::neighbour::NeighbourList;
use glam::DVec2;

/// A store of particle pairs with reference geometry and an interaction
/// factor `f_ij ∈ [0, 1]` that scales every pair sum.
pub trait BondStore: Send + Sync {
    /// The bonds as CSR lists (each bond appears once from each end).
    fn bonds(&self) -> &NeighbourList;

    /// Interaction factor of bond `c` (CSR position).
    fn factor(&self, c: usize) -> f64;

    /// True once bond `c` has broken (it never heals).
    fn is_broken(&self, c: usize) -> bool;

    /// Reference length of bond `c` (m).
    fn reference_length(&self, c: usize) -> f64;

    /// Updates the factors from the particles' damage; returns the number
    /// of bonds (counted from both ends) that broke in this update.
    fn update(&mut self, damage: &[f64]) -> usize;

    /// Fraction of bonds that are broken.
    fn broken_fraction(&self) -> f64;

    /// The broken bonds as pairs `(i, j)` with `i < j`, and their reference
    /// midpoints (m): the crack path.
    fn broken_pairs(&self, reference: &[DVec2]) -> Vec<(u32, u32, DVec2)>;
}
