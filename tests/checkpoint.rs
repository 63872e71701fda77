//! A resumed run ends bitwise equal to an uninterrupted one.

use glam::DVec2;
use sph_fracture::damage::Kurumatani;
use sph_fracture::formulation::{Formulation, FormulationSpec, TotalLagrangian, UpdatedLagrangian};
use sph_fracture::integrator::TimeStep;
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::loads::ConstantVelocity;
use sph_fracture::material::LinearElastic;
use sph_fracture::neighbour::CellGrid;
use sph_fracture::scenes::NotchedPlate;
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
    first.write_checkpoint(&path).unwrap();
    drop(first);
    let mut second = builder(spec.clone(), TimeStep::StableFraction(0.5))
        .build()
        .unwrap();
    second.resume(&path).unwrap();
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
    let e = other.resume(&path).unwrap_err();
    assert!(
        matches!(e, Error::IncompatibleParts(_)) && e.to_string().contains("time step"),
        "{e}"
    );
    std::fs::remove_file(&path).ok();
}

#[test]
fn resume_equals_uninterrupted_total_lagrangian() {
    resume_equals_uninterrupted(TotalLagrangian::st_venant_kirchhoff(), "total-lagrangian");
}

#[test]
fn resume_equals_uninterrupted_updated_lagrangian() {
    resume_equals_uninterrupted(UpdatedLagrangian::seed(), "updated-lagrangian");
}
