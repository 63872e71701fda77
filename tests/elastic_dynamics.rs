//! Elastic solid dynamics against analytical and published numbers
//! (VALIDATION.md A): patch test, P-wave, oscillating plate, conservation,
//! colliding rings, stable time step, thread independence.
//!
//! Run with `--nocapture` to see the measured values.

use glam::{DMat2, DVec2};
use sph_fracture::formulation::{
    Formulation, FormulationSpec, SolverParts, TotalLagrangian, UpdatedLagrangian,
};
use sph_fracture::geometry::{Lattice, Rectangle};
use sph_fracture::integrator::{PredictorCorrector, TimeStep};
use sph_fracture::kernel::{CubicSpline, Dimension, Kernel};
use sph_fracture::loads::ConstantVelocity;
use sph_fracture::material::{Constitutive, ElasticMaterial, LinearElastic};
use sph_fracture::neighbour::CellGrid;
use sph_fracture::scenes::{count_clusters, period_from_crossings, CollidingRings, OscillatingPlate, PlateLattice};
use sph_fracture::tensor::SymTensor2;
use sph_fracture::{Error, ParticleFlags, Particles, Simulation, SimulationBuilder};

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
    p.add_sites(&sites, ROCK.density, 0, ParticleFlags::NONE).unwrap();
    // Uniform volumes: every particle carries a full cell, so that the
    // interior sums are those of an unbounded lattice.
    for i in 0..p.len() {
        p.volume[i] = dx * dx;
        p.mass[i] = ROCK.density * dx * dx;
    }
    p
}

fn parts(dx: f64, ratio: f64) -> SolverParts<CubicSpline, LinearElastic, CellGrid> {
    SolverParts {
        kernel: CubicSpline::new(ratio * dx, Dimension::Two).unwrap(),
        material: LinearElastic::plane_strain(ROCK).unwrap(),
        search: CellGrid::new(),
        dx,
        stiffness_damping: 0.0,
    }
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
        .map(|e| (e.xx - expected.xx).abs().max((e.yy - expected.yy).abs()).max((e.xy - expected.xy).abs()))
        .fold(0.0_f64, f64::max);
    println!("TL patch test: worst strain error {worst:.2e} on strain {:.1e}", expected.xx.abs());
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
    assert!(amax < 1e-9 * scale, "interior acceleration {amax} vs scale {scale}");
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
            (e.xx - expected.xx).abs().max((e.yy - expected.yy).abs()).max((e.xy - expected.xy).abs())
        };
        let all = (0..p.len()).map(err).fold(0.0_f64, f64::max);
        let inner = interior(&p0, 2.7 * dx).into_iter().map(err).fold(0.0_f64, f64::max);
        println!("UL patch test (corrected = {corrected}): interior {inner:.2e}, all {all:.2e} on 1e-4");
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
        let amax = interior(&p0, 5.3 * dx).iter().map(|&i| acc[i].length()).fold(0.0_f64, f64::max);
        let scale = solver.stress()[0].xx.abs() / (ROCK.density * dx);
        assert!(amax < 1e-9 * scale, "interior acceleration {amax} vs {scale}");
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
        .prescribed_motion(ConstantVelocity { velocity: DVec2::new(v0, 0.0) })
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
    [arrival[1], 0.8 / c_p, speed, c_p, stress_behind, ROCK.density * c_p * v0]
}

#[test]
fn p_wave_arrives_at_x_over_cp() {
    for (name, [t, t_exact, c, c_p, s, s_exact]) in [
        ("total-Lagrangian", p_wave(TotalLagrangian::st_venant_kirchhoff())),
        ("updated-Lagrangian", p_wave(UpdatedLagrangian::gray().with_kernel_correction())),
    ] {
        println!(
            "P-wave {name}: arrival at 0.8 m {t:.4e} s vs x/c_p {t_exact:.4e} s ({:+.2} %), front speed {c:.1} vs c_p {c_p:.1} m/s ({:+.2} %), impact stress {s:.4e} vs ρ c_p v0 {s_exact:.4e} Pa ({:+.2} %)",
            100.0 * (t / t_exact - 1.0),
            100.0 * (c / c_p - 1.0),
            100.0 * (s / s_exact - 1.0)
        );
        assert!((t / t_exact - 1.0).abs() < 0.02, "{name}: arrival {t} vs {t_exact}");
        assert!((c / c_p - 1.0).abs() < 0.02, "{name}: front speed {c} vs {c_p}");
        assert!((s / s_exact - 1.0).abs() < 0.03, "{name}: stress {s} vs {s_exact}");
    }
}

