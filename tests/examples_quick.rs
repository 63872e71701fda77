//! The examples' `--quick` runs finish and write every file they promise.
//! `cargo test` builds the examples next to the test binaries; this test
//! runs them from there.

use std::path::PathBuf;
use std::process::Command;

fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe
        .parent()
        .and_then(|d| d.parent())
        .unwrap()
        .join("examples");
    let path = dir.join(name);
    assert!(
        path.exists(),
        "{} is not built: run `cargo test --release` (which builds the examples) or `cargo build --release --examples` first",
        path.display()
    );
    path
}

fn run_quick(name: &str, expected: &[&str]) -> String {
    let out = std::env::temp_dir().join(format!("sph_quick_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let summary = run_in(name, &out, &[], expected);
    std::fs::remove_dir_all(&out).ok();
    summary
}

fn run_in(name: &str, out: &std::path::Path, extra: &[&str], expected: &[&str]) -> String {
    let result = Command::new(example(name))
        .args(["--quick", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&result.stdout).to_string();
    assert!(
        result.status.success(),
        "{name} --quick failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&result.stderr)
    );
    // Progress on a stderr that is not a terminal is plain lines, not
    // redraws.
    assert!(
        !result.stderr.contains(&b'\r'),
        "{name} redrew a progress line into a pipe"
    );
    for f in expected {
        let p = out.join(f);
        let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{name} did not write {}", p.display());
    }
    std::fs::read_to_string(out.join("summary.json")).unwrap_or_default()
}

#[test]
fn dam_examples_write_everything() {
    let files = [
        "summary.json",
        "dam.pvd",
        "dam_00000.vtu",
        "damage.png",
        "max_principal_stress.png",
        "min_principal_stress.png",
        "crest_and_base.csv",
        "crest_displacement.png",
        "base_acceleration.png",
    ];
    let keys = [
        "\"particles\"",
        "\"steps\"",
        "\"dt_s\"",
        "\"wall_time_s\"",
        "\"synthetic_record\"",
        "\"first_damage_time_s\"",
        "\"first_damage_xy_m\"",
        "\"neck_crack_length_m\"",
        "\"base_crack_length_m\"",
        "\"max_damage\"",
        "\"config\"",
    ];
    let koyna = run_quick("koyna_earthquake", &files);
    let niwa = run_quick("niwa_sinusoidal", &files);
    for k in keys {
        assert!(koyna.contains(k) && niwa.contains(k), "summary lacks {k}");
    }
    assert!(koyna.contains("\"synthetic_record\": true"));
    assert!(niwa.contains("\"synthetic_record\": false"));
}

#[test]
fn validation_examples_write_everything() {
    let plate = run_quick(
        "oscillating_plate",
        &["summary.json", "tip.csv", "tip.png", "tip.svg", "plate.pvd"],
    );
    for k in [
        "\"formulation\"",
        "\"particles\"",
        "\"steps\"",
        "\"wall_time_s\"",
        "\"period_s\"",
        "\"analytical_period_s\"",
        "\"relative_error\"",
    ] {
        assert!(plate.contains(k), "plate summary lacks {k}");
    }
    run_quick(
        "notched_plate",
        &[
            "summary.json",
            "damage.png",
            "damage.svg",
            "crack_bonds.csv",
            "history.csv",
            "plate.pvd",
        ],
    );
    run_quick(
        "fracture_energy",
        &[
            "summary.json",
            "softening.png",
            "energy_ratio.png",
            "energy_ratio.svg",
        ],
    );
}

#[test]
fn stability_map_writes_its_tables_and_chart() {
    run_quick(
        "stability_map",
        &[
            "stability_map.csv",
            "critical_step.csv",
            "critical_step.png",
            "critical_step.svg",
        ],
    );
}

#[test]
fn accuracy_vs_speed_writes_its_table_and_charts() {
    run_quick(
        "accuracy_vs_speed",
        &[
            "accuracy_vs_speed.csv",
            "plate_error_vs_time.png",
            "plate_error_vs_time.svg",
            "dam_error_vs_time.png",
            "dam_error_vs_time.svg",
        ],
    );
}

#[test]
fn dam_example_resumes_from_its_checkpoint_and_reads_its_config() {
    let out = std::env::temp_dir().join(format!("sph_quick_resume_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let whole = run_in(
        "niwa_sinusoidal",
        &out,
        &["--checkpoint-every", "1000"],
        &["checkpoint.json", "checkpoint_run.json"],
    );
    let resumed = run_in("niwa_sinusoidal", &out, &["--resume"], &["dam_resumed.pvd"]);
    let field = |s: &str, key: &str| -> String {
        let i = s.find(key).unwrap();
        s[i..].lines().next().unwrap().to_string()
    };
    // The resumed run ends where the whole one did.
    for key in [
        "\"steps\"",
        "\"peak_crest_displacement_m\"",
        "\"max_damage\"",
    ] {
        assert_eq!(field(&whole, key), field(&resumed, key), "{key}");
    }
    // The configuration in the summary runs again with --config.
    let v: serde_json::Value = serde_json::from_str(&whole).unwrap();
    let cfg = out.join("config.json");
    std::fs::write(&cfg, serde_json::to_string_pretty(&v["config"]).unwrap()).unwrap();
    let out2 = out.join("again");
    let again = run_in(
        "niwa_sinusoidal",
        &out2,
        &["--config", cfg.to_str().unwrap()],
        &["summary.json"],
    );
    assert_eq!(field(&whole, "\"steps\""), field(&again, "\"steps\""));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn command_lines_are_checked() {
    let all = [
        "accuracy_vs_speed",
        "fracture_energy",
        "koyna_earthquake",
        "koyna_scene",
        "niwa_sinusoidal",
        "notched_plate",
        "oscillating_plate",
        "stability_map",
    ];
    for name in all {
        let help = Command::new(example(name)).arg("--help").output().unwrap();
        let text = String::from_utf8_lossy(&help.stdout);
        assert!(help.status.success(), "{name} --help failed");
        assert!(
            text.contains("Usage:") && text.contains("--"),
            "{name} --help: {text}"
        );
    }
    let refused = |name: &str, args: &[&str], says: &str| {
        let r = Command::new(example(name)).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "{name} {args:?} was accepted");
        assert!(err.contains(says), "{name} {args:?}: {err}");
    };
    // A flag the example does not use.
    refused("niwa_sinusoidal", &["--record-h", "x.AT2"], "--record-h");
    refused("oscillating_plate", &["--dx", "1"], "--dx");
    // A value that is itself a flag: no folder named `--quick`.
    let dir = std::env::temp_dir().join(format!("sph_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let r = Command::new(example("koyna_earthquake"))
        .current_dir(&dir)
        .args(["--out", "--quick"])
        .output()
        .unwrap();
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("a value is required for '--out"));
    assert!(!dir.join("--quick").exists());
    std::fs::remove_dir_all(&dir).ok();
    // A value of the wrong kind or outside the choices.
    refused("koyna_earthquake", &["--dx", "half"], "--dx");
    refused("koyna_earthquake", &["--dt", "tiny"], "possible values");
}
