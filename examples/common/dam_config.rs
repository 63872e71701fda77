//! The dam studies' configuration: what a run needs, the seed's values,
//! and the command-line flags that change them.

use crate::run_folder::FolderUse;
use serde::{Deserialize, Serialize};
use sph_fracture::bonds::BondDamageRule;
use sph_fracture::damage::{EquivalentStrain, StressSplit};
use sph_fracture::material::PlaneCondition;
use sph_fracture::scenes::{DamDamageLaw, Foundation, KoynaDam};
use std::path::{Path, PathBuf};

/// The rubble's friction coefficient of `--stress-split frictional`
/// without `--friction`: 0.7, a common coefficient of a cracked concrete
/// surface (on the range 0.6–1.0 of sliding concrete on concrete).
pub const DEFAULT_FRICTION: f64 = 0.7;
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
    /// Total-Lagrangian penalty contact between particles that were not
    /// neighbours at the start and come closer than this many dx (0: off,
    /// the seed's): what stops crack faces that slid past their bonds from
    /// passing through each other.
    #[serde(default)]
    pub contact: f64,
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
            contact: 0.0,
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
    /// The engineering preset of a study ([`KoynaDam::engineering`], the
    /// time step at half the stable limit; docs/crack_study.md).
    pub fn engineering(study: Study) -> Self {
        Self {
            scene: KoynaDam::engineering(),
            dt_policy: "stable".into(),
            out: match study {
                Study::Niwa => "out/niwa_sinusoidal_engineering".into(),
                Study::Koyna => "out/koyna_earthquake_engineering".into(),
            },
            ..Self::seed(study)
        }
    }

    /// Every model option of the run, by name, as `summary.json` lists
    /// them.
    pub fn options(&self) -> std::collections::BTreeMap<String, String> {
        let m = &self.scene.model;
        [
            ("formulation", self.formulation.clone()),
            ("time_step", self.dt_policy.clone()),
            ("hourglass", self.hourglass.to_string()),
            ("contact", self.contact.to_string()),
            ("bond_rule", m.bond_rule.name().to_string()),
            ("damage_law", m.damage_law.name().to_string()),
            ("equivalent_strain", m.equivalent_strain.name().to_string()),
            ("stress_split", m.stress_split.name().to_string()),
            (
                "friction",
                (m.stress_split.friction()).map_or("none".into(), |f| f.to_string()),
            ),
            ("plane", m.plane_name().to_string()),
            ("h_over_dx", self.scene.h_ratio.to_string()),
            ("lattice_jitter", self.scene.lattice_jitter.to_string()),
            ("jitter_seed", self.scene.jitter_seed.to_string()),
            (
                "lattice_rotation_deg",
                self.scene.lattice_rotation_deg.to_string(),
            ),
        ]
        .into_iter()
        .chain([
            ("reservoir_level_m", self.scene.reservoir.level.to_string()),
            ("westergaard", self.scene.reservoir.westergaard.to_string()),
            ("uplift", self.scene.reservoir.uplift.to_string()),
            ("foundation", self.scene.foundation.name().to_string()),
            (
                "interface_strength",
                self.scene.interface_strength.to_string(),
            ),
        ])
        .chain(match m.bond_rule {
            BondDamageRule::Tensile { break_multiple } => {
                Some(("tensile_break_multiple", break_multiple.to_string()))
            }
            BondDamageRule::Max | BondDamageRule::Mean => None,
        })
        .chain(match m.damage_law {
            DamDamageLaw::GradyKipp {
                weibull_m,
                reference_volume_m3,
                flaw_seed,
            } => vec![
                ("weibull_m", weibull_m.to_string()),
                (
                    "weibull_reference_volume_m3",
                    reference_volume_m3.to_string(),
                ),
                ("flaw_seed", flaw_seed.to_string()),
            ],
            DamDamageLaw::Kurumatani | DamDamageLaw::Oliver => Vec::new(),
        })
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }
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
    /// Total-Lagrangian penalty contact below this many dx between
    /// particles that were not neighbours at the start; default 0 (off).
    #[arg(long, value_name = "FACTOR_OF_DX")]
    contact: Option<f64>,
    /// Smoothing length over spacing; default 0.9 (the seed's h = 0.45 m at 0.5 m).
    #[arg(long, value_name = "R")]
    h_ratio: Option<f64>,
    /// A bond's damage from its two particles: max (default), mean, or
    /// tensile (max, acting only while the bond is stretched; breaks when
    /// fully damaged and stretched 10 threshold strains).
    #[arg(long, value_parser = ["max", "mean", "tensile"])]
    bond_rule: Option<String>,
    /// How damage degrades the stress: isotropic (default; compression
    /// too), spectral (tension only; a damaged particle still carries
    /// compression), volumetric-deviatoric (all but volumetric
    /// compression: a damaged particle carries pressure, no shear) or
    /// frictional (volumetric-deviatoric, the damaged part sliding as
    /// rubble with the --friction coefficient; total-Lagrangian only).
    #[arg(long, value_parser = ["isotropic", "spectral", "volumetric-deviatoric", "frictional"])]
    stress_split: Option<String>,
    /// With --stress-split frictional: the rubble's friction coefficient
    /// in simple shear; default 0.7.
    #[arg(long, value_name = "MU")]
    friction: Option<f64>,
    /// The equivalent strain that drives damage: modified-von-mises
    /// (default), rankine (largest principal strain) or mazars.
    #[arg(long, value_parser = ["modified-von-mises", "rankine", "mazars"])]
    equivalent_strain: Option<String>,
    /// The concrete's damage law: kurumatani (the seed's, default),
    /// oliver (energy-exact; spacings below 0.61 m) or grady-kipp (seeded
    /// flaws, Weibull modulus 9 calibrated on 1 m³; needs --stress-split
    /// spectral; config key scene.model.damage_law).
    #[arg(long, value_parser = ["kurumatani", "oliver", "grady-kipp"])]
    damage_law: Option<String>,
    /// With --damage-law grady-kipp: the seed of the flaws; default 1.
    #[arg(long, value_name = "N")]
    flaw_seed: Option<u64>,
    /// Plane strain (default) or plane stress.
    #[arg(long, value_parser = ["strain", "stress"])]
    plane: Option<String>,
    /// Tensile strength of the concrete (Pa); default 3.19e6, the seed's.
    #[arg(long, value_name = "PA")]
    tensile_strength: Option<f64>,
    /// Strength of the dam–rock interface (the dam's bottom row of
    /// particles) as a fraction of the concrete's: tensile strength this
    /// times f_t, fracture energy its square times G_f; default 1 (a
    /// monolithic base). Config key scene.interface_strength.
    #[arg(long, value_name = "FACTOR")]
    interface_strength: Option<f64>,
    /// Seeded jitter of the lattice, a fraction of dx in [0, 0.5); default
    /// 0 (the regular lattice). The seed is the config key
    /// scene.jitter_seed.
    #[arg(long, value_name = "FRACTION_OF_DX")]
    lattice_jitter: Option<f64>,
    /// Rotation of the lattice (degrees, counter-clockwise); default 0.
    #[arg(long, value_name = "DEG")]
    lattice_rotation: Option<f64>,
    /// Water level of the reservoir above the base (m); default 0, no
    /// reservoir (the seed's). Koyna in 1967: 91.75.
    #[arg(long, value_name = "LEVEL_M")]
    reservoir: Option<f64>,
    /// With --reservoir: the Westergaard added mass on the upstream face.
    #[arg(long)]
    westergaard: bool,
    /// With --reservoir: uplift under the base (the full head at the heel,
    /// falling to zero at the toe).
    #[arg(long)]
    uplift: bool,
    /// What the dam stands on: flush (the seed's 70 × 30 m rock block,
    /// its bottom driven; default), rigid (the base row fixed, the record
    /// as a body force) or wide (a block three times the base wide with
    /// dashpots on its sides and bottom, the record coming in through
    /// them; config key scene.foundation.wide.width for another width).
    #[arg(long, value_parser = ["flush", "rigid", "wide"])]
    foundation: Option<String>,
    /// VTK frames over the run; default 40.
    #[arg(long, value_name = "N")]
    frames: Option<u64>,
    /// Write OUT/checkpoint.json every N steps and when Ctrl-C stops the
    /// run; default 100000, 0: never.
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
    /// The set of options to start from: seed (the seed paper's, default)
    /// or engineering (tension-only damage, bonds that carry compression,
    /// the reservoir at 91.75 m, the wide foundation, the stable time
    /// step; its output folder ends in _engineering). Flags change it.
    #[arg(long, value_parser = ["seed", "engineering"], conflicts_with = "config")]
    preset: Option<String>,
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
        let mut cfg = match (&self.config, self.preset.as_deref()) {
            (Some(path), _) => read_config(path)?,
            (None, Some("engineering")) => DamConfig::engineering(study),
            (None, _) => DamConfig::seed(study),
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
        cfg.contact = self.contact.unwrap_or(cfg.contact);
        cfg.scene.h_ratio = self.h_ratio.unwrap_or(cfg.scene.h_ratio);
        let model = &mut cfg.scene.model;
        match self.bond_rule.as_deref() {
            Some("max") => model.bond_rule = BondDamageRule::Max,
            Some("mean") => model.bond_rule = BondDamageRule::Mean,
            // A tensile rule of the configuration keeps its stretch to
            // break.
            Some(_) if matches!(model.bond_rule, BondDamageRule::Tensile { .. }) => {}
            Some(_) => model.bond_rule = BondDamageRule::TENSILE,
            None => {}
        }
        match self.stress_split.as_deref() {
            Some("spectral") => model.stress_split = StressSplit::Spectral,
            Some("volumetric-deviatoric") => model.stress_split = StressSplit::VolumetricDeviatoric,
            // A frictional split of the configuration keeps its friction
            // (`--friction`, below, sets it).
            Some("frictional") => {
                let friction = model.stress_split.friction().unwrap_or(DEFAULT_FRICTION);
                model.stress_split = StressSplit::Frictional { friction };
            }
            Some(_) => model.stress_split = StressSplit::Isotropic,
            None => {}
        }
        match (self.friction, model.stress_split) {
            (Some(friction), StressSplit::Frictional { .. }) => {
                model.stress_split = StressSplit::Frictional { friction };
            }
            (Some(_), _) => {
                return Err("--friction is an option of --stress-split frictional".into());
            }
            (None, _) => {}
        }
        match self.equivalent_strain.as_deref() {
            Some("rankine") => model.equivalent_strain = EquivalentStrain::Rankine,
            Some("mazars") => model.equivalent_strain = EquivalentStrain::Mazars,
            Some(_) => model.equivalent_strain = EquivalentStrain::ModifiedVonMises,
            None => {}
        }
        match (self.damage_law.as_deref(), model.damage_law) {
            (Some("kurumatani"), _) => model.damage_law = DamDamageLaw::Kurumatani,
            (Some("oliver"), _) => model.damage_law = DamDamageLaw::Oliver,
            // A Grady–Kipp law of the configuration keeps its constants.
            (Some(_), DamDamageLaw::GradyKipp { .. }) => {}
            (Some(_), _) => model.damage_law = DamDamageLaw::grady_kipp(1),
            (None, _) => {}
        }
        if let Some(seed) = self.flaw_seed {
            match &mut model.damage_law {
                DamDamageLaw::GradyKipp { flaw_seed, .. } => *flaw_seed = seed,
                _ => return Err("--flaw-seed is an option of --damage-law grady-kipp".into()),
            }
        }
        match self.plane.as_deref() {
            Some("stress") => model.plane = PlaneCondition::Stress,
            Some(_) => model.plane = PlaneCondition::Strain,
            None => {}
        }
        cfg.scene.concrete.tensile_strength = self
            .tensile_strength
            .unwrap_or(cfg.scene.concrete.tensile_strength);
        cfg.scene.interface_strength = self
            .interface_strength
            .unwrap_or(cfg.scene.interface_strength);
        cfg.scene.lattice_jitter = self.lattice_jitter.unwrap_or(cfg.scene.lattice_jitter);
        cfg.scene.lattice_rotation_deg = self
            .lattice_rotation
            .unwrap_or(cfg.scene.lattice_rotation_deg);
        if let Some(level) = self.reservoir {
            cfg.scene.reservoir.level = level;
        }
        match self.foundation.as_deref() {
            Some("rigid") => cfg.scene.foundation = Foundation::Rigid,
            Some("wide") => cfg.scene.foundation = Foundation::wide(&cfg.scene.section),
            Some(_) => cfg.scene.foundation = Foundation::Flush,
            None => {}
        }
        cfg.scene.reservoir.westergaard |= self.westergaard;
        cfg.scene.reservoir.uplift |= self.uplift;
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
