//! `ameoba bench SCENE`, in the manner of MuJoCo's `testspeed`: how fast a scene steps,
//! with its commands active, and where each step's time goes.
//!
//! Timed passes run the bare simulation (no observer, no profile) and the fastest one
//! gives the rates; one further pass runs with [`Simulation::enable_profile`] for the split
//! between rapier's step, the ground model, the controller, contact monitoring and the
//! ledger, and, in a build with the `profile` feature, rapier's own stages (its counters); and one with a Rerun recording to a temporary file times the
//! recording. Wall times vary by a third on a shared machine: the criterion benchmarks
//! (`benches/sim.rs`) and their callgrind counts are the figures to compare.

use std::time::{Duration, Instant};

use crate::error::{Error, InputError};
use crate::model::Model;
use crate::sim::{NoObserver, Observer, Profile, Simulation, StepInfo};

/// What `ameoba bench` measured.
#[derive(Clone, Debug)]
pub struct Bench {
    /// Scene name.
    pub scene: String,
    /// Ground model.
    pub ground: &'static str,
    /// Integrator.
    pub integrator: &'static str,
    /// Time step (s).
    pub dt_s: f64,
    /// rapier substeps and PGS iterations.
    pub substeps: usize,
    /// PGS iterations per substep.
    pub pgs: usize,
    /// Steps per pass.
    pub steps: u64,
    /// Timed passes.
    pub passes: usize,
    /// Wall time of the fastest bare pass (s).
    pub wall_s: f64,
    /// The profiled pass.
    pub profile: Profile,
    /// Wall time of the profiled pass (s).
    pub profiled_wall_s: f64,
    /// Recording, if measured: time in the recorder per step (s), frames written, and the
    /// whole recording pass's wall time, flush to disk included (s).
    pub recording: Option<(f64, u64, f64)>,
}

impl Bench {
    /// Simulated time per pass (s).
    pub fn simulated_s(&self) -> f64 {
        self.steps as f64 * self.dt_s
    }
    /// Steps per second of wall time.
    pub fn steps_per_s(&self) -> f64 {
        self.steps as f64 / self.wall_s
    }
    /// Simulated seconds per wall second.
    pub fn real_time_factor(&self) -> f64 {
        self.simulated_s() / self.wall_s
    }
    /// Microseconds per step.
    pub fn us_per_step(&self) -> f64 {
        1e6 * self.wall_s / self.steps as f64
    }
    /// Milliseconds of one core per simulated second.
    pub fn ms_per_simulated_s(&self) -> f64 {
        1e3 * self.wall_s / self.simulated_s()
    }
}

fn pass(model: &Model, observer: &mut dyn Observer, profile: bool) -> Result<(f64, Option<Profile>), Error> {
    let t = Instant::now();
    let mut sim = Simulation::new(model);
    if profile {
        sim.enable_profile();
    }
    observer.start(&sim);
    for _ in 0..model.sim.steps {
        sim.step(observer).map_err(|e| InputError::Cli {
            flag: "SCENE".into(),
            message: format!("`{}`: the simulation failed: {e}", model.name),
        })?;
    }
    Ok((t.elapsed().as_secs_f64(), sim.profile().cloned()))
}

/// Times an observer's `step` calls.
struct Timed<'a> {
    inner: &'a mut dyn Observer,
    spent: Duration,
}

impl Observer for Timed<'_> {
    fn start(&mut self, sim: &Simulation) {
        self.inner.start(sim);
    }
    fn step(&mut self, sim: &Simulation, info: &StepInfo) {
        let t = Instant::now();
        self.inner.step(sim, info);
        self.spent += t.elapsed();
    }
    fn phase(&mut self, time_s: f64, name: &str) {
        self.inner.phase(time_s, name);
    }
}

/// Benchmarks `model`: `passes` bare passes (the fastest counts), one profiled pass and,
/// if `record`, one pass recording to a temporary `.rrd` file.
pub fn bench(model: &Model, passes: usize, record: bool) -> Result<Bench, Error> {
    let mut best = f64::INFINITY;
    for _ in 0..passes.max(1) {
        best = best.min(pass(model, &mut NoObserver, false)?.0);
    }
    let (profiled_wall_s, profile) = pass(model, &mut NoObserver, true)?;
    let recording = if record {
        let dir = std::env::temp_dir().join(format!("ameoba-bench-{}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|e| InputError::Cli {
            flag: "--record".into(),
            message: format!("cannot create {}: {e}", dir.display()),
        })?;
        let file = dir.join("bench.rrd");
        let opts = crate::output::record::RecordOptions::file(&file);
        let mut rec = crate::output::record::Recorder::start(model, &opts)?;
        let mut timed = Timed {
            inner: &mut rec,
            spent: Duration::ZERO,
        };
        let t = Instant::now();
        pass(model, &mut timed, false)?;
        let spent = timed.spent;
        let frames = rec.frames();
        rec.finish(None)?;
        let whole = t.elapsed().as_secs_f64();
        let _ = std::fs::remove_dir_all(&dir);
        Some((spent.as_secs_f64() / model.sim.steps as f64, frames, whole))
    } else {
        None
    };
    Ok(Bench {
        scene: model.name.clone(),
        ground: model.ground.kind.as_str(),
        integrator: model.sim.integrator.name(),
        dt_s: model.sim.dt_s,
        substeps: model.sim.solver_iterations,
        pgs: model.sim.pgs_iterations,
        steps: model.sim.steps,
        passes: passes.max(1),
        wall_s: best,
        profile: profile.unwrap_or_default(),
        profiled_wall_s,
        recording,
    })
}

/// The figures `ameoba bench --json` keeps: the speed, the solver contacts per step, each
/// stage's share of the profiled pass in percent (`share_ground_pct`, ...) and, with a
/// recording pass, its wall time against the bare pass.
pub fn figures(b: &Bench) -> serde_json::Map<String, serde_json::Value> {
    let mut v = serde_json::Map::new();
    v.insert("ms_per_simulated_s".into(), b.ms_per_simulated_s().into());
    v.insert("us_per_step".into(), b.us_per_step().into());
    v.insert("steps_per_s".into(), b.steps_per_s().into());
    v.insert("real_time_factor".into(), b.real_time_factor().into());
    v.insert("simulated_s".into(), b.simulated_s().into());
    let p = &b.profile;
    v.insert(
        "contacts_per_step".into(),
        (p.solver_contacts as f64 / p.steps.max(1) as f64).into(),
    );
    let total = p.total().as_secs_f64().max(1e-300);
    for (name, d) in [
        ("controller", p.controller),
        ("ground", p.ground),
        ("rapier", p.rapier),
        ("contacts", p.contacts),
        ("ledger", p.ledger),
    ] {
        v.insert(format!("share_{name}_pct"), (100.0 * d.as_secs_f64() / total).into());
    }
    if let Some((per_step, frames, whole)) = b.recording {
        v.insert("recorder_us_per_step".into(), (1e6 * per_step).into());
        v.insert("recorded_frames".into(), frames.into());
        v.insert("recording_pass_s".into(), whole.into());
        v.insert("bare_pass_s".into(), b.wall_s.into());
        v.insert("recording_over_bare".into(), (whole / b.wall_s.max(1e-300)).into());
    }
    v
}

/// The report `ameoba bench` prints.
pub fn text(b: &Bench) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "scene     {} (ground {}, integrator {}, dt {} ms, {} substep(s), {} PGS)",
        b.scene,
        b.ground,
        b.integrator,
        b.dt_s * 1e3,
        b.substeps,
        b.pgs
    );
    let _ = writeln!(
        s,
        "steps     {} = {:.3} s simulated; fastest of {} passes {:.4} s",
        b.steps,
        b.simulated_s(),
        b.passes,
        b.wall_s
    );
    let _ = writeln!(
        s,
        "speed     {:.0} steps/s, real-time factor {:.1}, {:.3} us/step, {:.3} ms per simulated s (one core)",
        b.steps_per_s(),
        b.real_time_factor(),
        b.us_per_step(),
        b.ms_per_simulated_s()
    );
    let p = &b.profile;
    let n = p.steps.max(1) as f64;
    let _ = writeln!(
        s,
        "contacts  {:.2} solver contact points per step",
        p.solver_contacts as f64 / n
    );
    let total = p.total().as_secs_f64();
    let _ = writeln!(
        s,
        "split     profiled pass {:.4} s ({:.3} us/step with the timers):",
        b.profiled_wall_s,
        1e6 * b.profiled_wall_s / n
    );
    let row = |s: &mut String, name: &str, d: Duration| {
        let _ = writeln!(
            s,
            "  {name:<26} {:>9.3} us/step {:>6.1}%",
            1e6 * d.as_secs_f64() / n,
            100.0 * d.as_secs_f64() / total.max(1e-300)
        );
    };
    row(&mut s, "controller + actuators", p.controller);
    row(&mut s, "ground model", p.ground);
    row(&mut s, "rapier step", p.rapier);
    if cfg!(feature = "profile") {
        let inside = p.rapier_collision + p.rapier_islands + p.rapier_solver + p.rapier_ccd + p.rapier_update;
        row(&mut s, "  collision detection", p.rapier_collision);
        row(&mut s, "  islands", p.rapier_islands);
        row(&mut s, "  solver", p.rapier_solver);
        row(&mut s, "  ccd", p.rapier_ccd);
        row(&mut s, "  update", p.rapier_update);
        row(&mut s, "  other", p.rapier.saturating_sub(inside));
    } else {
        let _ = writeln!(
            s,
            "    (rapier's own stages: build with `--features profile`, whose clock reads cost every step)"
        );
    }
    row(&mut s, "contact monitor + guards", p.contacts);
    row(&mut s, "ledger + impulse readback", p.ledger);
    if let Some((per_step, frames, whole)) = b.recording {
        let _ = writeln!(
            s,
            "recording {:.3} us/step in the recorder ({} frames to a temporary .rrd; rerun encodes on its own \
             thread); the recording pass took {:.4} s, flush included, against {:.4} s bare",
            1e6 * per_step,
            frames,
            whole,
            b.wall_s
        );
    }
    s
}
