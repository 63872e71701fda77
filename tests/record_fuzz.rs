//! Record readers against hostile files: the inputs that crashed or hung
//! the process before (an `NPTS` far larger than the data, a time step of
//! 1e-25 s, a CSV resampled at 1e-12 s over 100 s, values whose baseline
//! correction overflows), text encodings a header may come in, and a
//! mutation fuzz test: a few thousand mutated `.AT2` and CSV files, from a
//! fixed seed, through the public readers. None may panic, and a record
//! that is returned must be finite everywhere.

use sph_fracture::excitation::{Record, MAX_RESAMPLING};
use sph_fracture::glam::DVec2;
use sph_fracture::loads::PrescribedMotion;

const HEADER: &str = "PEER NGA STRONG MOTION DATABASE RECORD\nKOYNA 12/10/67, KOYNA DAM, LONG\n\
                      ACCELERATION TIME SERIES IN UNITS OF G\n";

fn at2(npts: &str, dt: &str, values: &[f64]) -> String {
    let mut s = format!("{HEADER}NPTS=  {npts}, DT=   {dt} SEC\n");
    for chunk in values.chunks(5) {
        for v in chunk {
            s += &format!("{v:15.7E}");
        }
        s += "\n";
    }
    s
}

fn signal(n: usize) -> Vec<f64> {
    (0..n).map(|k| 0.2 * (0.37 * k as f64).sin()).collect()
}

fn csv(rows: &[(f64, f64)]) -> String {
    let mut s = String::from("time_s,acc_g\n");
    for (t, a) in rows {
        s += &format!("{t},{a}\n");
    }
    s
}

/// Whether a record is finite at the times a run would ask for.
fn finite_everywhere(r: &Record) -> bool {
    let n = r.samples().len();
    let span = r.dt() * n as f64;
    r.samples().iter().all(|a| a.is_finite())
        && (0..=64).all(|k| {
            let t = span * k as f64 / 60.0;
            r.displacement(t).is_finite()
                && r.velocity(t).is_finite()
                && r.acceleration(t).is_finite()
        })
}

#[test]
fn a_header_announcing_more_samples_than_the_file_holds_is_refused() {
    // An `NPTS` of 10^15 used to reserve 8 PB before reading a sample.
    let text = at2("1000000000000000", ".0050", &signal(20));
    let e = Record::parse_at2("huge.at2", text.as_bytes(), DVec2::X).unwrap_err();
    assert!(e.to_string().contains("huge.at2"), "{e}");
    assert!(e.to_string().contains("NPTS"), "{e}");
}

#[test]
fn a_tiny_step_is_refused_not_a_panic() {
    // DT = 1e-100 s: its baseline correction is not finite (it came back
    // as all NaN, "peak 0.000 g").
    let text = at2("20", "1E-100", &signal(20));
    let e = Record::parse_at2("tiny.at2", text.as_bytes(), DVec2::X).unwrap_err();
    assert!(e.to_string().contains("not finite"), "{e}");
    // DT = 1e-25 s corrects, and answers at any time, however far past
    // the end (the lookup index overflowed and panicked).
    let text = at2("20", "1E-25", &signal(20));
    let r = Record::parse_at2("small.at2", text.as_bytes(), DVec2::X).unwrap();
    for t in [1e-3, 1e30, f64::MAX] {
        assert!(r.acceleration(t).is_finite(), "t = {t}");
        assert_eq!(r.acceleration(t), DVec2::ZERO, "after the end, t = {t}");
    }
}

#[test]
fn resampling_a_csv_at_a_tiny_step_is_refused_before_allocating() {
    // One step of 1e-12 s in 100 s: 10^14 samples (800 TB) before.
    let mut rows: Vec<(f64, f64)> = (0..=100).map(|k| (k as f64, 0.01)).collect();
    rows.insert(1, (1e-12, 0.02));
    let e = Record::parse_two_column("fine.csv", csv(&rows).as_bytes(), DVec2::X).unwrap_err();
    let m = e.to_string();
    assert!(m.contains("fine.csv") && m.contains("resampl"), "{m}");
    assert!(m.contains(&MAX_RESAMPLING.to_string()), "{m}");
    // Resampling that adds a few samples is still done.
    let rows = [
        (0.0, 0.0),
        (0.01, 0.1),
        (0.02, 0.0),
        (0.04, -0.1),
        (0.06, 0.0),
    ];
    let r = Record::parse_two_column("ok.csv", csv(&rows).as_bytes(), DVec2::X).unwrap();
    assert_eq!(r.samples().len(), 7);
}

#[test]
fn values_too_large_for_an_acceleration_are_refused() {
    let mut v = signal(20);
    v[7] = 1e308; // finite in g, infinite in m/s²
    let e = Record::parse_at2("big.at2", at2("20", ".01", &v).as_bytes(), DVec2::X).unwrap_err();
    assert!(e.to_string().contains("big.at2"), "{e}");
    let mut v = signal(20);
    v[3] = 1e200; // finite in m/s², its double integral overflows
    let e = Record::parse_at2("wide.at2", at2("20", "1E+120", &v).as_bytes(), DVec2::X);
    assert!(e.is_err());
}

#[test]
fn a_byte_order_mark_and_latin1_headers_are_read() {
    let text = at2("20", ".0100", &signal(20));
    let plain = Record::parse_at2("a.at2", text.as_bytes(), DVec2::X).unwrap();
    let mut bom = vec![0xEF, 0xBB, 0xBF];
    bom.extend_from_slice(text.as_bytes());
    let with_bom = Record::parse_at2("a.at2", &bom, DVec2::X).unwrap();
    assert_eq!(plain.samples(), with_bom.samples());
    // "KOYNA, MAHARASHTRA — São" in Latin-1: byte 0xE3 alone is not UTF-8.
    let latin1: Vec<u8> = text
        .replacen("KOYNA DAM", "S\u{e3}o KOYNA", 1)
        .chars()
        .map(|c| c as u32 as u8)
        .collect();
    assert!(std::str::from_utf8(&latin1).is_err());
    let l = Record::parse_at2("a.at2", &latin1, DVec2::X).unwrap();
    assert_eq!(plain.samples(), l.samples());
    // The same for a CSV with a BOM before its header.
    let rows: Vec<(f64, f64)> = (0..10).map(|k| (0.01 * k as f64, 0.1)).collect();
    let mut c = vec![0xEF, 0xBB, 0xBF];
    c.extend_from_slice(csv(&rows).as_bytes());
    assert_eq!(
        Record::parse_two_column("b.csv", &c, DVec2::X)
            .unwrap()
            .samples()
            .len(),
        10
    );
}

/// xorshift64*: a fixed, dependency-free stream of mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Tokens that have broken readers: extremes, non-numbers, separators.
const TOKENS: [&str; 16] = [
    "1E-25",
    "1e308",
    "-1e308",
    "NaN",
    "inf",
    "-0",
    "0",
    "1E+300",
    "NPTS=",
    "DT=",
    ",",
    "\n",
    "99999999999999999999",
    "\u{feff}",
    "\u{e9}",
    "5e-324",
];

fn mutate(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(b.len() + 1);
        match rng.below(6) {
            0 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                b[i] = rng.next() as u8;
            }
            1 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                b.splice(at..at, t.iter().copied());
            }
            2 => {
                let end = (at + 1 + rng.below(40)).min(b.len());
                b.drain(at.min(end)..end);
            }
            3 => {
                // Replace a number-looking run with a token.
                let end = (at + 1 + rng.below(12)).min(b.len());
                let t = TOKENS[rng.below(8)].as_bytes();
                b.splice(at.min(end)..end, t.iter().copied());
            }
            4 => b.truncate(at),
            _ => {
                let end = (at + rng.below(80)).min(b.len());
                let copy: Vec<u8> = b[at.min(end)..end].to_vec();
                b.splice(at..at, copy);
            }
        }
    }
    b
}

#[test]
fn mutated_record_files_never_panic_nor_return_non_finite_records() {
    let at2_seed = at2("40", ".0050", &signal(40));
    let rows: Vec<(f64, f64)> = (0..40)
        .map(|k| (0.005 * k as f64, 0.2 * (0.37 * k as f64).sin()))
        .collect();
    let csv_seed = csv(&rows);
    let mut rng = Rng(0x5EED_1967_0000_0001);
    let (mut ok, mut refused) = ([0usize; 2], [0usize; 2]);
    const EACH: usize = 2_000;
    for case in 0..2 * EACH {
        let at2_case = case % 2 == 0;
        let seed = if at2_case { &at2_seed } else { &csv_seed };
        let bytes = mutate(&mut rng, seed.as_bytes());
        let outcome = std::panic::catch_unwind(|| {
            if at2_case {
                Record::parse_at2("fuzz.at2", &bytes, DVec2::X)
            } else {
                Record::parse_two_column("fuzz.csv", &bytes, DVec2::X)
            }
        });
        let Ok(result) = outcome else {
            panic!(
                "case {case} panicked on {:?}",
                String::from_utf8_lossy(&bytes)
            );
        };
        let k = usize::from(!at2_case);
        match result {
            Ok(r) => {
                assert!(
                    finite_everywhere(&r),
                    "case {case}: a non-finite record from {:?}",
                    String::from_utf8_lossy(&bytes)
                );
                ok[k] += 1;
            }
            Err(e) => {
                let m = e.to_string();
                assert!(
                    m.contains("fuzz."),
                    "case {case}: error without the file: {m}"
                );
                refused[k] += 1;
            }
        }
    }
    println!(
        "{EACH} mutated AT2 files: {} read, {} refused; {EACH} mutated CSV files: {} read, {} refused",
        ok[0], refused[0], ok[1], refused[1]
    );
    // The mutations must exercise both outcomes of both readers.
    for k in 0..2 {
        assert!(
            ok[k] > EACH / 20 && refused[k] > EACH / 20,
            "{ok:?} {refused:?}"
        );
    }
}
