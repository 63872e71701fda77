//! Elastic solid dynamics against analytical and published numbers
//! (docs/validation.md, "Cases with known answers"): patch test, P-wave, oscillating plate, conservation,
//! colliding rings, stable time step, thread independence.
//!
//! Run with `--nocapture` to see the measured values.

use glam::{DMat2, DVec2};
use sph_fracture::damage::NoDamage;
use sph_fracture::formulation::{FormulationSpec, SolverParts, TotalLagrangian, UpdatedLagrangian};
use sph_fracture::geometry::{Lattice, Rectangle};
use sph_fracture::integrator::{PredictorCorrector, TimeStep};
use sph_fracture::kernel::{CubicSpline, Dimension, Kernel};
use sph_fracture::loads::ConstantVelocity;
use sph_fracture::material::{Constitutive, ElasticMaterial, LinearElastic};
use sph_fracture::neighbour::CellGrid;
use sph_fracture::prelude::*;
use sph_fracture::scenes::{count_clusters, CollidingRings, OscillatingPlate, PlateLattice};
use sph_fracture::tensor::SymTensor2;
use sph_fracture::{Error, ParticleFlags, ParticleInit, Particles, Simulation, SimulationBuilder};

const ROCK: ElasticMaterial = ElasticMaterial {
    young_modulus: 1.0e9,
    poisson_ratio: 0.25,
    density: 2000.0,
};

fn block(nx: usize, ny: usize, dx: f64) -> Particles {
    let r = Rectangle::new(
        DVec2::ZERO,
        DVec2::new((nx - 1) as f64 * dx, (ny - 1) as f64 * dx),
    )
    .unwrap();
    let mut p = Particles::new();
    let sites = Lattice::new(dx, DVec2::ZERO).unwrap().fill(&r).unwrap();
    p.add_sites(&sites, ROCK.density, 0, ParticleFlags::NONE)
        .unwrap();
    // Uniform volumes: every particle carries a full cell, so that the
    // interior sums are those of an unbounded lattice.
    for i in 0..p.len() {
        p.volume[i] = dx * dx;
        p.mass[i] = ROCK.density * dx * dx;
    }
    p
}

fn parts(dx: f64, ratio: f64) -> SolverParts<CubicSpline, LinearElastic, CellGrid, NoDamage> {
    SolverParts::elastic(
        CubicSpline::new(ratio * dx, Dimension::Two).unwrap(),
        LinearElastic::plane_strain(ROCK).unwrap(),
        CellGrid::new(),
        dx,
    )
}

fn grad_of_field() -> DMat2 {
    // ∂u_i/∂x_j, columns are ∂/∂x and ∂/∂y.
    DMat2::from_cols(DVec2::new(1.0e-4, -0.4e-4), DVec2::new(0.7e-4, -2.0e-4))
}

fn interior(p: &Particles, margin: f64) -> Vec<usize> {
    let (lo, hi) = p.position.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(a, b), x| (a.min(*x), b.max(*x)),
    );
    (0..p.len())
        .filter(|&i| {
            let x = p.position[i];
            x.x > lo.x + margin && x.x < hi.x - margin && x.y > lo.y + margin && x.y < hi.y - margin
        })
        .collect()
}

#[test]
fn patch_test_total_lagrangian_is_exact_everywhere() {
    let dx = 0.1;
    let p0 = block(24, 20, dx);
    let mut solver = TotalLagrangian::st_venant_kirchhoff()
        .into_solver(parts(dx, 1.3), &p0)
        .unwrap();
    let a = grad_of_field();
    let mut p = p0.clone();
    for x in p.position.iter_mut() {
        *x += a * *x;
    }
    let mut acc = vec![DVec2::ZERO; p.len()];
    solver.accelerations(&p, &mut acc);
    let f = DMat2::IDENTITY + a;
    let expected = SymTensor2::from_mat2_sym((f.transpose() * f - DMat2::IDENTITY) * 0.5, 0.0);
    let strain = solver.strain(&p);
    let worst = strain
        .iter()
        .map(|e| {
            (e.xx - expected.xx)
                .abs()
                .max((e.yy - expected.yy).abs())
                .max((e.xy - expected.xy).abs())
        })
        .fold(0.0_f64, f64::max);
    println!(
        "TL patch test: worst strain error {worst:.2e} on strain {:.1e}",
        expected.xx.abs()
    );
    // Corrected gradients reproduce a linear field at every particle,
    // boundary included.
    assert!(worst < 1e-10 * 1e-4 * 1e4, "worst strain error {worst}");
    // Uniform stress: no force where every neighbour has a full
    // neighbourhood too (two support radii from the boundary).
    let amax = interior(&p0, 5.3 * dx)
        .iter()
        .map(|&i| acc[i].length())
        .fold(0.0_f64, f64::max);
    let scale = solver.stress()[0].xx.abs() / (ROCK.density * dx);
    assert!(
        amax < 1e-9 * scale,
        "interior acceleration {amax} vs scale {scale}"
    );
}

#[test]
fn patch_test_updated_lagrangian_velocity_gradient() {
    let dx = 0.1;
    let p0 = block(24, 20, dx);
    let a = grad_of_field();
    for corrected in [false, true] {
        let spec = if corrected {
            UpdatedLagrangian::seed().with_kernel_correction()
        } else {
            UpdatedLagrangian::seed()
        };
        let mut p = p0.clone();
        for i in 0..p.len() {
            p.velocity[i] = a * p.position[i];
        }
        let mut solver = spec.into_solver(parts(dx, 1.3), &p).unwrap();
        solver.compute_rates(&p).unwrap();
        solver.advance(1.0, &mut p);
        let expected = SymTensor2::from_mat2_sym(a, 0.0);
        let strain = solver.strain(&p);
        let err = |i: usize| {
            let e = strain[i];
            (e.xx - expected.xx)
                .abs()
                .max((e.yy - expected.yy).abs())
                .max((e.xy - expected.xy).abs())
        };
        let all = (0..p.len()).map(err).fold(0.0_f64, f64::max);
        let inner = interior(&p0, 2.7 * dx)
            .into_iter()
            .map(err)
            .fold(0.0_f64, f64::max);
        println!(
            "UL patch test (corrected = {corrected}): interior {inner:.2e}, all {all:.2e} on 1e-4"
        );
        if corrected {
            assert!(all < 1e-15, "corrected gradient error {all}");
        } else {
            // Uncorrected: the interior first moment is 1.05 % off (see the
            // kernel-moment tests); boundaries are far worse.
            assert!(inner < 0.02 * 2.0e-4, "interior error {inner}");
            assert!(all > 10.0 * inner);
        }
        // Uniform strain gives uniform stress: no interior force.
        let mut acc = vec![DVec2::ZERO; p.len()];
        p.velocity.iter_mut().for_each(|v| *v = DVec2::ZERO);
        solver.accelerations(&p, &mut acc);
        let amax = interior(&p0, 5.3 * dx)
            .iter()
            .map(|&i| acc[i].length())
            .fold(0.0_f64, f64::max);
        let scale = solver.stress()[0].xx.abs() / (ROCK.density * dx);
        assert!(
            amax < 1e-9 * scale,
            "interior acceleration {amax} vs {scale}"
        );
    }
}

/// A piston drives the left face of a plane-strain block at `v0`. The front
/// passes probes at `x = 0.4 m` and `0.8 m` on the centre line (y = 0.6 m)
/// at `x / c_p`, before the release from the free top and bottom faces
/// reaches them, and
/// the mean stress behind it is `ρ c_p v0`. Returns (arrival at 0.8 m, exact
/// arrival, front speed between the probes, c_p, stress behind the front,
/// `ρ c_p v0`).
fn p_wave<Fs: FormulationSpec>(spec: Fs) -> [f64; 6] {
    let dx = 0.01;
    let (nx, ny) = (121, 121);
    let mut p = block(nx, ny, dx);
    for i in 0..p.len() {
        if p.position[i].x < 0.5 * dx {
            p.flags[i] = ParticleFlags::DRIVEN;
        }
    }
    let v0 = 0.01;
    let mat = LinearElastic::plane_strain(ROCK).unwrap();
    let c_p = mat.p_wave_speed();
    let mut sim = SimulationBuilder::new()
        .particles(p)
        .spacing(dx)
        .kernel(CubicSpline::new(1.3 * dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(mat)
        .formulation(spec)
        .prescribed_motion(ConstantVelocity {
            velocity: DVec2::new(v0, 0.0),
        })
        .build()
        .unwrap();
    let at = |x: f64| 60 * nx + (x / dx).round() as usize; // row y = 0.6 m
    let probes = [at(0.4), at(0.8)];
    let mut arrival = [f64::NAN; 2];
    let mut last = [(0.0, 0.0); 2];
    let mut stress_behind = f64::NAN;
    let t_end = 1.05 * 0.8 / c_p;
    sim.run_until(t_end, 1, |s| {
        for k in 0..2 {
            let v = s.particles().velocity[probes[k]].x;
            let (t0, v_prev) = last[k];
            if arrival[k].is_nan() && v >= 0.5 * v0 {
                arrival[k] = t0 + (s.time() - t0) * (0.5 * v0 - v_prev) / (v - v_prev);
            }
            last[k] = (s.time(), v);
        }
        // At t = 0.7/c_p the release from the piston's corners has reached
        // x = 0.36 m on the centre row and the front is at 0.7 m: average
        // from 0.38 m to 0.6 m, which smooths SPH's dispersive ringing
        // (±20 % particle to particle).
        if stress_behind.is_nan() && s.time() >= 0.7 / c_p {
            let row: Vec<usize> = (38..=60).map(|k| 60 * nx + k).collect();
            stress_behind = -row.iter().map(|&i| s.stress()[i].xx).sum::<f64>() / row.len() as f64;
        }
        Ok(())
    })
    .unwrap();
    let speed = 0.4 / (arrival[1] - arrival[0]);
    [
        arrival[1],
        0.8 / c_p,
        speed,
        c_p,
        stress_behind,
        ROCK.density * c_p * v0,
    ]
}

#[test]
fn p_wave_arrives_at_x_over_cp() {
    for (name, [t, t_exact, c, c_p, s, s_exact]) in [
        (
            "total-Lagrangian",
            p_wave(TotalLagrangian::st_venant_kirchhoff()),
        ),
        (
            "updated-Lagrangian",
            p_wave(UpdatedLagrangian::gray().with_kernel_correction()),
        ),
    ] {
        println!(
            "P-wave {name}: arrival at 0.8 m {t:.4e} s vs x/c_p {t_exact:.4e} s ({:+.2} %), front speed {c:.1} vs c_p {c_p:.1} m/s ({:+.2} %), impact stress {s:.4e} vs ρ c_p v0 {s_exact:.4e} Pa ({:+.2} %)",
            100.0 * (t / t_exact - 1.0),
            100.0 * (c / c_p - 1.0),
            100.0 * (s / s_exact - 1.0)
        );
        assert!(
            (t / t_exact - 1.0).abs() < 0.02,
            "{name}: arrival {t} vs {t_exact}"
        );
        assert!(
            (c / c_p - 1.0).abs() < 0.02,
            "{name}: front speed {c} vs {c_p}"
        );
        assert!(
            (s / s_exact - 1.0).abs() < 0.03,
            "{name}: stress {s} vs {s_exact}"
        );
    }
}

/// Runs the oscillating plate; returns (period, relative energy drift).
fn plate<Fs: FormulationSpec>(
    spec: Fs,
    rows: usize,
    ratio: f64,
    lattice: PlateLattice,
    periods: f64,
) -> (f64, f64) {
    let run = OscillatingPlate::gray(rows, lattice)
        .measure_period(spec, ratio, periods)
        .unwrap();
    (run.period_s.expect("a full swing"), run.energy_drift)
}

#[test]
fn plate_period_total_lagrangian_converges_to_the_continuum() {
    let t_ref = OscillatingPlate::CONTINUUM_PERIOD;
    let tl = || TotalLagrangian::st_venant_kirchhoff();
    let (t10, _) = plate(tl(), 10, 1.3, PlateLattice::CellCentred, 1.2);
    let (t20, _) = plate(tl(), 20, 1.3, PlateLattice::CellCentred, 1.2);
    let (e10, e20) = (t10 / t_ref - 1.0, t20 / t_ref - 1.0);
    println!("plate TL cell-centred h=1.3dx: H/10 {t10:.4} s ({:+.2} %), H/20 {t20:.4} s ({:+.2} %) vs 0.2552 s", 100.0 * e10, 100.0 * e20);
    assert!(e20.abs() < 0.03, "H/20 error {e20}");
    assert!(e20.abs() < e10.abs(), "no convergence: {e10} then {e20}");
}

#[test]
fn plate_period_updated_lagrangian_beats_pysph_and_converges() {
    // docs/validation.md, "Cases with known answers": PySPH's identical scheme on its node lattice gives
    // 0.2907 s at H/10 (+14.4 % on thin-plate theory) and 0.2862 s at H/20.
    let thin = OscillatingPlate::gray(10, PlateLattice::Nodes).thin_plate_period();
    let (t10, d10) = plate(
        UpdatedLagrangian::gray(),
        10,
        1.3,
        PlateLattice::Nodes,
        1.25,
    );
    let (t20, d20) = plate(
        UpdatedLagrangian::gray(),
        20,
        1.3,
        PlateLattice::Nodes,
        1.25,
    );
    println!(
        "plate UL (Gray, artificial stress) node lattice h=1.3dx: H/10 {t10:.4} s ({:+.2} % on thin plate, energy {:+.1} %), H/20 {t20:.4} s ({:+.2} %, energy {:+.1} %); PySPH 0.2907 / 0.2862 s",
        100.0 * (t10 / thin - 1.0),
        100.0 * d10,
        100.0 * (t20 / thin - 1.0),
        100.0 * d20
    );
    assert!(t10 <= 0.2907, "H/10 {t10} worse than PySPH's 0.2907 s");
    assert!(
        (t20 / thin - 1.0).abs() < (t10 / thin - 1.0).abs(),
        "no convergence"
    );
}

#[test]
fn energy_is_conserved_without_viscosity() {
    // Total-Lagrangian plate, no viscosity, no damping: 5 periods.
    let (t, drift) = plate(
        TotalLagrangian::st_venant_kirchhoff(),
        10,
        1.3,
        PlateLattice::CellCentred,
        5.0,
    );
    println!(
        "energy drift TL plate over 5 periods: {:+.2e} (period {t:.4} s)",
        drift
    );
    assert!(drift.abs() < 0.01, "drift {drift}");
    // The predictor-corrector too.
    let plate_pc = OscillatingPlate::gray(6, PlateLattice::CellCentred);
    let (particles, _) = plate_pc.particles().unwrap();
    let dx = plate_pc.dx();
    let mut sim = SimulationBuilder::new()
        .particles(particles)
        .spacing(dx)
        .kernel(CubicSpline::new(1.3 * dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(plate_pc.material).unwrap())
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .integrator(PredictorCorrector::new())
        .build()
        .unwrap();
    let e0 = sim.kinetic_energy() + sim.strain_energy();
    sim.run_until(5.0 * 0.29, 1000, |_| Ok(())).unwrap();
    let drift = (sim.kinetic_energy() + sim.strain_energy()) / e0 - 1.0;
    println!("energy drift TL plate (H/6), predictor-corrector, 5 periods: {drift:+.2e}");
    assert!(drift.abs() < 0.01, "drift {drift}");
}

/// A free block with a smooth, non-uniform initial velocity field.
fn free_block_sim<Fs: FormulationSpec>(
    spec: Fs,
) -> Simulation<
    Fs::Solver<CubicSpline, LinearElastic, CellGrid, NoDamage>,
    sph_fracture::integrator::Leapfrog,
> {
    let dx = 0.05;
    let mut p = block(20, 14, dx);
    for i in 0..p.len() {
        let x = p.position[i];
        p.velocity[i] = DVec2::new(
            0.3 + 0.2 * (3.0 * x.y).sin(),
            -0.1 + 0.25 * (2.0 * x.x).cos(),
        );
    }
    SimulationBuilder::new()
        .particles(p)
        .spacing(dx)
        .kernel(CubicSpline::new(1.3 * dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(ROCK).unwrap())
        .formulation(spec)
        .build()
        .unwrap()
}

fn momentum_drift<F: Formulation, I: sph_fracture::integrator::TimeIntegrator>(
    sim: &mut Simulation<F, I>,
) -> f64 {
    let p0 = sim.linear_momentum();
    for _ in 0..400 {
        sim.step().unwrap();
    }
    let scale: f64 = (0..sim.particles().len())
        .map(|i| sim.particles().mass[i] * sim.particles().velocity[i].length())
        .sum();
    (sim.linear_momentum() - p0).length() / scale
}

#[test]
fn linear_momentum_of_a_free_body_is_conserved() {
    let tl = momentum_drift(&mut free_block_sim(TotalLagrangian::st_venant_kirchhoff()));
    let ul = momentum_drift(&mut free_block_sim(UpdatedLagrangian::gray()));
    let ulc = momentum_drift(&mut free_block_sim(
        UpdatedLagrangian::gray().with_kernel_correction(),
    ));
    println!("momentum drift over 400 steps (relative to Σ m|v|): TL {tl:.1e}, UL {ul:.1e}, UL corrected {ulc:.1e}");
    // Every pair force is antisymmetric, kernel correction included (each
    // particle's correction multiplies its own stress): round-off only.
    for (name, d) in [("TL", tl), ("UL", ul), ("UL corrected", ulc)] {
        assert!(d < 1e-12, "{name}: {d}");
    }
}

/// Runs the rings to rebound; returns (mean x-velocity of the left ring at
/// the end / initial speed, largest cluster count after contact, final
/// cluster count).
fn rings<Fs: FormulationSpec>(spec: Fs) -> (f64, usize, usize) {
    let dx = 1e-3;
    let scene = CollidingRings::gray(dx);
    let mut sim = SimulationBuilder::new()
        .particles(scene.particles().unwrap())
        .spacing(dx)
        .kernel(CubicSpline::new(1.5 * dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(scene.material).unwrap())
        .formulation(spec)
        .build()
        .unwrap();
    let mut worst = 0;
    sim.run_until(4e-4, 100, |s| {
        if s.time() > scene.contact_time() {
            worst = worst.max(count_clusters(&s.particles().position, 1.5 * dx)?);
        }
        Ok(())
    })
    .unwrap();
    let p = sim.particles();
    let left: Vec<usize> = (0..p.len()).filter(|&i| p.region[i] == 0).collect();
    let vx = left.iter().map(|&i| p.velocity[i].x).sum::<f64>() / left.len() as f64;
    (
        vx / scene.speed(),
        worst,
        count_clusters(&p.position, 1.5 * dx).unwrap(),
    )
}

#[test]
fn colliding_rings_fragment_only_without_artificial_stress() {
    let (v_as, _, n_as) = rings(UpdatedLagrangian::gray());
    let (v_tl, _, n_tl) = rings(TotalLagrangian::st_venant_kirchhoff().with_contact(1.0));
    let (v_no, worst_no, n_no) = rings(UpdatedLagrangian::gray().without_artificial_stress());
    println!("rings at 4e-4 s (left ring's mean v_x / initial speed, clusters): UL+AS {v_as:+.2} {n_as}; TL+contact {v_tl:+.2} {n_tl}; UL without AS {v_no:+.2} {n_no} (up to {worst_no})");
    // With artificial stress, and total-Lagrangian: two intact rings moving
    // apart.
    assert!(v_as < -0.5 && n_as == 2, "UL+AS: {v_as} {n_as}");
    assert!(v_tl < -0.5 && n_tl == 2, "TL: {v_tl} {n_tl}");
    // Without it the documented failure: tensile instability, clumping and
    // fragments, and no clean rebound.
    assert!(
        worst_no > 2 && n_no > 2,
        "UL without AS did not fragment: {worst_no} {n_no}"
    );
    assert!(v_no > -0.5, "UL without AS rebounded: {v_no}");
}

#[test]
fn unstable_run_reports_step_particle_and_quantity() {
    let dx = 0.05;
    let p = block(10, 10, dx);
    let mut sim = SimulationBuilder::new()
        .particles(p)
        .spacing(dx)
        .kernel(CubicSpline::new(1.3 * dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(ROCK).unwrap())
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .time_step(TimeStep::Fixed(1.0))
        .allow_unstable_time_step()
        .gravity(DVec2::new(0.0, -9.81))
        .build()
        .unwrap();
    let e = sim.run_until(1e3, 1, |_| Ok(())).unwrap_err();
    match &e {
        Error::Unstable {
            step,
            particle,
            quantity,
            ..
        } => {
            assert!(*step > 0 && *particle < 100);
            assert!(!quantity.is_empty());
        }
        other => panic!("{other:?}"),
    }
    let msg = e.to_string();
    assert!(msg.contains("step") && msg.contains("particle"), "{msg}");
}

#[test]
fn an_unstable_run_stops_at_the_same_step_in_batches_as_in_single_steps() {
    // 1.6 times the predicted limit: it grows slowly from round-off.
    let build = |step: TimeStep| {
        let dx = 0.05;
        SimulationBuilder::new()
            .particles(block(10, 10, dx))
            .spacing(dx)
            .kernel(CubicSpline::new(1.3 * dx, Dimension::Two).unwrap())
            .neighbour_search(CellGrid::new())
            .material(LinearElastic::plane_strain(ROCK).unwrap())
            .formulation(TotalLagrangian::st_venant_kirchhoff())
            .time_step(step)
            .allow_unstable_time_step()
            .gravity(DVec2::new(0.0, -9.81))
            .build()
            .unwrap()
    };
    let limit = build(TimeStep::StableFraction(1.0)).stability_limit().limit;
    let build = || build(TimeStep::Fixed(1.6 * limit));
    let mut single = build();
    let e_single = loop {
        if let Err(e) = single.step() {
            break e;
        }
        assert!(single.steps() < 100_000, "never went unstable");
    };
    let mut batched = build();
    let e_batched = batched.run_until(1e3, 1000, |_| Ok(())).unwrap_err();
    assert_eq!(e_single.to_string(), e_batched.to_string());
    let Error::Unstable { step, .. } = e_single else {
        panic!("{e_single:?}")
    };
    assert!(step > 20, "should fail after some steps, at {step}");
    assert_eq!(single.particles().velocity, batched.particles().velocity);
    assert_eq!(single.particles().position, batched.particles().position);
}

#[test]
fn a_position_run_past_the_largest_float_is_reported() {
    // A block at rest (no load, so it stays exactly at rest), and one
    // free particle far from it moving at half the wave speed: only
    // its position goes wrong, in a step so long that the drift
    // overflows. The screen must still stop the run there.
    let dx = 0.05;
    let mut p = block(4, 4, dx);
    let material = LinearElastic::plane_strain(ROCK).unwrap();
    let far = p.push(ParticleInit {
        position: DVec2::new(100.0, 0.0),
        velocity: DVec2::new(0.5 * material.p_wave_speed(), 0.0),
        volume: dx * dx,
        density: ROCK.density,
        region: 0,
        flags: ParticleFlags::NONE,
    });
    let mut sim = SimulationBuilder::new()
        .particles(p)
        .spacing(dx)
        .kernel(CubicSpline::new(1.3 * dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(material)
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .time_step(TimeStep::Fixed(1e307))
        .allow_unstable_time_step()
        .build()
        .unwrap();
    match sim.step().unwrap_err() {
        Error::Unstable {
            particle, quantity, ..
        } => assert_eq!((particle, quantity), (far, "position")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn same_result_with_one_and_two_threads() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut a = free_block_sim(UpdatedLagrangian::gray().with_kernel_correction());
                let mut b = free_block_sim(TotalLagrangian::st_venant_kirchhoff());
                for _ in 0..100 {
                    a.step().unwrap();
                    b.step().unwrap();
                }
                (a.particles().clone(), b.particles().clone())
            })
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one.0.position, two.0.position);
    assert_eq!(one.0.velocity, two.0.velocity);
    assert_eq!(one.0.density, two.0.density);
    assert_eq!(one.1.position, two.1.position);
    assert_eq!(one.1.velocity, two.1.velocity);
}

#[test]
fn kernel_is_consistent_with_builder_h() {
    let sim = free_block_sim(TotalLagrangian::st_venant_kirchhoff());
    let k = CubicSpline::new(1.3 * 0.05, Dimension::Two).unwrap();
    assert_eq!(sim.formulation().smoothing_length(), k.smoothing_length());
    assert!(sim.neighbours().mean_neighbours() > 10.0);
    let _ = Constitutive::p_wave_speed(&LinearElastic::plane_strain(ROCK).unwrap());
}
