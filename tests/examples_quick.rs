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
    let keys = [
        keys.as_slice(),
        &["\"completed\": true", "\"peak_crest_horizontal_m\""],
    ]
    .concat();
    let koyna = run_quick("koyna_earthquake", &files);
    let niwa = run_quick("niwa_sinusoidal", &files);
    for k in keys {
        assert!(koyna.contains(k) && niwa.contains(k), "summary lacks {k}");
    }
    assert!(koyna.contains("\"synthetic_record\": true"));
    assert!(niwa.contains("\"synthetic_record\": false"));
    for (name, summary) in [("koyna_earthquake", &koyna), ("niwa_sinusoidal", &niwa)] {
        let v: serde_json::Value = serde_json::from_str(summary).unwrap();
        seed_preset_is_unchanged(name, &v);
        // The crack measures and the standing verdict; a measure that does
        // not apply (no crack in 0.3 s) is null, not 0.
        assert_eq!(v["dam_standing"], true, "{name}");
        assert_eq!(v["dam_particles_displaced"], 0, "{name}");
        assert_eq!(v["overlapping_dam_particles"], 0, "{name}");
        assert_eq!(v["neck_cut_through"], false, "{name}");
        for k in [
            "neck_crack_downstream_y_m",
            "neck_crack_upstream_y_m",
            "base_crack_start_x_m",
            "base_crack_interface_length_m",
            "base_crack_downstream_y_m",
            "vertical_split_depth_m",
            "base_reaction_over_water_force",
        ] {
            assert!(v[k].is_null(), "{name}: {k} = {}", v[k]);
        }
        assert!(v["largest_dam_displacement_m"].as_f64().unwrap() < 0.1);
        assert_eq!(v["broken_bond_directions"]["deg_0"], 0);
        assert_eq!(v["options"]["bond_rule"], "max");
        assert_eq!(v["options"]["stress_split"], "isotropic");
    }
}

#[test]
fn the_engineering_preset_runs_in_both_dam_examples() {
    for name in ["koyna_earthquake", "niwa_sinusoidal"] {
        let out = std::env::temp_dir().join(format!("sph_preset_{name}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let summary = run_in(name, &out, &["--preset", "engineering"], &["summary.json"]);
        let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
        assert_eq!(v["completed"], true, "{name}");
        for (key, value) in [
            ("stress_split", "spectral"),
            ("bond_rule", "tensile"),
            ("tensile_break_multiple", "10"),
            ("equivalent_strain", "modified-von-mises"),
            ("plane", "strain"),
            ("reservoir_level_m", "91.75"),
            ("westergaard", "false"),
            ("uplift", "false"),
            ("foundation", "wide"),
            ("time_step", "stable"),
        ] {
            assert_eq!(v["options"][key], value, "{name}: {key}");
        }
        // A flag changes the preset.
        let summary = run_in(
            name,
            &out,
            &[
                "--preset",
                "engineering",
                "--bond-rule",
                "max",
                "--overwrite",
            ],
            &["summary.json"],
        );
        let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
        assert_eq!(v["options"]["bond_rule"], "max", "{name}");
        assert_eq!(v["options"]["stress_split"], "spectral", "{name}");
        // A preset and a whole configuration do not mix.
        let cfg = out.join("summary.json");
        let e = run_failing(
            name,
            &out,
            &["--preset", "seed", "--config", cfg.to_str().unwrap()],
        );
        assert!(e.contains("--config"), "{e}");
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
fn the_damage_laws_are_chosen_and_reported_in_both_dam_examples() {
    let gk = [
        "--damage-law",
        "grady-kipp",
        "--stress-split",
        "spectral",
        "--flaw-seed",
        "7",
        "--tensile-strength",
        "1.5e6",
    ];
    for name in ["koyna_earthquake", "niwa_sinusoidal"] {
        let out = std::env::temp_dir().join(format!("sph_laws_{name}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let summary = run_in(name, &out, &gk, &["summary.json"]);
        let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
        assert_eq!(v["completed"], true, "{name}");
        assert_eq!(v["options"]["damage_law"], "grady-kipp", "{name}");
        assert_eq!(v["options"]["flaw_seed"], "7", "{name}");
        assert_eq!(v["options"]["weibull_m"], "9", "{name}");
        let law = &v["config"]["scene"]["model"]["damage_law"]["GradyKipp"];
        assert_eq!(law["flaw_seed"], 7, "{name}: {law}");
        if name == "niwa_sinusoidal" {
            // The weakened concrete cracks under the 0.3 s of shaking.
            let d = v["max_damage"].as_f64().unwrap();
            assert!(d > 0.5, "{name}: max damage {d}");
        }
        // The configuration it wrote runs the same law again.
        let cfg = out.join("summary.json");
        let again = run_in(
            name,
            &out,
            &["--config", cfg.to_str().unwrap(), "--overwrite"],
            &["summary.json"],
        );
        let a: serde_json::Value = serde_json::from_str(&again).unwrap();
        assert_eq!(a["max_damage"], v["max_damage"], "{name}");
        // The law needs tension-only degradation; its seed needs the law;
        // Oliver's law refuses a band wider than 2 ℓ_ch.
        let e = run_failing(name, &out, &["--damage-law", "grady-kipp", "--overwrite"]);
        assert!(e.contains("--stress-split spectral"), "{e}");
        let e = run_failing(name, &out, &["--flaw-seed", "3", "--overwrite"]);
        assert!(e.contains("--damage-law grady-kipp"), "{e}");
        let e = run_failing(name, &out, &["--damage-law", "oliver", "--overwrite"]);
        assert!(e.contains("snaps back"), "{e}");
        std::fs::remove_dir_all(&out).ok();
    }
}

/// The `--quick` summary of the seed preset, key by key, against the one
/// the version before the model options wrote (`tests/fixtures`): every
/// key it had, apart from the wall time and the configuration (which
/// names the output folder), holds the same value to the bit.
fn seed_preset_is_unchanged(name: &str, summary: &serde_json::Value) {
    let path = format!(
        "{}/tests/fixtures/{name}_quick_summary.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let fixture: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let keys = fixture.as_object().unwrap();
    assert!(keys.len() > 20, "{path} holds {} keys", keys.len());
    for (k, before) in keys {
        assert_eq!(&summary[k], before, "{name}: `{k}` changed");
    }
}

#[test]
fn the_model_options_run_and_are_reported() {
    // Every model option of both dam examples, in one --quick run each.
    let options = [
        ("stress_split", "--stress-split", "spectral"),
        ("bond_rule", "--bond-rule", "tensile"),
        ("equivalent_strain", "--equivalent-strain", "rankine"),
        ("plane", "--plane", "stress"),
    ];
    let mut args: Vec<&str> = options.iter().flat_map(|(_, f, v)| [*f, *v]).collect();
    args.extend(["--lattice-jitter", "0.1", "--lattice-rotation", "30"]);
    args.extend(["--reservoir", "91.75", "--westergaard", "--uplift"]);
    args.extend(["--contact", "0.9"]);
    for name in ["koyna_earthquake", "niwa_sinusoidal"] {
        let out = std::env::temp_dir().join(format!("sph_options_{name}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let summary = run_in(name, &out, &args, &["summary.json"]);
        std::fs::remove_dir_all(&out).ok();
        let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
        assert_eq!(v["completed"], true, "{name}");
        for (key, _, value) in options {
            assert_eq!(v["options"][key], value, "{name}: {key}");
        }
        let model = &v["config"]["scene"]["model"];
        assert_eq!(model["stress_split"], "Spectral", "{name}: {model}");
        assert_eq!(model["bond_rule"]["Tensile"]["break_multiple"], 10.0);
        assert_eq!(model["equivalent_strain"], "Rankine", "{name}: {model}");
        assert_eq!(model["plane"], "Stress", "{name}: {model}");
        assert_eq!(v["options"]["tensile_break_multiple"], "10");
        assert_eq!(v["options"]["lattice_jitter"], "0.1");
        assert_eq!(v["config"]["scene"]["lattice_jitter"], 0.1);
        assert_eq!(v["options"]["lattice_rotation_deg"], "30");
        assert_eq!(v["options"]["reservoir_level_m"], "91.75");
        assert_eq!(v["options"]["westergaard"], "true");
        assert_eq!(v["options"]["uplift"], "true");
        assert_eq!(v["options"]["contact"], "0.9");
        assert_eq!(v["options"]["foundation"], "flush");
        assert_eq!(v["options"]["interface_strength"], "1");
        assert!(v["config"]["scene"].get("interface_strength").is_none());
        assert_eq!(v["config"]["scene"]["reservoir"]["level"], 91.75);
        // The static state carries the water's force to the base.
        let w = v["base_reaction_over_water_force"].as_f64().unwrap();
        assert!((w - 1.0).abs() < 0.01, "{name}: reaction / water force {w}");
    }
    // The dam on a rigid base holds its water too, and its base
    // acceleration is the record's.
    let out = std::env::temp_dir().join(format!("sph_rigid_base_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let rigid = [
        "--foundation",
        "rigid",
        "--reservoir",
        "91.75",
        "--uplift",
        "--interface-strength",
        "0.5",
    ];
    let summary = run_in("koyna_earthquake", &out, &rigid, &["summary.json"]);
    let csv = std::fs::read_to_string(out.join("crest_and_base.csv")).unwrap();
    std::fs::remove_dir_all(&out).ok();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(v["options"]["foundation"], "rigid");
    assert_eq!(v["options"]["interface_strength"], "0.5");
    assert_eq!(v["config"]["scene"]["interface_strength"], 0.5);
    assert_eq!(v["foundation_particles"], 0);
    let w = v["base_reaction_over_water_force"].as_f64().unwrap();
    assert!(
        (w - 1.0).abs() < 0.01,
        "rigid base: reaction / water force {w}"
    );
    let peak_base_g = csv
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(5)?.parse::<f64>().ok())
        .fold(0.0_f64, |m, a| m.max(a.abs()));
    assert!(
        peak_base_g > 1e-3,
        "the rigid base's acceleration is flat: {peak_base_g} g"
    );
    // On the wide block with dashpots the water's load reaches the
    // released bottom; such a run cannot resume.
    let out = std::env::temp_dir().join(format!("sph_wide_block_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let wide = ["--foundation", "wide", "--reservoir", "91.75"];
    let summary = run_in("koyna_earthquake", &out, &wide, &["summary.json"]);
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(v["options"]["foundation"], "wide");
    assert_eq!(v["config"]["scene"]["foundation"]["wide"]["width"], 210.0);
    assert_eq!(v["dam_standing"], true);
    let w = v["base_reaction_over_water_force"].as_f64().unwrap();
    assert!(
        (w - 1.0).abs() < 0.01,
        "wide block: reaction / water force {w}"
    );
    // It resumes from a checkpoint written after its bottom was released,
    // and ends where the whole run did.
    let whole_crest = v["peak_crest_displacement_m"].clone();
    let with_checkpoints = [&wide[..], &["--checkpoint-every", "1000", "--overwrite"]].concat();
    run_in(
        "koyna_earthquake",
        &out,
        &with_checkpoints,
        &["checkpoint.json"],
    );
    let resumed = run_in(
        "koyna_earthquake",
        &out,
        &[&wide[..], &["--resume"]].concat(),
        &["summary.json"],
    );
    let r: serde_json::Value = serde_json::from_str(&resumed).unwrap();
    assert_eq!(r["completed"], true);
    assert_eq!(r["peak_crest_displacement_m"], whole_crest);
    std::fs::remove_dir_all(&out).ok();
    // Plane stress alone is softer than plane strain: a larger stable
    // step than the seed preset's.
    let out = std::env::temp_dir().join(format!("sph_plane_stress_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let summary = run_in(
        "koyna_earthquake",
        &out,
        &["--plane", "stress"],
        &["summary.json"],
    );
    std::fs::remove_dir_all(&out).ok();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let seed: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!(
            "{}/tests/fixtures/koyna_earthquake_quick_summary.json",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap(),
    )
    .unwrap();
    let (dt, dt_seed) = (
        v["stable_dt_limit_s"].as_f64(),
        seed["stable_dt_limit_s"].as_f64(),
    );
    assert!(dt.unwrap() > dt_seed.unwrap(), "{dt:?} vs {dt_seed:?}");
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

/// Runs `name --quick --out OUT ARGS`, expecting it to fail; returns
/// its stderr.
fn run_failing(name: &str, out: &std::path::Path, extra: &[&str]) -> String {
    let r = Command::new(example(name))
        .args(["--quick", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(!r.status.success(), "{name} {extra:?} succeeded");
    String::from_utf8_lossy(&r.stderr).to_string()
}

fn frames_in_index(out: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(out.join("dam.pvd")).unwrap();
    text.lines()
        .filter_map(|l| l.split("file=\"").nth(1))
        .map(|f| f.trim_end_matches("\"/>").to_string())
        .collect()
}

#[test]
fn dam_example_resumes_from_its_checkpoint_and_reads_its_config() {
    let out = std::env::temp_dir().join(format!("sph_quick_resume_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let whole = run_in(
        "niwa_sinusoidal",
        &out,
        &["--checkpoint-every", "1000"],
        &["checkpoint.json", "dam.pvd"],
    );
    let frames = frames_in_index(&out);
    // A checkpoint of another configuration is refused, naming the field.
    let e = run_failing(
        "niwa_sinusoidal",
        &out,
        &["--resume", "--bond-rule", "mean"],
    );
    assert!(e.contains("bond_rule"), "{e}");
    let resumed = run_in("niwa_sinusoidal", &out, &["--resume"], &["dam.pvd"]);
    let field = |s: &str, key: &str| -> String {
        let i = s.find(key).unwrap();
        s[i..].lines().next().unwrap().to_string()
    };
    // The resumed run ends where the whole one did, and its frames continue
    // the same series: the same index, no second series.
    for key in [
        "\"steps\"",
        "\"peak_crest_displacement_m\"",
        "\"max_damage\"",
        "\"completed\"",
    ] {
        assert_eq!(field(&whole, key), field(&resumed, key), "{key}");
    }
    assert_eq!(frames_in_index(&out), frames);
    assert!(whole.contains("\"completed\": true"), "{whole}");
    // The summary a run wrote is itself a configuration for --config.
    let summary = out.join("summary.json");
    let out2 = out.join("again");
    let again = run_in(
        "niwa_sinusoidal",
        &out2,
        &["--config", summary.to_str().unwrap()],
        &["summary.json"],
    );
    assert_eq!(field(&whole, "\"steps\""), field(&again, "\"steps\""));
    // A configuration with a key this version does not know is refused.
    let v: serde_json::Value = serde_json::from_str(&whole).unwrap();
    let mut cfg = v["config"].clone();
    cfg["scene"]["dx_typo"] = 0.5.into();
    let bad = out.join("bad.json");
    std::fs::write(&bad, cfg.to_string()).unwrap();
    let e = run_failing(
        "niwa_sinusoidal",
        &out.join("bad"),
        &["--config", bad.to_str().unwrap()],
    );
    assert!(e.contains("unknown field `dx_typo`"), "{e}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn dam_example_keeps_other_runs_and_reports_a_run_that_stopped() {
    let out = std::env::temp_dir().join(format!("sph_quick_folder_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    run_in("niwa_sinusoidal", &out, &[], &["summary.json"]);
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    // A second run into the same folder is refused...
    let e = run_failing("niwa_sinusoidal", &out, &[]);
    assert!(
        e.contains("another run's files") && e.contains("--overwrite"),
        "{e}"
    );
    // ...unless asked to overwrite, which deletes that run's files only.
    std::fs::write(out.join("dam_00099.vtu"), "stale frame").unwrap();
    run_in("niwa_sinusoidal", &out, &["--overwrite"], &["summary.json"]);
    assert!(
        !out.join("dam_00099.vtu").exists(),
        "a stale frame survived"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    // A frame that cannot be written stops the run at once, and the run
    // still leaves its summary, CSV and charts, saying why it stopped.
    let out3 = out.join("blocked");
    std::fs::create_dir_all(out3.join("dam_00000.vtu")).unwrap();
    let e = run_failing("niwa_sinusoidal", &out3, &[]);
    assert!(e.contains("dam_00000.vtu"), "{e}");
    let summary = std::fs::read_to_string(out3.join("summary.json")).unwrap();
    assert!(summary.contains("\"completed\": false"), "{summary}");
    assert!(summary.contains("dam_00000.vtu"), "{summary}");
    for f in ["crest_and_base.csv", "crest_displacement.png"] {
        assert!(out3.join(f).exists(), "{f} missing after an early stop");
    }
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let t = v["simulated_time_s"].as_f64().unwrap();
    assert!(
        t < 0.5 * 0.3,
        "the run went on to t = {t} s after the failed frame"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn dam_example_refuses_impossible_runs_before_starting() {
    let out = std::env::temp_dir().join(format!("sph_quick_refuse_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    for (args, says) in [
        (&["--duration", "0"][..], "duration"),
        (&["--duration", "NaN"][..], "duration"),
        (&["--duration", "1e9"][..], "--max-steps"),
        (&["--dx", "0.002"][..], "GB"),
        (&["--dx=-1"][..], "dx"),
        (&["--reservoir", "200"][..], "reservoir level"),
        (&["--westergaard"][..], "level above 0"),
        (
            &["--formulation", "updated-lagrangian", "--contact", "0.9"][..],
            "total-lagrangian option",
        ),
        (&["--contact", "5"][..], "contact_distance"),
    ] {
        let t0 = std::time::Instant::now();
        let e = run_failing("koyna_earthquake", &out, args);
        assert!(e.contains(says), "{args:?}: {e}");
        // Refused before the relaxation (which takes seconds even here).
        assert!(
            t0.elapsed().as_secs_f64() < 20.0,
            "{args:?} took {:?}",
            t0.elapsed()
        );
        assert!(
            !out.join("summary.json").exists(),
            "{args:?} wrote a summary"
        );
    }
    std::fs::remove_dir_all(&out).ok();
}

#[cfg(unix)]
#[test]
fn dam_example_interrupted_writes_what_it_did() {
    use std::io::{BufRead, BufReader};
    let out = std::env::temp_dir().join(format!("sph_quick_int_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut child = Command::new(example("niwa_sinusoidal"))
        .args(["--quick", "--duration", "30", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The handler is in place once the plan is printed.
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let first = lines.next().unwrap().unwrap();
    assert!(first.contains("study"), "{first}");
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let rest: Vec<String> = lines.map_while(|l| l.ok()).collect();
    let status = child.wait().unwrap();
    assert!(!status.success(), "an interrupted run reported success");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(
        summary.contains("\"completed\": false") && summary.contains("interrupted"),
        "{summary}\n{rest:?}"
    );
    assert!(out.join("crest_and_base.csv").exists());
    // A run that stopped early is not called standing or fallen.
    assert!(
        rest.iter().any(|l| l.contains("NOT JUDGED STANDING")),
        "{rest:?}"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[cfg(unix)]
#[test]
fn an_interrupted_dam_run_writes_a_checkpoint_and_resumes_from_it() {
    use std::io::{BufRead, BufReader, Read};
    let out = std::env::temp_dir().join(format!("sph_quick_int_ckpt_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    // Checkpoints are on (the default every 100 000 steps), but the run is
    // stopped long before the first one is due.
    let args = ["--quick", "--duration", "3", "--out"];
    let mut child = Command::new(example("niwa_sinusoidal"))
        .args(args)
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Stopped once its first progress line says the run is under way.
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "no progress line");
        if line.starts_with("niwa:") && line.contains('%') {
            break;
        }
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let mut rest = String::new();
    stderr.read_to_string(&mut rest).unwrap();
    assert!(!child.wait().unwrap().success(), "{rest}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], false, "{summary}");
    let stopped_at = summary["steps"].as_u64().unwrap();
    assert!(
        stopped_at > 0 && out.join("checkpoint.json").exists(),
        "{rest}"
    );
    // The resumed run starts at the step where the interrupted one stopped
    // and ends where an uninterrupted one does.
    let resumed = Command::new(example("niwa_sinusoidal"))
        .args(args)
        .arg(&out)
        .arg("--resume")
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&resumed.stdout);
    let err = String::from_utf8_lossy(&resumed.stderr);
    assert!(resumed.status.success(), "{said}\n{err}");
    assert!(
        said.contains(&format!("step {stopped_at}\n")),
        "resumed elsewhere than step {stopped_at}: {said}"
    );
    let whole = run_in(
        "niwa_sinusoidal",
        &out.join("whole"),
        &["--duration", "3"],
        &[],
    );
    let done: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let whole: serde_json::Value = serde_json::from_str(&whole).unwrap();
    for key in ["steps", "peak_crest_displacement_m", "completed"] {
        assert_eq!(done[key], whole[key], "{key}");
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn the_summary_counts_the_nearly_cut_particles_whose_correction_is_amplified() {
    let base = std::env::temp_dir().join(format!("sph_quick_amplified_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let amplified = |name: &str, folder: &str, args: &[&str]| -> serde_json::Value {
        let s = run_in(name, &base.join(folder), args, &["summary.json"]);
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        v["amplified_corrections"].clone()
    };
    // Undamaged: every correction is about the identity.
    assert_eq!(amplified("niwa_sinusoidal", "whole", &[]), 0);
    // Concrete three times weaker cracks at the neck within the 0.3 s,
    // and some particles there are left with nearly cut bonds.
    let out = base.join("weak");
    let r = Command::new(example("niwa_sinusoidal"))
        .args(["--quick", "--tensile-strength", "1.0e6", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success());
    let said = String::from_utf8_lossy(&r.stdout);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let n = v["amplified_corrections"].as_u64().unwrap();
    assert!(n > 0, "{v}");
    assert!(
        said.contains(&format!("{n} dam particles end nearly cut")),
        "{said}"
    );
    // The crack cuts some particles loose from the rock; the body the
    // bonds still hold moved no more than the farthest particle.
    let loose = v["detached_dam_particles"].as_u64().unwrap();
    assert!(
        loose > 0 && loose < v["dam_particles"].as_u64().unwrap() / 10,
        "{v}"
    );
    assert!(
        said.contains(&format!("DETACHED: {loose} dam particles")),
        "{said}"
    );
    let held = v["largest_attached_dam_displacement_m"].as_f64().unwrap();
    assert!(
        held <= v["largest_dam_displacement_m"].as_f64().unwrap(),
        "{v}"
    );
    let whole = std::fs::read_to_string(base.join("whole").join("summary.json")).unwrap();
    let whole: serde_json::Value = serde_json::from_str(&whole).unwrap();
    assert_eq!(whole["detached_dam_particles"], 0, "{whole}");
    // The seed's updated-Lagrangian scheme does not correct its gradients.
    let ul = ["--formulation", "updated-lagrangian"];
    assert!(amplified("koyna_earthquake", "ul", &ul).is_null());
    std::fs::remove_dir_all(&base).ok();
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
    refused(
        "niwa_sinusoidal",
        &["--interface-strength", "0", "--quick"],
        "interface_strength",
    );
}

#[test]
fn a_long_run_shows_progress_from_its_first_seconds() {
    // About 94 000 steps at 2 m, a few seconds: a plain progress line
    // (stderr is a pipe) after the first second, not only at the end.
    let out = std::env::temp_dir().join(format!("sph_quick_progress_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let r = Command::new(example("niwa_sinusoidal"))
        .args(["--quick", "--duration", "10", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("niwa:")).collect();
    assert!(!lines.is_empty(), "no progress line: {err}");
    assert!(
        lines[0].contains('%') && lines[0].contains("ETA"),
        "{}",
        lines[0]
    );
    std::fs::remove_dir_all(&out).ok();
}

/// Runs the Niwa example at `--quick` with a weakened concrete and the
/// stress-split flags `split` into a scratch folder `name`: it completes,
/// cracks, reports the split `reported`, and its configuration runs the
/// same model again. Returns the first and the second `summary.json` and
/// the folder.
fn a_split_runs_and_reads_back(
    name: &str,
    split: &[&str],
    reported: &str,
) -> (serde_json::Value, serde_json::Value, PathBuf) {
    let out = std::env::temp_dir().join(format!("sph_quick_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let args = [split, &["--tensile-strength", "1.0e6"]].concat();
    let v: serde_json::Value =
        serde_json::from_str(&run_in("niwa_sinusoidal", &out, &args, &["summary.json"])).unwrap();
    assert_eq!(v["completed"], true);
    assert_eq!(v["options"]["stress_split"], reported);
    // The weakened concrete cracks under the 0.3 s of shaking.
    assert!(v["max_damage"].as_f64().unwrap() > 0.5, "{v}");
    // Its configuration runs the same model again.
    let cfg = out.join("summary.json");
    let again = run_in(
        "niwa_sinusoidal",
        &out,
        &["--config", cfg.to_str().unwrap(), "--overwrite"],
        &["summary.json"],
    );
    let a: serde_json::Value = serde_json::from_str(&again).unwrap();
    assert_eq!(a["max_damage"], v["max_damage"]);
    (v, a, out)
}

#[test]
fn the_volumetric_deviatoric_split_is_chosen_reported_and_read_back() {
    let split = ["--stress-split", "volumetric-deviatoric"];
    let (v, _, out) = a_split_runs_and_reads_back("voldev", &split, "volumetric-deviatoric");
    let model = &v["config"]["scene"]["model"];
    assert_eq!(model["stress_split"], "VolumetricDeviatoric", "{model}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn the_frictional_split_is_chosen_with_its_friction_reported_and_read_back() {
    let split = ["--stress-split", "frictional", "--friction", "0.5"];
    let (v, a, out) = a_split_runs_and_reads_back("friction", &split, "frictional");
    let model = &v["config"]["scene"]["model"];
    assert_eq!(
        model["stress_split"]["Frictional"]["friction"], 0.5,
        "{model}"
    );
    assert_eq!(v["options"]["friction"], "0.5");
    assert_eq!(a["options"]["friction"], "0.5");
    // A friction without the split is a mistake, named before the run.
    let e = run_failing(
        "niwa_sinusoidal",
        &out,
        &["--friction", "0.5", "--overwrite"],
    );
    assert!(e.contains("--stress-split frictional"), "{e}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn total_lagrangian_dam_frames_carry_the_kernel_correction_gain() {
    let out = std::env::temp_dir().join(format!("sph_quick_gain_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    run_in("koyna_earthquake", &out, &[], &["dam_00000.vtu"]);
    let frame = std::fs::read(out.join("dam_00000.vtu")).unwrap();
    std::fs::remove_dir_all(&out).ok();
    let header = String::from_utf8_lossy(&frame[..frame.len().min(4096)]).to_string();
    assert!(header.contains("Name=\"correction_gain\""), "{header}");
}
