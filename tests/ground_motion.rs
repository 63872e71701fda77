//! Ground-motion readers on small files written here, baseline correction,
//! and the synthetic record.

use glam::DVec2;
use sph_fracture::excitation::{GroundMotion, Record, Sinusoid, SyntheticRecord, SyntheticSpec, G};
use sph_fracture::loads::PrescribedMotion;
use std::path::PathBuf;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph_gm_test_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(name: &str, text: &str) -> PathBuf {
    let p = dir().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn samples(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| 0.1 * (k as f64 * 0.3).sin() * (-(k as f64) / 40.0).exp())
        .collect()
}

fn at2(header4: &str, values: &[f64]) -> String {
    let mut s = String::from("PEER NGA STRONG MOTION DATABASE RECORD\nTEST 1967, STATION, 0\nACCELERATION TIME SERIES IN UNITS OF G\n");
    s += header4;
    s += "\n";
    for chunk in values.chunks(5) {
        let line: Vec<String> = chunk.iter().map(|v| format!("{v:15.7E}")).collect();
        s += &line.join("");
        s += "\n";
    }
    s
}

#[test]
fn at2_both_header_spellings() {
    let v = samples(23);
    let new = write("new.AT2", &at2("NPTS=     23, DT=   .0050 SEC", &v));
    let old = write("old.AT2", &at2("     23    0.0050    NPTS, DT", &v));
    let a = Record::read_at2(&new, DVec2::X).unwrap();
    let b = Record::read_at2(&old, DVec2::X).unwrap();
    assert_eq!(a.dt(), 0.005);
    assert_eq!(a.samples().len(), 23);
    assert_eq!(a.samples(), b.samples());
    assert!(!a.is_synthetic() && a.describe().contains("new.AT2"));
}

#[test]
fn malformed_at2_names_file_and_line() {
    let v = samples(12);
    let p = write("short.AT2", &at2("NPTS=     13, DT=   .0050 SEC", &v));
    let e = Record::read_at2(&p, DVec2::X).unwrap_err().to_string();
    assert!(
        e.contains("short.AT2") && e.contains("NPTS = 13") && e.contains("12"),
        "{e}"
    );
    let mut text = at2("NPTS=     12, DT=   .0050 SEC", &v);
    text = text.replacen("E-", "Q-", 1);
    let p = write("bad.AT2", &text);
    let e = Record::read_at2(&p, DVec2::X).unwrap_err().to_string();
    assert!(e.contains("bad.AT2") && e.contains("line 5"), "{e}");
    let p = write("nohead.AT2", &at2("no count here", &v));
    let e = Record::read_at2(&p, DVec2::X).unwrap_err().to_string();
    assert!(e.contains("line 4") && e.contains("NPTS"), "{e}");
    let e = Record::read_at2(&dir().join("missing.AT2"), DVec2::X)
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.AT2"), "{e}");
}

#[test]
fn two_column_files_with_comments_header_and_resampling() {
    let p = write(
        "rec.csv",
        "# Koyna-like test record\ntime_s,acc_g\n0.00,0.0\n0.01,0.1\n0.02,-0.2\n0.04,0.2\n",
    );
    let r = Record::read_two_column(&p, DVec2::Y).unwrap();
    assert!((r.dt() - 0.01).abs() < 1e-15);
    assert_eq!(r.samples().len(), 5); // 0.03 s is interpolated
    let p = write("ws.txt", "0 0\n0.5 1e-2\n1.0 0\n");
    assert_eq!(
        Record::read_two_column(&p, DVec2::X)
            .unwrap()
            .samples()
            .len(),
        3
    );
    let p = write("back.csv", "0,0\n0.01,0.1\n0.01,0.2\n");
    let e = Record::read_two_column(&p, DVec2::X)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("back.csv") && e.contains("line 3") && e.contains("increase"),
        "{e}"
    );
    let p = write("three.csv", "0,0,1\n");
    let e = Record::read_two_column(&p, DVec2::X)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 1") && e.contains("2 columns"), "{e}");
}

#[test]
fn baseline_correction_brings_the_ground_back_to_rest() {
    // A record with a deliberate offset: uncorrected, it would drift.
    let acc: Vec<f64> = samples(2000).iter().map(|a| (a + 0.01) * G).collect();
    let r = Record::from_samples("offset", 0.005, acc, DVec2::X).unwrap();
    let (v, u) = r.final_velocity_displacement();
    let t = 0.005 * 1999.0;
    let v_scale = r.peak_acceleration() * t;
    assert!(
        v.abs() < 1e-12 * v_scale && u.abs() < 1e-12 * v_scale * t,
        "{v} {u}"
    );
    // Velocity and acceleration are the derivatives of what the base follows.
    let e = 1e-6;
    for t in [0.3, 2.0, 7.77] {
        let dv = (r.displacement(t + e) - r.displacement(t - e)) / (2.0 * e);
        let da = (r.velocity(t + e) - r.velocity(t - e)) / (2.0 * e);
        assert!((dv - r.velocity(t)).length() < 1e-6);
        assert!((da - r.acceleration(t)).length() < 1e-4 * r.peak_acceleration());
    }
}

#[test]
fn synthetic_koyna_record_reaches_its_peaks_and_is_reproducible() {
    let a = SyntheticRecord::koyna_1967(1967).unwrap();
    let b = SyntheticRecord::koyna_1967(1967).unwrap();
    let c = SyntheticRecord::koyna_1967(7).unwrap();
    assert!((a.horizontal.peak_acceleration() / G - 0.474).abs() < 1e-12);
    assert!((a.vertical.peak_acceleration() / G - 0.312).abs() < 1e-12);
    assert_eq!(a.horizontal.samples(), b.horizontal.samples());
    assert_ne!(a.horizontal.samples(), c.horizontal.samples());
    assert!((a.duration() - 10.0).abs() < 1e-12);
    assert!(a.is_synthetic() && a.describe().contains("SYNTHETIC"));
    // Horizontal along x, vertical along y.
    let t = 4.0;
    assert_eq!(a.horizontal.acceleration(t).y, 0.0);
    assert_eq!(a.vertical.acceleration(t).x, 0.0);
    let (v, u) = a.horizontal.final_velocity_displacement();
    assert!(v.abs() < 1e-9 && u.abs() < 1e-9, "{v} {u}");
    // The strong phase is inside the envelope's plateau.
    let strong: f64 = a.horizontal.samples()[300..1100]
        .iter()
        .map(|x| x * x)
        .sum();
    let tail: f64 = a.horizontal.samples()[1900..].iter().map(|x| x * x).sum();
    assert!(strong > 20.0 * tail);
    let bad = SyntheticSpec {
        t2: 20.0,
        ..SyntheticSpec::firm_ground(0.3, 10.0, 1)
    };
    assert!(bad.generate(DVec2::X).is_err());
}

#[test]
fn sinusoid_presets() {
    let s = Sinusoid::niwa();
    assert!((s.acceleration(0.075).x / G - 0.1).abs() < 1e-12);
    assert_eq!(s.acceleration(10.5), DVec2::ZERO);
    assert!(s.describe().contains("0.100 g") && !s.is_synthetic());
}
