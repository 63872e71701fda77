//! A resumed run ends bitwise equal to an uninterrupted one; a checkpoint
//! of another run, a damaged one or one with impossible contents is
//! refused with the reason, never a panic; steps run in batches between
//! observations equal single steps.

use glam::DVec2;
use sph_fracture::damage::{Kurumatani, StressSplit};
use sph_fracture::formulation::{
    ArtificialViscosity, FormulationSpec, StateIo, TotalLagrangian, UpdatedLagrangian,
};
use sph_fracture::integrator::TimeStep;
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::loads::{ConstantVelocity, RayleighDamping};
use sph_fracture::material::LinearElastic;
use sph_fracture::neighbour::CellGrid;
use sph_fracture::prelude::*;
use sph_fracture::scenes::NotchedPlate;
use sph_fracture::simulation::content_digest;
use sph_fracture::{Error, SimulationBuilder};

fn builder<Fs: FormulationSpec>(
    spec: Fs,
    step: TimeStep,
) -> SimulationBuilder<
    CubicSpline,
    CellGrid,
    LinearElastic,
    Fs,
    sph_fracture::integrator::Leapfrog,
    Kurumatani,
> {
    let scene = NotchedPlate::concrete(31);
    let m = scene.material;
    let (a, b) = scene.notch();
    SimulationBuilder::new()
        .particles(scene.particles().unwrap())
        .spacing(scene.dx)
        .kernel(CubicSpline::new(0.9 * scene.dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(m.elastic(scene.density)).unwrap())
        .formulation(spec)
        .damage(Kurumatani::new(m).unwrap())
        .pre_crack(a, b)
        .gravity(DVec2::new(0.0, -9.81))
        .time_step(step)
        .prescribed_motion(ConstantVelocity {
            velocity: DVec2::new(0.0, 4.0 * scene.pull_speed),
        })
}

fn resume_equals_uninterrupted<Fs: FormulationSpec>(spec: Fs, name: &str) {
    let path = std::env::temp_dir().join(format!("sph_ckpt_{name}_{}.json", std::process::id()));
    let steps = 1200;
    let mut whole = builder(spec.clone(), TimeStep::StableFraction(0.5))
        .build()
        .unwrap();
    for _ in 0..steps {
        whole.step().unwrap();
    }
    let mut first = builder(spec.clone(), TimeStep::StableFraction(0.5))
        .build()
        .unwrap();
    for _ in 0..steps / 2 {
        first.step().unwrap();
    }
    first
        .write_checkpoint(&path, &config(1967), &vec![1.5, 2.5])
        .unwrap();
    drop(first);
    let mut second = builder(spec.clone(), TimeStep::StableFraction(0.5))
        .build()
        .unwrap();
    let run_state: Vec<f64> = second.resume(&path, &config(1967)).unwrap();
    assert_eq!(run_state, [1.5, 2.5]);
    assert_eq!(second.steps(), steps as u64 / 2);
    for _ in 0..steps / 2 {
        second.step().unwrap();
    }
    let (a, b) = (whole.particles(), second.particles());
    assert_eq!(a.position, b.position, "{name}: positions differ");
    assert_eq!(a.velocity, b.velocity, "{name}: velocities differ");
    assert_eq!(a.density, b.density);
    let (da, db) = (
        whole.formulation().damage().unwrap(),
        second.formulation().damage().unwrap(),
    );
    assert_eq!(da, db, "{name}: damage differs");
    assert_eq!(whole.time(), second.time());
    let max_d = da.damage.iter().cloned().fold(0.0, f64::max);
    println!("{name}: resumed run equals the uninterrupted one after {steps} steps (max damage {max_d:.3})");
    assert!(max_d > 0.0, "{name}: the window should include cracking");
    // A simulation built another way refuses the checkpoint.
    let mut other = builder(spec, TimeStep::StableFraction(0.4))
        .build()
        .unwrap();
    let e = other
        .resume::<_, Vec<f64>>(&path, &config(1967))
        .unwrap_err();
    assert!(
        matches!(e, Error::IncompatibleParts(_)) && e.to_string().contains("time_step"),
        "{e}"
    );
    std::fs::remove_file(&path).ok();
}

/// A run configuration as an example would store it.
fn config(seed: u64) -> serde_json::Value {
    serde_json::json!({"scene": {"dx": 0.02, "material": "concrete"}, "bond_rule": "max", "seed": seed})
}

/// Rewrites the body of a checkpoint with `edit`, with a header that
/// matches the new body: what a deliberately edited (or badly produced)
/// file looks like, so that its contents, not its checksum, are checked.
fn rewrite(path: &std::path::Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let text = std::fs::read_to_string(path).unwrap();
    let (header, body) = text.split_once('\n').unwrap();
    let mut v: serde_json::Value = serde_json::from_str(body).unwrap();
    edit(&mut v);
    let body = serde_json::to_string(&v).unwrap();
    let words: Vec<&str> = header.split(' ').collect();
    let head = words[..words.len() - 2].join(" ");
    let new = format!(
        "{head} {:016x} {}\n{body}",
        content_digest(body.as_bytes()),
        body.len()
    );
    std::fs::write(path, new).unwrap();
}

/// An edit of a checkpoint's body.
type Edit = fn(&mut serde_json::Value);

#[test]
fn foreign_damaged_and_impossible_checkpoints_are_refused() {
    let dir = std::env::temp_dir().join(format!("sph_ckpt_bad_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("checkpoint.json");
    let spec = TotalLagrangian::st_venant_kirchhoff();
    let build = || {
        builder(spec.clone(), TimeStep::StableFraction(0.5))
            .build()
            .unwrap()
    };
    let mut sim = build();
    for _ in 0..200 {
        sim.step().unwrap();
    }
    sim.write_checkpoint(&path, &config(1967), &7u32).unwrap();
    let original = std::fs::read(&path).unwrap();
    let refuse = |what: &str, expect: &str| {
        let mut fresh = build();
        let before = fresh.particles().clone();
        let e = fresh
            .resume::<_, u32>(&path, &config(1967))
            .expect_err(what)
            .to_string();
        assert!(e.contains(expect), "{what}: {e}");
        assert_eq!(fresh.particles(), &before, "{what}: state changed");
        assert_eq!(fresh.steps(), 0, "{what}");
        println!("{what}: {e}");
    };
    // Another run: its configuration, first differing field named.
    let mut fresh = build();
    let e = fresh
        .resume::<_, u32>(&path, &config(2024))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`configuration.seed`") && e.contains("2024"),
        "{e}"
    );
    // Another material (the same scene with a stiffer concrete).
    let scene = NotchedPlate::concrete(31);
    let mut stiffer = scene.material;
    stiffer.young_modulus *= 1.01;
    let mut other = builder(spec.clone(), TimeStep::Fixed(sim.dt()))
        .material(LinearElastic::plane_strain(stiffer.elastic(scene.density)).unwrap())
        .damage(Kurumatani::new(stiffer).unwrap())
        .build()
        .unwrap();
    let e = other
        .resume::<_, u32>(&path, &config(1967))
        .unwrap_err()
        .to_string();
    assert!(e.contains("wave_speed"), "{e}");
    // Truncated (a crash of a writer that did not rename) and edited.
    std::fs::write(&path, &original[..original.len() - 10]).unwrap();
    refuse("truncated", "truncated");
    let mut edited = original.clone();
    let at = edited.len() - 20;
    edited[at] = if edited[at] == b'1' { b'2' } else { b'1' };
    std::fs::write(&path, &edited).unwrap();
    refuse("edited", "checksum");
    std::fs::write(&path, b"{\"format\": 1}").unwrap();
    refuse("no header", "header");
    // Impossible contents behind a valid checksum.
    let cases: [(&str, &str, Edit); 6] = [
        ("a mass array one short", "mass", |v| {
            v["particles"]["mass"].as_array_mut().unwrap().pop();
        }),
        ("an acceleration array one short", "accelerations", |v| {
            v["acc"].as_array_mut().unwrap().pop();
        }),
        ("negative mass", "mass", |v| {
            v["particles"]["mass"][3] = (-1.0).into()
        }),
        ("damage above one", "damage", |v| {
            v["state"]["history"]["damage"][5] = 1.5.into()
        }),
        ("unknown flags", "unknown flags", |v| {
            v["particles"]["flags"][2] = 128.into()
        }),
        ("a bond factor above one", "factor", |v| {
            v["state"]["springs"]["factor"][0] = 2.0.into()
        }),
    ];
    for (what, expect, edit) in cases {
        std::fs::write(&path, &original).unwrap();
        rewrite(&path, edit);
        refuse(what, expect);
    }
    // A failed write leaves the previous checkpoint usable: here the
    // temporary file cannot be created.
    std::fs::write(&path, &original).unwrap();
    std::fs::create_dir_all(path.with_extension("partial")).unwrap();
    assert!(sim.write_checkpoint(&path, &config(1967), &8u32).is_err());
    let mut fresh = build();
    assert_eq!(fresh.resume::<_, u32>(&path, &config(1967)).unwrap(), 7);
    assert_eq!(fresh.steps(), 200);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn resume_equals_uninterrupted_total_lagrangian() {
    resume_equals_uninterrupted(TotalLagrangian::st_venant_kirchhoff(), "total-lagrangian");
}

#[test]
fn resume_equals_uninterrupted_updated_lagrangian() {
    resume_equals_uninterrupted(UpdatedLagrangian::seed(), "updated-lagrangian");
}

/// `run_until` with observations `every` steps against single steps: the
/// same state, bitwise, at every observation (the batched leapfrog opens
/// each step in the pass that closes the one before).
fn batches_equal_single_steps<Fs: FormulationSpec>(spec: Fs, damping: RayleighDamping, name: &str) {
    let (steps, every) = (600_u64, 97);
    let mut single = builder(spec.clone(), TimeStep::StableFraction(0.5))
        .damping(damping)
        .build()
        .unwrap();
    let mut batched = builder(spec, TimeStep::StableFraction(0.5))
        .damping(damping)
        .build()
        .unwrap();
    let t_end = steps as f64 * batched.dt();
    let mut seen = Vec::new();
    batched
        .run_until(t_end, every, |s| {
            seen.push((
                s.steps(),
                s.particles().clone(),
                s.formulation().damage().cloned(),
            ));
            Ok(())
        })
        .unwrap();
    assert_eq!(batched.steps(), steps, "{name}");
    assert_eq!(seen.len() as u64, steps.div_ceil(every), "{name}");
    for (at, p, d) in &seen {
        while single.steps() < *at {
            single.step().unwrap();
        }
        let q = single.particles();
        assert_eq!(
            p.position, q.position,
            "{name}: positions differ at step {at}"
        );
        assert_eq!(
            p.velocity, q.velocity,
            "{name}: velocities differ at step {at}"
        );
        assert_eq!(
            p.density, q.density,
            "{name}: densities differ at step {at}"
        );
        assert_eq!(
            d.as_ref(),
            single.formulation().damage(),
            "{name}: damage at {at}"
        );
    }
    assert_eq!(single.time(), batched.time());
    assert_eq!(single.base_reaction(), batched.base_reaction());
    let max_d = single
        .formulation()
        .damage()
        .unwrap()
        .damage
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    assert!(max_d > 0.0, "{name}: the window should include cracking");
    // And the run goes on from there as single steps would.
    batched.step().unwrap();
    single.step().unwrap();
    assert_eq!(
        batched.particles().velocity,
        single.particles().velocity,
        "{name}"
    );
}

#[test]
fn batched_steps_equal_single_steps_total_lagrangian() {
    batches_equal_single_steps(
        TotalLagrangian::st_venant_kirchhoff(),
        RayleighDamping::default(),
        "total-lagrangian",
    );
}

/// With viscosity and stiffness damping the passes read the velocities
/// too (the batched leapfrog hands them over in columns).
#[test]
fn batched_steps_equal_single_steps_total_lagrangian_with_viscosity_and_damping() {
    let mut spec = TotalLagrangian::st_venant_kirchhoff();
    spec.viscosity = Some(ArtificialViscosity::seed());
    batches_equal_single_steps(
        spec,
        // A β that leaves the step (and the cracking window) near the
        // undamped one.
        RayleighDamping {
            alpha: 1.616,
            beta: 1e-7,
        },
        "total-lagrangian (viscosity, Rayleigh damping)",
    );
}

#[test]
fn batched_steps_equal_single_steps_updated_lagrangian_with_drift_correction() {
    let mut spec = UpdatedLagrangian::seed();
    spec.xsph = Some(0.5);
    batches_equal_single_steps(
        spec,
        RayleighDamping::default(),
        "updated-lagrangian (seed, XSPH)",
    );
}

/// A run whose supports were released (a foundation handed to its
/// dashpots) resumes with them released and held by the same loads, and
/// ends bitwise equal to the uninterrupted run.
#[test]
fn a_run_with_released_supports_resumes_with_them_released() {
    let path = std::env::temp_dir().join(format!("sph_ckpt_released_{}.json", std::process::id()));
    let spec = TotalLagrangian::st_venant_kirchhoff();
    let make = || {
        builder(spec.clone(), TimeStep::StableFraction(0.5))
            .build()
            .unwrap()
    };
    // The driven particles of the lower edge.
    let lower = |s: &sph_fracture::Simulation<_, _>| -> Vec<usize> {
        let p = s.particles();
        let y0 = (0..p.len())
            .filter(|&i| !p.flags[i].is_free())
            .map(|i| p.position[i].y)
            .fold(f64::INFINITY, f64::min);
        (0..p.len())
            .filter(|&i| !p.flags[i].is_free() && p.position[i].y < y0 + 1e-9)
            .collect()
    };
    let steps = 600;
    let mut whole = make();
    for _ in 0..100 {
        whole.step().unwrap();
    }
    let bottom = lower(&whole);
    assert!(bottom.len() > 5);
    let held = whole.release_supports(&bottom).unwrap();
    let mut first = make();
    for _ in 0..100 {
        first.step().unwrap();
    }
    first.release_supports(&bottom).unwrap();
    for _ in 0..steps / 2 {
        whole.step().unwrap();
        first.step().unwrap();
    }
    first.write_checkpoint(&path, &config(7), &0u8).unwrap();
    drop(first);
    for _ in 0..steps / 2 {
        whole.step().unwrap();
    }
    // A freshly built simulation: the bottom is supported until the
    // checkpoint releases it again.
    let mut second = make();
    assert!(bottom
        .iter()
        .all(|&i| !second.particles().flags[i].is_free()));
    let _: u8 = second.resume(&path, &config(7)).unwrap();
    assert!(bottom
        .iter()
        .all(|&i| second.particles().flags[i].is_free()));
    for _ in 0..steps / 2 {
        second.step().unwrap();
    }
    let (a, b) = (whole.particles(), second.particles());
    assert_eq!(a.position, b.position, "positions differ");
    assert_eq!(a.velocity, b.velocity, "velocities differ");
    assert_ne!(held.total(), DVec2::ZERO);
    // The released particles moved: they are held by loads, not fixed.
    let moved = bottom
        .iter()
        .filter(|&&i| {
            let p0 = make().particles().position[i];
            (b.position[i] - p0).length() > 0.0
        })
        .count();
    assert!(moved > 0, "the released bottom did not move");
    // A checkpoint that releases a particle this simulation does not
    // support is refused, and leaves the simulation as it was.
    let fresh = make();
    let free = (0..b.len())
        .find(|&i| fresh.particles().flags[i].is_free())
        .unwrap();
    rewrite(&path, |v| {
        v["released"]["particles"][0] = serde_json::json!(free);
    });
    let mut third = make();
    let before = third.particles().position.clone();
    let e = third.resume::<_, u8>(&path, &config(7)).unwrap_err();
    assert!(e.to_string().contains("released"), "{e}");
    assert_eq!(third.particles().position, before);
    assert!(bottom
        .iter()
        .all(|&i| !third.particles().flags[i].is_free()));
    std::fs::remove_file(&path).ok();
}

/// The frictional split's slip is part of the state: a resumed run takes
/// it up where it was, and a checkpoint without it, or with a slip of
/// another length or not a number, is refused.
#[test]
fn the_rubbles_slip_is_saved_resumed_and_checked() {
    let dir = std::env::temp_dir().join(format!("sph_ckpt_slip_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("checkpoint.json");
    let build = || {
        builder(
            TotalLagrangian::small_strain(),
            TimeStep::StableFraction(0.5),
        )
        .stress_split(StressSplit::Frictional { friction: 0.7 })
        .build()
        .unwrap()
    };
    let mut sim = build();
    for _ in 0..1200 {
        sim.step().unwrap();
    }
    sim.write_checkpoint(&path, &config(1967), &7u32).unwrap();
    let state = sim.formulation().checkpoint();
    let slipped = state["slip"].as_array().unwrap().iter().filter(|e| {
        ["xx", "yy", "xy"]
            .iter()
            .any(|c| e[*c].as_f64().unwrap() != 0.0)
    });
    assert!(slipped.count() > 0, "the rubble should have slipped");
    let mut resumed = build();
    assert_eq!(resumed.resume::<_, u32>(&path, &config(1967)).unwrap(), 7);
    assert_eq!(resumed.formulation().checkpoint(), state);
    let original = std::fs::read(&path).unwrap();
    let cases: [(&str, Edit); 3] = [
        ("missing `slip`", |v| {
            v["state"].as_object_mut().unwrap().remove("slip");
        }),
        ("entries for", |v| {
            v["state"]["slip"].as_array_mut().unwrap().pop();
        }),
        ("invalid type", |v| {
            v["state"]["slip"][4]["xy"] = "inf".into()
        }),
    ];
    for (expect, edit) in cases {
        std::fs::write(&path, &original).unwrap();
        rewrite(&path, edit);
        let e = build()
            .resume::<_, u32>(&path, &config(1967))
            .expect_err(expect)
            .to_string();
        assert!(
            e.contains("slip") && e.contains(expect.trim_matches('`')),
            "{e}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
