//! Checkpoints: everything that evolves in a simulation, with the
//! configuration of the run it belongs to and the caller's own run state,
//! in one file guarded by a checksum.
//!
//! The file is one header line,
//! `sph-fracture checkpoint <format> fnv1a64 <checksum> <bytes>`, then the
//! body: JSON with exactly round-tripping numbers. A body whose length or
//! checksum does not match its header (a truncated or edited file) is
//! refused before it is parsed.

use super::Simulation;
use crate::error::{io_error, Error, Result};
use crate::formulation::{from_checkpoint, Formulation};
use crate::integrator::TimeIntegrator;
use crate::loads::ParticleLoads;
use crate::particles::{ParticleFlags, Particles};
use glam::DVec2;
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;
use std::io::Write;
use std::path::Path;

/// Version of the checkpoint layout.
pub const CHECKPOINT_FORMAT: u32 = 2;

/// The first word of a checkpoint file.
const MAGIC: &str = "sph-fracture checkpoint";

/// A 64-bit digest of `bytes` (FNV-1a): the checksum of a checkpoint's
/// contents, and a way to tie a checkpoint to the input files of its run
/// (a record's digest in its configuration). It detects truncation and
/// accidental edits, not deliberate forgery.
pub fn content_digest(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The first place (a dotted path) where `found` and `here` differ, with
/// both values, or `None` where they are equal.
fn first_difference(found: &Value, here: &Value, path: &str) -> Option<String> {
    let at = |key: &str| {
        if path.is_empty() {
            key.to_string()
        } else {
            format!("{path}.{key}")
        }
    };
    match (found, here) {
        (Value::Object(a), Value::Object(b)) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| {
                let (x, y) = (
                    a.get(k).unwrap_or(&Value::Null),
                    b.get(k).unwrap_or(&Value::Null),
                );
                first_difference(x, y, &at(k))
            })
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => a
            .iter()
            .zip(b)
            .enumerate()
            .find_map(|(i, (x, y))| first_difference(x, y, &at(&i.to_string()))),
        _ if found == here => None,
        _ => Some(format!(
            "`{}`: the checkpoint has {found}, this run {here}",
            if path.is_empty() { "(whole)" } else { path }
        )),
    }
}

/// What identifies the built simulation besides the caller's
/// configuration: parts, step, smoothing length, wave speed, damping,
/// gravity and particle count.
fn build_identity<F: Formulation, I: TimeIntegrator>(sim: &Simulation<F, I>) -> Value {
    let f = &sim.system.formulation;
    serde_json::json!({
        "formulation": f.name(),
        "integrator": sim.integrator.name(),
        "time_step_s": sim.dt,
        "smoothing_length_m": f.smoothing_length(),
        "wave_speed_m_s": f.wave_speed(),
        "stiffness_damping_s": f.stiffness_damping(),
        "mass_damping_per_s": sim.system.loads.mass_damping,
        "gravity_m_s2": sim.system.loads.gravity,
        "particles": sim.system.particles.len(),
    })
}

fn to_value<T: Serialize + ?Sized>(what: &str, v: &T) -> Result<Value> {
    serde_json::to_value(v).map_err(|e| Error::Io {
        path: String::new(),
        message: format!("the {what} cannot be written as JSON: {e}"),
    })
}

/// Refuses a particle state that cannot be this simulation's: the arrays
/// that never change during a run (mass, reference volume, region, flags)
/// must equal the built ones, and the rest must be valid.
fn check_particles(read: &Particles, built: &Particles) -> Result<()> {
    read.validate()
        .map_err(|e| Error::IncompatibleParts(format!("the checkpoint's particles: {e}")))?;
    if read.len() != built.len() {
        return Err(Error::IncompatibleParts(format!(
            "the checkpoint has {} particles, this simulation {}",
            read.len(),
            built.len()
        )));
    }
    let known = ParticleFlags::FIXED.union(ParticleFlags::DRIVEN);
    if let Some(i) = (0..read.len()).find(|&i| !known.contains(read.flags[i])) {
        return Err(Error::IncompatibleParts(format!(
            "the checkpoint's particle {i} has unknown flags {:?}",
            read.flags[i]
        )));
    }
    let differs = |name: &str, i: Option<usize>| match i {
        Some(i) => Err(Error::IncompatibleParts(format!(
            "the checkpoint's particle {i} has another {name} than this simulation's \
             (it was written for another scene)"
        ))),
        None => Ok(()),
    };
    let n = read.len();
    differs(
        "mass",
        (0..n).find(|&i| read.mass[i].to_bits() != built.mass[i].to_bits()),
    )?;
    differs(
        "reference volume",
        (0..n).find(|&i| read.volume[i].to_bits() != built.volume[i].to_bits()),
    )?;
    differs(
        "region",
        (0..n).find(|&i| read.region[i] != built.region[i]),
    )?;
    differs("flags", (0..n).find(|&i| read.flags[i] != built.flags[i]))
}

impl<F: Formulation, I: TimeIntegrator> Simulation<F, I> {
    /// Writes everything that evolves (particles, the formulation's state,
    /// the last accelerations, time and step count) to `path`, with the
    /// run's `configuration` (whatever shapes the state: scene, materials,
    /// loads, options; [`Self::resume`] refuses a checkpoint of another)
    /// and the caller's `run_state` (histories, counters), which
    /// [`Self::resume`] returns. [`Self::resume`] on a simulation built
    /// the same way continues bitwise.
    ///
    /// The file is written beside `path` and renamed over it once complete
    /// and flushed to disk, so a crash while writing leaves the previous
    /// checkpoint as it was.
    pub fn write_checkpoint<C, R>(
        &self,
        path: &Path,
        configuration: &C,
        run_state: &R,
    ) -> Result<()>
    where
        C: Serialize + ?Sized,
        R: Serialize + ?Sized,
    {
        let body = serde_json::json!({
            "build": build_identity(self),
            "configuration": to_value("configuration", configuration)?,
            "run_state": to_value("run state", run_state)?,
            "time": self.system.time,
            "steps": self.steps,
            "acc_valid": self.system.acc_valid,
            "acc": self.system.acc,
            "reaction": self.system.reaction,
            "released": self.system.released,
            "particles": self.system.particles,
            "state": self.system.formulation.checkpoint(),
        });
        let body = serde_json::to_string(&body).map_err(|e| io_error(path, e))?;
        let header = format!(
            "{MAGIC} {CHECKPOINT_FORMAT} fnv1a64 {:016x} {}\n",
            content_digest(body.as_bytes()),
            body.len()
        );
        let tmp = path.with_extension("partial");
        let write = || -> std::io::Result<()> {
            let mut file = std::fs::File::create(&tmp)?;
            file.write_all(header.as_bytes())?;
            file.write_all(body.as_bytes())?;
            file.sync_all()
        };
        write().map_err(|e| io_error(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| io_error(path, e))
    }

    /// Continues from a checkpoint written by [`Self::write_checkpoint`]
    /// for a simulation built the same way and a run of the same
    /// `configuration`; returns the run state stored with it.
    ///
    /// Errors (never a panic, whatever the file holds): an unreadable file;
    /// another format; a length or checksum that does not match the header;
    /// another formulation, integrator, time step, smoothing length, wave
    /// speed, damping, gravity or particle count; a configuration that
    /// differs (naming the first field that does); particles of another
    /// scene (mass, volume, region or flags); arrays of the wrong length,
    /// non-finite values, damage outside `[0, 1]`, unknown flags; a run
    /// state that does not parse as `R`. The simulation is unchanged when
    /// an error is returned.
    pub fn resume<C, R>(&mut self, path: &Path, configuration: &C) -> Result<R>
    where
        C: Serialize + ?Sized,
        R: DeserializeOwned,
    {
        let bytes = std::fs::read(path).map_err(|e| io_error(path, e))?;
        let bad =
            |m: String| Error::IncompatibleParts(format!("checkpoint `{}`: {m}", path.display()));
        let newline = bytes
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| bad("no header line: not a checkpoint of this library".into()))?;
        let header = std::str::from_utf8(&bytes[..newline])
            .map_err(|_| bad("the header line is not text".into()))?;
        let words: Vec<&str> = header.split(' ').collect();
        let expected_words = MAGIC.split(' ').count() + 4;
        if words.len() != expected_words || !header.starts_with(MAGIC) {
            return Err(bad(format!(
                "the header `{}` is not `{MAGIC} <format> fnv1a64 <checksum> <bytes>`",
                header.chars().take(80).collect::<String>()
            )));
        }
        let w = &words[words.len() - 4..];
        if w[0] != CHECKPOINT_FORMAT.to_string() {
            return Err(bad(format!(
                "format {} (this library reads format {CHECKPOINT_FORMAT})",
                w[0]
            )));
        }
        let body = &bytes[newline + 1..];
        if w[1] != "fnv1a64" || w[3] != body.len().to_string() {
            return Err(bad(format!(
                "the body holds {} bytes, the header announces {}: the file is truncated or edited",
                body.len(),
                w[3]
            )));
        }
        if w[2] != format!("{:016x}", content_digest(body)) {
            return Err(bad(
                "its checksum does not match its contents: the file is damaged or edited".into(),
            ));
        }
        let v: Value = serde_json::from_slice(body).map_err(|e| io_error(path, e))?;
        let field = |k: &str| v.get(k).cloned().unwrap_or(Value::Null);
        if let Some(d) = first_difference(&field("build"), &build_identity(self), "build") {
            return Err(bad(format!("it belongs to another simulation: {d}")));
        }
        let here = to_value("configuration", configuration)?;
        if let Some(d) = first_difference(&field("configuration"), &here, "configuration") {
            return Err(bad(format!("it belongs to another run: {d}")));
        }
        let particles: Particles = from_checkpoint(&v, "particles")?;
        // Supports released before the checkpoint are released again,
        // with the loads that held them: the checkpoint's particles are
        // free there, the freshly built ones supported.
        let released: ParticleLoads = match v.get("released") {
            None | Some(Value::Null) => ParticleLoads::new(),
            Some(_) => from_checkpoint(&v, "released")?,
        };
        released
            .check(particles.len())
            .map_err(|e| bad(format!("its released supports: {e}")))?;
        let release_now = self.system.released != released;
        let mut expected = self.system.particles.clone();
        if release_now {
            if !self.system.released.is_empty() {
                return Err(bad(
                    "it released other supports than this simulation already has".into(),
                ));
            }
            if let Some(&i) = released
                .particles
                .iter()
                .find(|&&i| i >= expected.len() || expected.flags[i].is_free())
            {
                return Err(bad(format!(
                    "it released particle {i}, which is not supported in this simulation"
                )));
            }
            for &i in &released.particles {
                expected.flags[i] = ParticleFlags::NONE;
            }
        }
        check_particles(&particles, &expected).map_err(|e| bad(e.to_string()))?;
        let acc: Vec<DVec2> = from_checkpoint(&v, "acc")?;
        let reaction: DVec2 = from_checkpoint(&v, "reaction")?;
        let time: f64 = from_checkpoint(&v, "time")?;
        let acc_valid: bool = from_checkpoint(&v, "acc_valid")?;
        let steps: u64 = from_checkpoint(&v, "steps")?;
        if acc.len() != particles.len() || !acc.iter().all(|a| a.is_finite()) {
            return Err(bad(format!(
                "{} accelerations for {} particles, or a non-finite one",
                acc.len(),
                particles.len()
            )));
        }
        if !(time.is_finite() && time >= 0.0 && reaction.is_finite()) {
            return Err(bad(format!(
                "time {time} s and base reaction {reaction:?} N/m must be finite (time ≥ 0)"
            )));
        }
        let run_state: R = from_checkpoint(&v, "run_state")?;
        // Last, as it changes the formulation's state (which it checks
        // first): nothing above has changed the simulation.
        self.system
            .formulation
            .restore_checkpoint(&field("state"))
            .map_err(|e| bad(e.to_string()))?;
        self.system.particles = particles;
        if release_now {
            self.system.hold_released(&released);
        }
        self.system.acc = acc;
        self.system.reaction = reaction;
        self.system.time = time;
        self.system.acc_valid = acc_valid;
        self.steps = steps;
        Ok(run_state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_difference_names_the_path() {
        let a = serde_json::json!({"scene": {"dx": 0.5, "h": [1, 2]}, "seed": 1});
        let b = serde_json::json!({"scene": {"dx": 0.5, "h": [1, 3]}, "seed": 2});
        let d = first_difference(&a, &b, "configuration").unwrap();
        assert!(d.starts_with("`configuration.scene.h.1`"), "{d}");
        assert!(first_difference(&a, &a, "").is_none());
        let c = serde_json::json!({"scene": {"dx": 0.5}});
        let d = first_difference(&a, &c, "").unwrap();
        assert!(d.contains("scene.h"), "{d}");
    }

    #[test]
    fn checksum_is_fnv1a() {
        // The published FNV-1a test vectors.
        assert_eq!(content_digest(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(content_digest(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
