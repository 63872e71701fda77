//! The reservoir: hydrostatic force and moment, the Westergaard added
//! mass and the uplift against their closed forms, the static reaction of
//! a dam holding back water, and the horizontal-only inertia of an added
//! mass.

use glam::DVec2;
use sph_fracture::damage::Kurumatani;
use sph_fracture::formulation::TotalLagrangian;
use sph_fracture::geometry::{Lattice, Rectangle};
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::loads::{HorizontalAddedMass, ParticleLoads};
use sph_fracture::material::{ElasticMaterial, LinearElastic};
use sph_fracture::neighbour::CellGrid;
use sph_fracture::prelude::*;
use sph_fracture::scenes::{KoynaDam, Reservoir, FOUNDATION};
use sph_fracture::{ParticleFlags, Particles, SimulationBuilder};

const G: f64 = 9.81;

fn koyna_with_water(dx: f64, rotation_deg: f64) -> KoynaDam {
    let mut k = KoynaDam::seed_paper();
    k.dx = dx;
    k.lattice_rotation_deg = rotation_deg;
    k.reservoir = Reservoir {
        level: Reservoir::KOYNA_LEVEL_M,
        water_density: 1000.0,
        westergaard: true,
        uplift: true,
    };
    k
}

#[test]
fn water_loads_match_the_closed_forms() {
    let h = Reservoir::KOYNA_LEVEL_M;
    let (force, moment, added) = (
        1000.0 * G * h * h / 2.0,
        1000.0 * G * h.powi(3) / 6.0,
        7.0 / 12.0 * 1000.0 * h * h,
    );
    for (dx, rotation) in [(2.0, 0.0), (1.0, 0.0), (2.0, 30.0)] {
        let k = koyna_with_water(dx, rotation);
        assert_eq!(k.reservoir.hydrostatic_force(G), force);
        assert_eq!(k.reservoir.hydrostatic_moment(G), moment);
        assert_eq!(k.reservoir.westergaard_mass(), added);
        let p = k.dam_and_foundation().unwrap();
        let w = k.reservoir_loads(&p, G).unwrap();
        let what = format!("dx = {dx} m, lattice at {rotation}°");
        // The face's shares tile it, so the resultant is exact.
        let f = w.pressure.total();
        assert!(
            (f.x / force - 1.0).abs() < 1e-12,
            "{what}: {} vs {force}",
            f.x
        );
        assert_eq!(f.y, 0.0);
        // Each share's force sits at its particle, not its centroid: the
        // moment about the heel is within 1 % (clockwise: negative).
        let m = -w.pressure.moment_about(&p.position, DVec2::ZERO);
        assert!((m / moment - 1.0).abs() < 0.01, "{what}: {m} vs {moment}");
        let a = w.added_mass.as_ref().unwrap();
        assert!((a.total() / added - 1.0).abs() < 1e-12, "{what}");
        assert!(a.check(p.len()).is_ok());
        // The uplift lifts the dam and presses the rock by the same
        // amount: ρ g H B / 2.
        let up: f64 = w.uplift.forces.iter().map(|f| f.y.max(0.0)).sum();
        let lift = k.reservoir.uplift_force(G, k.section.base_width);
        assert!((up / lift - 1.0).abs() < 1e-12, "{what}: {up} vs {lift}");
        assert!(w.uplift.total().length() < 1e-9 * lift, "{what}");
    }
}

#[test]
fn no_water_no_loads_and_bad_levels_are_refused() {
    let mut k = KoynaDam::seed_paper();
    k.dx = 2.0;
    let p = k.dam_and_foundation().unwrap();
    let w = k.reservoir_loads(&p, G).unwrap();
    assert!(w.pressure.is_empty() && w.uplift.is_empty() && w.added_mass.is_none());
    for level in [-1.0, 104.0, f64::NAN] {
        k.reservoir.level = level;
        assert!(k.validate().is_err(), "level {level}");
    }
    // Added mass or uplift without water would be silently nothing.
    k.reservoir = Reservoir::empty();
    k.reservoir.westergaard = true;
    let e = k.validate().unwrap_err().to_string();
    assert!(e.contains("level"), "{e}");
}

#[test]
fn a_relaxed_dam_carries_its_weight_and_its_water_to_the_base() {
    // The base reaction of the static state is the weight plus the
    // water's force, within 1 %; the uplift moves load between the dam and
    // its support but adds none. The full reservoir does not crack Koyna
    // on its foundation.
    let k = koyna_with_water(2.0, 0.0);
    let p = k.dam_and_foundation().unwrap();
    let weight = p.total_mass() * G;
    let w = k.reservoir_loads(&p, G).unwrap();
    let mut sim = SimulationBuilder::new()
        .particles(p)
        .spacing(k.dx)
        .kernel(CubicSpline::new(k.h_ratio * k.dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(k.concrete_elastic()).unwrap())
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .damage(Kurumatani::new(k.concrete).unwrap())
        .undamaged_region(FOUNDATION)
        .gravity(DVec2::new(0.0, -G))
        .particle_loads(w.pressure)
        .particle_loads(w.uplift)
        .build()
        .unwrap();
    let omega1 = std::f64::consts::TAU * KoynaDam::FE_FREQUENCIES_HZ[0];
    sim.relax(2.0 * omega1, 1e-6, 50_000, |_, _, _| {}).unwrap();
    sim.step().unwrap();
    let r = sim.base_reaction();
    let water = k.reservoir.hydrostatic_force(G);
    assert!((r.y / weight - 1.0).abs() < 0.01, "{} vs {weight}", r.y);
    assert!((-r.x / water - 1.0).abs() < 0.01, "{} vs {water}", r.x);
    let d = &sim.formulation().damage().unwrap().damage;
    let max_d = d.iter().cloned().fold(0.0, f64::max);
    assert_eq!(max_d, 0.0, "the static water load cracked the dam");
}

#[test]
fn added_mass_slows_the_horizontal_motion_only() {
    // A free block pushed by a uniform load moves rigidly: with an added
    // mass equal to its own, at half the load's acceleration
    // horizontally and the whole of it vertically.
    let dx = 0.1;
    let block = Rectangle::new(DVec2::ZERO, DVec2::new(0.5, 0.5)).unwrap();
    let mut p = Particles::new();
    let sites = Lattice::new(dx, DVec2::ZERO).unwrap().fill(&block).unwrap();
    p.add_sites(&sites, 2400.0, 0, ParticleFlags::NONE).unwrap();
    let n = p.len();
    let mut loads = ParticleLoads::new();
    for i in 0..n {
        loads.add(i, p.mass[i] * DVec2::new(1.0, 1.0));
    }
    let added = HorizontalAddedMass {
        particles: (0..n).collect(),
        mass: p.mass.clone(),
    };
    let concrete = ElasticMaterial {
        young_modulus: 30e9,
        poisson_ratio: 0.2,
        density: 2400.0,
    };
    let mut sim = SimulationBuilder::new()
        .particles(p)
        .spacing(dx)
        .kernel(CubicSpline::new(1.3 * dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(concrete).unwrap())
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .particle_loads(loads.clone())
        .horizontal_added_mass(added.clone())
        .build()
        .unwrap();
    for _ in 0..200 {
        sim.step().unwrap();
    }
    let t = sim.time();
    for v in &sim.particles().velocity {
        assert!((v.x / (0.5 * t) - 1.0).abs() < 1e-6, "{v} at t = {t}");
        assert!((v.y / t - 1.0).abs() < 1e-6, "{v} at t = {t}");
    }
    // A load on a particle that is not there, and a particle given added
    // mass twice, are refused when the simulation is built.
    let mut stray = loads;
    stray.add(n, DVec2::X);
    let twice = HorizontalAddedMass {
        particles: vec![0, 0],
        mass: vec![1.0, 1.0],
    };
    for (name, l, m) in [("load", Some(stray), None), ("mass", None, Some(twice))] {
        let mut p = Particles::new();
        p.add_sites(&sites, 2400.0, 0, ParticleFlags::NONE).unwrap();
        let mut b = SimulationBuilder::new()
            .particles(p)
            .spacing(dx)
            .kernel(CubicSpline::new(1.3 * dx, Dimension::Two).unwrap())
            .neighbour_search(CellGrid::new())
            .material(LinearElastic::plane_strain(concrete).unwrap())
            .formulation(TotalLagrangian::st_venant_kirchhoff());
        if let Some(l) = l {
            b = b.particle_loads(l);
        }
        if let Some(m) = m {
            b = b.horizontal_added_mass(m);
        }
        assert!(b.build().is_err(), "{name}");
    }
}
