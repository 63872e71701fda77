//! What a dam run leaves behind, complete or stopped early: the crest and
//! base histories (CSV and charts), the damage and principal-stress maps,
//! the last VTK frame and `summary.json`, which says whether the run
//! completed and, if not, why.

#![allow(dead_code)]

use crate::common::{largest_singular_value, write_fracture_frame};
use crate::dam::{DamConfig, Study};
use glam::DVec2;
use serde::Serialize;
use sph_fracture::excitation::G;
use sph_fracture::integrator::TimeIntegrator;
use sph_fracture::output::{
    write_csv, write_json, Axis, ColourScale, FieldMap, LineChart, PvdSeries, Series,
};
use sph_fracture::prelude::*;
use sph_fracture::scenes::{
    cluster_labels, displaced_beyond, largest_displacement, BondDirections, DamCracks, DAM,
};
use sph_fracture::{ParticleFlags, Simulation};
use std::path::Path;

/// One row of the crest and base history: time (s), crest displacement
/// relative to the ground (m, x and y), ground displacement (m, x and y),
/// base velocity (m/s, x; turned into acceleration in g when written).
pub type HistoryRow = [f64; 6];

/// The numbers of a run, in `summary.json`.
#[derive(Serialize)]
pub struct Summary {
    /// Whether the run reached its duration.
    pub completed: bool,
    /// Why it stopped early (`None` when it completed).
    pub stopped_because: Option<String>,
    pub study: Study,
    pub ground_motion: String,
    pub synthetic_record: bool,
    pub formulation: String,
    pub particles: usize,
    pub dam_particles: usize,
    pub foundation_particles: usize,
    pub simulated_time_s: f64,
    pub steps: u64,
    pub relaxation_steps: u64,
    pub dt_s: f64,
    pub stable_dt_limit_s: f64,
    pub wall_time_s: f64,
    /// Worker threads the run had (rayon's pool).
    pub threads: usize,
    pub base_reaction_over_weight: f64,
    /// With a reservoir: the static state's horizontal base reaction over
    /// the hydrostatic force on the face (1 when the water's load reaches
    /// the base); `None` without water.
    pub base_reaction_over_water_force: Option<f64>,
    pub first_damage_time_s: Option<f64>,
    pub first_damage_xy_m: Option<[f64; 2]>,
    pub neck_crack_length_m: f64,
    pub base_crack_length_m: f64,
    /// `[x_min, x_max, y_min, y_max]` of the largest connected neck crack.
    pub neck_crack_extent_m: Option<[f64; 4]>,
    /// The same for the base crack.
    pub base_crack_extent_m: Option<[f64; 4]>,
    pub max_damage: f64,
    /// Largest magnitude of the crest displacement relative to the ground
    /// (m): the vector's length, so a falling crest shows.
    pub peak_crest_displacement_m: f64,
    /// Largest |horizontal| and |vertical| parts of it (m).
    pub peak_crest_horizontal_m: f64,
    pub peak_crest_vertical_m: f64,
    /// The crest displacement at the end (m, x and y).
    pub final_crest_displacement_m: [f64; 2],
    /// Whether the dam stands: the run completed with every position
    /// finite, and at the end no dam particle is displaced more than
    /// [`STANDING_LIMIT_M`] relative to the base.
    pub dam_standing: bool,
    /// The largest displacement (m) of a dam particle relative to the base
    /// at the end (`None` if a position is not finite).
    pub largest_dam_displacement_m: Option<f64>,
    /// How many dam particles end more than [`STANDING_LIMIT_M`] from
    /// their place relative to the base (a few: loose fragments; many: a
    /// block that slid or fell).
    pub dam_particles_displaced: usize,
    /// How many dam particles no chain of unbroken bonds joins to the rock
    /// (or the fixed base) at the end: fragments, or a block the cracks
    /// cut loose (`sph_fracture::bonds::detached`). `None` without bonds.
    pub detached_dam_particles: Option<usize>,
    /// The largest displacement (m) relative to the base, at the end, of
    /// the dam particles the bonds still hold to the rock: whether the
    /// attached body stands, whatever its fragments do. `None` without
    /// bonds or if a position is not finite.
    pub largest_attached_dam_displacement_m: Option<f64>,
    /// How many dam particles end with a kernel correction that amplifies
    /// a gradient more than [`AMPLIFIED_CORRECTION`] times: nearly cut
    /// particles, whose gradient rests on bonds at `f ≈ 0.001`. The
    /// correction is ill-conditioned there, which is what made a jittered
    /// lattice unstable (docs/crack_study.md, "What carries the load
    /// across a cut neck"). `None` where the formulation does not correct
    /// its gradients.
    pub amplified_corrections: Option<usize>,
    /// How many dam particles end closer than [`OVERLAP_DX`] dx to another
    /// particle: matter passing through matter, what a particle that lost
    /// every bond does when nothing else stops it (no `--contact`). `None`
    /// where the state is not finite.
    pub overlapping_dam_particles: Option<usize>,
    /// Whether the neck crack cuts the section (see
    /// `sph_fracture::scenes::DamCracks`; cracked: D ≥ 0.9).
    pub neck_cut_through: bool,
    pub neck_crack_downstream_y_m: Option<f64>,
    pub neck_crack_upstream_y_m: Option<f64>,
    pub base_crack_start_x_m: Option<f64>,
    pub base_crack_interface_length_m: Option<f64>,
    pub base_crack_downstream_y_m: Option<f64>,
    pub vertical_split_depth_m: Option<f64>,
    /// Broken dam bonds by direction (0°, 45°, 90°, other).
    pub broken_bond_directions: BondDirections,
    /// Every model option that ran, by name.
    pub options: std::collections::BTreeMap<String, String>,
    pub config: DamConfig,
}

/// The amplification (largest singular value of the correction matrix,
/// about 1 in whole material) beyond which `amplified_corrections` counts
/// a particle.
pub const AMPLIFIED_CORRECTION: f64 = 100.0;

/// The distance, in spacings, below which two particles overlap
/// (`overlapping_dam_particles`): lattice neighbours start dx apart, and
/// a particle that passes through the lattice is always within `dx/√2`
/// of one of its sites (on a lattice jittered by less than a quarter of
/// dx, no two particles start this close).
pub const OVERLAP_DX: f64 = 0.75;

/// Displacement (m) relative to the base beyond which a dam particle shows
/// that the dam no longer stands (a block sliding or falling): about ten
/// times the crest's elastic sway under the Koyna record.
pub const STANDING_LIMIT_M: f64 = 1.0;

/// What the run knows besides the simulation: counts, probes and
/// histories.
pub struct RunRecord<'a> {
    pub cfg: &'a DamConfig,
    pub description: String,
    pub synthetic: bool,
    pub n_dam: usize,
    pub n_rock: usize,
    pub relax_steps: u64,
    pub reaction: f64,
    pub water_reaction: Option<f64>,
    pub first_damage: Option<(f64, DVec2)>,
    pub history: Vec<HistoryRow>,
    /// Reference positions (m).
    pub p0: &'a [DVec2],
    pub wall_time_s: f64,
}

/// Writes everything a run leaves behind, into `out`: the last frame, the
/// CSV, the charts, the maps and `summary.json`. `stopped` is why the run
/// ended early, if it did.
pub fn write_report<F: Formulation, I: TimeIntegrator>(
    out: &Path,
    sim: &Simulation<F, I>,
    series: &mut PvdSeries,
    mut r: RunRecord,
    stopped: Option<String>,
) -> Result<Summary, Box<dyn std::error::Error>> {
    let k = &r.cfg.scene;
    let history = &mut r.history;
    // A state that went wrong (non-finite) still gets its CSV and summary,
    // but no frame or map of it.
    let finite = sim.particles().position.iter().all(|x| x.is_finite());
    // The last frame is worth having but not worth the rest: if it cannot
    // be written, the run is reported as stopped by that.
    let mut stopped = stopped;
    if finite {
        if let Err(e) = write_fracture_frame(series, sim) {
            let why = format!("the last frame could not be written: {e}");
            stopped = Some(match stopped {
                Some(s) => format!("{s}; {why}"),
                None => why,
            });
        }
    }
    // Base acceleration from the recorded base velocity.
    for w in 1..history.len() {
        let dt = history[w][0] - history[w - 1][0];
        let a = if dt > 0.0 {
            (history[w][5] - history[w - 1][5]) / dt
        } else {
            0.0
        };
        history[w - 1][5] = a / G;
    }
    if let Some(last) = history.last_mut() {
        last[5] = 0.0;
    }
    let rows: Vec<Vec<f64>> = history.iter().map(|r| r.to_vec()).collect();
    write_csv(
        &out.join("crest_and_base.csv"),
        &[
            "time_s",
            "crest_dx_m",
            "crest_dy_m",
            "ground_dx_m",
            "ground_dy_m",
            "base_ax_g",
        ],
        &rows,
    )?;
    // Whether the dam stands, from the end state relative to the base.
    let p = sim.particles();
    let p0 = r.p0;
    let base = history
        .last()
        .map_or(DVec2::ZERO, |r| DVec2::new(r[3], r[4]));
    let dam: Vec<usize> = (0..p.len()).filter(|&i| p.region[i] == DAM).collect();
    let (xd, x0d): (Vec<DVec2>, Vec<DVec2>) = dam.iter().map(|&i| (p.position[i], p0[i])).unzip();
    let largest = largest_displacement(&xd, &x0d, base);
    let displaced = displaced_beyond(&xd, &x0d, base, STANDING_LIMIT_M);
    let standing = stopped.is_none() && largest.is_some_and(|m| m <= STANDING_LIMIT_M);
    // The body the unbroken bonds hold to the rock (or the fixed base),
    // told from what they cut loose.
    let detached = match sim.formulation().bonds() {
        Some(b) => {
            let anchored: Vec<bool> = (0..p.len())
                .map(|i| p.region[i] != DAM || p.flags[i].contains(ParticleFlags::FIXED))
                .collect();
            Some(sph_fracture::bonds::detached(b, &anchored)?)
        }
        None => None,
    };
    let detached_dam = detached
        .as_ref()
        .map(|d| dam.iter().filter(|&&i| d[i]).count());
    let largest_attached = detached.as_ref().and_then(|d| {
        let (x, x0): (Vec<DVec2>, Vec<DVec2>) = dam
            .iter()
            .filter(|&&i| !d[i])
            .map(|&i| (p.position[i], p0[i]))
            .unzip();
        largest_displacement(&x, &x0, base)
    });
    let fallen = if standing {
        String::new()
    } else {
        match largest {
            Some(m) => format!(
                " — DAM NOT STANDING: {displaced} dam particles moved over {STANDING_LIMIT_M} m, one {m:.1} m"
            ),
            None => " — DAM NOT STANDING: the state is not finite".into(),
        }
    };
    let tag = if r.synthetic {
        " (SYNTHETIC record)"
    } else {
        ""
    };
    let early = if stopped.is_some() {
        " [STOPPED EARLY]"
    } else {
        ""
    };
    LineChart {
        title: format!("Crest displacement relative to the ground{tag}{early}{fallen}"),
        x: Axis::linear("time (s)"),
        y: Axis::linear("displacement (m)"),
        series: vec![
            Series::line("horizontal", history.iter().map(|r| (r[0], r[1])).collect()),
            Series::line("vertical", history.iter().map(|r| (r[0], r[2])).collect()),
        ],
    }
    .write_png(&out.join("crest_displacement.png"), (900, 450))?;
    LineChart {
        title: format!("Base acceleration{tag}{early}"),
        x: Axis::linear("time (s)"),
        y: Axis::linear("horizontal acceleration (g)"),
        series: vec![Series::line(
            "base",
            history.iter().map(|r| (r[0], r[5])).collect(),
        )],
    }
    .write_png(&out.join("base_acceleration.png"), (900, 450))?;
    let damage = sim.formulation().damage().ok_or("no damage state")?;
    if finite {
        // Maps of a state that went wrong may fail to draw: say so in the
        // summary rather than lose it.
        let maps = write_maps(
            out,
            sim,
            &damage.damage,
            r.p0,
            k.section.base_width,
            k.dx,
            &format!("{tag}{early}"),
        );
        if let Err(e) = maps {
            let why = format!("the maps could not be drawn: {e}");
            stopped = Some(match stopped {
                Some(s) => format!("{s}; {why}"),
                None => why,
            });
        }
    }
    // Cracks: cracked (D ≥ 0.9) dam particles in the neck band and near the
    // base. Length = the band's cracked area over its width dx (each cracked
    // particle a crack-band cell of side dx); extent = the bounding box, in
    // the reference configuration, of the largest connected crack.
    let crack = |lo: f64, hi: f64| -> Result<Crack, Box<dyn std::error::Error>> {
        let x: Vec<DVec2> = (0..p.len())
            .filter(|&i| {
                p.region[i] == DAM && damage.damage[i] >= 0.9 && p0[i].y >= lo && p0[i].y < hi
            })
            .map(|i| p0[i])
            .collect();
        Crack::of(&x, k.dx)
    };
    let neck = k.section.neck_height;
    let neck_crack = crack(neck - 12.0, neck + 12.0)?;
    let base_crack = crack(0.0, 15.0)?;
    let cracked: Vec<bool> = dam.iter().map(|&i| damage.damage[i] >= 0.9).collect();
    let cracks = DamCracks::measure(&k.section, &x0d, &cracked, k.dx)?;
    let directions = match sim.formulation().bonds() {
        Some(b) => BondDirections::of_broken(b, p0, |i| p.region[i] == DAM)?,
        None => BondDirections::default(),
    };
    let peak = |f: &dyn Fn(&HistoryRow) -> f64| history.iter().fold(0.0_f64, |m, r| m.max(f(r)));
    let last = history.last().map_or([0.0; 2], |r| [r[1], r[2]]);
    let summary = Summary {
        completed: stopped.is_none(),
        stopped_because: stopped,
        study: r.cfg.study,
        ground_motion: r.description,
        synthetic_record: r.synthetic,
        formulation: sim.formulation().name().into(),
        particles: p.len(),
        dam_particles: r.n_dam,
        foundation_particles: r.n_rock,
        simulated_time_s: sim.time(),
        steps: sim.steps(),
        relaxation_steps: r.relax_steps,
        dt_s: sim.dt(),
        stable_dt_limit_s: sim.stability_limit().limit,
        wall_time_s: r.wall_time_s,
        threads: rayon::current_num_threads(),
        base_reaction_over_weight: r.reaction,
        base_reaction_over_water_force: r.water_reaction,
        first_damage_time_s: r.first_damage.map(|f| f.0),
        first_damage_xy_m: r.first_damage.map(|f| [f.1.x, f.1.y]),
        neck_crack_length_m: neck_crack.length_m,
        base_crack_length_m: base_crack.length_m,
        neck_crack_extent_m: neck_crack.extent_m,
        base_crack_extent_m: base_crack.extent_m,
        max_damage: damage.damage.iter().cloned().fold(0.0, f64::max),
        peak_crest_displacement_m: peak(&|r| r[1].hypot(r[2])),
        peak_crest_horizontal_m: peak(&|r| r[1].abs()),
        peak_crest_vertical_m: peak(&|r| r[2].abs()),
        final_crest_displacement_m: last,
        dam_standing: standing,
        largest_dam_displacement_m: largest,
        dam_particles_displaced: displaced,
        detached_dam_particles: detached_dam,
        largest_attached_dam_displacement_m: largest_attached,
        amplified_corrections: sim.formulation().kernel_corrections().map(|b| {
            dam.iter()
                .filter(|&&i| {
                    b.get(i).is_some_and(|&m| {
                        // A non-finite correction counts as amplified.
                        let a = largest_singular_value(m);
                        a > AMPLIFIED_CORRECTION || a.is_nan()
                    })
                })
                .count()
        }),
        overlapping_dam_particles: finite
            .then(|| sph_fracture::scenes::overlapping(&p.position, &dam, OVERLAP_DX * k.dx).ok())
            .flatten(),
        neck_cut_through: cracks.neck_cut_through,
        neck_crack_downstream_y_m: cracks.neck_crack_downstream_y_m,
        neck_crack_upstream_y_m: cracks.neck_crack_upstream_y_m,
        base_crack_start_x_m: cracks.base_crack_start_x_m,
        base_crack_interface_length_m: cracks.base_crack_interface_length_m,
        base_crack_downstream_y_m: cracks.base_crack_downstream_y_m,
        vertical_split_depth_m: cracks.vertical_split_depth_m,
        broken_bond_directions: directions,
        options: r.cfg.options(),
        config: r.cfg.clone(),
    };
    write_json(&out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// How deep under the base (m) the maps show the rock.
const MAP_ROCK_DEPTH_M: f64 = 5.0;

/// The damage and principal-stress maps at the end (the seed's Figs. 3–6):
/// the dam and the rock within [`MAP_ROCK_DEPTH_M`] of its base, chosen by
/// where each particle started and drawn where it is, so that the maps of
/// every foundation frame the dam alike and a particle that moved far
/// stays in the picture.
fn write_maps<F: Formulation, I: TimeIntegrator>(
    out: &Path,
    sim: &Simulation<F, I>,
    damage: &[f64],
    p0: &[DVec2],
    base_width: f64,
    dx: f64,
    tag: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let p = sim.particles();
    let shown: Vec<usize> = (0..p.len())
        .filter(|&i| {
            let x = p0[i];
            p.region[i] == DAM
                || (x.y > -MAP_ROCK_DEPTH_M
                    && x.x > -MAP_ROCK_DEPTH_M
                    && x.x < base_width + MAP_ROCK_DEPTH_M)
        })
        .collect();
    let positions: Vec<DVec2> = shown.iter().map(|&i| p.position[i]).collect();
    let stress = sim.stress();
    let s1: Vec<f64> = shown
        .iter()
        .map(|&i| stress[i].principal().max / 1e6)
        .collect();
    let s2: Vec<f64> = shown
        .iter()
        .map(|&i| stress[i].principal().min / 1e6)
        .collect();
    let damage: Vec<f64> = shown.iter().map(|&i| damage[i]).collect();
    for (file, title, label, values, scale, range) in [
        (
            "damage",
            "Damage",
            "damage D (-)",
            &damage,
            ColourScale::Heat,
            Some((0.0, 1.0)),
        ),
        (
            "max_principal_stress",
            "Maximum principal stress",
            "σ1 (MPa)",
            &s1,
            ColourScale::Diverging,
            None,
        ),
        (
            "min_principal_stress",
            "Minimum principal stress",
            "σ2 (MPa)",
            &s2,
            ColourScale::Diverging,
            None,
        ),
    ] {
        let map = FieldMap {
            title: format!("{title} at t = {:.2} s{tag}", sim.time()),
            label: label.into(),
            positions: &positions,
            values,
            dx,
            scale,
            range,
        };
        map.write_png(&out.join(format!("{file}.png")), 900)?;
    }
    Ok(())
}

/// Prints the summary's findings.
pub fn print_summary(s: &Summary, out: &Path, label: &str) {
    match s.first_damage_time_s {
        Some(t) => println!(
            "first damage at t = {t:.3} s at ({:.1}, {:.1}) m; neck crack {:.1} m, base crack {:.1} m, max damage {:.3}",
            s.first_damage_xy_m.unwrap_or_default()[0],
            s.first_damage_xy_m.unwrap_or_default()[1],
            s.neck_crack_length_m,
            s.base_crack_length_m,
            s.max_damage
        ),
        None => println!("no damage in {:.2} s", s.simulated_time_s),
    }
    for (name, c) in [
        ("neck", &s.neck_crack_extent_m),
        ("base", &s.base_crack_extent_m),
    ] {
        if let Some(e) = c {
            println!(
                "largest {name} crack spans x {:.1} to {:.1} m, y {:.1} to {:.1} m",
                e[0], e[1], e[2], e[3]
            );
        }
    }
    println!(
        "peak crest displacement {:.3} m (horizontal {:.3} m, vertical {:.3} m); at the end ({:.3}, {:.3}) m",
        s.peak_crest_displacement_m,
        s.peak_crest_horizontal_m,
        s.peak_crest_vertical_m,
        s.final_crest_displacement_m[0],
        s.final_crest_displacement_m[1]
    );
    let y = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1} m"));
    println!(
        "neck crack: cut through {}, meets the downstream face at y {}, the upstream face at y {}; \
         base crack from x {} along {} of the interface, meets the downstream face at y {}; \
         deepest interior crack {} below the neck",
        s.neck_cut_through,
        y(s.neck_crack_downstream_y_m),
        y(s.neck_crack_upstream_y_m),
        y(s.base_crack_start_x_m),
        y(s.base_crack_interface_length_m),
        y(s.base_crack_downstream_y_m),
        y(s.vertical_split_depth_m),
    );
    match (s.dam_standing, s.largest_dam_displacement_m) {
        (true, Some(m)) => println!("the dam stands (largest dam displacement {m:.3} m)"),
        (false, Some(m)) if !s.completed => println!(
            "NOT JUDGED STANDING: the run stopped at t = {:.4} s, before its end (largest dam \
             displacement then {m:.2} m; {} of {} dam particles beyond {STANDING_LIMIT_M} m)",
            s.simulated_time_s, s.dam_particles_displaced, s.dam_particles
        ),
        (false, Some(m)) => println!(
            "THE DAM DOES NOT STAND: a dam particle moved {m:.2} m relative to the base (limit {STANDING_LIMIT_M} m); {} of {} dam particles moved more than that",
            s.dam_particles_displaced, s.dam_particles
        ),
        (_, None) => println!("THE DAM DOES NOT STAND: the state is not finite"),
    }
    if let Some(n) = s.detached_dam_particles.filter(|&n| n > 0) {
        let held = s
            .largest_attached_dam_displacement_m
            .map_or("not finite".to_string(), |m| format!("{m:.3} m"));
        println!(
            "DETACHED: {n} dam particles are joined to the rock by no chain of unbroken bonds \
             (fragments, or a block cut loose); the largest displacement of the attached body \
             is {held}"
        );
    }
    if let Some(n) = s.overlapping_dam_particles.filter(|&n| n > 0) {
        let why = if s.config.contact == 0.0 {
            "particles that lost every bond pass through the rest without --contact"
        } else {
            "contact did not keep them apart"
        };
        println!(
            "OVERLAP: {n} dam particles end within {OVERLAP_DX} dx of another particle: {why}"
        );
    }
    if let Some(n) = s.amplified_corrections.filter(|&n| n > 0) {
        println!(
            "{n} dam particles end nearly cut, with a kernel correction that amplifies more than \
             {AMPLIFIED_CORRECTION}x: an ill-conditioned gradient (docs/crack_study.md)"
        );
    }
    println!(
        "{} steps in {:.1} s; wrote {}{label}",
        s.steps,
        s.wall_time_s,
        out.display()
    );
}

/// A crack measured from its cracked particles.
struct Crack {
    length_m: f64,
    extent_m: Option<[f64; 4]>,
}

impl Crack {
    /// From the reference positions `x` of the cracked particles at
    /// spacing `dx`; particles closer than 1.5 dx are one crack.
    fn of(x: &[DVec2], dx: f64) -> Result<Self, Box<dyn std::error::Error>> {
        let labels = cluster_labels(x, 1.5 * dx)?;
        let mut size = std::collections::BTreeMap::new();
        for &l in &labels {
            *size.entry(l).or_insert(0usize) += 1;
        }
        let largest = size
            .iter()
            .max_by_key(|(l, n)| (**n, std::cmp::Reverse(**l)));
        let extent_m = largest.map(|(&root, _)| {
            let pts = x
                .iter()
                .zip(&labels)
                .filter(|(_, &l)| l == root)
                .map(|(p, _)| *p);
            pts.fold(
                [
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                ],
                |e, p| [e[0].min(p.x), e[1].max(p.x), e[2].min(p.y), e[3].max(p.y)],
            )
        });
        Ok(Self {
            length_m: x.len() as f64 * dx,
            extent_m,
        })
    }
}
