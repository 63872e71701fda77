//! The Koyna scene: particle counts and the dam's fundamental frequency
//! (VALIDATION.md B).

use glam::DVec2;
use sph_fracture::formulation::{Formulation, TotalLagrangian};
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::material::LinearElastic;
use sph_fracture::neighbour::CellGrid;
use sph_fracture::scenes::{period_from_crossings, KoynaDam, DAM, FOUNDATION};
use sph_fracture::SimulationBuilder;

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
fn fundamental_frequency_on_a_rigid_base() {
    let mut k = KoynaDam::seed_paper();
    k.dx = 1.0;
    let mut p = k.dam_on_rigid_base().unwrap();
    let h = k.section.height;
    // Release from a first-mode-like velocity field.
    for i in 0..p.len() {
        let y = p.position[i].y / h;
        if p.flags[i].is_free() {
            p.velocity[i] = DVec2::new(0.01 * y * y, 0.0);
        }
    }
    let crest = (0..p.len())
        .max_by(|&a, &b| (p.position[a].y + 1e-3 * p.position[a].x).total_cmp(&(p.position[b].y + 1e-3 * p.position[b].x)))
        .unwrap();
    let mut sim = SimulationBuilder::new()
        .particles(p)
        .spacing(k.dx)
        .kernel(CubicSpline::new(1.3 * k.dx, Dimension::Two).unwrap())
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(k.concrete_elastic()).unwrap())
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .build()
        .unwrap();
    let x0 = sim.particles().position[crest].x;
    let (mut t, mut x) = (vec![0.0], vec![0.0]);
    sim.run_until(4.0 * 0.326, 10, |s| {
        t.push(s.time());
        x.push(s.particles().position[crest].x - x0);
        Ok(())
    })
    .unwrap();
    let period = period_from_crossings(&t, &x, true).unwrap();
    let f = 1.0 / period;
    let f_fe = KoynaDam::FE_FREQUENCIES_HZ[0];
    println!(
        "Koyna dam on a rigid base, dx = 1 m, {} particles, {}: f1 = {f:.3} Hz against {f_fe} Hz (FE), {:+.2} %",
        sim.particles().len(),
        sim.formulation().name(),
        100.0 * (f / f_fe - 1.0)
    );
    assert!((f / f_fe - 1.0).abs() < 0.05, "f1 = {f} Hz");
}
