//! The Koyna scene: particle counts and the dam's fundamental frequency
//! (docs/validation.md, "The Koyna dam").

use glam::DVec2;
use sph_fracture::formulation::TotalLagrangian;
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::material::LinearElastic;
use sph_fracture::neighbour::CellGrid;
use sph_fracture::prelude::*;
use sph_fracture::scenes::{KoynaDam, DAM, FOUNDATION};
use sph_fracture::{ParticleFlags, SimulationBuilder};

#[test]
fn seed_scene_particle_counts() {
    let k = KoynaDam::seed_paper();
    let p = k.dam_and_foundation().unwrap();
    let dam = p.indices_in_region(DAM).len();
    let rock = p.indices_in_region(FOUNDATION).len();
    // 14 547 in the section with its base row; that row is the
    // foundation's top row here, so 14 547 - 141 above it.
    assert_eq!(rock, 8_601);
    assert_eq!(dam, 14_547 - 141);
    assert_eq!(k.dam_on_rigid_base().unwrap().len(), 14_547);
    let area = p.total_volume();
    assert!((area - (k.section.area() + 70.0 * 30.0)).abs() < 1e-9 * area);
}

#[test]
fn the_engineering_preset_differs_from_the_seed_only_in_its_model_water_and_rock() {
    use sph_fracture::bonds::BondDamageRule;
    use sph_fracture::damage::StressSplit;
    use sph_fracture::scenes::{DamModel, Foundation};
    let seed = KoynaDam::seed_paper();
    let eng = KoynaDam::engineering();
    eng.validate().unwrap();
    assert_eq!(seed.model, DamModel::seed());
    assert_eq!(eng.model.stress_split, StressSplit::Spectral);
    assert_eq!(eng.model.bond_rule, BondDamageRule::TENSILE);
    assert_eq!(eng.reservoir.level, 91.75);
    assert!(!eng.reservoir.westergaard && !eng.reservoir.uplift);
    assert_eq!(eng.foundation, Foundation::Wide { width: 210.0 });
    // Everything else is the seed's.
    let back = KoynaDam {
        model: seed.model,
        reservoir: seed.reservoir,
        foundation: seed.foundation,
        ..eng.clone()
    };
    assert_eq!(back, seed);
    // A scene written before the model options existed reads as the seed's.
    let mut v = serde_json::to_value(&seed).unwrap();
    v.as_object_mut().unwrap().remove("model");
    let old: KoynaDam = serde_json::from_value(v).unwrap();
    assert_eq!(old, seed);
    let round: KoynaDam = serde_json::from_value(serde_json::to_value(&eng).unwrap()).unwrap();
    assert_eq!(round, eng);
}

#[test]
fn a_weak_interface_is_the_dams_bottom_row_and_leaves_old_scenes_unchanged() {
    let mut k = KoynaDam::engineering();
    k.dx = 2.0;
    let p = k.particles().unwrap();
    // As strong as the concrete: no factors, and the key is not written,
    // so a scene (and a checkpoint's identity) from before reads the same.
    assert!(k.strength_factors(&p).is_empty());
    let v = serde_json::to_value(&k).unwrap();
    assert!(v.get("interface_strength").is_none());
    assert_eq!(serde_json::from_value::<KoynaDam>(v).unwrap(), k);
    k.interface_strength = 0.5;
    let f = k.strength_factors(&p);
    assert_eq!(f.len(), p.len());
    // The weak particles are exactly the dam's lowest row (y = dx), across
    // the whole base.
    let bottom: Vec<usize> = (0..p.len())
        .filter(|&i| p.region[i] == DAM && p.position[i].y == k.dx)
        .collect();
    let weak: Vec<usize> = (0..p.len()).filter(|&i| f[i] == 0.5).collect();
    assert_eq!(weak, bottom);
    assert!(f.iter().all(|&s| s == 0.5 || s == 1.0));
    let span = weak.iter().map(|&i| p.position[i].x).fold(0.0, f64::max)
        - weak
            .iter()
            .map(|&i| p.position[i].x)
            .fold(f64::MAX, f64::min);
    assert!(span > k.section.base_width - 3.0 * k.dx, "span {span} m");
    let round: KoynaDam = serde_json::from_value(serde_json::to_value(&k).unwrap()).unwrap();
    assert_eq!(round, k);
    for bad in [0.0, -0.5, f64::NAN, f64::INFINITY] {
        k.interface_strength = bad;
        assert!(k.validate().is_err(), "{bad}");
    }
}

#[test]
fn a_jittered_lattice_moves_every_free_particle_a_little_and_repeats_with_its_seed() {
    let mut k = KoynaDam::seed_paper();
    k.dx = 2.0;
    let regular = k.dam_and_foundation().unwrap();
    k.lattice_jitter = 0.2;
    k.jitter_seed = 7;
    let jittered = k.dam_and_foundation().unwrap();
    assert_eq!(jittered.len(), regular.len());
    let mut moved = 0;
    for i in 0..regular.len() {
        let d = jittered.position[i] - regular.position[i];
        // Up to ±0.1 dx in each component; the driven row stays.
        assert!(
            d.x.abs() <= 0.2 && d.y.abs() <= 0.2,
            "particle {i} moved {d}"
        );
        if regular.flags[i].contains(ParticleFlags::DRIVEN) {
            assert_eq!(d, DVec2::ZERO);
        } else if d.x != 0.0 && d.y != 0.0 {
            moved += 1;
        }
        assert_eq!(jittered.mass[i], regular.mass[i]);
    }
    let driven = (0..regular.len())
        .filter(|&i| regular.flags[i].contains(ParticleFlags::DRIVEN))
        .count();
    assert_eq!(moved, regular.len() - driven);
    // The same seed, the same lattice; another seed, another.
    assert_eq!(k.dam_and_foundation().unwrap().position, jittered.position);
    k.jitter_seed = 8;
    assert_ne!(k.dam_and_foundation().unwrap().position, jittered.position);
    // Half a spacing could put two particles on one site: refused.
    k.lattice_jitter = 0.5;
    assert!(k.dam_and_foundation().is_err());
}

#[test]
fn a_rotated_lattice_fills_the_same_area_along_turned_rows() {
    let mut k = KoynaDam::seed_paper();
    k.dx = 2.0;
    let regular = k.dam_and_foundation().unwrap();
    k.lattice_rotation_deg = 30.0;
    let p = k.dam_and_foundation().unwrap();
    // The fill's areas add up to the outline's whatever the rotation.
    let area = k.section.area() + 70.0 * 30.0;
    assert!((p.total_volume() - area).abs() < 1e-9 * area);
    // About one particle per dx² (the regular lattice has more: its
    // nodes on the straight edges).
    let n = k.estimated_particles().unwrap();
    assert!((p.len() as f64 - n).abs() < 0.02 * n, "{} vs {n}", p.len());
    assert!(p.len() < regular.len());
    // Each particle's nearest neighbour lies along a turned row: at 30°
    // or 120° from the x axis.
    let x = &p.position;
    let i = (0..p.len())
        .min_by(|&a, &b| {
            let c = DVec2::new(35.0, 20.0);
            (x[a] - c).length().total_cmp(&(x[b] - c).length())
        })
        .unwrap();
    let j = (0..p.len())
        .filter(|&j| j != i)
        .min_by(|&a, &b| (x[a] - x[i]).length().total_cmp(&(x[b] - x[i]).length()))
        .unwrap();
    let d = x[j] - x[i];
    assert!((d.length() - 2.0).abs() < 1e-9);
    let angle = d.y.atan2(d.x).to_degrees().rem_euclid(90.0);
    assert!((angle - 30.0).abs() < 1e-6, "{angle}");
    // A driven strip at the bottom, dam and rock both present.
    let driven = (0..p.len())
        .filter(|&i| p.flags[i].contains(ParticleFlags::DRIVEN))
        .count();
    assert!((30..=45).contains(&driven), "{driven}");
    assert!(!p.indices_in_region(DAM).is_empty() && !p.indices_in_region(FOUNDATION).is_empty());
    k.lattice_rotation_deg = f64::NAN;
    assert!(k.dam_and_foundation().is_err());
}

#[test]
fn fundamental_frequency_on_a_rigid_base() {
    let mut k = KoynaDam::seed_paper();
    k.dx = 1.0;
    let run = k
        .measure_fundamental(TotalLagrangian::st_venant_kirchhoff(), 1.3, 4.0 * 0.326)
        .unwrap();
    let f = run.frequency_hz().expect("a full swing");
    let f_fe = KoynaDam::FE_FREQUENCIES_HZ[0];
    println!(
        "Koyna dam on a rigid base, dx = 1 m, {} particles, total-Lagrangian: f1 = {f:.3} Hz against {f_fe} Hz (FE), {:+.2} %",
        run.particles,
        100.0 * (f / f_fe - 1.0)
    );
    assert!((f / f_fe - 1.0).abs() < 0.05, "f1 = {f} Hz");
}

#[test]
fn the_fundamental_frequency_falls_on_flexible_rock_and_with_the_reservoir() {
    // The first natural frequency of each scene from a free-vibration
    // run at 2 m: the flush rock block's flexibility and the Westergaard
    // added mass of a full reservoir both lower it.
    use sph_fracture::scenes::{Foundation, Reservoir};
    const DX: f64 = 2.0;
    let f1 = |foundation: Foundation, westergaard: bool| {
        let mut k = KoynaDam::seed_paper();
        k.dx = DX;
        k.foundation = foundation;
        if westergaard {
            k.reservoir = Reservoir {
                westergaard: true,
                ..Reservoir::hydrostatic(Reservoir::KOYNA_LEVEL_M)
            };
        }
        let run = k
            .measure_scene_fundamental(TotalLagrangian::st_venant_kirchhoff(), 1.3, 1.6)
            .unwrap();
        run.frequency_hz().expect("a full swing")
    };
    let rigid = f1(Foundation::Rigid, false);
    let flush = f1(Foundation::Flush, false);
    let water = f1(Foundation::Rigid, true);
    let wide = f1(Foundation::Wide { width: 210.0 }, false);
    println!(
        "Koyna f1 at dx = {DX} m: rigid base {rigid:.3} Hz, flush rock block {flush:.3} Hz, \
         wide block (bottom held, dashpots off) {wide:.3} Hz, \
         rigid base with Westergaard's added mass (91.75 m) {water:.3} Hz"
    );
    assert!(wide < 0.97 * rigid, "wide {wide} Hz, rigid {rigid} Hz");
    let f_fe = KoynaDam::FE_FREQUENCIES_HZ[0];
    assert!((rigid / f_fe - 1.0).abs() < 0.1, "rigid {rigid} Hz");
    assert!(flush < 0.97 * rigid, "flush {flush} Hz, rigid {rigid} Hz");
    assert!(
        water < 0.97 * rigid,
        "with water {water} Hz, rigid {rigid} Hz"
    );
}

#[test]
fn static_gravity_base_reaction_equals_the_weight_and_nothing_cracks() {
    use sph_fracture::damage::Kurumatani;
    let mut k = KoynaDam::seed_paper();
    k.dx = 1.0;
    let p = k.dam_on_rigid_base().unwrap();
    let weight = p.total_mass() * 9.81;
    let mut sim = SimulationBuilder::new()
        .particles(p)
        .spacing(k.dx)
        .kernel(CubicSpline::new(k.h_ratio * k.dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(k.concrete_elastic()).unwrap())
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .damage(Kurumatani::new(k.concrete).unwrap())
        .gravity(DVec2::new(0.0, -9.81))
        .build()
        .unwrap();
    let omega1 = std::f64::consts::TAU * KoynaDam::FE_FREQUENCIES_HZ[0];
    let steps = sim.relax(2.0 * omega1, 1e-6, 50_000, |_, _, _| {}).unwrap();
    sim.step().unwrap();
    let r = sim.base_reaction();
    let max_d = sim
        .formulation()
        .damage()
        .unwrap()
        .damage
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    println!(
        "static gravity after {steps} relaxation steps: base reaction {:.5e} N/m against weight {weight:.5e} N/m ({:+.3} %), horizontal {:.2e}; max damage {max_d}",
        r.y,
        100.0 * (r.y / weight - 1.0),
        r.x
    );
    assert!(
        (r.y / weight - 1.0).abs() < 0.01,
        "reaction {} vs weight {weight}",
        r.y
    );
    assert!(r.x.abs() < 0.01 * weight);
    assert_eq!(max_d, 0.0, "gravity alone damaged the dam");
    assert_eq!(sim.time(), sim.dt());
}

/// A velocity pulse of `duration` s, then rest.
#[derive(Debug)]
struct Pulse {
    v: f64,
    duration: f64,
}

impl sph_fracture::loads::PrescribedMotion for Pulse {
    fn displacement(&self, t: f64) -> DVec2 {
        DVec2::new(self.v * t.clamp(0.0, self.duration), 0.0)
    }
    fn velocity(&self, t: f64) -> DVec2 {
        DVec2::new(if t < self.duration { self.v } else { 0.0 }, 0.0)
    }
    fn acceleration(&self, _t: f64) -> DVec2 {
        DVec2::ZERO
    }
}

/// Wave energy left in a block after a pulse has had time to cross it
/// twice, as a fraction of the energy it held when the pulse was inside.
fn energy_left(absorbing: bool) -> f64 {
    use sph_fracture::integrator::AbsorbingBoundary;
    use sph_fracture::material::Constitutive;
    use sph_fracture::{ParticleFlags, ParticleInit, Particles};
    let dx = 0.02;
    let (nx, ny) = (61, 31);
    let k = KoynaDam::seed_paper();
    let mut p = Particles::new();
    for j in 0..ny {
        for i in 0..nx {
            p.push(ParticleInit {
                position: DVec2::new(i as f64, j as f64) * dx,
                velocity: DVec2::ZERO,
                volume: dx * dx,
                density: k.density,
                region: 0,
                flags: if i == 0 {
                    ParticleFlags::DRIVEN
                } else {
                    ParticleFlags::NONE
                },
            });
        }
    }
    let mat = LinearElastic::plane_strain(k.concrete_elastic()).unwrap();
    let (cp, cs) = (mat.p_wave_speed(), mat.shear_wave_speed());
    let mut b = SimulationBuilder::new()
        .particles(p.clone())
        .spacing(dx)
        .kernel(CubicSpline::new(1.3 * dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(mat)
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .prescribed_motion(Pulse {
            v: 0.01,
            duration: 0.2 / cp,
        });
    if absorbing {
        let (mut idx, mut nrm, mut len) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..p.len() {
            let (ix, iy) = (i % nx, i / nx);
            let mut n = DVec2::ZERO;
            if ix == nx - 1 {
                n.x += 1.0;
            }
            if iy == 0 {
                n.y -= 1.0;
            }
            if iy == ny - 1 {
                n.y += 1.0;
            }
            if ix > 0 && n != DVec2::ZERO {
                idx.push(i);
                nrm.push(n.normalize());
                len.push(dx);
            }
        }
        b = b.absorbing_boundary(AbsorbingBoundary {
            particles: idx,
            normals: nrm,
            length: len,
            density: k.density,
            p_wave_speed: cp,
            s_wave_speed: cs,
            free_field: None,
        });
    }
    let mut sim = b.build().unwrap();
    let mut peak = 0.0_f64;
    sim.run_until(3.0 * 1.2 / cp, 5, |s| {
        if s.time() < 0.8 / cp {
            peak = peak.max(s.kinetic_energy() + s.strain_energy());
        }
        Ok(())
    })
    .unwrap();
    (sim.kinetic_energy() + sim.strain_energy()) / peak
}

#[test]
fn absorbing_boundary_lets_waves_out() {
    let free = energy_left(false);
    let absorbed = energy_left(true);
    println!("wave energy left after two crossings: free faces {free:.3}, Lysmer–Kuhlemeyer dashpots {absorbed:.3}");
    assert!(free > 0.8, "free block lost its energy: {free}");
    assert!(absorbed < 0.15, "dashpots kept {absorbed} of the energy");
}

#[test]
fn rigid_base_relative_formulation_matches_a_driven_base() {
    use sph_fracture::excitation::Sinusoid;
    use sph_fracture::loads::PrescribedMotion;
    use sph_fracture::ParticleFlags;
    let mut k = KoynaDam::seed_paper();
    k.dx = 2.0;
    let shaking = Sinusoid::horizontal(0.1, 0.3, 10.0).unwrap();
    let fixed = k.dam_on_rigid_base().unwrap();
    let mut driven = fixed.clone();
    for f in driven.flags.iter_mut() {
        if *f == ParticleFlags::FIXED {
            *f = ParticleFlags::DRIVEN;
        }
    }
    let crest = (0..fixed.len())
        .max_by(|&a, &b| fixed.position[a].y.total_cmp(&fixed.position[b].y))
        .unwrap();
    let build = |p| {
        SimulationBuilder::new()
            .particles(p)
            .spacing(k.dx)
            .kernel(CubicSpline::new(1.3 * k.dx, Dimension::Two).unwrap())
            .neighbour_search(CellGrid::new())
            .material(LinearElastic::plane_strain(k.concrete_elastic()).unwrap())
            .formulation(TotalLagrangian::st_venant_kirchhoff())
    };
    let mut total = build(driven).prescribed_motion(shaking).build().unwrap();
    let mut relative = build(fixed).rigid_base_excitation(shaking).build().unwrap();
    let x0 = total.particles().position[crest].x;
    let (mut worst, mut peak) = (0.0_f64, 0.0_f64);
    for _ in 0..(1.0 / total.dt()) as usize {
        total.step().unwrap();
        relative.step().unwrap();
        let u_total =
            total.particles().position[crest].x - x0 - shaking.displacement(total.time()).x;
        let u_rel = relative.particles().position[crest].x - x0;
        worst = worst.max((u_total - u_rel).abs());
        peak = peak.max(u_rel.abs());
    }
    println!("crest displacement relative to the ground over 1 s: peak {peak:.3e} m, largest difference between the formulations {worst:.2e} m");
    assert!(peak > 1e-3, "the dam barely moved: {peak}");
    assert!(
        worst < 0.01 * peak,
        "formulations differ by {worst} on {peak}"
    );
}

/// A vertical velocity half-sine of peak `v` (m/s) and `duration` (s).
#[derive(Debug)]
struct VerticalHalfSine {
    v: f64,
    duration: f64,
}

impl sph_fracture::loads::PrescribedMotion for VerticalHalfSine {
    fn displacement(&self, t: f64) -> DVec2 {
        let t = t.clamp(0.0, self.duration);
        let w = std::f64::consts::PI / self.duration;
        DVec2::new(0.0, self.v * (1.0 - (w * t).cos()) / w)
    }
    fn velocity(&self, t: f64) -> DVec2 {
        let on = (0.0..self.duration).contains(&t);
        let w = std::f64::consts::PI / self.duration;
        DVec2::new(0.0, if on { self.v * (w * t).sin() } else { 0.0 })
    }
    fn acceleration(&self, t: f64) -> DVec2 {
        let on = (0.0..self.duration).contains(&t);
        let w = std::f64::consts::PI / self.duration;
        DVec2::new(0.0, if on { self.v * w * (w * t).cos() } else { 0.0 })
    }
}

#[test]
fn an_incident_wave_through_the_dashpots_doubles_at_the_surface_and_leaves() {
    // A rock block 80 m wide, 30 m deep (dx = 1 m) with dashpots on its
    // sides and bottom and nothing driven. The ground motion v_g, a
    // vertical pulse, enters through the bottom dashpots as an incident P
    // wave of half its amplitude; the free surface doubles it back to
    // v_g; the reflection leaves through the bottom. The side dashpots
    // act relative to the layer's free field, so the wave passes them.
    use sph_fracture::geometry::{Lattice, Rectangle};
    use sph_fracture::integrator::{AbsorbingBoundary, FreeField, TimeStep};
    use sph_fracture::material::Constitutive;
    use sph_fracture::{ParticleFlags, Particles};
    let (dx, width, depth) = (1.0, 80.0, 30.0);
    let k = KoynaDam::seed_paper();
    let block = Rectangle::new(DVec2::new(0.0, -depth), DVec2::new(width, 0.0)).unwrap();
    let sites = Lattice::new(dx, DVec2::ZERO).unwrap().fill(&block).unwrap();
    let mut p = Particles::new();
    p.add_sites(&sites, k.density, FOUNDATION, ParticleFlags::NONE)
        .unwrap();
    let mat = LinearElastic::plane_strain(k.concrete_elastic()).unwrap();
    let (cp, cs) = (mat.p_wave_speed(), mat.shear_wave_speed());
    let mut dashpots = AbsorbingBoundary::block_sides_and_bottom(
        &p,
        |_| true,
        0.0,
        width,
        -depth,
        dx,
        k.density,
        cp,
        cs,
    );
    dashpots.free_field = Some(FreeField {
        surface_y: 0.0,
        bottom_y: -depth,
    });
    let surface = (0..p.len())
        .min_by(|&a, &b| {
            let c = DVec2::new(0.5 * width, 0.0);
            (p.position[a] - c)
                .length()
                .total_cmp(&(p.position[b] - c).length())
        })
        .unwrap();
    let v_g = 0.01;
    // A pulse 16 m (16 dx) long; an 8 m one is spread by the lattice and
    // reaches the surface 27 % low.
    let pulse = 16.0 / cp;
    let mut sim = SimulationBuilder::new()
        .particles(p)
        .spacing(dx)
        .kernel(CubicSpline::new(1.3 * dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(mat)
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .absorbing_boundary(dashpots)
        .prescribed_motion(VerticalHalfSine {
            v: v_g,
            duration: pulse,
        })
        .time_step(TimeStep::StableFraction(0.5))
        .build()
        .unwrap();
    let (mut peak_v, mut peak_e) = (0.0_f64, 0.0_f64);
    let crossing = depth / cp;
    sim.run_until(pulse + 3.0 * crossing, 2, |s| {
        peak_v = peak_v.max(s.particles().velocity[surface].y);
        peak_e = peak_e.max(s.kinetic_energy() + s.strain_energy());
        Ok(())
    })
    .unwrap();
    let left = (sim.kinetic_energy() + sim.strain_energy()) / peak_e;
    println!(
        "incident wave: surface peak {peak_v:.5} m/s for a ground motion of {v_g} m/s \
         ({:+.1} %); energy left after the reflection went out {left:.3}",
        100.0 * (peak_v / v_g - 1.0)
    );
    assert!(
        (peak_v / v_g - 1.0).abs() < 0.1,
        "surface peak {peak_v} m/s"
    );
    assert!(left < 0.1, "{left} of the energy stayed");
}

#[test]
fn the_wide_block_is_the_section_on_a_wider_rock_with_dashpots_around_it() {
    use sph_fracture::scenes::Foundation;
    let mut k = KoynaDam::seed_paper();
    k.dx = 1.0;
    k.foundation = Foundation::wide(&k.section);
    let p = k.particles().unwrap();
    let area = p.total_volume();
    let expected = k.section.area() + 210.0 * 30.0;
    assert!((area / expected - 1.0).abs() < 1e-9, "{area} vs {expected}");
    // The upstream face stays vertical: no dam particle upstream of the
    // heel.
    for i in p.indices_in_region(DAM) {
        assert!(p.position[i].x > -1e-9, "dam particle at {}", p.position[i]);
    }
    let b = k.foundation_dashpots(&p).unwrap();
    for (&i, n) in b.particles.iter().zip(&b.normals) {
        let x = p.position[i];
        let on_edge = (n.x < 0.0 && x.x < -70.0 + 0.5)
            || (n.x > 0.0 && x.x > 140.0 - 0.5)
            || (n.y < 0.0 && x.y < -30.0 + 0.5);
        assert!(on_edge, "{x} with normal {n}");
    }
    // The dashpots' lengths add up to the two sides and the bottom.
    let total: f64 = b.length.iter().sum();
    assert!((total - (2.0 * 30.0 + 210.0)).abs() < 1e-9, "{total}");
    assert!(KoynaDam::seed_paper().foundation_dashpots(&p).is_none());
    k.foundation = Foundation::Wide { width: 60.0 };
    assert!(k.validate().is_err(), "a block narrower than the base");
}

#[test]
fn released_supports_hold_the_static_state() {
    // The wide-foundation scene relaxed on its fixed bottom, then
    // released to its dashpots: the support's forces become the loads
    // that hold it, the dam's weight still reaches them, and nothing
    // moves.
    use sph_fracture::scenes::Foundation;
    let mut k = KoynaDam::seed_paper();
    k.dx = 2.0;
    k.foundation = Foundation::wide(&k.section);
    let p = k.particles().unwrap();
    let weight = p.total_mass() * 9.81;
    let dashpots = k.foundation_dashpots(&p).unwrap();
    let bottom: Vec<usize> = (0..p.len()).filter(|&i| !p.flags[i].is_free()).collect();
    assert!(!bottom.is_empty());
    let mut sim = SimulationBuilder::new()
        .particles(p)
        .spacing(k.dx)
        .kernel(CubicSpline::new(k.h_ratio * k.dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(k.concrete_elastic()).unwrap())
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .gravity(DVec2::new(0.0, -9.81))
        .absorbing_boundary(dashpots)
        .build()
        .unwrap();
    let omega1 = std::f64::consts::TAU * KoynaDam::FE_FREQUENCIES_HZ[0];
    sim.relax(2.0 * omega1, 1e-8, 100_000, |_, _, _| {})
        .unwrap();
    let x0 = sim.particles().position.clone();
    // Not a supported particle: refused, and nothing changes.
    assert!(sim.release_supports(&[bottom[0] + 10_000_000]).is_err());
    let held = sim.release_supports(&bottom).unwrap().total();
    assert!(
        (held.y / weight - 1.0).abs() < 1e-3,
        "{} vs {weight}",
        held.y
    );
    assert!(sim.release_supports(&bottom).is_err(), "released twice");
    sim.run_until(0.2, 100, |_| Ok(())).unwrap();
    let moved = sim
        .particles()
        .position
        .iter()
        .zip(&x0)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(moved < 1e-4, "the released scene moved {moved} m");
    assert_eq!(sim.base_reaction(), DVec2::ZERO);
}
