//! The cell grid returns exactly the brute-force pair set (docs/validation.md, "Cases with known answers").

use glam::DVec2;
use proptest::prelude::*;
use sph_fracture::neighbour::{BruteForce, CellGrid, NeighbourList, NeighbourSearch};

fn both(positions: &[DVec2], radius: f64) -> (NeighbourList, NeighbourList) {
    let mut grid = NeighbourList::default();
    let mut brute = NeighbourList::default();
    CellGrid::new()
        .search(positions, radius, &mut grid)
        .unwrap();
    BruteForce.search(positions, radius, &mut brute).unwrap();
    (grid, brute)
}

fn lattice(nx: usize, ny: usize, dx: f64, origin: DVec2) -> Vec<DVec2> {
    let mut v = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            v.push(origin + DVec2::new(i as f64, j as f64) * dx);
        }
    }
    v
}

#[test]
fn lattice_neighbour_counts_are_the_known_shells() {
    let dx = 0.5;
    let pts = lattice(30, 30, dx, DVec2::new(-3.0, 7.0));
    // Support 2h for h = 0.9 dx (the seed's): 8 neighbours; h = 1.3 dx: 20;
    // h = 2 dx: r < 4 dx holds 44.
    for (ratio, expected) in [(0.9, 8), (1.3, 20), (2.0, 44)] {
        let (grid, brute) = both(&pts, 2.0 * ratio * dx);
        assert_eq!(grid, brute, "h = {ratio} dx");
        let centre = 15 * 30 + 15;
        assert_eq!(grid.neighbours(centre).len(), expected, "h = {ratio} dx");
    }
}

#[test]
fn symmetric_and_self_free() {
    let pts = lattice(17, 9, 1.0, DVec2::ZERO);
    let (grid, _) = both(&pts, 2.6);
    for i in 0..pts.len() {
        for &j in grid.neighbours(i) {
            assert_ne!(j as usize, i);
            assert!(grid.neighbours(j as usize).contains(&(i as u32)));
        }
    }
}

#[test]
fn far_outlier_uses_sparse_cells_and_still_agrees() {
    let mut pts = lattice(20, 20, 0.1, DVec2::ZERO);
    pts.push(DVec2::new(1e6, -3e5));
    pts.push(DVec2::new(1e6 + 0.05, -3e5));
    let (grid, brute) = both(&pts, 0.26);
    assert_eq!(grid, brute);
    assert_eq!(grid.neighbours(400), &[401]);
}

#[test]
fn bad_input_is_an_error() {
    let mut list = NeighbourList::default();
    let pts = vec![DVec2::ZERO, DVec2::new(f64::NAN, 0.0)];
    let e = CellGrid::new().search(&pts, 1.0, &mut list).unwrap_err();
    assert!(e.to_string().contains("particle 1"), "{e}");
    assert!(CellGrid::new().search(&pts[..1], 0.0, &mut list).is_err());
    assert!(BruteForce
        .search(&pts[..1], f64::INFINITY, &mut list)
        .is_err());
    CellGrid::new().search(&[], 1.0, &mut list).unwrap();
    assert!(list.is_empty());
}

#[test]
fn grid_memory_reuse_gives_the_same_answer() {
    let mut grid = CellGrid::new();
    let mut a = NeighbourList::default();
    let mut b = NeighbourList::default();
    let big = lattice(40, 40, 0.3, DVec2::ZERO);
    let small = lattice(5, 7, 0.3, DVec2::new(2.0, 2.0));
    grid.search(&big, 0.7, &mut a).unwrap();
    grid.search(&small, 0.7, &mut a).unwrap();
    BruteForce.search(&small, 0.7, &mut b).unwrap();
    assert_eq!(a, b);
}

fn cloud() -> impl Strategy<Value = Vec<DVec2>> {
    prop::collection::vec((-50.0f64..50.0, -20.0f64..20.0), 1..400)
        .prop_map(|v| v.into_iter().map(|(x, y)| DVec2::new(x, y)).collect())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    #[test]
    fn random_clouds_match_brute_force(pts in cloud(), radius in 0.05f64..15.0) {
        let (grid, brute) = both(&pts, radius);
        prop_assert_eq!(grid, brute);
    }

    #[test]
    fn jittered_lattices_match_brute_force(
        nx in 1usize..40,
        ny in 1usize..40,
        ratio in prop::sample::select(vec![0.9, 1.0, 1.3, 1.5, 2.0]),
        jitter in prop::collection::vec((-0.2f64..0.2, -0.2f64..0.2), 1600),
    ) {
        let dx = 0.5;
        let mut pts = lattice(nx, ny, dx, DVec2::new(0.25, -1.0));
        for (p, (jx, jy)) in pts.iter_mut().zip(jitter) {
            *p += DVec2::new(jx, jy) * dx;
        }
        let (grid, brute) = both(&pts, 2.0 * ratio * dx);
        prop_assert_eq!(grid, brute);
    }

    /// Exact lattices put many pairs at exactly the search radius (r = dx,
    /// √2 dx, ...): both searches must treat the boundary the same way.
    #[test]
    fn exact_lattices_at_shell_radii_match_brute_force(
        nx in 1usize..30,
        shell in prop::sample::select(vec![1.0, 2f64.sqrt(), 2.0, 5f64.sqrt()]),
        dx in prop::sample::select(vec![0.5, 0.1, 1e-3, 7.0]),
    ) {
        let pts = lattice(nx, 25, dx, DVec2::new(-13.0 * dx, 3.0 * dx));
        let (grid, brute) = both(&pts, shell * dx);
        prop_assert_eq!(grid, brute);
    }
}
