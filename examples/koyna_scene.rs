//! Builds the Koyna dam–foundation particle scene of the seed paper and
//! reports what it holds: particle counts, areas, masses and neighbours.
//!
//! Run: `cargo run --release --example koyna_scene [-- --dx 0.5]`

use glam::DVec2;
use sph_fracture::formulation::TotalLagrangian;
use sph_fracture::geometry::{GravityDamSection, Lattice, Polygon, Rectangle, Shape};
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::material::{ElasticMaterial, LinearElastic};
use sph_fracture::neighbour::CellGrid;
use sph_fracture::{ParticleFlags, Particles, SimulationBuilder};
use std::time::Instant;

/// Concrete density of the Koyna dam (kg/m³).
const CONCRETE_DENSITY: f64 = 2643.0;
/// Region id of the dam.
const DAM: u32 = 0;
/// Region id of the foundation rock.
const ROCK: u32 = 1;

/// Builds the Koyna dam–foundation scene and reports what it holds.
#[derive(clap::Parser)]
#[command(name = "koyna_scene")]
struct Cli {
    /// Particle spacing (m); 0.5 is the seed paper's.
    #[arg(long, default_value_t = 0.5)]
    dx: f64,
}

fn main() {
    if let Err(e) = run(<Cli as clap::Parser>::parse().dx) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run(dx: f64) -> Result<(), Box<dyn std::error::Error>> {
    let started = Instant::now();
    let section = GravityDamSection::koyna();
    let dam = section.polygon()?;
    let depth = 30.0;
    let rock = Rectangle::new(DVec2::new(0.0, -depth), DVec2::new(section.base_width, 0.0))?;
    // Dam and foundation as one outline, filled on one lattice: the
    // interface row y = 0 is filled once, and belongs to the rock.
    let mut outline = vec![
        DVec2::new(0.0, -depth),
        DVec2::new(section.base_width, -depth),
    ];
    outline.extend_from_slice(&dam.vertices()[1..]);
    let system = Polygon::new(outline)?;
    let sites = Lattice::new(dx, DVec2::ZERO)?.fill(&system)?;
    let (rock_sites, dam_sites): (Vec<_>, Vec<_>) =
        sites.into_iter().partition(|s| s.position.y <= 0.25 * dx);
    let mut particles = Particles::new();
    let rock_range =
        particles.add_sites(&rock_sites, CONCRETE_DENSITY, ROCK, ParticleFlags::NONE)?;
    let dam_range = particles.add_sites(&dam_sites, CONCRETE_DENSITY, DAM, ParticleFlags::NONE)?;

    let h = 0.9 * dx; // the seed's h = 0.45 m on dx = 0.5 m
    let sim = SimulationBuilder::new()
        .particles(particles)
        .spacing(dx)
        .kernel(CubicSpline::new(h, Dimension::Two)?)
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(ElasticMaterial {
            young_modulus: 31.03e9,
            poisson_ratio: 0.2,
            density: CONCRETE_DENSITY,
        })?)
        .formulation(TotalLagrangian::st_venant_kirchhoff())
        .build()?;

    let p = sim.particles();
    let dam_area: f64 = dam_range.clone().map(|i| p.volume[i]).sum();
    let rock_area: f64 = rock_range.clone().map(|i| p.volume[i]).sum();
    println!("Koyna dam–foundation scene at dx = {dx} m, h = {h} m");
    println!(
        "  dam           : {:>6} particles above the interface, area {:.2} m²",
        dam_range.len(),
        dam_area
    );
    println!(
        "  foundation    : {:>6} particles (interface row included), area {:.2} m²",
        rock_range.len(),
        rock_area
    );
    println!(
        "  together      : area {:.2} m² against {:.2} m² for the outline",
        dam_area + rock_area,
        dam.area() + rock.area()
    );
    println!(
        "  total         : {:>6} particles, mass {:.4e} kg/m",
        p.len(),
        p.total_mass()
    );
    println!(
        "  neighbours    : {:.2} per particle within 2h = {} m",
        sim.neighbours().mean_neighbours(),
        2.0 * h
    );
    let limit = sim.stability_limit();
    println!(
        "  stable step   : {:.3e} s (highest frequency {:.3e} rad/s; the seed paper runs at 5e-6 s)",
        limit.limit, limit.omega_max
    );
    println!("  built in {:.3} s", started.elapsed().as_secs_f64());
    Ok(())
}
