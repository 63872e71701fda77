//! The Grady–Kipp damage law (docs/physics.md, "Grady–Kipp damage"): its
//! flaws follow the Weibull distribution and are the same for the same
//! seed, a bar stretched at constant strain rate fails at the strength the
//! law predicts, and the builder refuses the combinations it cannot run.
//!
//! Run with `--nocapture` to see the measured values.

use glam::DVec2;
use sph_fracture::bonds::BondDamageRule;
use sph_fracture::damage::{DamageLaw, FractureMaterial, GradyKipp, StressSplit, D_MAX};
use sph_fracture::formulation::{FormulationSpec, SolverParts, TotalLagrangian};
use sph_fracture::geometry::{Lattice, Rectangle};
use sph_fracture::integrator::PredictorCorrector;
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::material::{Constitutive, LinearElastic};
use sph_fracture::neighbour::CellGrid;
use sph_fracture::prelude::*;
use sph_fracture::{Error, ParticleFlags, Particles, SimulationBuilder};

const DENSITY: f64 = 2643.0;

fn concrete() -> FractureMaterial {
    FractureMaterial::koyna_concrete()
}

/// The law with Weibull modulus 9, calibrated on a 1 m³ volume.
fn law(seed: u64) -> GradyKipp {
    GradyKipp::calibrated(concrete(), DENSITY, 9.0, 1.0, seed).unwrap()
}

fn bar(nx: usize, ny: usize, dx: f64) -> Particles {
    let r = Rectangle::new(
        DVec2::ZERO,
        DVec2::new((nx - 1) as f64 * dx, (ny - 1) as f64 * dx),
    )
    .unwrap();
    let mut p = Particles::new();
    let sites = Lattice::new(dx, DVec2::ZERO).unwrap().fill(&r).unwrap();
    p.add_sites(&sites, DENSITY, 0, ParticleFlags::NONE)
        .unwrap();
    for i in 0..p.len() {
        p.volume[i] = dx * dx;
        p.mass[i] = DENSITY * dx * dx;
    }
    p
}

#[test]
fn flaws_follow_the_weibull_distribution_and_the_seed() {
    // 10 000 particles of 0.25 m² each: the chance that a particle holds no
    // flaw below ε is exp(-k V ε^m).
    let n = 10_000;
    let v = 0.25;
    let volumes = vec![v; n];
    let l = law(11).for_particles(&volumes, None).unwrap();
    let k = l.weibull_k();
    for target in [0.2, 0.5, 0.8] {
        // The ε at which a fraction `target` of the particles holds an
        // active flaw.
        let e = (-(1.0_f64 - target).ln() / (k * v)).powf(1.0 / 9.0);
        let below = (0..n).filter(|&i| l.flaws_of(i)[0] < e).count() as f64 / n as f64;
        let sigma = (target * (1.0 - target) / n as f64).sqrt();
        println!("ε = {e:.3e}: {below:.4} of the particles hold an active flaw (Weibull {target})");
        assert!((below - target).abs() < 4.0 * sigma, "{below} vs {target}");
    }
    let again = law(11).for_particles(&volumes, None).unwrap();
    let other = law(12).for_particles(&volumes, None).unwrap();
    let same = (0..n).all(|i| l.flaws_of(i) == again.flaws_of(i));
    let differ = (0..n)
        .filter(|&i| l.flaws_of(i) != other.flaws_of(i))
        .count();
    assert!(same, "the same seed gave other flaws");
    assert!(
        differ > n / 2,
        "another seed changed only {differ} particles"
    );
}

/// The mean damage the law predicts at time `t` (s) for particles with
/// flaws `flaws`, strained along their equivalent strain at `rate` (1/s):
/// `D^{1/3}` grows at `n_a c_g / R_s` between activations, up to
/// `(n_a / n)^{1/3}`, solved event by event.
fn predicted_damage(flaws: &[f64], rate: f64, growth: f64, t: f64) -> f64 {
    let n = flaws.len();
    let mut y: f64 = 0.0;
    for j in 0..n {
        let start = flaws[j] / rate;
        if start >= t {
            break;
        }
        let end = flaws.get(j + 1).map_or(t, |f| (f / rate).min(t));
        let active = (j + 1) as f64;
        let cap = (active / n as f64).min(D_MAX).cbrt();
        y = (y + active * growth * (end - start)).min(cap.max(y));
    }
    y.powi(3)
}

/// Stretches a bar at `rate` (1/s) in uniaxial strain along x, every
/// particle moved with the affine motion, through the total-Lagrangian
/// solver's own steps; returns the peak mean stress σ_xx (Pa) and the
/// peak the law predicts.
fn stretched_bar(rate: f64) -> (f64, f64) {
    let dx = 0.25;
    let p0 = bar(40, 6, dx);
    let material = LinearElastic::plane_strain(concrete().elastic(DENSITY)).unwrap();
    let modulus = material.p_wave_modulus();
    let gk = law(1967).with_band_width(dx).unwrap();
    let parts = SolverParts {
        kernel: CubicSpline::new(1.3 * dx, Dimension::Two).unwrap(),
        material,
        search: CellGrid::new(),
        dx,
        stiffness_damping: 0.0,
        damage: gk.clone(),
        stress_split: StressSplit::Spectral,
        bond_rule: BondDamageRule::Max,
        critical_damage: sph_fracture::bonds::DEFAULT_CRITICAL_DAMAGE,
        pre_cracks: Vec::new(),
        can_damage: None,
    };
    let mut solver = TotalLagrangian::small_strain()
        .into_solver(parts, &p0)
        .unwrap();
    // The flaws the solver drew: the same law prepared for the same
    // particles.
    let prepared = gk.clone().for_particles(&p0.volume, None).unwrap();
    // c_g = 0.4 sqrt(G / ρ), G = E / (2 (1 + ν)), over R_s = dx / 2.
    let c = concrete();
    let shear = c.young_modulus / (2.0 * (1.0 + c.poisson_ratio));
    let growth = 0.4 * (shear / DENSITY).sqrt() / (0.5 * dx);
    assert!((prepared.crack_speed() - 0.4 * 2211.7).abs() < 1.0);
    let dt = 1e-7;
    let mut p = p0.clone();
    let mut acc = vec![DVec2::ZERO; p.len()];
    let (mut peak, mut predicted_peak) = (0.0_f64, 0.0_f64);
    let mut t = 0.0;
    let mut failed = false;
    for _ in 0..200_000 {
        t += dt;
        let e = rate * t;
        for (x, x0) in p.position.iter_mut().zip(&p0.position) {
            *x = DVec2::new(x0.x * (1.0 + e), x0.y);
        }
        solver.compute_rates(&p).unwrap();
        solver.advance(dt, &mut p);
        solver.accelerations(&p, &mut acc);
        let mean = solver.stress().iter().map(|s| s.xx).sum::<f64>() / p.len() as f64;
        peak = peak.max(mean);
        let d = (0..p.len())
            .map(|i| predicted_damage(prepared.flaws_of(i), rate, growth, t))
            .sum::<f64>()
            / p.len() as f64;
        predicted_peak = predicted_peak.max(modulus * e * (1.0 - d));
        if mean < 0.3 * peak {
            failed = true;
            break;
        }
    }
    assert!(failed, "the bar still carries its peak stress at t = {t} s");
    (peak, predicted_peak)
}

#[test]
fn a_bar_at_constant_strain_rate_fails_at_the_strength_the_law_predicts() {
    let f_t = concrete().tensile_strength;
    let mut strengths = Vec::new();
    for rate in [0.3, 3.0] {
        let (peak, predicted) = stretched_bar(rate);
        println!(
            "strain rate {rate} 1/s: peak mean stress {:.3} MPa, predicted {:.3} MPa ({:+.2} %), f_t {:.2} MPa",
            peak / 1e6,
            predicted / 1e6,
            100.0 * (peak / predicted - 1.0),
            f_t / 1e6
        );
        assert!(
            (peak / predicted - 1.0).abs() < 0.05,
            "peak {peak} Pa, predicted {predicted} Pa"
        );
        strengths.push(peak);
    }
    // Cracks grow at a finite speed, so the faster bar is the stronger.
    assert!(
        strengths[1] > 1.05 * strengths[0],
        "strength {strengths:?} does not rise with the strain rate"
    );
}

#[test]
fn the_builder_refuses_grady_kipp_without_tension_only_degradation_or_with_two_evaluations() {
    let material = LinearElastic::plane_strain(concrete().elastic(DENSITY)).unwrap();
    let base = || {
        SimulationBuilder::new()
            .particles(bar(10, 4, 0.25))
            .spacing(0.25)
            .kernel(CubicSpline::new(0.325, Dimension::Two).unwrap())
            .neighbour_search(CellGrid::new())
            .material(material)
            .formulation(TotalLagrangian::small_strain())
            .damage(law(1))
    };
    let Err(err) = base().build() else {
        panic!("isotropic split accepted")
    };
    assert!(
        matches!(&err, Error::IncompatibleParts(m) if m.contains("tension only")),
        "{err}"
    );
    let Err(err) = base()
        .stress_split(StressSplit::Spectral)
        .integrator(PredictorCorrector::new())
        .build()
    else {
        panic!("predictor-corrector accepted")
    };
    assert!(
        matches!(&err, Error::IncompatibleParts(m) if m.contains("Leapfrog")),
        "{err}"
    );
    let sim = base().stress_split(StressSplit::Spectral).build().unwrap();
    let kappa = &sim.formulation().damage().unwrap().kappa;
    // Each particle starts with its weakest flaw's activation strain.
    assert!(kappa.windows(2).any(|w| w[0] != w[1]));
    assert!(kappa.iter().all(|&k| k > 0.0 && k < 1e-2));
}
