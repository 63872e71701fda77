//! Neighbour-search build time: the Koyna dam–foundation scene at 0.5 m
//! (about 23 000 particles) and a 200 000-particle block.
//!
//! Run: `cargo bench --bench neighbour_search`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::DVec2;
use sph_fracture::geometry::{GravityDamSection, Lattice, Rectangle};
use sph_fracture::neighbour::{CellGrid, NeighbourList, NeighbourSearch};
use std::hint::black_box;

/// The dam section and a 70 m × 30 m foundation on one 0.5 m lattice; the
/// dam's bottom row is the foundation's top row, counted once.
fn koyna_scene() -> Vec<DVec2> {
    let lattice = Lattice::new(0.5, DVec2::ZERO).unwrap();
    let dam = GravityDamSection::koyna().polygon().unwrap();
    let rock = Rectangle::new(DVec2::new(0.0, -30.0), DVec2::new(70.0, 0.0)).unwrap();
    let mut pts: Vec<DVec2> = lattice
        .fill(&rock)
        .unwrap()
        .iter()
        .map(|s| s.position)
        .collect();
    pts.extend(
        lattice
            .fill(&dam)
            .unwrap()
            .iter()
            .filter(|s| s.position.y > 0.0)
            .map(|s| s.position),
    );
    pts
}

fn block(n_side_x: usize, n_side_y: usize, dx: f64) -> Vec<DVec2> {
    let r = Rectangle::new(
        DVec2::ZERO,
        DVec2::new((n_side_x - 1) as f64 * dx, (n_side_y - 1) as f64 * dx),
    )
    .unwrap();
    Lattice::new(dx, DVec2::ZERO)
        .unwrap()
        .fill(&r)
        .unwrap()
        .iter()
        .map(|s| s.position)
        .collect()
}

fn bench(c: &mut Criterion) {
    let dx = 0.5;
    let scenes = [("koyna", koyna_scene()), ("block", block(500, 400, dx))];
    let mut group = c.benchmark_group("neighbour_search");
    group.sample_size(20);
    for (name, pts) in &scenes {
        for (label, h) in [("h0.9dx", 0.9 * dx), ("h1.3dx", 1.3 * dx)] {
            group.throughput(Throughput::Elements(pts.len() as u64));
            let id = BenchmarkId::new(format!("cell_grid/{name}/{label}"), pts.len());
            let mut grid = CellGrid::new();
            let mut list = NeighbourList::default();
            group.bench_with_input(id, pts, |b, pts| {
                b.iter(|| {
                    grid.search(black_box(pts), 2.0 * h, &mut list).unwrap();
                    black_box(list.pair_count())
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
