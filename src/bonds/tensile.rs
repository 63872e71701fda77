//! The `Tensile` bond rule's stretch state: a damaged bond acts only while
//! stretched beyond its rest length, and breaks for good only when fully
//! damaged and stretched well beyond it.

use super::{BondDamageRule, PseudoSprings};
use glam::DVec2;

impl PseudoSprings {
    /// Under the `Tensile` rule, reads the stretch `(r - r0) / r0` of every
    /// damaged, unbroken bond at the positions `x` (m): the factor is
    /// `1 - D_ij` while stretched and 1 while not, and a bond whose damage
    /// has reached the breaking damage breaks once its stretch exceeds
    /// `break_multiple × threshold` (`threshold`: the damage law's
    /// threshold strain). Appends the rows whose factors changed to
    /// `touched` (a row may be appended more than once); returns the
    /// number of bonds (counted from both ends) that broke. Other rules:
    /// nothing to do.
    pub fn update_stretch(
        &mut self,
        x: &[DVec2],
        threshold: f64,
        touched: &mut Vec<usize>,
    ) -> usize {
        let BondDamageRule::Tensile { break_multiple } = self.rule else {
            return 0;
        };
        if x.len() != self.list.len() {
            return 0;
        }
        if !self.watch_valid {
            self.rebuild_watch();
        }
        let limit = break_multiple * threshold;
        let (list, length) = (&self.list, &self.length);
        let (factor, broken) = (&mut self.factor, &mut self.broken);
        let (bond_damage, stretched) = (&self.bond_damage, &mut self.stretched);
        let critical = self.critical;
        let mut newly = 0;
        self.watch.retain(|&(i, c)| {
            let (i, c) = (i as usize, c as usize);
            if broken[c] {
                return false;
            }
            let j = list.indices[c] as usize;
            let r0 = length[c];
            let stretch = ((x[i] - x[j]).length() - r0) / r0;
            let d = bond_damage[c];
            let new = if d >= critical && stretch > limit {
                broken[c] = true;
                newly += 1;
                0.0
            } else {
                stretched[c] = stretch > 0.0;
                if stretched[c] {
                    1.0 - d
                } else {
                    1.0
                }
            };
            if new != factor[c] {
                factor[c] = new;
                touched.push(i);
            }
            !broken[c]
        });
        self.broken_count += newly;
        newly
    }

    /// The damaged, unbroken bonds, row by row.
    fn rebuild_watch(&mut self) {
        self.watch.clear();
        for i in 0..self.list.len() {
            for c in self.list.offsets[i]..self.list.offsets[i + 1] {
                if self.bond_damage[c] > 0.0 && !self.broken[c] {
                    self.watch.push((i as u32, c as u32));
                }
            }
        }
        self.watch_valid = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bonds::BondStore;
    use crate::neighbour::{BruteForce, NeighbourList, NeighbourSearch};

    /// Two particles 1 m apart, bonded, under the `Tensile` rule breaking
    /// at 10 threshold strains of 1e-4.
    fn pair() -> (PseudoSprings, Vec<DVec2>) {
        let x = vec![DVec2::ZERO, DVec2::new(1.0, 0.0)];
        let mut list = NeighbourList::default();
        BruteForce.search(&x, 1.5, &mut list).unwrap();
        (
            PseudoSprings::new(&list, &x, BondDamageRule::TENSILE, 0.999).unwrap(),
            x,
        )
    }

    #[test]
    fn a_compressed_damaged_bond_is_whole_a_stretched_one_follows_its_damage() {
        let (mut b, x0) = pair();
        let mut touched = Vec::new();
        b.update(&[0.6, 0.0]);
        // Shortened by 1 mm: the damage does not act.
        let x = [x0[0], x0[1] - DVec2::new(1e-3, 0.0)];
        assert_eq!(b.update_stretch(&x, 1e-4, &mut touched), 0);
        assert_eq!(b.factors(), &[1.0, 1.0]);
        // Stretched: 1 - D.
        let x = [x0[0], x0[1] + DVec2::new(1e-4, 0.0)];
        b.update_stretch(&x, 1e-4, &mut touched);
        assert_eq!(b.factors(), &[0.4, 0.4]);
        assert_eq!(touched.len(), 4, "{touched:?}");
        // Compressed again: whole again, never broken.
        let x = [x0[0], x0[1] - DVec2::new(1e-2, 0.0)];
        b.update_stretch(&x, 1e-4, &mut touched);
        assert_eq!(b.factors(), &[1.0, 1.0]);
        assert_eq!(b.broken_fraction(), 0.0);
        // More damage while compressed leaves the factor whole.
        b.update(&[0.9, 0.2]);
        assert_eq!(b.factors(), &[1.0, 1.0]);
    }

    #[test]
    fn a_bond_breaks_only_fully_damaged_and_stretched_past_the_limit() {
        let (mut b, x0) = pair();
        let mut touched = Vec::new();
        let stretch = |s: f64| [x0[0], x0[1] + DVec2::new(s, 0.0)];
        // Fully damaged, stretched 5 threshold strains: weakened, whole.
        b.update(&[0.999, 0.0]);
        assert_eq!(b.update_stretch(&stretch(5e-4), 1e-4, &mut touched), 0);
        assert!((b.factors()[0] - 0.001).abs() < 1e-12);
        // Past 10 threshold strains: broken for good, from both ends.
        assert_eq!(b.update_stretch(&stretch(1.1e-3), 1e-4, &mut touched), 2);
        assert_eq!(b.factors(), &[0.0, 0.0]);
        assert!(b.is_broken(0) && b.is_broken(1));
        b.update_stretch(&stretch(-1e-2), 1e-4, &mut touched);
        assert_eq!(b.factors(), &[0.0, 0.0]);
        // Half damaged and stretched far: weakened, not broken.
        let (mut b, _) = pair();
        b.update(&[0.5, 0.0]);
        assert_eq!(b.update_stretch(&stretch(1e-1), 1e-4, &mut touched), 0);
        assert_eq!(b.factors(), &[0.5, 0.5]);
    }

    #[test]
    fn a_non_positive_break_multiple_is_refused() {
        let (_, x) = pair();
        let mut list = NeighbourList::default();
        BruteForce.search(&x, 1.5, &mut list).unwrap();
        let rule = BondDamageRule::Tensile {
            break_multiple: 0.0,
        };
        assert!(PseudoSprings::new(&list, &x, rule, 0.999).is_err());
    }
}
