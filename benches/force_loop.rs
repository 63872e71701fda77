//! One full step of each formulation on about 23 000 particles (the Koyna
//! dam–foundation scene at 0.5 m), for the seed paper's neighbourhood
//! (h = 0.9 dx: 8 neighbours) and for h = 1.3 dx (20 neighbours).
//!
//! The `damage_cost` group compares the total-Lagrangian step with no
//! damage law (the elastic path) and with Kurumatani's law on intact
//! concrete (bonds, history and closure all running).
//!
//! The `koyna_seed_step` group is one step of the Koyna earthquake
//! example's scheme: total-Lagrangian with the seed's artificial
//! viscosity, Rayleigh damping, Kurumatani damage and gravity, at the
//! seed's Δt = 5e-6 s; its time per step times 2·10⁶ steps is the
//! example's wall time at the seed's settings.
//!
//! The `plate_step` group is one step of the oscillating plate at
//! dx = 0.5 mm (PySPH's `solid_mech/oscillating_plate` resolution: 20 541
//! particles on the node lattice, h = 1.3 dx) with the updated-Lagrangian
//! scheme with artificial stress (Gray et al.) and with total-Lagrangian.
//!
//! Run: `cargo bench --bench force_loop`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::DVec2;
use sph_fracture::damage::{FractureMaterial, Kurumatani, NoDamage};
use sph_fracture::formulation::{
    ArtificialViscosity, FormulationSpec, TotalLagrangian, UpdatedLagrangian,
};
use sph_fracture::geometry::{GravityDamSection, Lattice, Polygon};
use sph_fracture::integrator::{Leapfrog, TimeStep};
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::loads::RayleighDamping;
use sph_fracture::material::{ElasticMaterial, LinearElastic};
use sph_fracture::neighbour::CellGrid;
use sph_fracture::scenes::{OscillatingPlate, PlateLattice};
use sph_fracture::{ParticleFlags, Particles, Simulation, SimulationBuilder};

const DX: f64 = 0.5;

fn koyna_particles() -> Particles {
    let dam = GravityDamSection::koyna();
    let mut outline = vec![DVec2::new(0.0, -30.0), DVec2::new(dam.base_width, -30.0)];
    outline.extend_from_slice(&dam.polygon().unwrap().vertices()[1..]);
    let system = Polygon::new(outline).unwrap();
    let sites = Lattice::new(DX, DVec2::ZERO)
        .unwrap()
        .fill(&system)
        .unwrap();
    let mut p = Particles::new();
    p.add_sites(&sites, 2643.0, 0, ParticleFlags::NONE).unwrap();
    for i in 0..p.len() {
        if p.position[i].y < -30.0 + 0.5 * DX {
            p.flags[i] = ParticleFlags::FIXED;
        }
        // A small smooth motion, so that every term does real work.
        let x = p.position[i];
        p.velocity[i] = DVec2::new(1e-3 * (x.y / 20.0).sin(), 1e-4 * (x.x / 15.0).cos());
    }
    p
}

fn builder<Fs: FormulationSpec>(
    spec: Fs,
    ratio: f64,
) -> SimulationBuilder<CubicSpline, CellGrid, LinearElastic, Fs, Leapfrog> {
    SimulationBuilder::new()
        .particles(koyna_particles())
        .spacing(DX)
        .kernel(CubicSpline::new(ratio * DX, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(
            LinearElastic::plane_strain(ElasticMaterial {
                young_modulus: 31.03e9,
                poisson_ratio: 0.2,
                density: 2643.0,
            })
            .unwrap(),
        )
        .formulation(spec)
        .gravity(DVec2::new(0.0, -9.81))
}

fn sim<Fs: FormulationSpec>(
    spec: Fs,
    ratio: f64,
) -> Simulation<Fs::Solver<CubicSpline, LinearElastic, CellGrid, NoDamage>, Leapfrog> {
    builder(spec, ratio).build().unwrap()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("force_loop");
    group.sample_size(20);
    for (label, ratio) in [("h0.9dx", 0.9), ("h1.3dx", 1.3)] {
        macro_rules! one {
            ($name:expr, $spec:expr) => {{
                let mut s = sim($spec, ratio);
                s.step().unwrap();
                let n = s.particles().len() as u64;
                group.throughput(Throughput::Elements(n));
                group.bench_function(BenchmarkId::new(format!("{}/{label}", $name), n), |b| {
                    b.iter(|| s.step().unwrap())
                });
            }};
        }
        one!("total_lagrangian", TotalLagrangian::st_venant_kirchhoff());
        one!("updated_lagrangian_seed", UpdatedLagrangian::seed());
        one!("updated_lagrangian_gray", UpdatedLagrangian::gray());
        one!(
            "updated_lagrangian_corrected",
            UpdatedLagrangian::gray().with_kernel_correction()
        );
    }
    group.finish();
    let mut group = c.benchmark_group("damage_cost");
    group.sample_size(20);
    // Without gravity: suddenly loaded by its weight without relaxation,
    // the dam cracks at its base within a few thousand steps, and the bench
    // would time a fracturing step instead of an intact one.
    let mut elastic = builder(TotalLagrangian::st_venant_kirchhoff(), 0.9)
        .gravity(DVec2::ZERO)
        .build()
        .unwrap();
    let mut damaged = builder(TotalLagrangian::st_venant_kirchhoff(), 0.9)
        .gravity(DVec2::ZERO)
        .damage(Kurumatani::new(FractureMaterial::koyna_concrete()).unwrap())
        .build()
        .unwrap();
    let n = elastic.particles().len() as u64;
    group.throughput(Throughput::Elements(n));
    group.bench_function(BenchmarkId::new("no_damage", n), |b| {
        b.iter(|| elastic.step().unwrap())
    });
    group.bench_function(BenchmarkId::new("kurumatani_intact", n), |b| {
        b.iter(|| damaged.step().unwrap())
    });
    group.finish();
    let mut group = c.benchmark_group("koyna_seed_step");
    group.sample_size(20);
    let mut tl = TotalLagrangian::st_venant_kirchhoff();
    tl.viscosity = Some(ArtificialViscosity::seed());
    let mut koyna = builder(tl, 0.9)
        .damage(Kurumatani::new(FractureMaterial::koyna_concrete()).unwrap())
        .damping(RayleighDamping::seed())
        .time_step(TimeStep::Fixed(5e-6))
        .build()
        .unwrap();
    group.throughput(Throughput::Elements(n));
    group.bench_function(BenchmarkId::new("total_lagrangian", n), |b| {
        b.iter(|| koyna.step().unwrap())
    });
    // As the example steps: 100 steps in one batch, in which the leapfrog
    // opens each step in the pass that closes the one before and hands the
    // displacements over (single steps do neither).
    const BATCH: u64 = 100;
    group.throughput(Throughput::Elements(n * BATCH));
    group.bench_function(BenchmarkId::new("total_lagrangian_100_steps", n), |b| {
        b.iter(|| {
            let t_end = koyna.time() + BATCH as f64 * koyna.dt();
            koyna.run_until(t_end, BATCH, |_| Ok(())).unwrap()
        })
    });
    group.finish();
    let mut group = c.benchmark_group("plate_step");
    group.sample_size(20);
    let plate = OscillatingPlate::gray(40, PlateLattice::Nodes);
    macro_rules! plate_one {
        ($name:expr, $spec:expr) => {{
            let (particles, _) = plate.particles().unwrap();
            let mut s: Simulation<_, Leapfrog> = SimulationBuilder::new()
                .particles(particles)
                .spacing(plate.dx())
                .kernel(CubicSpline::new(1.3 * plate.dx(), Dimension::Two).unwrap())
                .neighbour_search(CellGrid::new())
                .material(LinearElastic::plane_strain(plate.material).unwrap())
                .formulation($spec)
                .build()
                .unwrap();
            s.step().unwrap();
            let n = s.particles().len() as u64;
            group.throughput(Throughput::Elements(n));
            group.bench_function(BenchmarkId::new($name, n), |b| b.iter(|| s.step().unwrap()));
        }};
    }
    plate_one!("updated_lagrangian_gray", UpdatedLagrangian::gray());
    plate_one!("total_lagrangian", TotalLagrangian::st_venant_kirchhoff());
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
