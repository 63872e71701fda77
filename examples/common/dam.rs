//! The Koyna dam studies of the seed paper, shared by `niwa_sinusoidal`
//! and `koyna_earthquake`: scene, loads, run, pictures and summary.

#![allow(dead_code)]

use crate::common::{write_fracture_frame, Progress};
use crate::dam_report::{print_summary, write_report, HistoryRow, RunRecord};
use crate::run_folder::{self, FolderUse};
use glam::DVec2;
use serde::{Deserialize, Serialize};
use sph_fracture::bonds::BondDamageRule;
use sph_fracture::damage::{EquivalentStrain, Kurumatani, StressSplit};
use sph_fracture::excitation::{GroundMotion, Record, Sinusoid, SyntheticRecord, TwoComponent};
use sph_fracture::formulation::{FormulationSpec, TotalLagrangian, UpdatedLagrangian};
use sph_fracture::integrator::{Leapfrog, TimeStep};
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::loads::PrescribedMotion;
use sph_fracture::material::LinearElastic;
use sph_fracture::neighbour::CellGrid;
use sph_fracture::output::PvdSeries;
use sph_fracture::prelude::*;
use sph_fracture::scenes::{KoynaDam, DAM, FOUNDATION};
use sph_fracture::simulation::{content_digest, DEFAULT_CRITICAL_DAMAGE};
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
/// `--config FILE` (a configuration, or the `summary.json` of a run).
/// Unknown keys are refused.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
    /// default), `mean` or `tensile` (acting only while stretched).
    #[serde(default = "max_bond_rule")]
    pub bond_rule: String,
    /// Under the `tensile` rule, the stretch at which a fully damaged bond
    /// breaks, in threshold strains.
    #[serde(default = "ten")]
    pub tensile_break_multiple: f64,
    /// How damage degrades the stress: `isotropic` (the default) or
    /// `spectral` (tension only).
    #[serde(default = "isotropic")]
    pub stress_split: String,
    /// The equivalent strain that drives damage: `modified-von-mises`
    /// (the default), `rankine` or `mazars`.
    #[serde(default = "modified_von_mises")]
    pub equivalent_strain: String,
    /// `strain` (plane strain, the default) or `stress` (plane stress).
    #[serde(default = "plane_strain")]
    pub plane: String,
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
            tensile_break_multiple: ten(),
            stress_split: isotropic(),
            equivalent_strain: modified_von_mises(),
            plane: plane_strain(),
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

impl DamConfig {
    /// Every model option of the run, by name, as `summary.json` lists
    /// them.
    pub fn options(&self) -> std::collections::BTreeMap<String, String> {
        [
            ("formulation", self.formulation.clone()),
            ("time_step", self.dt_policy.clone()),
            ("hourglass", self.hourglass.to_string()),
            ("bond_rule", self.bond_rule.clone()),
            ("damage_law", "kurumatani".into()),
            ("equivalent_strain", self.equivalent_strain.clone()),
            ("stress_split", self.stress_split.clone()),
            ("plane", self.plane.clone()),
            ("h_over_dx", self.scene.h_ratio.to_string()),
            ("lattice_jitter", self.scene.lattice_jitter.to_string()),
            ("jitter_seed", self.scene.jitter_seed.to_string()),
            (
                "lattice_rotation_deg",
                self.scene.lattice_rotation_deg.to_string(),
            ),
        ]
        .into_iter()
        .chain((self.bond_rule == "tensile").then(|| {
            (
                "tensile_break_multiple",
                self.tensile_break_multiple.to_string(),
            )
        }))
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }
}

fn modified_von_mises() -> String {
    "modified-von-mises".into()
}

fn plane_strain() -> String {
    "strain".into()
}

fn ten() -> f64 {
    10.0
}

fn isotropic() -> String {
    "isotropic".into()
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
    /// A bond's damage from its two particles: max (default), mean, or
    /// tensile (max, acting only while the bond is stretched; breaks when
    /// fully damaged and stretched 10 threshold strains).
    #[arg(long, value_parser = ["max", "mean", "tensile"])]
    bond_rule: Option<String>,
    /// How damage degrades the stress: isotropic (default; compression
    /// too) or spectral (tension only; a damaged particle still carries
    /// compression).
    #[arg(long, value_parser = ["isotropic", "spectral"])]
    stress_split: Option<String>,
    /// The equivalent strain that drives damage: modified-von-mises
    /// (default), rankine (largest principal strain) or mazars.
    #[arg(long, value_parser = ["modified-von-mises", "rankine", "mazars"])]
    equivalent_strain: Option<String>,
    /// Plane strain (default) or plane stress.
    #[arg(long, value_parser = ["strain", "stress"])]
    plane: Option<String>,
    /// Seeded jitter of the lattice, a fraction of dx in [0, 0.5); default
    /// 0 (the regular lattice). The seed is the config key
    /// scene.jitter_seed.
    #[arg(long, value_name = "FRACTION_OF_DX")]
    lattice_jitter: Option<f64>,
    /// Rotation of the lattice (degrees, counter-clockwise); default 0.
    #[arg(long, value_name = "DEG")]
    lattice_rotation: Option<f64>,
    /// VTK frames over the run; default 40.
    #[arg(long, value_name = "N")]
    frames: Option<u64>,
    /// Write OUT/checkpoint.json every N steps; default 100000, 0: never.
    #[arg(long, value_name = "N")]
    checkpoint_every: Option<u64>,
    /// Continue from OUT/checkpoint.json (same configuration).
    #[arg(long, conflicts_with = "overwrite")]
    resume: bool,
    /// Delete the files of the run already in OUT first (a new run into
    /// a folder that holds one is refused without it).
    #[arg(long)]
    overwrite: bool,
    /// Refuse a run of more steps than this (a typo in --duration or
    /// --dx would otherwise run for days); default 20000000.
    #[arg(long, value_name = "N", default_value_t = 20_000_000)]
    max_steps: u64,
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
    /// The configuration these flags ask for, and how to start.
    pub fn config(self) -> Result<(DamConfig, Launch), Box<dyn std::error::Error>> {
        let (mut cfg, launch) = self.flags.config(Study::Koyna)?;
        if let Some(h) = self.record_h {
            cfg.record_horizontal = Some(h);
        }
        if let Some(v) = self.record_v {
            cfg.record_vertical = Some(v);
        }
        if let Some(seed) = self.seed {
            cfg.synthetic_seed = seed;
        }
        Ok((cfg, launch))
    }
}

impl NiwaCli {
    /// The configuration these flags ask for, and how to start.
    pub fn config(self) -> Result<(DamConfig, Launch), Box<dyn std::error::Error>> {
        self.flags.config(Study::Niwa)
    }
}

impl DamFlags {
    /// The seed's configuration of `study` (or the `--config` file's), with
    /// these flags applied.
    fn config(self, study: Study) -> Result<(DamConfig, Launch), Box<dyn std::error::Error>> {
        let mut cfg = match &self.config {
            Some(path) => read_config(path)?,
            None => DamConfig::seed(study),
        };
        if cfg.study != study {
            return Err(format!(
                "the configuration is of the {:?} study; this example runs the {study:?} study",
                cfg.study
            )
            .into());
        }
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
        if let Some(s) = self.stress_split {
            cfg.stress_split = s;
        }
        if let Some(e) = self.equivalent_strain {
            cfg.equivalent_strain = e;
        }
        if let Some(p) = self.plane {
            cfg.plane = p;
        }
        cfg.scene.lattice_jitter = self.lattice_jitter.unwrap_or(cfg.scene.lattice_jitter);
        cfg.scene.lattice_rotation_deg = self
            .lattice_rotation
            .unwrap_or(cfg.scene.lattice_rotation_deg);
        if let Some(p) = self.dt {
            cfg.dt_policy = p;
        }
        cfg.frames = self.frames.unwrap_or(cfg.frames);
        cfg.checkpoint_every = self.checkpoint_every.unwrap_or(cfg.checkpoint_every);
        if let Some(o) = self.out {
            cfg.out = o;
        }
        cfg.scene.validate()?;
        if cfg.frames == 0 {
            return Err("--frames must be at least 1".into());
        }
        let folder = match (self.resume, self.overwrite) {
            (true, _) => FolderUse::Resume,
            (false, true) => FolderUse::Overwrite,
            (false, false) => FolderUse::New,
        };
        Ok((
            cfg,
            Launch {
                folder,
                max_steps: self.max_steps,
            },
        ))
    }
}

/// How a run starts, besides its configuration.
#[derive(Debug, Clone, Copy)]
pub struct Launch {
    /// New, overwriting or resumed.
    pub folder: FolderUse,
    /// The most steps a run may take.
    pub max_steps: u64,
}

/// A configuration from `path`: a configuration file, or a run's
/// `summary.json` (its `config`), unknown keys refused.
fn read_config(path: &Path) -> Result<DamConfig, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    if let Some(c) = v.get_mut("config") {
        v = c.take();
    }
    Ok(serde_json::from_value(v).map_err(|e| format!("{}: {e}", path.display()))?)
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

/// What a resumed run needs besides the simulation's state; stored in the
/// checkpoint with it.
#[derive(Serialize, Deserialize)]
struct RunState {
    history: Vec<HistoryRow>,
    first_damage: Option<(f64, [f64; 2])>,
    relax_steps: u64,
    reaction: f64,
    /// Times (s) of the VTK frames written so far.
    frame_times: Vec<f64>,
}

/// Whether `name` is a file a dam run writes into its folder.
fn is_run_file(name: &str) -> bool {
    const FIXED: [&str; 9] = [
        "summary.json",
        "checkpoint.json",
        "checkpoint.partial",
        "crest_and_base.csv",
        "crest_displacement.png",
        "base_acceleration.png",
        "damage.png",
        "max_principal_stress.png",
        "min_principal_stress.png",
    ];
    let frame = name
        .strip_prefix("dam_")
        .and_then(|r| r.strip_suffix(".vtu"));
    FIXED.contains(&name)
        || name == "dam.pvd"
        || frame.is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
}

/// The configuration a checkpoint must match: everything that shapes the
/// state (not the output folder, frame count or checkpoint interval), with
/// a digest of each record file's contents.
fn checkpoint_identity(cfg: &DamConfig) -> Result<serde_json::Value, Box<dyn std::error::Error>> {
    let mut v = serde_json::to_value(cfg)?;
    if let Some(o) = v.as_object_mut() {
        for k in ["out", "frames", "checkpoint_every"] {
            o.remove(k);
        }
        for (key, file) in [
            ("record_horizontal_digest", &cfg.record_horizontal),
            ("record_vertical_digest", &cfg.record_vertical),
        ] {
            if let Some(f) = file {
                let bytes = std::fs::read(f).map_err(|e| format!("{f}: {e}"))?;
                o.insert(
                    key.into(),
                    format!("{:016x}", content_digest(&bytes)).into(),
                );
            }
        }
    }
    Ok(v)
}

/// Bytes of memory a particle of the dam scenes takes (state, neighbour
/// and bond lists, lane copies), rounded up from the peak resident memory
/// of the Koyna run: 19.7 MB at 1 m (5 814 particles), 44.0 MB at 0.5 m
/// (23 007), 1.4 kB a particle between the two.
const BYTES_PER_PARTICLE: f64 = 2_000.0;

/// Refuses a scene that would not fit in the memory this machine has
/// free (read from `/proc/meminfo` where there is one), before any
/// particle is made.
fn check_memory(scene: &KoynaDam) -> Result<(), Box<dyn std::error::Error>> {
    let n = scene.estimated_particles()?;
    let bytes = n * BYTES_PER_PARTICLE;
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        t.lines()
            .find(|l| l.starts_with("MemAvailable:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<f64>().ok())
            .map(|kb| kb * 1024.0)
    });
    let limit = available
        .unwrap_or(f64::INFINITY)
        .min(u32::MAX as f64 * BYTES_PER_PARTICLE);
    if bytes > limit {
        return Err(format!(
            "dx = {} m makes about {n:.3e} particles, which need about {:.1} GB; \
             this machine has {:.1} GB free: use a coarser --dx",
            scene.dx,
            bytes / 1e9,
            available.unwrap_or(f64::NAN) / 1e9
        )
        .into());
    }
    Ok(())
}

/// Runs a study with its configuration, from the start or from the
/// output folder's checkpoint.
pub fn run((cfg, launch): (DamConfig, Launch)) -> Result<(), Box<dyn std::error::Error>> {
    match cfg.formulation.as_str() {
        "total-lagrangian" => {
            let mut tl = TotalLagrangian::st_venant_kirchhoff().with_hourglass(cfg.hourglass);
            tl.viscosity = Some(cfg.scene.viscosity);
            simulate(cfg, tl, launch)
        }
        "updated-lagrangian" => {
            let mut ul = UpdatedLagrangian::seed();
            ul.viscosity = Some(cfg.scene.viscosity);
            simulate(cfg, ul, launch)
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
    launch: Launch,
) -> Result<(), Box<dyn std::error::Error>> {
    let started = Instant::now();
    let out = PathBuf::from(&cfg.out);
    let resume = launch.folder == FolderUse::Resume;
    let k = &cfg.scene;
    check_memory(k)?;
    let time_step = match cfg.dt_policy.as_str() {
        "seed" => TimeStep::Fixed(k.dt),
        "stable" => TimeStep::StableFraction(0.5),
        other => return Err(format!("--dt {other}: use seed or stable").into()),
    };
    let bond_rule = match cfg.bond_rule.as_str() {
        "max" => BondDamageRule::Max,
        "mean" => BondDamageRule::Mean,
        "tensile" => BondDamageRule::Tensile {
            break_multiple: cfg.tensile_break_multiple,
        },
        other => return Err(format!("--bond-rule {other}: use max, mean or tensile").into()),
    };
    let stress_split = match cfg.stress_split.as_str() {
        "isotropic" => StressSplit::Isotropic,
        "spectral" => StressSplit::Spectral,
        other => return Err(format!("--stress-split {other}: use isotropic or spectral").into()),
    };
    let measure = match cfg.equivalent_strain.as_str() {
        "modified-von-mises" => EquivalentStrain::ModifiedVonMises,
        "rankine" => EquivalentStrain::Rankine,
        "mazars" => EquivalentStrain::Mazars,
        other => {
            return Err(format!(
                "--equivalent-strain {other}: use modified-von-mises, rankine or mazars"
            )
            .into())
        }
    };
    let material = match cfg.plane.as_str() {
        "strain" => LinearElastic::plane_strain(k.concrete_elastic())?,
        "stress" => LinearElastic::plane_stress(k.concrete_elastic())?,
        other => return Err(format!("--plane {other}: use strain or stress").into()),
    };
    let identity = checkpoint_identity(&cfg)?;
    let motion = ground(&cfg)?;
    let synthetic = motion.is_synthetic();
    let description = motion.describe();
    run_folder::prepare(&out, launch.folder, is_run_file)?;
    let particles = k.dam_and_foundation()?;
    let n_dam = particles.indices_in_region(DAM).len();
    let n_rock = particles.indices_in_region(FOUNDATION).len();
    let weight = particles.total_mass() * 9.81;
    let mut sim: Sim<Fs> = SimulationBuilder::new()
        .particles(particles)
        .spacing(k.dx)
        .kernel(CubicSpline::new(k.h_ratio * k.dx, Dimension::Two)?)
        .neighbour_search(CellGrid::new())
        .material(material)
        .formulation(spec)
        .damage(Kurumatani::new(k.concrete)?.with_equivalent_strain(measure))
        .undamaged_region(FOUNDATION)
        .bonds(bond_rule, DEFAULT_CRITICAL_DAMAGE)
        .stress_split(stress_split)
        .damping(k.damping)
        .gravity(DVec2::new(0.0, -9.81))
        .time_step(time_step)
        .prescribed_motion(Ground(motion))
        .build()?;
    let steps_total = (k.duration / sim.dt()).ceil();
    if steps_total > launch.max_steps as f64 {
        return Err(format!(
            "{} s at dt = {:.3e} s is {steps_total:.3e} steps, more than --max-steps {}: \
             check --duration and --dx, or raise --max-steps",
            k.duration,
            sim.dt(),
            launch.max_steps
        )
        .into());
    }
    let steps_total = steps_total as u64;
    run_folder::watch_interrupt();
    let label = if synthetic {
        "  [SYNTHETIC ground motion]"
    } else {
        ""
    };
    println!(
        "{:?} study: {} dam + {} foundation particles at dx = {} m, {}, dt = {:.2e} s (stable limit {:.2e} s), {} s, {steps_total} steps{label}",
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
    let state: RunState = if resume {
        let st: RunState = sim.resume(&checkpoint, &identity)?;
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
            frame_times: Vec::new(),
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
    // About 4000 samples over the run, and at least one every 1000 steps
    // so that progress shows from the first seconds of a long run.
    let every = (steps_total / 4000).clamp(1, 1000);
    let frame_every = (steps_total / cfg.frames.max(1)).max(1);
    // A resumed run continues the series: the frames before the checkpoint
    // stay, the next one takes the next number.
    let mut series = PvdSeries::continuing(&out, "dam", &state.frame_times);
    let mut history: Vec<HistoryRow> = state.history;
    let mut first_damage: Option<(f64, DVec2)> =
        state.first_damage.map(|(t, x)| (t, DVec2::new(x[0], x[1])));
    let mut progress = Progress::new(
        match cfg.study {
            Study::Niwa => "niwa",
            Study::Koyna => "koyna",
        },
        k.duration,
    );
    let ground_ref = |s: &Sim<Fs>| s.particles().position[base] - p0[base];
    let outcome = sim.run_until(k.duration, every, |s| {
        let g = ground_ref(s);
        let c = s.particles().position[crest] - p0[crest] - g;
        let v_base = s.particles().velocity[base].x; // differentiated in the report
        history.push([s.time(), c.x, c.y, g.x, g.y, v_base]);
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
        // A frame or checkpoint that cannot be written stops the run now,
        // not at its end.
        if s.steps() % frame_every < every {
            write_fracture_frame(&mut series, s)?;
        }
        if cfg.checkpoint_every > 0 && s.steps() % cfg.checkpoint_every < every {
            let run_state = RunState {
                history: history.clone(),
                first_damage: first_damage.map(|(t, x)| (t, [x.x, x.y])),
                relax_steps,
                reaction,
                frame_times: series.frame_times(),
            };
            s.write_checkpoint(&checkpoint, &identity, &run_state)?;
        }
        progress.update(s.time(), s.steps());
        if run_folder::interrupted() {
            return Err(sph_fracture::Error::Interrupted);
        }
        Ok(())
    });
    progress.finish();
    let stopped = outcome.err().map(|e| e.to_string());
    let record = RunRecord {
        cfg: &cfg,
        description,
        synthetic,
        n_dam,
        n_rock,
        relax_steps,
        reaction,
        first_damage,
        history,
        p0: &p0,
        wall_time_s: started.elapsed().as_secs_f64(),
    };
    let summary = write_report(&out, &sim, &mut series, record, stopped)?;
    print_summary(&summary, &out, label);
    match &summary.stopped_because {
        None => Ok(()),
        Some(why) => Err(format!(
            "the run stopped at t = {:.4} s: {why}; what it did is in {} (summary.json says \"completed\": false)",
            sim.time(),
            out.display()
        )
        .into()),
    }
}
