//! Which particles the unbroken bonds still hold to an anchor: the body
//! that stands on its support, told from fragments and blocks cut loose.

use super::BondStore;
use crate::error::{Error, Result};

/// For each particle, whether no chain of unbroken bonds joins it to a
/// particle with `anchored[i]` (the rock, a fixed base). An anchored
/// particle is never detached. A detached particle is a fragment or part
/// of a block that the broken bonds cut loose; a damaged bond that has
/// not broken still joins (under [`BondDamageRule::Tensile`] it carries
/// compression in full).
///
/// [`BondDamageRule::Tensile`]: super::BondDamageRule::Tensile
///
/// Errors: `anchored` not one flag per particle of the bonds.
pub fn detached<B: BondStore>(bonds: &B, anchored: &[bool]) -> Result<Vec<bool>> {
    let list = bonds.bonds();
    if anchored.len() != list.len() {
        return Err(Error::IncompatibleParts(format!(
            "{} anchor flags for the bonds of {} particles",
            anchored.len(),
            list.len()
        )));
    }
    let mut reached = anchored.to_vec();
    let mut stack: Vec<usize> = (0..list.len()).filter(|&i| anchored[i]).collect();
    while let Some(i) = stack.pop() {
        for c in list.offsets[i]..list.offsets[i + 1] {
            let j = list.indices[c] as usize;
            if !reached[j] && !bonds.is_broken(c) {
                reached[j] = true;
                stack.push(j);
            }
        }
    }
    Ok(reached.into_iter().map(|r| !r).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bonds::{BondDamageRule, PseudoSprings};
    use crate::neighbour::{BruteForce, NeighbourList, NeighbourSearch};
    use glam::DVec2;

    /// Bonds of a 10 × 4 lattice of spacing 1 m with its nearest and
    /// diagonal neighbours (radius 1.5 m).
    fn lattice() -> (PseudoSprings, Vec<DVec2>) {
        let x: Vec<DVec2> = (0..40)
            .map(|k| DVec2::new((k % 10) as f64, (k / 10) as f64))
            .collect();
        let mut list = NeighbourList::default();
        BruteForce.search(&x, 1.5, &mut list).unwrap();
        let b = PseudoSprings::from_pairs(&list, &x, BondDamageRule::Max, 0.9).unwrap();
        (b, x)
    }

    #[test]
    fn cut_bonds_detach_what_they_cut_off_and_nothing_else() {
        let (mut b, x) = lattice();
        // Anchored: the bottom row.
        let anchored: Vec<bool> = x.iter().map(|p| p.y == 0.0).collect();
        assert!(detached(&b, &anchored).unwrap().iter().all(|d| !d));
        // A cut from the top down to y = 1.5 between x = 6 and 7 leaves
        // the right part joined through the bottom rows.
        b.cut(&x, DVec2::new(6.5, 3.5), DVec2::new(6.5, 1.5));
        assert!(detached(&b, &anchored).unwrap().iter().all(|d| !d));
        // Cutting above the bottom row from one side to the other frees
        // the three rows above it: 30 particles.
        b.cut(&x, DVec2::new(-0.5, 0.5), DVec2::new(9.5, 0.5));
        let d = detached(&b, &anchored).unwrap();
        for (i, p) in x.iter().enumerate() {
            assert_eq!(d[i], p.y > 0.0, "particle {i} at {p}");
        }
        // One particle (9, 0) cut out of the anchored row is anchored
        // itself, so never detached.
        assert!(!d[9]);
    }

    #[test]
    fn an_isolated_particle_is_detached_and_a_wrong_count_is_refused() {
        let (mut b, x) = lattice();
        let anchored: Vec<bool> = x.iter().map(|p| p.y == 0.0).collect();
        // Ring in the particle at (4, 2): a 12-gon of radius 0.7 m whose
        // corners lie off every bond's direction.
        let c = DVec2::new(4.0, 2.0);
        let corner = |k: usize| c + 0.7 * DVec2::from_angle((10.0 + 30.0 * k as f64).to_radians());
        for k in 0..12 {
            b.cut(&x, corner(k), corner(k + 1));
        }
        let d = detached(&b, &anchored).unwrap();
        assert_eq!(d.iter().filter(|&&d| d).count(), 1);
        assert!(d[24]);
        assert!(detached(&b, &anchored[..39]).is_err());
    }
}
