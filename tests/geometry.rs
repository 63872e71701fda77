//! Lattice fills of the Koyna section and its foundation (docs/validation.md, "The Koyna dam").

use approx::assert_relative_eq;
use glam::DVec2;
use sph_fracture::geometry::{GravityDamSection, Lattice, Rectangle, Shape};

#[test]
fn koyna_section_at_half_metre_holds_14547_particles() {
    let dam = GravityDamSection::koyna().polygon().unwrap();
    let sites = Lattice::new(0.5, DVec2::ZERO).unwrap().fill(&dam).unwrap();
    // docs/validation.md, "The Koyna dam": 14 547 with boundary points included (the seed paper
    // reports 14 521, a 0.2 % match).
    assert_eq!(sites.len(), 14_547);
    let area: f64 = sites.iter().map(|s| s.area).sum();
    let exact = dam.area();
    let rel = (area - exact) / exact;
    println!("Koyna dam: particle area {area:.4} m², polygon {exact:.4} m², relative {rel:.2e}");
    // Every bit of the polygon belongs to exactly one site: the clipped
    // cells tile it, and slivers of outside cells go to a neighbour. Uniform
    // dx² volumes would instead be 1.3 % high.
    assert!(rel.abs() < 1e-12, "relative area error {rel}");
}

#[test]
fn koyna_foundation_block_holds_8601_particles_and_exact_area() {
    let block = Rectangle::new(DVec2::new(0.0, -30.0), DVec2::new(70.0, 0.0)).unwrap();
    let sites = Lattice::new(0.5, DVec2::ZERO)
        .unwrap()
        .fill(&block)
        .unwrap();
    assert_eq!(sites.len(), 141 * 61);
    assert_eq!(sites.len(), 8_601);
    let area: f64 = sites.iter().map(|s| s.area).sum();
    assert_relative_eq!(area, 2100.0, max_relative = 1e-12);
}

#[test]
fn polygon_sites_are_inside_and_interior_cells_are_full() {
    let dam = GravityDamSection::koyna().polygon().unwrap();
    let sites = Lattice::new(1.0, DVec2::ZERO).unwrap().fill(&dam).unwrap();
    for s in &sites {
        assert!(dam.contains(s.position, 1e-9));
        assert!(s.area > 0.0 && s.area <= 2.0);
        if dam.distance_to_boundary(s.position) > 2.5 {
            assert_relative_eq!(s.area, 1.0, epsilon = 1e-12);
        }
    }
}
