//! Fracture with pseudo-springs: crack path from a notch, crack closure,
//! the interlock of a closed crack, and the damage machinery's silence
//! where nothing can break.

use glam::DVec2;
use sph_fracture::bonds::BondStore;
use sph_fracture::damage::DamageLaw;
use sph_fracture::damage::{FractureMaterial, Kurumatani, NoDamage, Oliver};
use sph_fracture::formulation::{FormulationSpec, TotalLagrangian, UlStress, UpdatedLagrangian};
use sph_fracture::integrator::{Leapfrog, TimeStep};
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::loads::ConstantVelocity;
use sph_fracture::material::LinearElastic;
use sph_fracture::neighbour::CellGrid;
use sph_fracture::prelude::*;
use sph_fracture::scenes::{softening_work, NotchedPlate, StrainPath};
use sph_fracture::simulation::Built;
use sph_fracture::{Error, ParticleFlags, ParticleInit, Particles, SimulationBuilder};

fn elastic(m: &FractureMaterial, density: f64) -> LinearElastic {
    LinearElastic::plane_strain(m.elastic(density)).unwrap()
}

/// The notched plate with Kurumatani damage, pulled apart until 0.012 s.
fn pulled_notched_plate<Fs: FormulationSpec>(
    scene: &NotchedPlate,
    spec: Fs,
    ratio: f64,
) -> Built<Fs, CubicSpline, LinearElastic, CellGrid, Kurumatani, Leapfrog> {
    let m = scene.material;
    let (a, b) = scene.notch();
    let mut sim = SimulationBuilder::new()
        .particles(scene.particles().unwrap())
        .spacing(scene.dx)
        .kernel(CubicSpline::new(ratio * scene.dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(elastic(&m, scene.density))
        .formulation(spec)
        .damage(Kurumatani::new(m).unwrap())
        .pre_crack(a, b)
        .prescribed_motion(ConstantVelocity {
            velocity: DVec2::new(0.0, scene.pull_speed),
        })
        .build()
        .unwrap();
    sim.run_until(0.012, 1000, |_| Ok(())).unwrap();
    sim
}

/// Pulls the notched plate apart; returns (largest distance of a cracked
/// particle beyond the tip from the notch line, in dx; furthest x reached
/// by the crack / plate size; dissipated energy J/m).
fn notched<Fs: FormulationSpec>(spec: Fs, ratio: f64, n: usize) -> (f64, f64, f64) {
    let scene = NotchedPlate::concrete(n);
    let sim = pulled_notched_plate(&scene, spec, ratio);
    let d = &sim.formulation().damage().unwrap().damage;
    let x0 = &sim.formulation().bonds().unwrap().bonds().clone();
    let _ = x0;
    let tip = scene.notch_tip();
    let (mut dev, mut reach) = (0.0_f64, 0.0_f64);
    let n_side = (scene.size / scene.dx).round() as usize + 1;
    for (k, &dk) in d.iter().enumerate() {
        let x = DVec2::new((k % n_side) as f64, (k / n_side) as f64) * scene.dx;
        if dk >= 0.9 && x.x > tip.x {
            dev = dev.max((x.y - tip.y).abs() / scene.dx);
            reach = reach.max(x.x / scene.size);
        }
    }
    (
        dev,
        reach,
        sim.formulation().damage().unwrap().total_dissipated(),
    )
}

#[test]
fn notched_plate_crack_runs_straight_from_the_tip() {
    // The seed's neighbourhood (8 neighbours) keeps the crack band one
    // particle wide: within 2 dx of the line.
    let (dev, reach, w) = notched(TotalLagrangian::st_venant_kirchhoff(), 0.9, 41);
    println!("notched plate, total-Lagrangian, h = 0.9 dx: cracked particles within {dev:.2} dx of the notch line, crack reaches x = {reach:.2} L, dissipated {w:.1} J/m");
    assert!(dev <= 2.0, "crack strays {dev} dx from the line");
    assert!(reach >= 0.95, "crack stopped at {reach}");
    // A wider kernel smears the band over three rows (measured 2.5 dx, one
    // particle at the far edge): reported, and held to 3 dx.
    let (dev, reach, w) = notched(TotalLagrangian::st_venant_kirchhoff(), 1.3, 41);
    println!("notched plate, total-Lagrangian, h = 1.3 dx: within {dev:.2} dx, reaches x = {reach:.2} L, dissipated {w:.1} J/m");
    assert!(dev <= 3.0 && reach >= 0.95, "{dev} {reach}");
    let ul = UpdatedLagrangian::seed();
    assert_eq!(ul.stress, UlStress::TotalStrain);
    let (dev, reach, _) = notched(ul, 0.9, 41);
    println!("notched plate, updated-Lagrangian (seed), h = 0.9 dx: within {dev:.2} dx, reaches {reach:.2} L");
    assert!(dev <= 2.0 && reach >= 0.95, "UL: {dev} {reach}");
}

/// An `nx` × `ny` grid of concrete particles (2400 kg/m³) at spacing `dx`
/// (m) from the origin, row by row, its lowest `held` rows flagged `flag`.
fn grid(nx: usize, ny: usize, dx: f64, held: usize, flag: ParticleFlags) -> Particles {
    let mut p = Particles::new();
    for j in 0..ny {
        for i in 0..nx {
            p.push(ParticleInit {
                position: DVec2::new(i as f64, j as f64) * dx,
                velocity: DVec2::ZERO,
                volume: dx * dx,
                density: 2400.0,
                region: 0,
                flags: if j < held { flag } else { ParticleFlags::NONE },
            });
        }
    }
    p
}

/// A column of particles with every bond across y = 0.5 cut, loaded by a
/// piston at the bottom: returns the mean velocity (m/s) of the part above
/// the crack after the pulse has had time to cross.
fn across_crack(v_piston: f64) -> f64 {
    let dx = 0.02;
    let (nx, ny) = (11, 51);
    let p = grid(nx, ny, dx, 1, ParticleFlags::DRIVEN);
    let m = FractureMaterial::koyna_concrete();
    let crack_y = 0.5 + 0.5 * dx;
    let mut sim = SimulationBuilder::new()
        .particles(p)
        .spacing(dx)
        .kernel(CubicSpline::new(1.3 * dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(elastic(&m, 2400.0))
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .pre_crack(DVec2::new(-dx, crack_y), DVec2::new(1.0, crack_y))
        .prescribed_motion(ConstantVelocity {
            velocity: DVec2::new(0.0, v_piston),
        })
        .build()
        .unwrap();
    let c_p = 3612.0;
    sim.run_until(0.9 / c_p, 1000, |_| Ok(())).unwrap();
    let p = sim.particles();
    let above: Vec<usize> = (0..p.len())
        .filter(|&i| p.position[i].y > crack_y + 0.05)
        .collect();
    above.iter().map(|&i| p.velocity[i].y).sum::<f64>() / above.len() as f64
}

#[test]
fn closed_crack_transmits_compression_but_not_tension() {
    let v = 0.05;
    let push = across_crack(v);
    let pull = across_crack(-v);
    println!("across a cut crack: pushed at {v} m/s the far side moves at {push:.4} m/s; pulled, {pull:.4} m/s");
    // Compression crosses the closed crack (the far side is set moving
    // toward +y), tension does not.
    assert!(push > 0.3 * v, "compression not transmitted: {push}");
    assert!(
        pull.abs() < 0.02 * v,
        "tension transmitted across a cut crack: {pull}"
    );
}

/// A total-Lagrangian builder of concrete particles `p` at spacing `dx`
/// (m) with the seed's `h = 0.9 dx`, every bond across `y = crack_y` (m)
/// from `x = -dx` to `x_end` (m) cut before the start.
fn across_cut(
    p: Particles,
    dx: f64,
    crack_y: f64,
    x_end: f64,
) -> SimulationBuilder<CubicSpline, CellGrid, LinearElastic, TotalLagrangian> {
    SimulationBuilder::new()
        .particles(p)
        .spacing(dx)
        .kernel(CubicSpline::new(0.9 * dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(elastic(&FractureMaterial::koyna_concrete(), 2400.0))
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .pre_crack(DVec2::new(-dx, crack_y), DVec2::new(x_end, crack_y))
}

/// Two concrete blocks, 0.2 × 0.2 m at dx = 2 cm, one above the other
/// across a pre-cut crack, meet at 1 m/s each and bounce apart. The cut
/// bonds push through their closure springs alone (nothing else crosses a
/// cut), which act only below a bond's rest length and store
/// `c (r0 - r)² / (2 r0)`: they neither make nor lose energy, so once the
/// blocks are apart their kinetic and strain energy is what they came
/// with. A particle that lost every bond (the loose fragments of
/// docs/crack_study.md) is moved by those springs alone.
#[test]
fn blocks_bounce_apart_across_a_cut_crack_with_the_energy_they_brought() {
    let (dx, n, v) = (0.02, 10, 1.0);
    let mut p = grid(11, 2 * n, dx, 0, ParticleFlags::NONE);
    let start = p.position.clone();
    for i in 0..p.len() {
        p.velocity[i].y = if i < 11 * n { v } else { -v };
    }
    let mut sim = across_cut(p, dx, (n as f64 - 0.5) * dx, 1.0)
        .time_step(TimeStep::StableFraction(0.125))
        .build()
        .unwrap();
    let brought = sim.kinetic_energy();
    // The contact lasts about twice a block's height over the P-wave
    // speed (0.11 ms); run four times that.
    let mut deepest: f64 = 0.0;
    while sim.time() < 4.0 * 2.0 * n as f64 * dx / 3612.0 {
        sim.step().unwrap();
        let lower = sim.particles().position[11 * (n - 1) + 5].y;
        let upper = sim.particles().position[11 * n + 5].y;
        deepest = deepest.max(dx - (upper - lower));
    }
    let p = sim.particles();
    // They met and came apart: every pair across the crack is farther
    // apart than at the start, and the blocks move away from each other.
    assert!(
        deepest > 1e-5,
        "the blocks never pressed on the crack: {deepest} m"
    );
    for i in 0..11 * n {
        for j in 11 * n..p.len() {
            let r0 = (start[i] - start[j]).length();
            if r0 < 2.0 * dx {
                let r = (p.position[i] - p.position[j]).length();
                assert!(
                    r > r0,
                    "particles {i} and {j} still in contact: {r} < {r0} m"
                );
            }
        }
    }
    let mean_vy = |r: std::ops::Range<usize>| {
        let k = r.len() as f64;
        r.map(|i| p.velocity[i].y).sum::<f64>() / k
    };
    let (down, up) = (mean_vy(0..11 * n), mean_vy(11 * n..p.len()));
    assert!(
        down < -0.5 * v && up > 0.5 * v,
        "no bounce: {down}, {up} m/s"
    );
    // At a quarter of the default step the leapfrog's own error is 6e-4
    // here (5e-3 at the default step: it falls with the step squared, and
    // two blocks that never part show the same).
    let kept = (sim.kinetic_energy() + sim.strain_energy()) / brought;
    println!("blocks across a cut crack: pressed {deepest:.2e} m, left at {down:.3} / {up:.3} m/s; energy kept {kept:.5}");
    assert!(
        (kept - 1.0).abs() < 2e-3,
        "energy not kept: {kept} of what they brought"
    );
}

/// Mean horizontal slide (m) after 0.01 s of a 1 m × 0.5 m concrete block
/// (dx = 5 cm, the seed's h = 0.9 dx) resting on a fixed one across a
/// pre-cut horizontal crack, under a body force of `ratio` times
/// 981 m/s² along the crack and 981 m/s² pressing it shut; and the slide
/// of a frictionless block, `ratio · 981 · 0.01² / 2`.
fn slide_on_closed_crack(ratio: f64) -> (f64, f64) {
    let (dx, g) = (0.05, 981.0);
    let (nx, below, above) = (21, 3, 10);
    let p = grid(nx, below + above, dx, below, ParticleFlags::FIXED);
    let mut sim = across_cut(p, dx, (below as f64 - 0.5) * dx, 1.0 + dx)
        .gravity(DVec2::new(ratio * g, -g))
        .build()
        .unwrap();
    let t = 0.01;
    sim.run_until(t, 100, |_| Ok(())).unwrap();
    let p = sim.particles();
    let top: Vec<usize> = (0..p.len()).filter(|&i| p.flags[i].is_free()).collect();
    let slide = top
        .iter()
        .map(|&i| p.position[i].x - (i % nx) as f64 * dx)
        .sum::<f64>()
        / top.len() as f64;
    (slide, 0.5 * ratio * g * t * t)
}

#[test]
fn a_closed_crack_on_the_lattice_interlocks_like_friction_near_one() {
    // Closure acts along each cut bond. Across a horizontal crack on the
    // 8-neighbour lattice the diagonal bonds make a saw-tooth: sliding
    // compresses one diagonal, which pushes back and lifts the block. So
    // a closed crack without any friction law holds a tangential load of
    // half the normal one (a few tens of µm of elastic give), and slides,
    // slower than a free block, under twice the normal load: an apparent
    // friction coefficient between about 0.8 and 1.2
    // (docs/physics.md, "Crack closure").
    let (held, free_held) = slide_on_closed_crack(0.5);
    let (slid, free_slid) = slide_on_closed_crack(2.0);
    println!(
        "closed crack: T/N = 0.5 slides {held:.2e} m (free {free_held:.2e} m); \
         T/N = 2 slides {slid:.2e} m (free {free_slid:.2e} m)"
    );
    assert!(held.abs() < 1e-2 * free_held, "T/N = 0.5 slid {held} m");
    assert!(
        slid > 0.2 * free_slid && slid < 0.7 * free_slid,
        "T/N = 2 slid {slid} m"
    );
}

#[test]
fn damage_machinery_is_silent_where_nothing_breaks() {
    // A plate vibrating well below its strength: with Kurumatani's law (and
    // its bonds, history and closure) the run is bitwise the elastic one.
    let strong = FractureMaterial {
        tensile_strength: 1e12,
        compressive_strength: 1e13,
        ..FractureMaterial::koyna_concrete()
    };
    let run = |with_damage: bool| {
        let scene = NotchedPlate::concrete(21);
        let mut p = scene.particles().unwrap();
        for i in 0..p.len() {
            p.flags[i] = ParticleFlags::NONE;
            let x = p.position[i];
            p.velocity[i] = DVec2::new(0.01 * (3.0 * x.y).sin(), 0.02 * (2.0 * x.x).cos());
        }
        let b = SimulationBuilder::new()
            .particles(p)
            .spacing(scene.dx)
            .kernel(CubicSpline::new(1.3 * scene.dx, Dimension::Two).unwrap())
            .neighbour_search(CellGrid::new())
            .material(elastic(&strong, scene.density))
            .formulation(TotalLagrangian::st_venant_kirchhoff());
        if with_damage {
            let mut s = b.damage(Kurumatani::new(strong).unwrap()).build().unwrap();
            for _ in 0..200 {
                s.step().unwrap();
            }
            assert_eq!(s.formulation().bonds().unwrap().broken_fraction(), 0.0);
            assert!(s
                .formulation()
                .damage()
                .unwrap()
                .damage
                .iter()
                .all(|d| *d == 0.0));
            s.particles().clone()
        } else {
            let mut s = b.damage(NoDamage).build().unwrap();
            for _ in 0..200 {
                s.step().unwrap();
            }
            assert!(s.formulation().damage().is_none() && s.formulation().bonds().is_none());
            s.particles().clone()
        }
    };
    let elastic_run = run(false);
    let damage_run = run(true);
    assert_eq!(elastic_run.position, damage_run.position);
    assert_eq!(elastic_run.velocity, damage_run.velocity);
}

#[test]
fn builder_refuses_snap_back_and_rate_form_damage() {
    let m = FractureMaterial::koyna_concrete();
    let scene = NotchedPlate {
        dx: 1.0,
        size: 20.0,
        ..NotchedPlate::concrete(21)
    };
    let base = || {
        SimulationBuilder::new()
            .particles(scene.particles().unwrap())
            .spacing(scene.dx)
            .kernel(CubicSpline::new(1.3 * scene.dx, Dimension::Two).unwrap())
            .neighbour_search(CellGrid::new())
            .material(elastic(&m, scene.density))
    };
    // dx = 1 m > 2 ℓ_ch = 0.61 m: Oliver's law would snap back.
    let e = base()
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .damage(Oliver::new(m).unwrap())
        .build()
        .unwrap_err();
    assert!(matches!(e, Error::IncompatibleParts(_)), "{e:?}");
    assert!(e.to_string().contains("refine the spacing"), "{e}");
    // Kurumatani's law has no such limit.
    assert!(base()
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .damage(Kurumatani::new(m).unwrap())
        .build()
        .is_ok());
    // Damage with the rate-form deviator is refused.
    let e = base()
        .formulation(UpdatedLagrangian::gray())
        .damage(Kurumatani::new(m).unwrap())
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("TotalStrain"), "{e}");
}

#[test]
fn notched_plate_dissipates_what_its_crack_band_absorbs_at_every_spacing() {
    // The crack band is one particle wide and held laterally, so each of
    // its particles absorbs the law's softening work along uniaxial strain
    // (for the modified von Mises strain with k = 10 that is 0.47 of the
    // uniaxial-stress value G_f/h + f_t²/2E). The plate should dissipate
    // that times the band's volume, whatever the spacing.
    let m = FractureMaterial::koyna_concrete();
    let mut ratios = Vec::new();
    for n in [21, 41, 81] {
        let (dev, reach, w) = notched(TotalLagrangian::st_venant_kirchhoff(), 0.9, n);
        let scene = NotchedPlate::concrete(n);
        let law = Kurumatani::new(m)
            .unwrap()
            .with_band_width(scene.dx)
            .unwrap();
        let band = softening_work(
            &law,
            m.young_modulus,
            m.poisson_ratio,
            StrainPath::UniaxialStrain,
        );
        let uniaxial = softening_work(
            &law,
            m.young_modulus,
            m.poisson_ratio,
            StrainPath::UniaxialStress,
        );
        let crack = (scene.size - scene.notch_tip().x) * scene.dx;
        let ratio = w / (band * crack);
        println!(
            "notched plate n = {n} (dx = {:.4} m): dissipated {w:.1} J/m = {ratio:.3} of the band's uniaxial-strain work ({:.1} J/m); that work is {:.3} of the uniaxial-stress one",
            scene.dx,
            band * crack,
            band / uniaxial
        );
        assert!(dev <= 2.0 && reach >= 0.95);
        ratios.push(ratio);
    }
    for r in &ratios {
        assert!((r - 1.0).abs() < 0.12, "ratio {r}");
    }
    // Measured 1.11, 1.02, 0.98: the coarsest plate (20 spacings across)
    // damages a few particles off the band; the two finer ones agree.
    assert!(
        (ratios[1] - ratios[2]).abs() < 0.05,
        "dissipation depends on the spacing: {ratios:?}"
    );
}

/// The notched plate pulled until it cracks, in a pool of `threads`
/// threads; returns positions, damage and the broken-bond fraction.
fn cracked_state<Fs: FormulationSpec + Send>(
    spec: Fs,
    threads: usize,
) -> (Vec<DVec2>, Vec<f64>, f64) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| {
            let sim = pulled_notched_plate(&NotchedPlate::concrete(21), spec, 1.3);
            let f = sim.formulation();
            (
                sim.particles().position.clone(),
                f.damage().unwrap().damage.clone(),
                f.bonds().unwrap().broken_fraction(),
            )
        })
}

#[test]
fn cracking_is_identical_for_any_thread_count() {
    for (name, one, two, three) in [
        (
            "total-Lagrangian",
            cracked_state(TotalLagrangian::st_venant_kirchhoff(), 1),
            cracked_state(TotalLagrangian::st_venant_kirchhoff(), 2),
            cracked_state(TotalLagrangian::st_venant_kirchhoff(), 3),
        ),
        (
            "updated-Lagrangian",
            cracked_state(UpdatedLagrangian::seed(), 1),
            cracked_state(UpdatedLagrangian::seed(), 2),
            cracked_state(UpdatedLagrangian::seed(), 3),
        ),
    ] {
        assert!(
            one.2 > 0.0,
            "{name}: nothing broke, the test proves nothing"
        );
        assert_eq!(one, two, "{name}: 1 and 2 threads differ");
        assert_eq!(one, three, "{name}: 1 and 3 threads differ");
    }
}
