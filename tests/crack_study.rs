//! The crack study example: a small matrix at `--quick` writes its table
//! and sheet, reads completed runs back instead of running them again, and
//! refuses a matrix it cannot run before the first run starts.

use std::path::{Path, PathBuf};
use std::process::Command;

fn crack_study(args: &[&str]) -> (bool, String) {
    let exe = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/release/examples/crack_study");
    let out = Command::new(&exe)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{}: {e} (cargo build --release --examples)", exe.display()));
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

fn write_matrix(dir: &Path, name: &str, runs: &str) -> String {
    let p = dir.join(name);
    std::fs::write(
        &p,
        format!(r#"{{"title": "test", "common": ["--dt", "stable"], "runs": [{runs}]}}"#),
    )
    .unwrap();
    p.display().to_string()
}

#[test]
fn a_quick_study_writes_its_table_and_sheet_and_goes_on_where_it_stopped() {
    let dir = std::env::temp_dir().join(format!("sph_crack_study_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let runs = r#"{"label": "seed", "example": "koyna_earthquake", "args": []},
        {"label": "eng, 1 thread", "example": "niwa_sinusoidal",
         "args": ["--preset", "engineering"], "threads": 1}"#;
    let matrix = write_matrix(&dir, "m.json", runs);
    let out = dir.join("out");
    let out_s = out.display().to_string();
    let (ok, text) = crack_study(&["--quick", "--matrix", &matrix, "--out", &out_s]);
    assert!(ok, "{text}");
    let csv = std::fs::read_to_string(out.join("crack_study.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    for col in [
        "label",
        "stress_split",
        "bond_rule",
        "foundation",
        "threads",
        "neck_cut_through",
        "base_crack_start_x_m",
        "vertical_split_depth_m",
        "dam_standing",
        "wall_time_s",
        "crack_class",
    ] {
        assert!(header.contains(&col), "no column {col}: {}", lines[0]);
    }
    let col = |row: &str, name: &str| -> String {
        let i = header.iter().position(|h| *h == name).unwrap();
        // The second label holds a comma: quoted.
        let cells: Vec<String> = match row.strip_prefix('"') {
            Some(rest) => {
                let end = rest.find('"').unwrap();
                std::iter::once(rest[..end].to_string())
                    .chain(rest[end + 2..].split(',').map(String::from))
                    .collect()
            }
            None => row.split(',').map(String::from).collect(),
        };
        cells[i].clone()
    };
    assert_eq!(col(lines[1], "stress_split"), "isotropic");
    assert_eq!(col(lines[2], "label"), "eng, 1 thread");
    assert_eq!(col(lines[2], "stress_split"), "spectral");
    assert_eq!(col(lines[2], "foundation"), "wide");
    assert_eq!(col(lines[2], "threads"), "1");
    assert_eq!(col(lines[1], "completed"), "true");
    let sheet = std::fs::metadata(out.join("crack_study_sheet.png")).unwrap();
    assert!(sheet.len() > 1000);
    // Run again: both runs are read back, not run.
    let (ok, text) = crack_study(&["--quick", "--matrix", &matrix, "--out", &out_s]);
    assert!(ok, "{text}");
    assert_eq!(text.matches("read back").count(), 2, "{text}");
    assert_eq!(
        std::fs::read_to_string(out.join("crack_study.csv")).unwrap(),
        csv
    );
    // The same label with other flags is refused, not mixed in.
    let changed = write_matrix(
        &dir,
        "changed.json",
        r#"{"label": "seed", "example": "koyna_earthquake", "args": ["--plane", "stress"]}"#,
    );
    let (ok, text) = crack_study(&["--quick", "--matrix", &changed, "--out", &out_s]);
    assert!(!ok && text.contains("another configuration"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_matrix_it_cannot_run_is_refused_before_any_run() {
    let dir = std::env::temp_dir().join(format!("sph_crack_study_bad_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out").display().to_string();
    let good = r#"{"label": "a", "example": "koyna_earthquake", "args": []}"#;
    for (runs, expect) in [
        (format!("{good}, {good}"), "share the label"),
        (
            r#"{"label": "b", "example": "koyna_earthquake", "args": ["--out", "x"]}"#.into(),
            "sets --out itself",
        ),
        (
            format!(
                r#"{good}, {{"label": "b", "example": "koyna_earthquake", "args": ["--bond-rule", "glue"]}}"#
            ),
            "glue",
        ),
        (
            r#"{"label": "b", "example": "notched_plate", "args": []}"#.into(),
            "notched_plate",
        ),
        (
            r#"{"label": "b", "example": "koyna_earthquake", "threads": 0}"#.into(),
            "at least 1",
        ),
        (String::new(), "1 to 1000 runs"),
    ] {
        let matrix = write_matrix(&dir, "m.json", &runs);
        let (ok, text) = crack_study(&["--quick", "--matrix", &matrix, "--out", &out]);
        assert!(!ok, "{runs}: accepted");
        assert!(text.contains(expect), "{runs}: {text}");
        // Nothing ran.
        assert!(
            !dir.join("out/a/summary.json").exists(),
            "{runs}: a run started"
        );
    }
    let (ok, text) = crack_study(&["--matrix", &dir.join("none.json").display().to_string()]);
    assert!(!ok && text.contains("none.json"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The fields of a CSV line, split at commas outside double quotes (run
/// labels hold commas).
fn csv_fields(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// A crack study's table: the CSV text, its header and its rows.
struct Table {
    csv: String,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// Every row's value in the column `name`.
    fn column(&self, name: &str) -> Vec<String> {
        let c = self.header.iter().position(|h| h == name);
        let c = c.unwrap_or_else(|| panic!("no column {name}: {}", self.csv));
        self.rows.iter().map(|r| r[c].clone()).collect()
    }
}

/// Runs the matrix `examples/<file>` at `--quick` into a scratch folder
/// and returns its table.
fn quick_table(file: &str) -> Table {
    let dir = std::env::temp_dir().join(format!("sph_crack_study_{file}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let matrix = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(file);
    let out = dir.display().to_string();
    let (ok, text) = crack_study(&[
        "--quick",
        "--matrix",
        matrix.to_str().unwrap(),
        "--out",
        &out,
    ]);
    assert!(ok, "{text}");
    let csv = std::fs::read_to_string(dir.join("crack_study.csv")).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let lines: Vec<&str> = csv.lines().collect();
    let header = csv_fields(lines[0]);
    let rows = lines[1..].iter().map(|l| csv_fields(l)).collect();
    Table { csv, header, rows }
}

#[test]
fn the_grady_kipp_matrix_runs_at_quick_and_names_its_laws() {
    let t = quick_table("crack_study_grady_kipp.json");
    let csv = &t.csv;
    assert_eq!(t.rows.len(), 6, "{csv}");
    assert_eq!(
        t.column("damage_law"),
        [
            "grady-kipp",
            "grady-kipp",
            "kurumatani",
            "grady-kipp",
            "grady-kipp",
            "grady-kipp"
        ],
        "{csv}"
    );
    assert_eq!(t.column("flaw_seed")[1], "2", "{csv}");
    assert_eq!(t.column("synthetic_seed")[3], "1968", "{csv}");
}

#[test]
fn the_niwa_matrix_runs_at_quick_and_varies_the_reservoir_and_the_foundation() {
    let t = quick_table("crack_study_niwa.json");
    let csv = &t.csv;
    assert_eq!(t.rows.len(), 5, "{csv}");
    assert!(
        t.column("example").iter().all(|e| e == "niwa_sinusoidal"),
        "{csv}"
    );
    assert_eq!(
        t.column("reservoir_level_m"),
        ["0", "91.75", "0", "0", "91.75"],
        "{csv}"
    );
    assert_eq!(
        t.column("foundation"),
        ["wide", "flush", "flush", "flush", "wide"],
        "{csv}"
    );
    assert_eq!(
        t.column("stress_split"),
        ["spectral", "spectral", "spectral", "isotropic", "spectral"],
        "{csv}"
    );
}

/// Runs a matrix of the engineering preset under the robustness table's
/// changes with stress split `split` at `--quick`: every row has the
/// split, the record seeds are `seeds`, and rows 3 and 4 have the tensile
/// strength ±2 %. Returns its table.
fn a_split_matrix_runs_the_robustness_changes(file: &str, split: &str, seeds: &[&str]) -> Table {
    let t = quick_table(file);
    let csv = &t.csv;
    assert_eq!(t.rows.len(), seeds.len(), "{csv}");
    assert!(t.column("stress_split").iter().all(|s| s == split), "{csv}");
    assert_eq!(t.column("synthetic_seed"), seeds, "{csv}");
    let strengths: Vec<f64> = t
        .column("tensile_strength_pa")
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(strengths[3], 3_126_200.0, "{csv}");
    assert_eq!(strengths[4], 3_253_800.0, "{csv}");
    t
}

#[test]
fn the_volumetric_deviatoric_matrix_runs_at_quick_with_its_split_seeds_and_strengths() {
    a_split_matrix_runs_the_robustness_changes(
        "crack_study_voldev.json",
        "volumetric-deviatoric",
        &["1967", "1968", "1969", "1967", "1967", "1967"],
    );
}

#[test]
fn the_frictional_matrix_runs_at_quick_with_its_friction_seeds_and_strengths() {
    let t = a_split_matrix_runs_the_robustness_changes(
        "crack_study_friction.json",
        "frictional",
        &["1967", "1968", "1969", "1967", "1967"],
    );
    assert!(t.column("friction").iter().all(|f| f == "0.7"), "{}", t.csv);
}

#[test]
fn the_interface_matrix_runs_at_quick_with_its_strengths_and_seeds() {
    let t = quick_table("crack_study_interface.json");
    let csv = &t.csv;
    assert_eq!(t.rows.len(), 4, "{csv}");
    assert_eq!(
        t.column("interface_strength"),
        ["0.5", "0.5", "0.5", "0.3"],
        "{csv}"
    );
    assert_eq!(
        t.column("synthetic_seed"),
        ["1967", "1968", "1969", "1967"],
        "{csv}"
    );
    assert!(t.column("foundation").iter().all(|f| f == "wide"), "{csv}");
}

#[test]
fn the_flush_matrix_runs_the_engineering_preset_at_quick_on_the_flush_block() {
    let t = quick_table("crack_study_flush.json");
    let csv = &t.csv;
    assert_eq!(t.rows.len(), 3, "{csv}");
    assert!(t.column("foundation").iter().all(|f| f == "flush"), "{csv}");
    assert!(
        t.column("reservoir_level_m").iter().all(|l| l == "91.75"),
        "{csv}"
    );
    assert_eq!(
        t.column("synthetic_seed"),
        ["1967", "1968", "1969"],
        "{csv}"
    );
}

#[test]
fn the_lattice_matrix_runs_at_quick_with_its_rotations_and_seeds() {
    let t = quick_table("crack_study_lattice.json");
    let csv = &t.csv;
    assert_eq!(t.rows.len(), 6, "{csv}");
    assert_eq!(
        t.column("lattice_rotation_deg"),
        ["30", "30", "30", "15", "15", "15"],
        "{csv}"
    );
    assert_eq!(
        t.column("synthetic_seed"),
        ["1967", "1968", "1969", "1967", "1968", "1969"],
        "{csv}"
    );
    assert!(t.column("foundation").iter().all(|f| f == "wide"), "{csv}");
}
