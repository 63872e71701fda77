//! The Koyna dam studies of the seed paper, shared by `niwa_sinusoidal`
//! and `koyna_earthquake`: scene, loads, run, pictures and summary.

#![allow(dead_code)]

use crate::common::{write_fracture_frame, Progress};
use crate::dam_report::{print_summary, write_report, HistoryRow, RunRecord};
use crate::run_folder::{self, FolderUse};

#[path = "dam_config.rs"]
mod config;
#[allow(unused_imports)]
pub use config::{DamConfig, KoynaCli, Launch, NiwaCli, Study};
use glam::DVec2;
use serde::{Deserialize, Serialize};
use sph_fracture::damage::{DamageLaw, GradyKipp, Kurumatani, LocalStrength, Oliver, StressSplit};
use sph_fracture::excitation::{GroundMotion, Record, Sinusoid, SyntheticRecord, TwoComponent};
use sph_fracture::formulation::{FormulationSpec, TotalLagrangian, UpdatedLagrangian};
use sph_fracture::integrator::{Leapfrog, TimeStep};
use sph_fracture::kernel::{CubicSpline, Dimension};
use sph_fracture::loads::PrescribedMotion;
use sph_fracture::material::LinearElastic;
use sph_fracture::neighbour::CellGrid;
use sph_fracture::output::PvdSeries;
use sph_fracture::prelude::*;
use sph_fracture::scenes::{DamDamageLaw, Foundation, KoynaDam, DAM, FOUNDATION};
use sph_fracture::simulation::{content_digest, DEFAULT_CRITICAL_DAMAGE};
use sph_fracture::{Simulation, SimulationBuilder};
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    /// The static horizontal reaction over the water force (with water).
    #[serde(default)]
    water_reaction: Option<f64>,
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

/// A configuration as JSON without the keys that say where and how often
/// a run writes (output folder, frame count, checkpoint interval): what
/// is left shapes the run's state.
pub fn without_output_keys(mut config: serde_json::Value) -> serde_json::Value {
    if let Some(o) = config.as_object_mut() {
        for k in ["out", "frames", "checkpoint_every"] {
            o.remove(k);
        }
    }
    config
}

/// The configuration a checkpoint must match: everything that shapes the
/// state (not the output folder, frame count or checkpoint interval), with
/// a digest of each record file's contents.
fn checkpoint_identity(cfg: &DamConfig) -> Result<serde_json::Value, Box<dyn std::error::Error>> {
    let mut v = without_output_keys(serde_json::to_value(cfg)?);
    if let Some(o) = v.as_object_mut() {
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
    let k = &cfg.scene;
    let model = k.model;
    let measure = model.equivalent_strain;
    match model.damage_law {
        DamDamageLaw::Kurumatani => {
            let law = Kurumatani::new(k.concrete)?.with_equivalent_strain(measure);
            run_with(cfg, law, launch)
        }
        DamDamageLaw::Oliver => {
            let law = Oliver::new(k.concrete)?.with_equivalent_strain(measure);
            run_with(cfg, law, launch)
        }
        DamDamageLaw::GradyKipp { .. } if model.stress_split != StressSplit::Spectral => {
            Err("--damage-law grady-kipp degrades tension only: add --stress-split spectral".into())
        }
        DamDamageLaw::GradyKipp {
            weibull_m,
            reference_volume_m3,
            flaw_seed,
        } => {
            let law = GradyKipp::calibrated(
                k.concrete,
                k.density,
                weibull_m,
                reference_volume_m3,
                flaw_seed,
            )?
            .with_equivalent_strain(measure);
            run_with(cfg, law, launch)
        }
    }
}

/// [`run`] with the damage law `law`, for the configuration's formulation.
fn run_with<D: DamageLaw>(
    cfg: DamConfig,
    law: D,
    launch: Launch,
) -> Result<(), Box<dyn std::error::Error>> {
    match cfg.formulation.as_str() {
        "total-lagrangian" => {
            let mut tl = TotalLagrangian::st_venant_kirchhoff().with_hourglass(cfg.hourglass);
            tl.viscosity = Some(cfg.scene.viscosity);
            if cfg.contact != 0.0 {
                tl = tl.with_contact(cfg.contact);
            }
            simulate(cfg, tl, law, launch)
        }
        "updated-lagrangian" if cfg.contact != 0.0 => Err(
            "--contact is a total-lagrangian option: the updated-lagrangian formulation \
             has no contact search"
                .into(),
        ),
        "updated-lagrangian" => {
            let mut ul = UpdatedLagrangian::seed();
            ul.viscosity = Some(cfg.scene.viscosity);
            simulate(cfg, ul, law, launch)
        }
        other => Err(format!("unknown formulation `{other}` (try --help)").into()),
    }
}

type Sim<Fs, D> =
    Simulation<<Fs as FormulationSpec>::Solver<CubicSpline, LinearElastic, CellGrid, D>, Leapfrog>;

fn simulate<Fs: FormulationSpec, D: DamageLaw>(
    cfg: DamConfig,
    spec: Fs,
    law: D,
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
    let model = k.model;
    let material = LinearElastic::new(k.concrete_elastic(), model.plane)?;
    let identity = checkpoint_identity(&cfg)?;
    let motion = ground(&cfg)?;
    let synthetic = motion.is_synthetic();
    let description = motion.describe();
    run_folder::prepare(&out, launch.folder, is_run_file)?;
    let particles = k.particles()?;
    // Each particle's strength (the weak interface's; empty: all the
    // concrete's).
    let law = LocalStrength::new(law, k.strength_factors(&particles))?;
    let n_dam = particles.indices_in_region(DAM).len();
    let n_rock = particles.indices_in_region(FOUNDATION).len();
    let weight = particles.total_mass() * 9.81;
    let water = k.reservoir_loads(&particles, 9.81)?;
    let water_force = k.reservoir.hydrostatic_force(9.81);
    let dashpots = k.foundation_dashpots(&particles);
    let mut builder = SimulationBuilder::new()
        .particles(particles)
        .spacing(k.dx)
        .kernel(CubicSpline::new(k.h_ratio * k.dx, Dimension::Two)?)
        .neighbour_search(CellGrid::new())
        .material(material)
        .formulation(spec)
        .damage(law)
        .undamaged_region(FOUNDATION)
        .bonds(model.bond_rule, DEFAULT_CRITICAL_DAMAGE)
        .stress_split(model.stress_split)
        .damping(k.damping)
        .gravity(DVec2::new(0.0, -9.81))
        .time_step(time_step)
        .particle_loads(water.pressure)
        .particle_loads(water.uplift);
    builder = match k.foundation {
        Foundation::Rigid => builder.rigid_base_excitation(Ground(motion)),
        // On the wide block no particle is driven: the motion is what the
        // dashpots bring in.
        Foundation::Flush | Foundation::Wide { .. } => builder.prescribed_motion(Ground(motion)),
    };
    if let Some(d) = dashpots {
        builder = builder.absorbing_boundary(d);
    }
    if let Some(m) = water.added_mass {
        builder = builder.horizontal_added_mass(m);
    }
    let mut sim: Sim<Fs, LocalStrength<D>> = builder.build()?;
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
        let mut held = DVec2::ZERO;
        if let Foundation::Wide { .. } = k.foundation {
            // The static state stands on the fixed bottom; the shaking
            // comes in through the dashpots, the bottom held by the
            // forces its support carried.
            let bottom: Vec<usize> = (0..sim.particles().len())
                .filter(|&i| !sim.particles().flags[i].is_free())
                .collect();
            held = sim.release_supports(&bottom)?.total();
        }
        sim.step()?;
        // On the wide block the support's force is the load that now
        // holds its bottom.
        let support = sim.base_reaction() + held;
        let reaction = support.y / weight;
        let water_reaction = k.reservoir.is_active().then(|| -support.x / water_force);
        let water_line = water_reaction.map_or(String::new(), |w| {
            format!(", horizontal base reaction / water force = {w:.4}")
        });
        println!("static state after {relax_steps} relaxation steps: base reaction / weight = {reaction:.4}{water_line}");
        RunState {
            history: Vec::new(),
            first_damage: None,
            relax_steps,
            reaction,
            water_reaction,
            frame_times: Vec::new(),
        }
    };
    let (relax_steps, reaction, water_reaction) =
        (state.relax_steps, state.reaction, state.water_reaction);
    // Probes.
    let crest = (0..p0.len())
        .filter(|&i| sim.particles().region[i] == DAM)
        .max_by(|&a, &b| (p0[a].y + 1e-6 * p0[a].x).total_cmp(&(p0[b].y + 1e-6 * p0[b].x)))
        .ok_or("no dam particle")?;
    // The ground: the driven or fixed particle nearest the middle of the
    // bottom; on the wide block (no support once released) the rock
    // under the middle of the dam's base.
    let wide = matches!(k.foundation, Foundation::Wide { .. });
    let ground_at = match wide {
        true => DVec2::new(0.5 * k.section.base_width, 0.0),
        false => DVec2::new(35.0, -30.0),
    };
    let p = sim.particles();
    let base = (0..p0.len())
        .filter(|&i| match wide {
            true => p.region[i] == FOUNDATION,
            false => !p.flags[i].is_free(),
        })
        .min_by(|&a, &b| {
            (p0[a] - ground_at)
                .length()
                .total_cmp(&(p0[b] - ground_at).length())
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
    )
    .resuming_at(sim.time(), sim.steps());
    // On a rigid base the ground moves only in the record: its velocity
    // is read there, not off the (fixed) base.
    let ground_probe = match k.foundation {
        Foundation::Rigid => Some(ground(&cfg)?),
        Foundation::Flush | Foundation::Wide { .. } => None,
    };
    let ground_ref = |s: &Sim<Fs, LocalStrength<D>>| s.particles().position[base] - p0[base];
    let outcome = sim.run_until(k.duration, every, |s| {
        let g = ground_ref(s);
        let c = s.particles().position[crest] - p0[crest] - g;
        // Differentiated in the report.
        let v_base = match &ground_probe {
            Some(m) => m.velocity(s.time()).x,
            None => s.particles().velocity[base].x,
        };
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
        // Ctrl-C stops the run after this step; with checkpoints on, it
        // writes one first, so that `--resume` loses nothing.
        let interrupted = run_folder::interrupted();
        if cfg.checkpoint_every > 0 && (interrupted || s.steps() % cfg.checkpoint_every < every) {
            let run_state = RunState {
                history: history.clone(),
                first_damage: first_damage.map(|(t, x)| (t, [x.x, x.y])),
                relax_steps,
                reaction,
                water_reaction,
                frame_times: series.frame_times(),
            };
            s.write_checkpoint(&checkpoint, &identity, &run_state)?;
        }
        progress.update(s.time(), s.steps());
        if interrupted {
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
        water_reaction,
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
