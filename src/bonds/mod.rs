//! Bonds between particles: the pseudo-springs that carry the interaction
//! factor of each pair and break for good when the pair is damaged.

mod connectivity;
mod pseudo_springs;
mod tensile;

pub use connectivity::detached;
pub use pseudo_springs::{BondDamageRule, PseudoSprings};

use crate::error::{Error, Result};
use crate::neighbour::NeighbourList;
use glam::DVec2;

/// Bond damage at which a pseudo-spring breaks, unless set: the damage
/// cap itself, so that a crack band dissipates its whole softening curve
/// (breaking at 0.99 cut a third of the energy of a 1 m notched plate at
/// dx = 12.5 mm, where `h ≪ ℓ_ch` makes the softening tail long).
pub const DEFAULT_CRITICAL_DAMAGE: f64 = crate::damage::D_MAX;

/// A store of particle pairs with reference geometry and an interaction
/// factor `f_ij ∈ [0, 1]` that scales every pair sum of a damaging solver.
///
/// The solvers build one from the reference neighbour list
/// ([`BondStore::from_pairs`]), read the factors in CSR order of that list
/// ([`BondStore::factors`]), and after each damage update ask it to
/// refresh the factors ([`BondStore::update_rows`] or
/// [`BondStore::update_around`]), and at every force evaluation with a
/// rule that reads the stretch, [`BondStore::update_stretch`]. A factor
/// must stay in `[0, 1]` and, but for a stretch rule's damaged bond under
/// compression, may only fall (no healing); a broken bond's factor is 0
/// for good. Choose the store
/// with `TotalLagrangian::with_bond_store` or
/// `UpdatedLagrangian::with_bond_store`; [`PseudoSprings`] is the
/// default. The store is written into checkpoints, hence the serde bounds.
pub trait BondStore:
    Send + Sync + Clone + std::fmt::Debug + serde::Serialize + serde::de::DeserializeOwned
{
    /// Bonds for every pair of `list` at reference positions `x0` (m), with
    /// `rule` and breaking damage `critical` in `(0, 1]`, all intact.
    fn from_pairs(
        list: &NeighbourList,
        x0: &[DVec2],
        rule: BondDamageRule,
        critical: f64,
    ) -> Result<Self>;

    /// The bonds as CSR lists (each bond appears once from each end).
    fn bonds(&self) -> &NeighbourList;

    /// Interaction factors of all bonds, in CSR order of [`Self::bonds`].
    fn factors(&self) -> &[f64];

    /// Interaction factor of bond `c` (CSR position).
    #[inline]
    fn factor(&self, c: usize) -> f64 {
        self.factors()[c]
    }

    /// True once bond `c` has broken (it never heals).
    fn is_broken(&self, c: usize) -> bool;

    /// Reference length of bond `c` (m).
    fn reference_length(&self, c: usize) -> f64;

    /// Breaks every bond that crosses the segment from `a` to `b` (m) in the
    /// reference configuration `x0`: a pre-cut crack or notch. Returns the
    /// number of bonds cut (counted from both ends).
    fn cut(&mut self, x0: &[DVec2], a: DVec2, b: DVec2) -> usize;

    /// Updates the factors from the particles' damage and sets
    /// `touched[i]` to whether any factor of particle `i`'s bonds changed.
    /// With `changed` (`changed[i]`: particle `i`'s damage changed since
    /// the last update) a store may skip the rows where neither end
    /// changed. Returns the number of bonds (counted from both ends) that
    /// broke.
    fn update_rows(
        &mut self,
        damage: &[f64],
        changed: Option<&[bool]>,
        touched: &mut [bool],
    ) -> usize;

    /// [`Self::update_rows`] for a few changed particles (`changed`, their
    /// indices): appends each row whose factors changed to `touched`,
    /// once. The default runs `update_rows` over every row with the
    /// changed ones marked; a store may visit only those rows and their
    /// neighbours.
    fn update_around(
        &mut self,
        damage: &[f64],
        changed: &[usize],
        touched: &mut Vec<usize>,
    ) -> usize {
        let n = self.bonds().len();
        let mut mask = vec![false; n];
        for &i in changed {
            mask[i] = true;
        }
        let mut t = vec![false; n];
        let broke = self.update_rows(damage, Some(&mask), &mut t);
        touched.extend((0..n).filter(|&i| t[i]));
        broke
    }

    /// Updates the factors that depend on the bonds' current stretch, at
    /// the positions `x` (m), for a rule that reads it (the `Tensile`
    /// rule; `threshold` is the damage law's threshold strain): appends
    /// the rows whose factors changed to `touched` (a row possibly more
    /// than once) and returns the number of bonds (counted from both
    /// ends) that broke. The default reads no stretch.
    fn update_stretch(&mut self, x: &[DVec2], threshold: f64, touched: &mut Vec<usize>) -> usize {
        let _ = (x, threshold, touched);
        0
    }

    /// Updates the factors from the particles' damage; returns the number
    /// of bonds (counted from both ends) that broke in this update.
    fn update(&mut self, damage: &[f64]) -> usize {
        let mut touched = vec![false; self.bonds().len()];
        self.update_rows(damage, None, &mut touched)
    }

    /// Fraction of bonds that are broken.
    fn broken_fraction(&self) -> f64;

    /// The broken bonds as pairs `(i, j)` with `i < j`, and their reference
    /// midpoints (m): the crack path.
    fn broken_pairs(&self, reference: &[DVec2]) -> Vec<(u32, u32, DVec2)> {
        let list = self.bonds();
        let mut out = Vec::new();
        for i in 0..list.len() {
            for c in list.offsets[i]..list.offsets[i + 1] {
                let j = list.indices[c];
                if self.is_broken(c) && (i as u32) < j {
                    out.push((i as u32, j, 0.5 * (reference[i] + reference[j as usize])));
                }
            }
        }
        out
    }

    /// Checks that `self`, read from a checkpoint, is a state of `built`'s
    /// bonds (the same pairs, factors in `[0, 1]`, broken bonds at zero).
    /// The default checks those; a store with more state checks more.
    fn check_state_of(&self, built: &Self) -> Result<()> {
        if self.bonds() != built.bonds() || self.factors().len() != built.factors().len() {
            return Err(Error::IncompatibleParts(
                "the checkpoint's bonds join other particle pairs than this simulation's".into(),
            ));
        }
        let f = self.factors();
        match (0..f.len()).find(|&c| !(0.0..=1.0).contains(&f[c]) || (self.is_broken(c) && f[c] != 0.0)) {
            Some(c) => Err(Error::IncompatibleParts(format!(
                "the checkpoint's bonds hold factor {} at bond {c}; a factor lies in [0, 1], zero once broken",
                f[c]
            ))),
            None => Ok(()),
        }
    }
}
