//! Pseudo-springs (Chakraborty & Shaw 2013): the initial neighbours, frozen.

use super::BondStore;
use crate::error::{Error, Result};
use crate::neighbour::NeighbourList;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// How a bond's damage follows from its two particles' damage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum BondDamageRule {
    /// `D_ij = max(D_i, D_j)`: a crack band one particle wide cuts every
    /// bond of its particles, so the band opens into two free faces. The
    /// default.
    Max,
    /// `D_ij = (D_i + D_j) / 2`: a bond breaks only when both ends are
    /// damaged; a one-particle band leaves its bonds half intact.
    Mean,
    /// `D_ij = max(D_i, D_j)`, acting only while the pair is stretched
    /// beyond its rest length (`f_ij = 1 - D_ij` then, 1 while it is not):
    /// a damaged bond carries compression in full. It breaks for good only
    /// when `D_ij` reaches the breaking damage *and* its stretch
    /// `(r - r0) / r0` exceeds `break_multiple` times the damage law's
    /// threshold strain. The stretch is read at every force evaluation
    /// ([`super::BondStore::update_stretch`]).
    Tensile {
        /// The stretch to break, in threshold strains (10 in the dam
        /// examples).
        break_multiple: f64,
    },
}

impl BondDamageRule {
    /// The `Tensile` rule breaking at ten threshold strains.
    pub const TENSILE: Self = Self::Tensile {
        break_multiple: 10.0,
    };

    /// The name the examples and `summary.json` use (`max`, `mean`,
    /// `tensile`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Max => "max",
            Self::Mean => "mean",
            Self::Tensile { .. } => "tensile",
        }
    }

    /// Whether bond factors depend on the current stretch.
    pub fn reads_stretch(self) -> bool {
        matches!(self, Self::Tensile { .. })
    }
}

/// Pseudo-springs: one bond per initial neighbour pair (within the kernel
/// support at t = 0), with its reference length, `f_ij = 1 - D_ij`, broken
/// permanently (`f_ij = 0`) once `D_ij ≥ critical` (under the `Tensile`
/// rule, once stretched far enough as well).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PseudoSprings {
    pub(super) list: NeighbourList,
    pub(super) length: Vec<f64>,
    pub(super) factor: Vec<f64>,
    pub(super) broken: Vec<bool>,
    pub(super) rule: BondDamageRule,
    pub(super) critical: f64,
    pub(super) broken_count: usize,
    /// Under the `Tensile` rule (empty otherwise): each bond's damage
    /// `D_ij`, and whether it was stretched at the last stretch update.
    #[serde(default)]
    pub(super) bond_damage: Vec<f64>,
    #[serde(default)]
    pub(super) stretched: Vec<bool>,
    /// The damaged, unbroken bonds `(row, bond)` whose stretch is read;
    /// rebuilt from `bond_damage` where not `watch_valid`.
    #[serde(skip)]
    pub(super) watch: Vec<(u32, u32)>,
    #[serde(skip)]
    pub(super) watch_valid: bool,
}

impl PseudoSprings {
    /// Bonds for every pair of `list` at reference positions `x0` (m), with
    /// `rule` and breaking damage `critical` in `(0, 1]`.
    pub fn new(
        list: &NeighbourList,
        x0: &[DVec2],
        rule: BondDamageRule,
        critical: f64,
    ) -> Result<Self> {
        if !(critical.is_finite() && critical > 0.0 && critical <= 1.0) {
            return Err(Error::invalid(
                "critical bond damage",
                critical,
                "must lie in (0, 1]",
            ));
        }
        let mut length = vec![0.0; list.pair_count()];
        for i in 0..list.len() {
            for c in list.offsets[i]..list.offsets[i + 1] {
                length[c] = (x0[i] - x0[list.indices[c] as usize]).length();
            }
        }
        if let BondDamageRule::Tensile { break_multiple } = rule {
            if !(break_multiple.is_finite() && break_multiple > 0.0) {
                return Err(Error::invalid(
                    "tensile break multiple",
                    break_multiple,
                    "must be positive and finite",
                ));
            }
        }
        let n = length.len();
        let tensile = rule.reads_stretch();
        Ok(Self {
            list: list.clone(),
            factor: vec![1.0; n],
            broken: vec![false; n],
            length,
            rule,
            critical,
            broken_count: 0,
            bond_damage: if tensile { vec![0.0; n] } else { Vec::new() },
            stretched: if tensile { vec![true; n] } else { Vec::new() },
            watch: Vec::new(),
            watch_valid: false,
        })
    }

    /// The rule in use.
    pub fn rule(&self) -> BondDamageRule {
        self.rule
    }

    /// Breaks every bond that crosses the segment from `a` to `b` (m) in the
    /// reference configuration `x0`: a pre-cut crack or notch.
    pub fn cut(&mut self, x0: &[DVec2], a: DVec2, b: DVec2) -> usize {
        let mut n = 0;
        for i in 0..self.list.len() {
            for c in self.list.offsets[i]..self.list.offsets[i + 1] {
                let j = self.list.indices[c] as usize;
                if !self.broken[c] && segments_cross(x0[i], x0[j], a, b) {
                    self.broken[c] = true;
                    self.factor[c] = 0.0;
                    n += 1;
                }
            }
        }
        self.broken_count += n;
        n
    }
}

impl PseudoSprings {
    /// Checks that `self`, read from a file, is a state of `built`'s bonds:
    /// the same pairs, reference lengths, rule and breaking damage, factors
    /// in `[0, 1]`, a broken bond's factor zero, and the broken count
    /// consistent. Errors name the first thing that differs.
    pub fn check_state_of(&self, built: &PseudoSprings) -> Result<()> {
        let bad = |what: String| {
            Err(Error::IncompatibleParts(format!(
                "the checkpoint's bonds {what}"
            )))
        };
        if self.list != built.list {
            return bad("join other particle pairs than this simulation's".into());
        }
        if self.length != built.length {
            return bad("have other reference lengths than this simulation's".into());
        }
        if self.rule != built.rule || self.critical.to_bits() != built.critical.to_bits() {
            return bad(format!(
                "use rule {:?} breaking at {}, this simulation {:?} at {}",
                self.rule, self.critical, built.rule, built.critical
            ));
        }
        let n = self.length.len();
        if self.factor.len() != n || self.broken.len() != n {
            return bad(format!(
                "hold {} factors and {} broken flags for {n} bonds",
                self.factor.len(),
                self.broken.len()
            ));
        }
        if let Some(c) = (0..n).find(|&c| {
            !(0.0..=1.0).contains(&self.factor[c]) || (self.broken[c] && self.factor[c] != 0.0)
        }) {
            return bad(format!(
                "hold factor {} (broken: {}) at bond {c}; a factor lies in [0, 1], zero once broken",
                self.factor[c], self.broken[c]
            ));
        }
        let m = if self.rule.reads_stretch() { n } else { 0 };
        if self.bond_damage.len() != m || self.stretched.len() != m {
            return bad(format!(
                "hold {} bond damages and {} stretch flags for {m}",
                self.bond_damage.len(),
                self.stretched.len()
            ));
        }
        if let Some(c) = self
            .bond_damage
            .iter()
            .position(|d| !(0.0..=1.0).contains(d))
        {
            return bad(format!(
                "hold bond damage {} at bond {c}; it lies in [0, 1]",
                self.bond_damage[c]
            ));
        }
        let broken = self.broken.iter().filter(|&&b| b).count();
        if broken != self.broken_count {
            return bad(format!(
                "count {} broken bonds but {broken} are marked",
                self.broken_count
            ));
        }
        Ok(())
    }

    /// Updates the factors from the particles' damage, in parallel by
    /// rows, and sets `touched[i]` to whether any factor of particle `i`'s
    /// bonds changed. With `changed` (`changed[i]`: particle `i`'s damage
    /// changed since the last update), rows where neither end changed are
    /// skipped; their factors cannot have changed. Returns the number of
    /// bonds (counted from both ends) that broke.
    pub fn update_rows(
        &mut self,
        damage: &[f64],
        changed: Option<&[bool]>,
        touched: &mut [bool],
    ) -> usize {
        use rayon::prelude::*;
        let list = &self.list;
        let (rule, critical) = (self.rule, self.critical);
        let factor = crate::parallel::SharedSlice::new(&mut self.factor);
        let broken = crate::parallel::SharedSlice::new(&mut self.broken);
        let bond_damage = crate::parallel::SharedSlice::new(&mut self.bond_damage);
        let stretched = &self.stretched;
        let tensile = rule.reads_stretch();
        // Chunks with a plain loop inside: item by item, this pass, which
        // runs in every step in which damage grows, cost more than its work.
        const CHUNK: usize = crate::parallel::CHUNK;
        let update_row = |i: usize, t: &mut bool| -> usize {
            let row = list.offsets[i]..list.offsets[i + 1];
            *t = false;
            if let Some(ch) = changed {
                if !ch[i] && !list.indices[row.clone()].iter().any(|&j| ch[j as usize]) {
                    return 0;
                }
            }
            // SAFETY: row `i`'s entries are read and written by this task
            // only.
            let (f, b) = unsafe { (factor.range_mut(row.clone()), broken.range_mut(row.clone())) };
            // SAFETY: as above (the arrays are empty unless `tensile`).
            let tb = tensile.then(|| {
                (
                    unsafe { bond_damage.range_mut(row.clone()) },
                    &stretched[row.clone()],
                )
            });
            let (n, t_row, _) =
                refresh_row(rule, critical, damage, i, &list.indices[row], f, b, tb);
            *t = t_row;
            n
        };
        let newly: usize = touched
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(c, rows)| {
                let first = c * CHUNK;
                rows.iter_mut()
                    .enumerate()
                    .map(|(r, t)| update_row(first + r, t))
                    .sum::<usize>()
            })
            .sum();
        self.broken_count += newly;
        // The damaged bonds to watch are found again at the next stretch
        // update.
        self.watch_valid = false;
        newly
    }

    /// [`Self::update_rows`] for a few changed particles: updates the rows
    /// of the particles in `changed` (those whose damage changed since the
    /// last update) and of their neighbours, the only rows whose factors
    /// can have changed, and appends each row whose factors changed to
    /// `touched`, once. The factors are those `update_rows` computes.
    /// Returns the number of bonds (counted from both ends) that broke.
    pub(crate) fn update_around(
        &mut self,
        damage: &[f64],
        changed: &[usize],
        touched: &mut Vec<usize>,
    ) -> usize {
        let list = &self.list;
        let mut newly = 0;
        for &i in changed {
            let rows = std::iter::once(i).chain(list.neighbours(i).iter().map(|&j| j as usize));
            for r in rows {
                let row = list.offsets[r]..list.offsets[r + 1];
                // A row visited a second time finds its factors up to date
                // and is not appended again.
                let tensile = self.rule.reads_stretch().then(|| {
                    (
                        &mut self.bond_damage[row.clone()],
                        &self.stretched[row.clone()],
                    )
                });
                let (n, t, new_damaged) = refresh_row(
                    self.rule,
                    self.critical,
                    damage,
                    r,
                    &list.indices[row.clone()],
                    &mut self.factor[row.clone()],
                    &mut self.broken[row.clone()],
                    tensile,
                );
                newly += n;
                if t {
                    touched.push(r);
                }
                if self.watch_valid {
                    let first = row.start;
                    self.watch
                        .extend(new_damaged.iter().map(|&k| (r as u32, (first + k) as u32)));
                }
            }
        }
        self.broken_count += newly;
        newly
    }
}

/// Sets the factors `factor` and broken flags `broken` of the bonds of
/// particle `i` to its neighbours `neighbours` from the damage; returns
/// how many bonds broke, whether any factor changed, and (under the
/// `Tensile` rule, whose bond damage and stretch flags are `tensile`) the
/// positions in the row of the bonds first damaged now.
#[inline]
#[allow(clippy::too_many_arguments)]
fn refresh_row(
    rule: BondDamageRule,
    critical: f64,
    damage: &[f64],
    i: usize,
    neighbours: &[u32],
    factor: &mut [f64],
    broken: &mut [bool],
    mut tensile: Option<(&mut [f64], &[bool])>,
) -> (usize, bool, Vec<usize>) {
    let (mut n, mut touched, mut first) = (0, false, Vec::new());
    for (k, ((&j, f), b)) in neighbours.iter().zip(factor).zip(broken).enumerate() {
        if *b {
            continue;
        }
        let (di, dj) = (damage[i], damage[j as usize]);
        let new = match (rule, tensile.as_mut()) {
            (BondDamageRule::Tensile { .. }, Some((bond_damage, stretched))) => {
                // Breaks only at a stretch update; acts while stretched.
                let d = di.max(dj);
                if bond_damage[k] == 0.0 && d > 0.0 {
                    first.push(k);
                }
                bond_damage[k] = d;
                if stretched[k] {
                    1.0 - d
                } else {
                    1.0
                }
            }
            _ => {
                let d = match rule {
                    BondDamageRule::Mean => 0.5 * (di + dj),
                    _ => di.max(dj),
                };
                if d >= critical {
                    *b = true;
                    n += 1;
                    0.0
                } else {
                    1.0 - d
                }
            }
        };
        if new != *f {
            *f = new;
            touched = true;
        }
    }
    (n, touched, first)
}

fn segments_cross(p1: DVec2, p2: DVec2, q1: DVec2, q2: DVec2) -> bool {
    let d1 = (p2 - p1).perp_dot(q1 - p1);
    let d2 = (p2 - p1).perp_dot(q2 - p1);
    let d3 = (q2 - q1).perp_dot(p1 - q1);
    let d4 = (q2 - q1).perp_dot(p2 - q1);
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

impl BondStore for PseudoSprings {
    fn from_pairs(
        list: &NeighbourList,
        x0: &[DVec2],
        rule: BondDamageRule,
        critical: f64,
    ) -> Result<Self> {
        PseudoSprings::new(list, x0, rule, critical)
    }

    fn bonds(&self) -> &NeighbourList {
        &self.list
    }

    fn factors(&self) -> &[f64] {
        &self.factor
    }

    #[inline]
    fn factor(&self, c: usize) -> f64 {
        self.factor[c]
    }

    fn is_broken(&self, c: usize) -> bool {
        self.broken[c]
    }

    fn reference_length(&self, c: usize) -> f64 {
        self.length[c]
    }

    fn cut(&mut self, x0: &[DVec2], a: DVec2, b: DVec2) -> usize {
        PseudoSprings::cut(self, x0, a, b)
    }

    fn update_rows(
        &mut self,
        damage: &[f64],
        changed: Option<&[bool]>,
        touched: &mut [bool],
    ) -> usize {
        PseudoSprings::update_rows(self, damage, changed, touched)
    }

    fn update_around(
        &mut self,
        damage: &[f64],
        changed: &[usize],
        touched: &mut Vec<usize>,
    ) -> usize {
        PseudoSprings::update_around(self, damage, changed, touched)
    }

    fn update_stretch(&mut self, x: &[DVec2], threshold: f64, touched: &mut Vec<usize>) -> usize {
        PseudoSprings::update_stretch(self, x, threshold, touched)
    }

    fn broken_fraction(&self) -> f64 {
        if self.broken.is_empty() {
            0.0
        } else {
            self.broken_count as f64 / self.broken.len() as f64
        }
    }

    fn check_state_of(&self, built: &Self) -> Result<()> {
        PseudoSprings::check_state_of(self, built)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbour::{BruteForce, NeighbourSearch};

    fn row(n: usize) -> (Vec<DVec2>, NeighbourList) {
        let x: Vec<DVec2> = (0..n).map(|i| DVec2::new(i as f64, 0.0)).collect();
        let mut l = NeighbourList::default();
        BruteForce.search(&x, 1.5, &mut l).unwrap();
        (x, l)
    }

    #[test]
    fn max_rule_cuts_every_bond_of_a_damaged_particle_mean_rule_does_not() {
        let (x, l) = row(5);
        let damage = [0.0, 0.0, 0.995, 0.0, 0.0];
        let mut max = PseudoSprings::new(&l, &x, BondDamageRule::Max, 0.99).unwrap();
        let mut mean = PseudoSprings::new(&l, &x, BondDamageRule::Mean, 0.99).unwrap();
        // Particle 2's bonds (to 1 and 3) counted from both ends: 4 entries.
        assert_eq!(max.update(&damage), 4);
        assert_eq!(mean.update(&damage), 0);
        let c = l.offsets[1] + l.neighbours(1).iter().position(|&j| j == 2).unwrap();
        assert!(max.is_broken(c) && max.factor(c) == 0.0);
        assert!((mean.factor(c) - (1.0 - 0.4975)).abs() < 1e-12);
        assert_eq!(max.broken_pairs(&x).len(), 2);
        // Broken for good: healing the damage does not restore the bond.
        max.update(&[0.0; 5]);
        assert!(max.is_broken(c));
        assert!((max.broken_fraction() - 4.0 / 8.0).abs() < 1e-12);
    }

    #[test]
    fn cut_breaks_bonds_across_a_segment() {
        let (x, l) = row(4);
        let mut s = PseudoSprings::new(&l, &x, BondDamageRule::Max, 0.99).unwrap();
        assert_eq!(s.cut(&x, DVec2::new(1.5, -1.0), DVec2::new(1.5, 1.0)), 2);
        assert!(PseudoSprings::new(&l, &x, BondDamageRule::Max, 0.0).is_err());
    }
}
