//! The Koyna dam under the 1967 earthquake (the seed paper's §5.2): dam and
//! foundation, both components of the ground motion, 10 s. Without record
//! files it uses a synthetic accelerogram with the Koyna peaks (0.474 g
//! horizontal, 0.312 g vertical), and says so in every output.
//!
//! Run: `cargo run --release --example koyna_earthquake` (`--help`).

#[path = "common/mod.rs"]
mod common;

#[path = "common/dam.rs"]
mod dam;

#[path = "common/dam_report.rs"]
mod dam_report;

#[path = "common/run_folder.rs"]
mod run_folder;

fn main() {
    common::main_with(|cli: dam::KoynaCli| dam::run(cli.config()?));
}
