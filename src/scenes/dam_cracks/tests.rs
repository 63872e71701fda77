//! Crack measures of hand-drawn crack patterns on the Koyna section.

use super::*;
use crate::bonds::{BondDamageRule, PseudoSprings};
use crate::geometry::Lattice;
use crate::neighbour::{CellGrid, NeighbourList, NeighbourSearch};
use approx::assert_relative_eq;

/// The Koyna section's dam particles at 1 m (the row y = 0 belongs to the
/// foundation, as in the dam-and-foundation scene).
fn koyna_sites() -> (GravityDamSection, Vec<DVec2>) {
    let s = GravityDamSection::koyna();
    let sites = Lattice::new(1.0, DVec2::ZERO)
        .unwrap()
        .fill(&s.polygon().unwrap())
        .unwrap();
    let x = sites
        .iter()
        .map(|s| s.position)
        .filter(|p| p.y > 0.5)
        .collect();
    (s, x)
}

fn measure(cracked: impl Fn(DVec2) -> bool) -> DamCracks {
    let (s, x) = koyna_sites();
    let flags: Vec<bool> = x.iter().map(|p| cracked(*p)).collect();
    DamCracks::measure(&s, &x, &flags, 1.0).unwrap()
}

#[test]
fn an_uncracked_dam_has_no_crack_measures() {
    let m = measure(|_| false);
    assert!(!m.neck_cut_through);
    assert_eq!(m.neck_crack_downstream_y_m, None);
    assert_eq!(m.neck_crack_upstream_y_m, None);
    assert_eq!(m.base_crack_start_x_m, None);
    assert_eq!(m.base_crack_interface_length_m, None);
    assert_eq!(m.base_crack_downstream_y_m, None);
    assert_eq!(m.vertical_split_depth_m, None);
}

#[test]
fn a_horizontal_neck_crack_across_the_section_cuts_it_through() {
    // The row at y = 66 m, face to face.
    let m = measure(|p| p.y == 66.0);
    assert!(m.neck_cut_through);
    assert_eq!(m.neck_crack_downstream_y_m, Some(66.0));
    assert_eq!(m.neck_crack_upstream_y_m, Some(66.0));
    // Its interior particles lie 0.5 m below the neck elevation.
    assert_eq!(m.vertical_split_depth_m, Some(0.5));
    assert_eq!(m.base_crack_start_x_m, None);
}

#[test]
fn an_inclined_neck_crack_meets_the_upstream_face_lower() {
    // From the slope change (19.25, 66.5) down to (0, 58), two rows thick.
    let line = |p: DVec2| 66.5 - (19.25 - p.x) * 8.5 / 19.25;
    let m = measure(|p| (p.y - line(p)).abs() <= 1.0);
    assert!(m.neck_cut_through);
    let down = m.neck_crack_downstream_y_m.unwrap();
    let up = m.neck_crack_upstream_y_m.unwrap();
    assert!((65.0..=68.0).contains(&down), "{down}");
    assert!((57.0..=59.0).contains(&up), "{up}");
}

#[test]
fn a_neck_crack_that_stops_short_of_the_upstream_face_does_not_cut_through() {
    let m = measure(|p| p.y == 66.0 && p.x >= 8.0);
    assert!(!m.neck_cut_through);
    assert_eq!(m.neck_crack_downstream_y_m, Some(66.0));
    assert_eq!(m.neck_crack_upstream_y_m, None);
}

#[test]
fn a_vertical_split_below_the_neck_shows_its_depth() {
    // The neck crack and a split at x = 10 m down to y = 5 m.
    let m = measure(|p| p.y == 66.0 || (p.x == 10.0 && p.y >= 5.0 && p.y <= 66.0));
    assert!(m.neck_cut_through);
    assert_eq!(m.vertical_split_depth_m, Some(61.5));
    // A neck crack that turns down the split and reaches the upstream
    // face far below the neck does not cut the neck through.
    let m = measure(|p| {
        (p.y == 66.0 && p.x >= 10.0)
            || (p.x == 10.0 && p.y >= 5.0 && p.y <= 66.0)
            || (p.y == 5.0 && p.x <= 10.0)
    });
    assert!(!m.neck_cut_through);
    assert_eq!(m.neck_crack_upstream_y_m, None);
    assert_eq!(m.vertical_split_depth_m, Some(61.5));
    // A split not connected to the neck band is not counted.
    let m = measure(|p| p.y == 66.0 || (p.x == 10.0 && p.y >= 5.0 && p.y <= 40.0));
    assert_eq!(m.vertical_split_depth_m, Some(0.5));
}

#[test]
fn a_base_crack_along_the_interface_then_up_to_the_downstream_face() {
    // Along the interface row from x = 24 m to 31 m, then at 45° up to
    // the downstream face: (31, 1) + t (1, 1) meets the face
    // x = 70 - 50.75 y / 66.5 near y = 23 m.
    let m = measure(|p| {
        (p.y == 1.0 && (24.0..=31.0).contains(&p.x)) || (p.x - p.y == 30.0 && p.y >= 1.0)
    });
    assert_eq!(m.base_crack_start_x_m, Some(24.0));
    assert_eq!(m.base_crack_interface_length_m, Some(8.0));
    let y = m.base_crack_downstream_y_m.unwrap();
    assert!((21.0..=24.0).contains(&y), "{y}");
    assert!(!m.neck_cut_through);
    assert_eq!(m.vertical_split_depth_m, None);
}

#[test]
fn a_base_crack_that_stays_inside_does_not_meet_the_downstream_face() {
    let m = measure(|p| p.y == 1.0 && (0.0..=10.0).contains(&p.x));
    assert_eq!(m.base_crack_start_x_m, Some(0.0));
    assert_eq!(m.base_crack_interface_length_m, Some(11.0));
    assert_eq!(m.base_crack_downstream_y_m, None);
}

#[test]
fn mismatched_inputs_are_errors() {
    let (s, x) = koyna_sites();
    assert!(DamCracks::measure(&s, &x, &[true], 1.0).is_err());
    let flags = vec![false; x.len()];
    assert!(DamCracks::measure(&s, &x, &flags, 0.0).is_err());
}

/// The bonds of a 20 × 20 square lattice at 1 m with the seed's eight
/// neighbours (support 1.5 m: the nearest and the diagonal ones).
fn lattice_bonds() -> (PseudoSprings, Vec<DVec2>) {
    let x: Vec<DVec2> = (0..400)
        .map(|k| DVec2::new((k % 20) as f64, (k / 20) as f64))
        .collect();
    let mut list = NeighbourList::default();
    CellGrid::new().search(&x, 1.5, &mut list).unwrap();
    let b = PseudoSprings::new(&list, &x, BondDamageRule::Max, 1.0).unwrap();
    (b, x)
}

#[test]
fn a_cut_across_the_square_lattice_breaks_bonds_of_known_directions() {
    // A horizontal cut between rows 9 and 10, across 20 columns, crosses
    // the vertical bond of every column and two diagonals of each of the
    // 19 gaps between columns.
    let (mut b, x) = lattice_bonds();
    b.cut(&x, DVec2::new(-1.0, 9.5), DVec2::new(20.0, 9.5));
    let d = BondDirections::of_broken(&b, &x, |_| true).unwrap();
    assert_eq!(
        d,
        BondDirections {
            deg_0: 0,
            deg_45: 38,
            deg_90: 20,
            other: 0
        }
    );
    // A vertical cut: the mirror image.
    let (mut b, x) = lattice_bonds();
    b.cut(&x, DVec2::new(9.5, -1.0), DVec2::new(9.5, 20.0));
    let d = BondDirections::of_broken(&b, &x, |_| true).unwrap();
    assert_eq!(
        d,
        BondDirections {
            deg_0: 20,
            deg_45: 38,
            deg_90: 0,
            other: 0
        }
    );
    // A 45° cut from corner to corner crosses no diagonal along it: the
    // nearest bonds and the other diagonal.
    let (mut b, x) = lattice_bonds();
    b.cut(&x, DVec2::new(-0.5, 0.0), DVec2::new(19.0, 19.5));
    let d = BondDirections::of_broken(&b, &x, |_| true).unwrap();
    assert_eq!(d.other, 0);
    assert_eq!(d.deg_0, d.deg_90);
    assert!(d.deg_45 > 0 && d.deg_0 > 0, "{d:?}");
    // Only the bonds between included particles count.
    let d = BondDirections::of_broken(&b, &x, |i| x[i].x < 5.0).unwrap();
    assert!(d.deg_0 + d.deg_45 + d.deg_90 < 20);
    assert!(BondDirections::of_broken(&b, &x[..10], |_| true).is_err());
}

#[test]
fn the_largest_displacement_is_relative_to_the_base_and_fails_on_nan() {
    let x0 = [DVec2::ZERO, DVec2::new(1.0, 0.0)];
    let x = [DVec2::new(0.1, 0.0), DVec2::new(1.1, -2.0)];
    let m = largest_displacement(&x, &x0, DVec2::new(0.1, 0.0)).unwrap();
    assert_relative_eq!(m, 2.0, epsilon = 1e-12);
    let bad = [DVec2::new(f64::NAN, 0.0), DVec2::ZERO];
    assert_eq!(largest_displacement(&bad, &x0, DVec2::ZERO), None);
    assert_eq!(displaced_beyond(&x, &x0, DVec2::new(0.1, 0.0), 1.0), 1);
    assert_eq!(displaced_beyond(&x, &x0, DVec2::new(0.1, 0.0), 2.5), 0);
    assert_eq!(displaced_beyond(&bad, &x0, DVec2::ZERO, 1.0), 1);
}

#[test]
fn a_one_particle_band_separates_the_lattice_at_0_and_90_degrees_but_not_at_45() {
    // The seed's lattice bias, counted: a band one particle wide, all of
    // its particles fully damaged, under the `Max` rule (every bond of a
    // damaged particle breaks). Across a band at 0° or 90° no bond is
    // left; across one at 45° each particle of the band leaves the
    // anti-diagonal bond of its two neighbours on either side intact, so
    // the faces stay joined (0.71 bonds per metre of band).
    type OnBand = fn(DVec2) -> bool;
    let bands: [(&str, OnBand, OnBand, usize, BondDirections); 3] = [
        (
            "0°",
            |p| p.y == 10.0,
            |p| p.y > 10.0,
            0,
            BondDirections {
                deg_0: 19,
                deg_45: 76,
                deg_90: 40,
                other: 0,
            },
        ),
        (
            "90°",
            |p| p.x == 10.0,
            |p| p.x > 10.0,
            0,
            BondDirections {
                deg_0: 40,
                deg_45: 76,
                deg_90: 19,
                other: 0,
            },
        ),
        (
            "45°",
            |p| p.x == p.y,
            |p| p.y > p.x,
            19,
            BondDirections {
                deg_0: 38,
                deg_45: 55,
                deg_90: 38,
                other: 0,
            },
        ),
    ];
    for (name, on_band, above, crossing, broken) in bands {
        let (mut b, x) = lattice_bonds();
        let damage: Vec<f64> = x
            .iter()
            .map(|p| if on_band(*p) { 1.0 } else { 0.0 })
            .collect();
        b.update(&damage);
        let list = b.bonds().clone();
        let mut intact_across = 0;
        for i in 0..x.len() {
            for c in list.offsets[i]..list.offsets[i + 1] {
                let j = list.indices[c] as usize;
                let off = |k: usize| !on_band(x[k]);
                let across = off(i) && off(j) && above(x[i]) != above(x[j]);
                if j > i && across && !b.is_broken(c) {
                    intact_across += 1;
                }
            }
        }
        assert_eq!(
            intact_across, crossing,
            "{name}: intact bonds across the band"
        );
        let d = BondDirections::of_broken(&b, &x, |_| true).unwrap();
        assert_eq!(d, broken, "{name}: broken bonds by direction");
    }
}

#[test]
fn overlapping_particles_are_those_within_the_distance_of_another() {
    let (_, mut x) = koyna_sites();
    let n = x.len();
    let all: Vec<usize> = (0..n).collect();
    // Lattice neighbours are dx apart: none within 0.99 dx, all within
    // 1.01 dx.
    assert_eq!(overlapping(&x, &all, 0.99).unwrap(), 0);
    assert_eq!(overlapping(&x, &all, 1.01).unwrap(), n);
    // Three particles moved into the body, one of them exactly onto a
    // site, and one moved to open space beside the dam.
    x[10] = x[500] + DVec2::new(0.2, 0.1);
    x[11] = x[900];
    x[12] = x[1500] + DVec2::new(-0.3, 0.0);
    x[13] = DVec2::new(-30.0, 40.0);
    let brute = |of: &[usize], d: f64| {
        of.iter()
            .filter(|&&i| (0..n).any(|j| j != i && (x[i] - x[j]).length() < d))
            .count()
    };
    // Each moved particle and the one it landed on.
    assert_eq!(overlapping(&x, &all, 0.5).unwrap(), 6);
    assert_eq!(overlapping(&x, &[10, 13], 0.5).unwrap(), 1);
    for d in [0.5, 0.9, 1.01] {
        assert_eq!(overlapping(&x, &all, d).unwrap(), brute(&all, d), "{d}");
    }
    assert!(overlapping(&x, &[n], 0.5).is_err());
    assert!(overlapping(&x, &all, 0.0).is_err());
}
