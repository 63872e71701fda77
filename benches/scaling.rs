//! How the cost of a step grows with the particle count: each hot pass and
//! the whole step on square blocks of 5 184, 20 736, 82 944 and 331 776
//! particles (h = 1.3 dx), for the total-Lagrangian formulation and the
//! updated-Lagrangian one with artificial stress (Gray et al.). Linear
//! growth shows as a constant throughput (particles per second).
//!
//! Passes: the neighbour search (cell grid), the updated-Lagrangian rates
//! pass (pairs, velocity gradient, continuity, XSPH, stress rates), each
//! formulation's force pass, and one leapfrog step of each.
//!
//! Run: `cargo bench --bench scaling`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::DVec2;
use sph_fracture::damage::NoDamage;
use sph_fracture::formulation::{FormulationSpec, SolverParts, TotalLagrangian, UpdatedLagrangian};
use sph_fracture::geometry::{Lattice, Rectangle};
use sph_fracture::integrator::Leapfrog;
use sph_fracture::kernel::{CubicSpline, Dimension, Kernel};
use sph_fracture::material::{ElasticMaterial, LinearElastic};
use sph_fracture::neighbour::{CellGrid, NeighbourList, NeighbourSearch};
use sph_fracture::prelude::*;
use sph_fracture::{ParticleFlags, Particles, Simulation, SimulationBuilder};
use std::time::Duration;

const DX: f64 = 0.01;
const SIDES: [usize; 4] = [72, 144, 288, 576];
const ROCK: ElasticMaterial = ElasticMaterial {
    young_modulus: 1.0e9,
    poisson_ratio: 0.25,
    density: 2000.0,
};

/// A `side × side` block with a smooth velocity and displacement field.
fn block(side: usize) -> Particles {
    let w = side as f64 * DX;
    let r = Rectangle::new(DVec2::ZERO, DVec2::splat(w)).unwrap();
    let sites = Lattice::new(DX, DVec2::splat(0.5 * DX))
        .unwrap()
        .fill(&r)
        .unwrap();
    let mut p = Particles::new();
    p.add_sites(&sites, ROCK.density, 0, ParticleFlags::NONE)
        .unwrap();
    for i in 0..p.len() {
        let x = p.position[i] / w;
        p.velocity[i] = DVec2::new(1e-3 * (3.0 * x.y).sin(), 1e-3 * (2.0 * x.x).cos());
    }
    p
}

fn kernel() -> CubicSpline {
    CubicSpline::new(1.3 * DX, Dimension::Two).unwrap()
}

fn parts() -> SolverParts<CubicSpline, LinearElastic, CellGrid, NoDamage> {
    SolverParts::elastic(
        kernel(),
        LinearElastic::plane_strain(ROCK).unwrap(),
        CellGrid::new(),
        DX,
    )
}

fn simulation<Fs: FormulationSpec>(
    spec: Fs,
    p: Particles,
) -> Simulation<Fs::Solver<CubicSpline, LinearElastic, CellGrid, NoDamage>, Leapfrog> {
    SimulationBuilder::new()
        .particles(p)
        .spacing(DX)
        .kernel(kernel())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(ROCK).unwrap())
        .formulation(spec)
        .build()
        .unwrap()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("scaling");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
    for side in SIDES {
        let p = block(side);
        let n = p.len() as u64;
        group.throughput(Throughput::Elements(n));

        let mut list = NeighbourList::default();
        let mut grid = CellGrid::new();
        let radius = kernel().support_radius();
        group.bench_function(BenchmarkId::new("neighbour_search", n), |b| {
            b.iter(|| grid.search(&p.position, radius, &mut list).unwrap())
        });

        let mut acc = vec![DVec2::ZERO; p.len()];
        let mut ul = UpdatedLagrangian::gray().into_solver(parts(), &p).unwrap();
        ul.compute_rates(&p).unwrap();
        group.bench_function(BenchmarkId::new("ul_rates_pass", n), |b| {
            b.iter(|| ul.compute_rates(&p).unwrap())
        });
        group.bench_function(BenchmarkId::new("ul_force_pass", n), |b| {
            b.iter(|| ul.accelerations(&p, &mut acc))
        });
        let mut tl = TotalLagrangian::st_venant_kirchhoff()
            .into_solver(parts(), &p)
            .unwrap();
        group.bench_function(BenchmarkId::new("tl_force_pass", n), |b| {
            b.iter(|| tl.accelerations(&p, &mut acc))
        });

        let mut s = simulation(TotalLagrangian::st_venant_kirchhoff(), p.clone());
        group.bench_function(BenchmarkId::new("tl_step", n), |b| {
            b.iter(|| s.step().unwrap())
        });
        let mut s = simulation(UpdatedLagrangian::gray(), p.clone());
        group.bench_function(BenchmarkId::new("ul_step", n), |b| {
            b.iter(|| s.step().unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
