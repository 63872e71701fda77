//! The builder refuses bad parts and bad combinations with actionable errors.

use glam::DVec2;
use sph_fracture::damage::StressSplit;
use sph_fracture::formulation::{TotalLagrangian, UlStress, UpdatedLagrangian};
use sph_fracture::geometry::{Lattice, Rectangle};
use sph_fracture::integrator::TimeStep;
use sph_fracture::kernel::{CubicSpline, Dimension, WendlandC2};
use sph_fracture::material::{ElasticMaterial, LinearElastic};
use sph_fracture::neighbour::{BruteForce, CellGrid};
use sph_fracture::prelude::*;
use sph_fracture::{Error, ParticleFlags, Particles, SimulationBuilder};

fn rock() -> LinearElastic {
    LinearElastic::plane_strain(ElasticMaterial {
        young_modulus: 1e9,
        poisson_ratio: 0.25,
        density: 1000.0,
    })
    .unwrap()
}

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
        .material(rock())
        .formulation(TotalLagrangian::st_venant_kirchhoff())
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
        .formulation(UpdatedLagrangian::seed())
        .material(rock())
        .build()
        .unwrap();
    assert_eq!(sim.formulation().smoothing_length(), 0.2);
}

#[test]
fn each_missing_part_is_named() {
    let cases = [
        (
            SimulationBuilder::new()
                .spacing(0.1)
                .kernel(kernel(0.13))
                .neighbour_search(CellGrid::new())
                .material(rock())
                .formulation(UpdatedLagrangian::seed())
                .build()
                .unwrap_err(),
            "particles",
        ),
        (
            SimulationBuilder::new()
                .particles(block(0.1))
                .kernel(kernel(0.13))
                .neighbour_search(CellGrid::new())
                .material(rock())
                .formulation(UpdatedLagrangian::seed())
                .build()
                .unwrap_err(),
            "spacing",
        ),
        (
            SimulationBuilder::new()
                .particles(block(0.1))
                .spacing(0.1)
                .neighbour_search(CellGrid::new())
                .material(rock())
                .formulation(UpdatedLagrangian::seed())
                .build()
                .unwrap_err(),
            "kernel",
        ),
        (
            SimulationBuilder::new()
                .particles(block(0.1))
                .spacing(0.1)
                .kernel(kernel(0.13))
                .material(rock())
                .formulation(UpdatedLagrangian::seed())
                .build()
                .unwrap_err(),
            "neighbour_search",
        ),
        (
            SimulationBuilder::new()
                .particles(block(0.1))
                .spacing(0.1)
                .kernel(kernel(0.13))
                .neighbour_search(CellGrid::new())
                .formulation(UpdatedLagrangian::seed())
                .build()
                .unwrap_err(),
            "material",
        ),
        (
            SimulationBuilder::new()
                .particles(block(0.1))
                .spacing(0.1)
                .kernel(kernel(0.13))
                .neighbour_search(CellGrid::new())
                .material(rock())
                .build()
                .unwrap_err(),
            "formulation",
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
            .material(rock())
            .formulation(UpdatedLagrangian::seed())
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
        .material(rock())
        .formulation(UpdatedLagrangian::seed())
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
        .material(rock())
        .formulation(UpdatedLagrangian::seed())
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
        .material(rock())
        .formulation(UpdatedLagrangian::seed())
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("particle 7"), "{e}");
}

fn complete() -> SimulationBuilder<CubicSpline, CellGrid, LinearElastic, TotalLagrangian> {
    SimulationBuilder::new()
        .particles(block(0.1))
        .spacing(0.1)
        .kernel(kernel(0.13))
        .neighbour_search(CellGrid::new())
        .material(rock())
        .formulation(TotalLagrangian::st_venant_kirchhoff())
}

#[test]
fn fixed_step_above_the_stable_limit_is_refused_with_the_limit() {
    let limit = complete().build().unwrap().stability_limit().limit;
    let e = complete()
        .time_step(TimeStep::Fixed(1.2 * limit))
        .build()
        .unwrap_err();
    match &e {
        Error::TimeStepAboveLimit { dt, limit: l, .. } => {
            assert_eq!(*dt, 1.2 * limit);
            assert_eq!(*l, limit);
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("allow_unstable_time_step"), "{e}");
    // Opting in builds it, and a step below the limit needs no opt-in.
    let sim = complete()
        .time_step(TimeStep::Fixed(1.2 * limit))
        .allow_unstable_time_step()
        .build()
        .unwrap();
    assert_eq!(sim.dt(), 1.2 * limit);
    assert!(complete()
        .time_step(TimeStep::Fixed(0.9 * limit))
        .build()
        .is_ok());
    for f in [0.0, 1.5, f64::NAN] {
        assert!(complete()
            .time_step(TimeStep::StableFraction(f))
            .build()
            .is_err());
    }
}

#[test]
fn incompatible_options_are_refused() {
    let stress = LinearElastic::plane_stress(ElasticMaterial {
        young_modulus: 1e9,
        poisson_ratio: 0.25,
        density: 1000.0,
    })
    .unwrap();
    let mut ul = UpdatedLagrangian::gray();
    ul.stress = UlStress::EosDeviator;
    let e = complete()
        .material(stress)
        .formulation(ul)
        .build()
        .unwrap_err();
    assert!(matches!(e, Error::IncompatibleParts(_)), "{e:?}");
    let e = complete()
        .formulation(TotalLagrangian::st_venant_kirchhoff().with_hourglass(-1.0))
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("hourglass"), "{e}");
    let mut ul = UpdatedLagrangian::seed();
    ul.xsph = Some(2.0);
    assert!(complete().formulation(ul).build().is_err());
    // A stress split degrades by damage: without a damage law it is a
    // mistake, not a silent no-op.
    let e = complete()
        .stress_split(StressSplit::Spectral)
        .build()
        .unwrap_err();
    assert!(matches!(e, Error::IncompatibleParts(_)), "{e:?}");
    assert!(e.to_string().contains("spectral"), "{e}");
    assert!(complete()
        .stress_split(StressSplit::Isotropic)
        .build()
        .is_ok());
}

#[test]
fn particles_of_another_density_than_the_material_are_refused() {
    // One constitutive model describes every particle: a region of another
    // density would move with the wrong inertia for its stiffness.
    let mut p = block(0.1);
    p.density[7] = 2000.0;
    let e = SimulationBuilder::new()
        .particles(p)
        .spacing(0.1)
        .kernel(kernel(0.13))
        .neighbour_search(CellGrid::new())
        .material(rock())
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .build()
        .unwrap_err();
    assert!(matches!(e, Error::IncompatibleParts(_)), "{e}");
    assert!(
        e.to_string().contains("particle 7") && e.to_string().contains("density"),
        "{e}"
    );
}

#[test]
fn a_damage_law_of_another_material_is_refused() {
    use sph_fracture::damage::{FractureMaterial, Kurumatani};
    // The law's strain threshold f_t / E stands for the strength only with
    // the model's E.
    let concrete = FractureMaterial::koyna_concrete();
    let model = |m: FractureMaterial| LinearElastic::plane_strain(m.elastic(1000.0)).unwrap();
    let build = |law_material: FractureMaterial| {
        SimulationBuilder::new()
            .particles(block(0.1))
            .spacing(0.1)
            .kernel(kernel(0.13))
            .neighbour_search(CellGrid::new())
            .material(model(concrete))
            .formulation(TotalLagrangian::st_venant_kirchhoff())
            .damage(Kurumatani::new(law_material).unwrap())
            .build()
    };
    assert!(build(concrete).is_ok());
    let mut stiffer = concrete;
    stiffer.young_modulus *= 1.1;
    let e = build(stiffer).unwrap_err();
    assert!(e.to_string().contains("damage law assumes E"), "{e}");
    let mut other_nu = concrete;
    other_nu.poisson_ratio = 0.3;
    assert!(build(other_nu).is_err());
}

#[test]
fn the_frictional_split_is_refused_where_its_slip_cannot_be_kept() {
    use sph_fracture::damage::{FractureMaterial, Kurumatani};
    use sph_fracture::integrator::PredictorCorrector;
    let concrete = FractureMaterial::koyna_concrete();
    let damaged = |friction: f64| {
        SimulationBuilder::new()
            .particles(block(0.1))
            .spacing(0.1)
            .kernel(kernel(0.13))
            .neighbour_search(CellGrid::new())
            .material(LinearElastic::plane_strain(concrete.elastic(1000.0)).unwrap())
            .formulation(TotalLagrangian::small_strain())
            .damage(Kurumatani::new(concrete).unwrap())
            .stress_split(StressSplit::Frictional { friction })
    };
    assert!(damaged(0.7).build().is_ok());
    // A friction coefficient that is no number of one.
    for bad in [-0.5, f64::NAN] {
        let e = damaged(bad).build().unwrap_err();
        assert!(e.to_string().contains("friction"), "{e}");
    }
    // The slip is measured from the reference configuration.
    let e = damaged(0.7)
        .formulation(UpdatedLagrangian::seed())
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("total-Lagrangian"), "{e}");
    // A predicted state would slip for good.
    let e = damaged(0.7)
        .integrator(PredictorCorrector::new())
        .build()
        .unwrap_err();
    assert!(matches!(e, Error::IncompatibleParts(_)), "{e:?}");
    assert!(e.to_string().contains("Leapfrog"), "{e}");
}
