//! The builder refuses bad parts and bad combinations with actionable errors.

use glam::DVec2;
use sph_fracture::geometry::{Lattice, Rectangle};
use sph_fracture::kernel::{CubicSpline, Dimension, Kernel, WendlandC2};
use sph_fracture::neighbour::{BruteForce, CellGrid};
use sph_fracture::{Error, ParticleFlags, Particles, SimulationBuilder};

fn block(dx: f64) -> Particles {
    let r = Rectangle::new(DVec2::ZERO, DVec2::new(1.0, 0.5)).unwrap();
    let mut p = Particles::new();
    p.add_sites(
        &Lattice::new(dx, DVec2::ZERO).unwrap().fill(&r).unwrap(),
        1000.0,
        0,
        ParticleFlags::NONE,
    )
    .unwrap();
    p
}

fn kernel(h: f64) -> CubicSpline {
    CubicSpline::new(h, Dimension::Two).unwrap()
}

#[test]
fn complete_builder_builds_and_finds_neighbours() {
    let sim = SimulationBuilder::new()
        .particles(block(0.1))
        .spacing(0.1)
        .kernel(kernel(0.13))
        .neighbour_search(CellGrid::new())
        .build()
        .unwrap();
    assert_eq!(sim.particles().len(), 11 * 6);
    assert_eq!(sim.time(), 0.0);
    // Interior particle (5, 3): the full 20-neighbour shell of h = 1.3 dx.
    assert_eq!(sim.neighbours().neighbours(3 * 11 + 5).len(), 20);
}

#[test]
fn any_kernel_and_search_combine() {
    let sim = SimulationBuilder::new()
        .neighbour_search(BruteForce)
        .kernel(WendlandC2::new(0.2, Dimension::Two).unwrap())
        .spacing(0.1)
        .particles(block(0.1))
        .build()
        .unwrap();
    assert_eq!(sim.kernel().support_radius(), 0.4);
}

#[test]
fn each_missing_part_is_named() {
    let cases = [
        (
            SimulationBuilder::new()
                .spacing(0.1)
                .kernel(kernel(0.13))
                .neighbour_search(CellGrid::new())
                .build()
                .unwrap_err(),
            "particles",
        ),
        (
            SimulationBuilder::new()
                .particles(block(0.1))
                .kernel(kernel(0.13))
                .neighbour_search(CellGrid::new())
                .build()
                .unwrap_err(),
            "spacing",
        ),
        (
            SimulationBuilder::new()
                .particles(block(0.1))
                .spacing(0.1)
                .neighbour_search(CellGrid::new())
                .build()
                .unwrap_err(),
            "kernel",
        ),
        (
            SimulationBuilder::new()
                .particles(block(0.1))
                .spacing(0.1)
                .kernel(kernel(0.13))
                .build()
                .unwrap_err(),
            "neighbour_search",
        ),
    ];
    for (err, setter) in cases {
        assert!(matches!(err, Error::MissingPart { .. }), "{err:?}");
        assert!(err.to_string().contains(setter), "{err}");
    }
}

#[test]
fn bad_numbers_are_refused_with_their_value() {
    for dx in [0.0, -0.1, f64::NAN] {
        let e = SimulationBuilder::new()
            .particles(block(0.1))
            .spacing(dx)
            .kernel(kernel(0.13))
            .neighbour_search(CellGrid::new())
            .build()
            .unwrap_err();
        assert!(
            matches!(e, Error::InvalidParameter { name: "dx", .. }),
            "{e:?}"
        );
    }
    assert!(CubicSpline::new(-1.0, Dimension::Two).is_err());
}

#[test]
fn kernel_too_narrow_for_the_spacing_is_incompatible() {
    let e = SimulationBuilder::new()
        .particles(block(0.1))
        .spacing(0.1)
        .kernel(kernel(0.04))
        .neighbour_search(CellGrid::new())
        .build()
        .unwrap_err();
    assert!(matches!(e, Error::IncompatibleParts(_)), "{e:?}");
    assert!(e.to_string().contains("raise h above 0.05"), "{e}");
}

#[test]
fn empty_or_non_finite_particles_are_refused() {
    let e = SimulationBuilder::new()
        .particles(Particles::new())
        .spacing(0.1)
        .kernel(kernel(0.13))
        .neighbour_search(CellGrid::new())
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("empty"), "{e}");
    let mut p = block(0.1);
    p.position[7] = DVec2::new(f64::INFINITY, 0.0);
    let e = SimulationBuilder::new()
        .particles(p)
        .spacing(0.1)
        .kernel(kernel(0.13))
        .neighbour_search(CellGrid::new())
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("particle 7"), "{e}");
}
