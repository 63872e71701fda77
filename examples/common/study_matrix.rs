//! The crack study's matrix (runs as command lines of the dam examples),
//! running one of them, and the row of the study's table that a run's
//! `summary.json` gives.

#![allow(dead_code)]

use crate::dam::{self, DamConfig, KoynaCli, Launch, NiwaCli};
use crate::run_folder::FolderUse;
use clap::Parser;
use serde::Deserialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The most runs a matrix may hold.
pub const MAX_RUNS: usize = 1000;

/// A matrix file: a title, flags every run takes, and the runs.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Matrix {
    /// Title of the study (the sheet's heading).
    pub title: String,
    /// Flags put before each run's own (a run's flag may not repeat one).
    #[serde(default)]
    pub common: Vec<String>,
    /// The runs, in order.
    pub runs: Vec<MatrixRun>,
}

/// One run of a matrix.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatrixRun {
    /// What the run is, unique in the matrix; its folder is named after it.
    pub label: String,
    /// `koyna_earthquake` or `niwa_sinusoidal`.
    pub example: String,
    /// The example's flags (not `--out`, `--resume` or `--overwrite`: the
    /// study sets those).
    #[serde(default)]
    pub args: Vec<String>,
    /// Worker threads of the run; default: rayon's (all cores, or
    /// `RAYON_NUM_THREADS`).
    pub threads: Option<usize>,
}

/// A run ready to start: its parsed configuration and folder.
pub struct Plan {
    /// The run's label.
    pub label: String,
    /// The example whose command line it is.
    pub example: String,
    /// The command line's flags, `--out` last.
    pub args: Vec<String>,
    /// The run's output folder.
    pub folder: PathBuf,
    /// The configuration the flags give.
    pub cfg: DamConfig,
    /// How it starts.
    pub launch: Launch,
    /// Worker threads (`None`: rayon's default).
    pub threads: Option<usize>,
}

/// A folder name from a label: letters, digits, `-` and `.` kept, anything
/// else `_`.
pub fn folder_name(label: &str) -> String {
    label
        .chars()
        .map(|c| match c {
            'a'..='z' | 'A'..='Z' | '0'..='9' | '-' | '.' => c,
            _ => '_',
        })
        .collect()
}

impl Matrix {
    /// Reads a matrix from JSON text, refusing unknown keys, no runs, more
    /// than [`MAX_RUNS`], and labels that are empty or repeat (also as
    /// folder names).
    pub fn parse(text: &str) -> Result<Self, String> {
        let m: Matrix = serde_json::from_str(text).map_err(|e| e.to_string())?;
        if m.runs.is_empty() || m.runs.len() > MAX_RUNS {
            return Err(format!(
                "a matrix holds 1 to {MAX_RUNS} runs, not {}",
                m.runs.len()
            ));
        }
        let mut seen = std::collections::BTreeSet::new();
        for r in &m.runs {
            if r.label.trim().is_empty() {
                return Err("a run has an empty label".into());
            }
            if !seen.insert(folder_name(&r.label)) {
                return Err(format!(
                    "two runs share the label (or folder name) `{}`",
                    r.label
                ));
            }
            if r.threads == Some(0) {
                return Err(format!("{}: threads must be at least 1", r.label));
            }
        }
        Ok(m)
    }

    /// Each run's configuration, parsed as its example would parse it,
    /// into a folder under `out`; with `quick`, at 2 m for at most 0.3 s.
    pub fn plans(&self, out: &Path, quick: bool) -> Result<Vec<Plan>, Box<dyn std::error::Error>> {
        let mut plans = Vec::with_capacity(self.runs.len());
        for r in &self.runs {
            for a in &r.args {
                if ["--out", "--resume", "--overwrite", "--config"].contains(&a.as_str()) {
                    return Err(format!("{}: the study sets {a} itself", r.label).into());
                }
            }
            let folder = out.join(folder_name(&r.label));
            let mut args = self.common.clone();
            args.extend(r.args.iter().cloned());
            args.extend(["--out".to_string(), folder.display().to_string()]);
            let argv = std::iter::once(r.example.clone()).chain(args.iter().cloned());
            let parsed = match r.example.as_str() {
                "koyna_earthquake" => KoynaCli::try_parse_from(argv).map(|c| c.config()),
                "niwa_sinusoidal" => NiwaCli::try_parse_from(argv).map(|c| c.config()),
                other => {
                    return Err(format!(
                        "{}: example `{other}`: use koyna_earthquake or niwa_sinusoidal",
                        r.label
                    )
                    .into())
                }
            };
            let (mut cfg, launch) = parsed
                .map_err(|e| format!("{}: {}", r.label, e.render()))?
                .map_err(|e| format!("{}: {e}", r.label))?;
            if quick {
                cfg.scene.dx = 2.0;
                cfg.scene.duration = cfg.scene.duration.min(0.3);
                cfg.frames = 3;
            }
            plans.push(Plan {
                label: r.label.clone(),
                example: r.example.clone(),
                args,
                folder,
                cfg,
                launch,
                threads: r.threads,
            });
        }
        Ok(plans)
    }
}

impl Plan {
    /// The command line, as a person would type it.
    pub fn command_line(&self) -> String {
        let threads = self
            .threads
            .map_or(String::new(), |t| format!("RAYON_NUM_THREADS={t} "));
        format!("{threads}{} {}", self.example, self.args.join(" "))
    }

    /// Whether the folder holds a completed run of this configuration; an
    /// error if it holds a completed run of another one (a changed matrix
    /// with a label kept: `--overwrite` or a new label).
    pub fn completed_before(&self) -> Result<bool, Box<dyn std::error::Error>> {
        let path = self.folder.join("summary.json");
        let Ok(text) = std::fs::read_to_string(&path) else {
            return Ok(false);
        };
        let v: Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        if v["completed"] != Value::Bool(true) {
            return Ok(false);
        }
        let mine = dam::without_output_keys(serde_json::to_value(&self.cfg)?);
        let threads = v["threads"].as_u64().map(|t| t as usize);
        if dam::without_output_keys(v["config"].clone()) != mine
            || (self.threads.is_some() && threads != self.threads)
        {
            return Err(format!(
                "{} holds a completed run of another configuration than `{}` asks for: \
                 --overwrite to run it again, or give the run another label",
                self.folder.display(),
                self.label
            )
            .into());
        }
        Ok(true)
    }

    /// Runs it (deleting the files of a run already in its folder), on its
    /// own thread pool where it names a thread count.
    pub fn run(&self) -> Result<(), String> {
        let launch = Launch {
            folder: FolderUse::Overwrite,
            ..self.launch
        };
        let job = || dam::run((self.cfg.clone(), launch)).map_err(|e| e.to_string());
        match self.threads {
            None => job(),
            Some(t) => rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| e.to_string())?
                .install(job),
        }
    }
}

/// Whether a run cracked like the published Koyna studies, in four parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CrackClass {
    /// Damage connects the downstream slope change to the upstream face.
    pub neck_cut: bool,
    /// A crack along the base.
    pub base_crack: bool,
    /// No interior crack more than [`SPLIT_DEPTH_M`] below the neck.
    pub no_split: bool,
    /// No dam particle more than 1 m from its place (relative to the base).
    pub standing: bool,
}

/// The depth below the neck crack (m) past which an interior crack counts
/// as a vertical split.
pub const SPLIT_DEPTH_M: f64 = 10.0;

impl CrackClass {
    /// The class of the published studies: all four.
    pub const PUBLISHED: Self = Self {
        neck_cut: true,
        base_crack: true,
        no_split: true,
        standing: true,
    };

    /// The class in words.
    pub fn describe(&self) -> String {
        let yes_no = |b: bool, yes: &str, no: &str| if b { yes } else { no }.to_string();
        [
            yes_no(self.neck_cut, "neck cut through", "neck not cut through"),
            yes_no(self.base_crack, "base crack", "no base crack"),
            yes_no(self.no_split, "no vertical split", "vertical split"),
            yes_no(self.standing, "standing", "not standing"),
        ]
        .join(", ")
    }

    /// The class in a few characters: `N` neck cut, `B` base crack, `S`
    /// vertical split, `F` fallen (a particle moved more than 1 m), `-`
    /// where a part is absent.
    pub fn code(&self) -> String {
        [
            if self.neck_cut { 'N' } else { '-' },
            if self.base_crack { 'B' } else { '-' },
            if self.no_split { '-' } else { 'S' },
            if self.standing { '-' } else { 'F' },
        ]
        .iter()
        .collect()
    }

    /// [`Self::code`] with the words, for a panel title.
    pub fn short(&self) -> String {
        format!("{}: {}", self.code(), self.describe())
    }
}

/// One row of the study's table: what a run's `summary.json` says.
pub struct StudyRow {
    /// The run's label.
    pub label: String,
    /// The example.
    pub example: String,
    /// The run's folder.
    pub folder: PathBuf,
    /// Every column: name and cell text.
    pub cells: Vec<(String, String)>,
    /// Its crack class.
    pub class: CrackClass,
    /// The class and the crack measures in a line, for a panel title.
    pub brief: String,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
}

/// The measures of `summary.json` the table keeps, in order.
const MEASURES: [&str; 27] = [
    "completed",
    "stopped_because",
    "simulated_time_s",
    "steps",
    "dt_s",
    "first_damage_time_s",
    "first_damage_xy_m",
    "neck_cut_through",
    "neck_crack_downstream_y_m",
    "neck_crack_upstream_y_m",
    "neck_crack_length_m",
    "base_crack_start_x_m",
    "base_crack_interface_length_m",
    "base_crack_downstream_y_m",
    "base_crack_length_m",
    "vertical_split_depth_m",
    "max_damage",
    "peak_crest_displacement_m",
    "dam_standing",
    "dam_particles_displaced",
    "detached_dam_particles",
    "largest_attached_dam_displacement_m",
    "amplified_corrections",
    "overlapping_dam_particles",
    "largest_dam_displacement_m",
    "broken_bond_directions",
    "wall_time_s",
];

fn cell(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        Value::Array(a) => a.iter().map(cell).collect::<Vec<_>>().join(" "),
        other => other.to_string(),
    }
}

impl StudyRow {
    /// Reads the row of `plan` from its folder's `summary.json`.
    pub fn read(plan: &Plan) -> Result<Self, Box<dyn std::error::Error>> {
        let path = plan.folder.join("summary.json");
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let v: Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut cells = vec![
            ("label".to_string(), plan.label.clone()),
            ("example".to_string(), plan.example.clone()),
        ];
        let scene = &v["config"]["scene"];
        cells.push(("dx_m".into(), cell(&scene["dx"])));
        cells.push(("duration_s".into(), cell(&scene["duration"])));
        cells.push((
            "synthetic_seed".into(),
            cell(&v["config"]["synthetic_seed"]),
        ));
        cells.push((
            "tensile_strength_pa".into(),
            cell(&scene["concrete"]["tensile_strength"]),
        ));
        cells.push(("threads".into(), cell(&v["threads"])));
        if let Some(options) = v["options"].as_object() {
            let sorted: BTreeMap<_, _> = options.iter().collect();
            cells.extend(sorted.into_iter().map(|(k, x)| (k.clone(), cell(x))));
        }
        for key in MEASURES {
            match &v[key] {
                Value::Object(o) => {
                    let sorted: BTreeMap<_, _> = o.iter().collect();
                    cells.extend(
                        sorted
                            .into_iter()
                            .map(|(k, x)| (format!("{key}.{k}"), cell(x))),
                    );
                }
                x => cells.push((key.to_string(), cell(x))),
            }
        }
        let split = v["vertical_split_depth_m"].as_f64();
        let class = CrackClass {
            neck_cut: v["neck_cut_through"] == Value::Bool(true),
            base_crack: !v["base_crack_start_x_m"].is_null(),
            no_split: split.is_none_or(|d| d <= SPLIT_DEPTH_M),
            standing: v["dam_standing"] == Value::Bool(true),
        };
        cells.push(("crack_class".into(), class.code()));
        let m = |key: &str| {
            v[key]
                .as_f64()
                .map_or("-".to_string(), |x| format!("{x:.0}"))
        };
        let brief = format!(
            "{}{}  neck {}/{}  base {}  split {}",
            class.code(),
            if v["completed"] == Value::Bool(true) {
                ""
            } else {
                " stopped"
            },
            m("neck_crack_downstream_y_m"),
            m("neck_crack_upstream_y_m"),
            m("base_crack_downstream_y_m"),
            m("vertical_split_depth_m"),
        );
        Ok(Self {
            label: plan.label.clone(),
            example: plan.example.clone(),
            folder: plan.folder.clone(),
            cells,
            class,
            brief,
            wall_time_s: v["wall_time_s"].as_f64().unwrap_or(f64::NAN),
        })
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes the rows as CSV: one column for every name any row has (in the
/// order they first appear), empty where a row lacks it.
pub fn write_table(path: &Path, rows: &[StudyRow]) -> Result<(), Box<dyn std::error::Error>> {
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        for (k, _) in &r.cells {
            if !names.contains(&k.as_str()) {
                names.push(k);
            }
        }
    }
    let mut text = names
        .iter()
        .map(|n| csv_field(n))
        .collect::<Vec<_>>()
        .join(",");
    text.push('\n');
    for r in rows {
        let line: Vec<String> = names
            .iter()
            .map(|n| {
                r.cells
                    .iter()
                    .find(|(k, _)| k == n)
                    .map_or(String::new(), |(_, x)| csv_field(x))
            })
            .collect();
        text.push_str(&line.join(","));
        text.push('\n');
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()).into())
}
