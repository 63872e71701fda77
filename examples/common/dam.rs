//! The Koyna dam studies of the seed paper, shared by `niwa_sinusoidal`
//! and `koyna_earthquake`: scene, loads, run, pictures and summary.

#![allow(dead_code)]

use crate::common::{write_fracture_frame, Progress};
use glam::DVec2;
use serde::{Deserialize, Serialize};
use sph_fracture::bonds::BondDamageRule;
use sph_fracture::damage::Kurumatani;
use sph_fracture::excitation::{GroundMotion, Record, Sinusoid, SyntheticRecord, TwoComponent, G};
use sph_fracture::formulation::{Formulation, FormulationSpec, TotalLagrangian, UpdatedLagrangian};
use sph_fracture::integrator::{Leapfrog, TimeStep};
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::loads::PrescribedMotion;
use sph_fracture::material::LinearElastic;
use sph_fracture::neighbour::CellGrid;
use sph_fracture::output::{
    ensure_dir, write_csv, write_json, Axis, ColourScale, FieldMap, LineChart, PvdSeries, Series,
};
use sph_fracture::scenes::{cluster_labels, KoynaDam, DAM, FOUNDATION};
use sph_fracture::simulation::DEFAULT_CRITICAL_DAMAGE;
use sph_fracture::{Simulation, SimulationBuilder};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which of the seed's two studies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Study {
    /// Sinusoidal base shaking (Niwa & Clough shaking-table test).
    Niwa,
    /// The Koyna 1967 earthquake, both components.
    Koyna,
}

/// Everything a run needs; written to `summary.json` and readable with
/// `--config FILE`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DamConfig {
    /// The study.
    pub study: Study,
    /// The scene, with the seed's numbers unless changed.
    pub scene: KoynaDam,
    /// `total-lagrangian` or `updated-lagrangian`.
    pub formulation: String,
    /// `seed` (the seed's fixed 5e-6 s) or `stable` (half the predicted limit).
    pub dt_policy: String,
    /// Hourglass-control coefficient of the total-Lagrangian formulation
    /// (0: off).
    #[serde(default)]
    pub hourglass: f64,
    /// How a bond's damage follows its two particles: `max` (the library's
    /// default) or `mean`.
    #[serde(default = "max_bond_rule")]
    pub bond_rule: String,
    /// Horizontal record file (`.AT2` or two columns); Koyna only.
    pub record_horizontal: Option<String>,
    /// Vertical record file; Koyna only.
    pub record_vertical: Option<String>,
    /// Seed of the synthetic record used when no file is given.
    pub synthetic_seed: u64,
    /// Sinusoid peak (g) and period (s); Niwa only.
    pub sinusoid_peak_g: f64,
    /// Sinusoid period (s).
    pub sinusoid_period_s: f64,
    /// VTK frames over the run.
    pub frames: u64,
    /// Write `checkpoint.json` in the output folder every this many steps
    /// (0: never).
    pub checkpoint_every: u64,
    /// Output folder.
    pub out: String,
}

impl DamConfig {
    /// The seed's configuration of a study.
    pub fn seed(study: Study) -> Self {
        Self {
            study,
            scene: KoynaDam::seed_paper(),
            formulation: "total-lagrangian".into(),
            dt_policy: "seed".into(),
            hourglass: 0.0,
            bond_rule: max_bond_rule(),
            record_horizontal: None,
            record_vertical: None,
            synthetic_seed: 1967,
            sinusoid_peak_g: 0.1,
            sinusoid_period_s: 0.3,
            frames: 40,
            checkpoint_every: 100_000,
            out: match study {
                Study::Niwa => "out/niwa_sinusoidal".into(),
                Study::Koyna => "out/koyna_earthquake".into(),
            },
        }
    }
}

fn max_bond_rule() -> String {
    "max".into()
}

/// The flags both dam studies take; each overrides the seed's value (or
/// the `--config` file's).
#[derive(clap::Args, Debug)]
pub struct DamFlags {
    /// total-lagrangian (default) or updated-lagrangian (the seed's scheme).
    #[arg(long, value_parser = ["total-lagrangian", "updated-lagrangian"])]
    formulation: Option<String>,
    /// Particle spacing (m); default 0.5, the seed's.
    #[arg(long, value_name = "M")]
    dx: Option<f64>,
    /// Simulated time (s); default 10.
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Time step: seed (the seed's fixed 5e-6 s, default) or stable (half
    /// the predicted limit).
    #[arg(long, value_parser = ["seed", "stable"])]
    dt: Option<String>,
    /// Total-Lagrangian hourglass-control coefficient; default 0 (off).
    #[arg(long, value_name = "C")]
    hourglass: Option<f64>,
    /// Smoothing length over spacing; default 0.9 (the seed's h = 0.45 m at 0.5 m).
    #[arg(long, value_name = "R")]
    h_ratio: Option<f64>,
    /// A bond's damage from its two particles: max (default) or mean.
    #[arg(long, value_parser = ["max", "mean"])]
    bond_rule: Option<String>,
    /// VTK frames over the run; default 40.
    #[arg(long, value_name = "N")]
    frames: Option<u64>,
    /// Write OUT/checkpoint.json every N steps; default 100000, 0: never.
    #[arg(long, value_name = "N")]
    checkpoint_every: Option<u64>,
    /// Continue from OUT/checkpoint.json (same configuration).
    #[arg(long)]
    resume: bool,
    /// Read the whole configuration from a JSON file (as in summary.json).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Output folder; default out/koyna_earthquake or out/niwa_sinusoidal.
    #[arg(long, value_name = "DIR")]
    out: Option<String>,
    /// A short coarse run that exercises everything (2 m spacing, 0.3 s).
    #[arg(long)]
    quick: bool,
}

/// The Koyna dam under the 1967 earthquake (the seed paper's §5.2), dam and
/// foundation, both components of the ground motion.
#[derive(clap::Parser, Debug)]
#[command(name = "koyna_earthquake")]
pub struct KoynaCli {
    #[command(flatten)]
    flags: DamFlags,
    /// Horizontal record (.AT2, or two columns: time s, acceleration g).
    #[arg(long, value_name = "FILE")]
    record_h: Option<String>,
    /// Vertical record (needs --record-h).
    #[arg(long, value_name = "FILE")]
    record_v: Option<String>,
    /// Seed of the synthetic record used without files; default 1967.
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
}

/// The Koyna dam under sinusoidal base shaking (the seed paper's §5.1, the
/// Niwa & Clough shaking-table test), dam and foundation.
#[derive(clap::Parser, Debug)]
#[command(name = "niwa_sinusoidal")]
pub struct NiwaCli {
    #[command(flatten)]
    flags: DamFlags,
}

impl KoynaCli {
    /// The configuration these flags ask for, and whether to resume.
    pub fn config(self) -> Result<(DamConfig, bool), Box<dyn std::error::Error>> {
        let (mut cfg, resume) = self.flags.config(Study::Koyna)?;
        if let Some(h) = self.record_h {
            cfg.record_horizontal = Some(h);
        }
        if let Some(v) = self.record_v {
            cfg.record_vertical = Some(v);
        }
        if let Some(seed) = self.seed {
            cfg.synthetic_seed = seed;
        }
        Ok((cfg, resume))
    }
}

impl NiwaCli {
    /// The configuration these flags ask for, and whether to resume.
    pub fn config(self) -> Result<(DamConfig, bool), Box<dyn std::error::Error>> {
        self.flags.config(Study::Niwa)
    }
}

impl DamFlags {
    /// The seed's configuration of `study` (or the `--config` file's), with
    /// these flags applied.
    fn config(self, study: Study) -> Result<(DamConfig, bool), Box<dyn std::error::Error>> {
        let mut cfg = match &self.config {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?
            }
            None => DamConfig::seed(study),
        };
        if self.quick {
            cfg.scene.dx = 2.0;
            cfg.scene.duration = 0.3;
            cfg.dt_policy = "stable".into();
            cfg.frames = 3;
        }
        if let Some(f) = self.formulation {
            cfg.formulation = f;
        }
        cfg.scene.dx = self.dx.unwrap_or(cfg.scene.dx);
        cfg.scene.duration = self.duration.unwrap_or(cfg.scene.duration);
        cfg.hourglass = self.hourglass.unwrap_or(cfg.hourglass);
        cfg.scene.h_ratio = self.h_ratio.unwrap_or(cfg.scene.h_ratio);
        if let Some(r) = self.bond_rule {
            cfg.bond_rule = r;
        }
        if let Some(p) = self.dt {
            cfg.dt_policy = p;
        }
        cfg.frames = self.frames.unwrap_or(cfg.frames);
        cfg.checkpoint_every = self.checkpoint_every.unwrap_or(cfg.checkpoint_every);
        if let Some(o) = self.out {
            cfg.out = o;
        }
        Ok((cfg, self.resume))
    }
}

/// A ground motion behind a box, so that sinusoids and records share a type.
#[derive(Debug)]
struct Ground(Box<dyn GroundMotion>);

impl PrescribedMotion for Ground {
    fn displacement(&self, t: f64) -> DVec2 {
        self.0.displacement(t)
    }
    fn velocity(&self, t: f64) -> DVec2 {
        self.0.velocity(t)
    }
    fn acceleration(&self, t: f64) -> DVec2 {
        self.0.acceleration(t)
    }
}

fn read_record(path: &str, direction: DVec2) -> sph_fracture::Result<Record> {
    let p = Path::new(path);
    if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("at2")) {
        Record::read_at2(p, direction)
    } else {
        Record::read_two_column(p, direction)
    }
}

fn ground(cfg: &DamConfig) -> sph_fracture::Result<Box<dyn GroundMotion>> {
    let duration = cfg.scene.duration;
    Ok(match cfg.study {
        Study::Niwa => Box::new(Sinusoid::horizontal(
            cfg.sinusoid_peak_g,
            cfg.sinusoid_period_s,
            duration,
        )?),
        Study::Koyna => match (&cfg.record_horizontal, &cfg.record_vertical) {
            (Some(h), Some(v)) => Box::new(TwoComponent {
                horizontal: read_record(h, DVec2::X)?,
                vertical: read_record(v, DVec2::Y)?,
            }),
            (Some(h), None) => Box::new(read_record(h, DVec2::X)?),
            (None, Some(_)) => {
                return Err(sph_fracture::Error::IncompatibleParts(
                    "a vertical record needs a horizontal one (--record-h)".into(),
                ))
            }
            (None, None) => Box::new(SyntheticRecord::koyna_1967(cfg.synthetic_seed)?),
        },
    })
}

#[derive(Serialize)]
struct Summary {
    study: Study,
    ground_motion: String,
    synthetic_record: bool,
    formulation: String,
    particles: usize,
    dam_particles: usize,
    foundation_particles: usize,
    steps: u64,
    relaxation_steps: u64,
    dt_s: f64,
    stable_dt_limit_s: f64,
    wall_time_s: f64,
    base_reaction_over_weight: f64,
    first_damage_time_s: Option<f64>,
    first_damage_xy_m: Option<[f64; 2]>,
    neck_crack_length_m: f64,
    base_crack_length_m: f64,
    /// `[x_min, x_max, y_min, y_max]` of the largest connected neck crack.
    neck_crack_extent_m: Option<[f64; 4]>,
    /// The same for the base crack.
    base_crack_extent_m: Option<[f64; 4]>,
    max_damage: f64,
    peak_crest_displacement_m: f64,
    config: DamConfig,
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

/// What a resumed run needs besides the simulation's own checkpoint.
#[derive(Serialize, Deserialize)]
struct RunState {
    history: Vec<Vec<f64>>,
    first_damage: Option<(f64, [f64; 2])>,
    relax_steps: u64,
    reaction: f64,
    frames: usize,
}

/// Runs a study with its configuration, from the start or from the
/// output folder's checkpoint.
pub fn run((cfg, resume): (DamConfig, bool)) -> Result<(), Box<dyn std::error::Error>> {
    match cfg.formulation.as_str() {
        "total-lagrangian" => {
            let mut tl = TotalLagrangian::st_venant_kirchhoff().with_hourglass(cfg.hourglass);
            tl.viscosity = Some(cfg.scene.viscosity);
            simulate(cfg, tl, resume)
        }
        "updated-lagrangian" => {
            let mut ul = UpdatedLagrangian::seed();
            ul.viscosity = Some(cfg.scene.viscosity);
            simulate(cfg, ul, resume)
        }
        other => Err(format!("unknown formulation `{other}` (try --help)").into()),
    }
}

type Sim<Fs> = Simulation<
    <Fs as FormulationSpec>::Solver<CubicSpline, LinearElastic, CellGrid, Kurumatani>,
    Leapfrog,
>;

fn simulate<Fs: FormulationSpec>(
    cfg: DamConfig,
    spec: Fs,
    resume: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    let started = Instant::now();
    let out = PathBuf::from(&cfg.out);
    ensure_dir(&out)?;
    let k = &cfg.scene;
    let motion = ground(&cfg)?;
    let synthetic = motion.is_synthetic();
    let description = motion.describe();
    let particles = k.dam_and_foundation()?;
    let n_dam = particles.indices_in_region(DAM).len();
    let n_rock = particles.indices_in_region(FOUNDATION).len();
    let weight = particles.total_mass() * 9.81;
    let time_step = match cfg.dt_policy.as_str() {
        "seed" => TimeStep::Fixed(k.dt),
        "stable" => TimeStep::StableFraction(0.5),
        other => return Err(format!("--dt {other}: use seed or stable").into()),
    };
    let bond_rule = match cfg.bond_rule.as_str() {
        "max" => BondDamageRule::Max,
        "mean" => BondDamageRule::Mean,
        other => return Err(format!("--bond-rule {other}: use max or mean").into()),
    };
    let mut sim: Sim<Fs> = SimulationBuilder::new()
        .particles(particles)
        .spacing(k.dx)
        .kernel(CubicSpline::new(k.h_ratio * k.dx, Dimension::Two)?)
        .neighbour_search(CellGrid::new())
        .material(LinearElastic::plane_strain(k.concrete_elastic())?)
        .formulation(spec)
        .damage(Kurumatani::new(k.concrete)?)
        .undamaged_region(FOUNDATION)
        .bonds(bond_rule, DEFAULT_CRITICAL_DAMAGE)
        .damping(k.damping)
        .gravity(DVec2::new(0.0, -9.81))
        .time_step(time_step)
        .prescribed_motion(Ground(motion))
        .build()?;
    let label = if synthetic {
        "  [SYNTHETIC ground motion]"
    } else {
        ""
    };
    println!(
        "{:?} study: {} dam + {} foundation particles at dx = {} m, {}, dt = {:.2e} s (stable limit {:.2e} s), {} s{label}",
        cfg.study,
        n_dam,
        n_rock,
        k.dx,
        sim.formulation().name(),
        sim.dt(),
        sim.stability_limit().limit,
        k.duration
    );
    println!("ground motion: {description}");
    let p0 = sim.particles().position.clone();
    let checkpoint = out.join("checkpoint.json");
    let state_file = out.join("checkpoint_run.json");
    let mut state = if resume {
        sim.resume(&checkpoint)?;
        let text = std::fs::read_to_string(&state_file)
            .map_err(|e| format!("{}: {e}", state_file.display()))?;
        let st: RunState = serde_json::from_str(&text)?;
        println!(
            "resumed from {} at t = {:.4} s, step {}",
            checkpoint.display(),
            sim.time(),
            sim.steps()
        );
        st
    } else {
        // Static state under gravity first.
        let omega1 = std::f64::consts::TAU * KoynaDam::FE_FREQUENCIES_HZ[0];
        let t0 = Instant::now();
        let mut spinner = Progress::spinner("relaxing");
        let relax_steps = sim.relax(2.0 * omega1, 1e-8, 2_000_000, |_, steps, ke| {
            spinner.message(format!(
                "{steps} steps, kinetic energy {ke:.1e} of peak (goal 1e-8), {:.0} steps/s",
                steps as f64 / t0.elapsed().as_secs_f64().max(1e-9)
            ));
        })?;
        spinner.finish();
        sim.step()?;
        let reaction = sim.base_reaction().y / weight;
        println!("static state after {relax_steps} relaxation steps: base reaction / weight = {reaction:.4}");
        RunState {
            history: Vec::new(),
            first_damage: None,
            relax_steps,
            reaction,
            frames: 0,
        }
    };
    let (relax_steps, reaction) = (state.relax_steps, state.reaction);
    // Probes.
    let crest = (0..p0.len())
        .filter(|&i| sim.particles().region[i] == DAM)
        .max_by(|&a, &b| (p0[a].y + 1e-6 * p0[a].x).total_cmp(&(p0[b].y + 1e-6 * p0[b].x)))
        .ok_or("no dam particle")?;
    let base = (0..p0.len())
        .filter(|&i| !sim.particles().flags[i].is_free())
        .min_by(|&a, &b| {
            (p0[a] - DVec2::new(35.0, -30.0))
                .length()
                .total_cmp(&(p0[b] - DVec2::new(35.0, -30.0)).length())
        })
        .ok_or("no base particle")?;
    let steps_total = (k.duration / sim.dt()).ceil() as u64;
    // About 4000 samples over the run, and at least one every 1000 steps
    // so that progress shows from the first second of a long run.
    let every = (steps_total / 4000).clamp(1, 1000);
    let frame_every = (steps_total / cfg.frames.max(1)).max(1);
    // A resumed run writes a second series, so earlier frames stay.
    let mut series = PvdSeries::new(&out, if resume { "dam_resumed" } else { "dam" });
    let mut history: Vec<Vec<f64>> = std::mem::take(&mut state.history);
    let mut first_damage: Option<(f64, DVec2)> =
        state.first_damage.map(|(t, x)| (t, DVec2::new(x[0], x[1])));
    let mut failure: Option<Box<dyn std::error::Error + Send + Sync>> = None;
    let mut progress = Progress::new(
        match cfg.study {
            Study::Niwa => "niwa",
            Study::Koyna => "koyna",
        },
        k.duration,
    );
    let ground_ref = |s: &Sim<Fs>| s.particles().position[base] - p0[base];
    sim.run_until(k.duration, every, |s| {
        let g = ground_ref(s);
        let c = s.particles().position[crest] - p0[crest] - g;
        let a_base = (s.particles().velocity[base]).x; // recorded as velocity; acceleration below
        history.push(vec![s.time(), c.x, c.y, g.x, g.y, a_base]);
        if first_damage.is_none() {
            if let Some(d) = s.formulation().damage() {
                if let Some(i) = (0..d.damage.len())
                    .filter(|&i| d.damage[i] > 0.0)
                    .max_by(|&a, &b| d.damage[a].total_cmp(&d.damage[b]))
                {
                    first_damage = Some((s.time(), p0[i]));
                }
            }
        }
        if s.steps() % frame_every < every {
            if let Err(e) = write_fracture_frame(&mut series, s) {
                failure = Some(e.into());
            }
        }
        if cfg.checkpoint_every > 0 && s.steps() % cfg.checkpoint_every < every {
            let run_state = RunState {
                history: history.clone(),
                first_damage: first_damage.map(|(t, x)| (t, [x.x, x.y])),
                relax_steps,
                reaction,
                frames: series.len(),
            };
            let written = s
                .write_checkpoint(&checkpoint)
                .map_err(|e| e.into())
                .and_then(|_| {
                    serde_json::to_string(&run_state)
                        .map_err(|e| e.into())
                        .and_then(|t| std::fs::write(&state_file, t).map_err(|e| e.into()))
                });
            if let Err(e) = written {
                failure = Some(e);
            }
        }
        progress.update(s.time(), s.steps());
        Ok(())
    })?;
    let wall = progress.finish();
    if let Some(e) = failure {
        return Err(e);
    }
    write_fracture_frame(&mut series, &sim)?;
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
        &history,
    )?;
    let tag = if synthetic { " (SYNTHETIC record)" } else { "" };
    LineChart {
        title: format!("Crest displacement relative to the ground{tag}"),
        x: Axis::linear("time (s)"),
        y: Axis::linear("displacement (m)"),
        series: vec![
            Series::line("horizontal", history.iter().map(|r| (r[0], r[1])).collect()),
            Series::line("vertical", history.iter().map(|r| (r[0], r[2])).collect()),
        ],
    }
    .write_png(&out.join("crest_displacement.png"), (900, 450))?;
    LineChart {
        title: format!("Base acceleration{tag}"),
        x: Axis::linear("time (s)"),
        y: Axis::linear("horizontal acceleration (g)"),
        series: vec![Series::line(
            "base",
            history.iter().map(|r| (r[0], r[5])).collect(),
        )],
    }
    .write_png(&out.join("base_acceleration.png"), (900, 450))?;
    // Maps at the end (the seed's Figs. 3–6).
    let p = sim.particles();
    let damage = sim.formulation().damage().ok_or("no damage state")?;
    let s1: Vec<f64> = sim
        .stress()
        .iter()
        .map(|t| t.principal().max / 1e6)
        .collect();
    let s2: Vec<f64> = sim
        .stress()
        .iter()
        .map(|t| t.principal().min / 1e6)
        .collect();
    for (file, title, label, values, scale, range) in [
        (
            "damage",
            "Damage",
            "damage D (-)",
            &damage.damage,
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
            positions: &p.position,
            values,
            dx: k.dx,
            scale,
            range,
        };
        map.write_png(&out.join(format!("{file}.png")), 900)?;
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
    let summary = Summary {
        study: cfg.study,
        ground_motion: description,
        synthetic_record: synthetic,
        formulation: sim.formulation().name().into(),
        particles: p.len(),
        dam_particles: n_dam,
        foundation_particles: n_rock,
        steps: sim.steps(),
        relaxation_steps: relax_steps,
        dt_s: sim.dt(),
        stable_dt_limit_s: sim.stability_limit().limit,
        wall_time_s: started.elapsed().as_secs_f64().max(wall),
        base_reaction_over_weight: reaction,
        first_damage_time_s: first_damage.map(|f| f.0),
        first_damage_xy_m: first_damage.map(|f| [f.1.x, f.1.y]),
        neck_crack_length_m: neck_crack.length_m,
        base_crack_length_m: base_crack.length_m,
        neck_crack_extent_m: neck_crack.extent_m,
        base_crack_extent_m: base_crack.extent_m,
        max_damage: damage.damage.iter().cloned().fold(0.0, f64::max),
        peak_crest_displacement_m: history.iter().fold(0.0_f64, |m, r| m.max(r[1].abs())),
        config: cfg.clone(),
    };
    write_json(&out.join("summary.json"), &summary)?;
    match summary.first_damage_time_s {
        Some(t) => println!(
            "first damage at t = {t:.3} s at ({:.1}, {:.1}) m; neck crack {:.1} m, base crack {:.1} m, max damage {:.3}",
            summary.first_damage_xy_m.unwrap_or_default()[0],
            summary.first_damage_xy_m.unwrap_or_default()[1],
            summary.neck_crack_length_m,
            summary.base_crack_length_m,
            summary.max_damage
        ),
        None => println!("no damage in {:.2} s", sim.time()),
    }
    for (name, c) in [
        ("neck", &summary.neck_crack_extent_m),
        ("base", &summary.base_crack_extent_m),
    ] {
        if let Some(e) = c {
            println!(
                "largest {name} crack spans x {:.1} to {:.1} m, y {:.1} to {:.1} m",
                e[0], e[1], e[2], e[3]
            );
        }
    }
    println!(
        "{} steps in {:.1} s; wrote {}{label}",
        sim.steps(),
        summary.wall_time_s,
        out.display()
    );
    Ok(())
}
