//! Accuracy against cost: the steady radius at the Fig. 7 points (paper-sim, v_t = 1 m/s,
//! beta = 0 .. 9pi/10, model A 20 x 4) for a grid of time steps, rapier substeps
//! (`sim.solver_iterations`) and PGS iterations (`sim.pgs_iterations`), each against a
//! 0.25 ms reference run of the same scene, with the cost per simulated second.
//!
//! `ameoba accuracy` prints the table that `docs/PERFORMANCE.md` holds; the defaults are
//! chosen from it and a test holds them within 0.5% of the reference at every point.

use std::f64::consts::PI;

use rayon::prelude::*;

use crate::analysis::scenes::constant;
use crate::error::InputError;
use crate::model::compile_generated;
use crate::spec::scene::{GroundKind, GroundSpec, Integrator, MeasureSpec, RobotSpec, SceneSpec, SimSpec};

/// The Fig. 7 steady-turn scene at one beta: the paper-sim robot, both belts at 1 m/s,
/// 16 s fitted over 6-16 s, the solver settings `s` if given (else the defaults), on
/// ground model `ground`.
pub fn scene(beta_rad: f64, s: Option<&Settings>, ground: GroundKind) -> SceneSpec {
    let mut spec = SceneSpec {
        name: Some("fig7-point".into()),
        ground: GroundSpec {
            model: Some(ground),
            ..GroundSpec::default()
        },
        sim: SimSpec {
            duration_s: Some(16.0),
            record_every: Some(10),
            ..SimSpec::default()
        },
        measure: MeasureSpec {
            fit_from_s: Some(6.0),
            fit_to_s: None,
        },
        ..SceneSpec::new(RobotSpec::preset("paper-sim"), constant(beta_rad, 1.0))
    };
    if let Some(s) = s {
        // This table is the explicit integrator's (the widened one, analysis::widened,
        // compares both).
        spec.sim.integrator = Some(Integrator::Explicit);
        spec.sim.dt_s = Some(s.dt_s);
        spec.sim.solver_iterations = Some(s.substeps as i64);
        spec.sim.pgs_iterations = Some(s.pgs as i64);
        spec.sim.record_every = Some(((0.01 / s.dt_s).round() as i64).max(1));
    }
    spec
}

/// Solver settings of one row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Time step (s).
    pub dt_s: f64,
    /// rapier substeps (`sim.solver_iterations`).
    pub substeps: usize,
    /// PGS iterations per substep (`sim.pgs_iterations`).
    pub pgs: usize,
}

/// The reference: 0.25 ms, 4 substeps, 1 PGS iteration.
pub const REFERENCE: Settings = Settings {
    dt_s: 0.00025,
    substeps: 4,
    pgs: 1,
};

/// The Fig. 7 betas (rad).
pub fn fig7_betas() -> Vec<f64> {
    (0..10).map(|k| k as f64 * 0.1 * PI).collect()
}

/// Steady radius at `beta` with `s` (m), or the compile error.
pub fn radius_m(s: &Settings, beta: f64, ground: &str) -> Result<f64, InputError> {
    let kind = GroundKind::from_name(ground).ok_or_else(|| InputError::Cli {
        flag: "--ground".into(),
        message: format!("`{ground}`: allowed patch, lumped"),
    })?;
    let model = compile_generated("fig7-point.toml", &scene(beta, Some(s), kind), &[])?;
    let out = crate::run::run_model(model);
    if let Some(f) = out.fault {
        return Err(InputError::Cli {
            flag: "accuracy".into(),
            message: format!("simulation fault at beta = {beta}: {f}"),
        });
    }
    Ok(out.summary.turn.and_then(|t| t.metrics.radius_m).unwrap_or(f64::NAN))
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Settings.
    pub settings: Settings,
    /// Relative radius error against the reference at each Fig. 7 beta (`None`: rejected).
    pub errors: Option<Vec<f64>>,
    /// Why the settings were rejected by the compile step.
    pub rejected: Option<String>,
    /// Wall time per simulated second, one thread (s).
    pub cost_s_per_s: f64,
}

/// Reference radii at the Fig. 7 betas (in parallel).
pub fn reference(ground: &str) -> Result<Vec<f64>, InputError> {
    fig7_betas()
        .par_iter()
        .map(|b| radius_m(&REFERENCE, *b, ground))
        .collect()
}

/// Measures one row: every Fig. 7 point on this thread, timed; the cost is the fastest of
/// three passes (this machine is shared and noisy; the minimum repeats best).
pub fn measure(s: Settings, reference: &[f64], ground: &str) -> Row {
    measure_passes(s, reference, ground, 3)
}

/// [`measure`] with `passes` timed passes (at least one; the errors are the same in each).
pub fn measure_passes(s: Settings, reference: &[f64], ground: &str, passes: usize) -> Row {
    let mut best = f64::INFINITY;
    let mut errors = Vec::new();
    for pass in 0..passes.max(1) {
        let t = std::time::Instant::now();
        errors.clear();
        for (b, r_ref) in fig7_betas().iter().zip(reference) {
            match radius_m(&s, *b, ground) {
                Ok(r) => errors.push((r - r_ref) / r_ref),
                Err(e) => {
                    return Row {
                        settings: s,
                        errors: None,
                        rejected: Some(e.to_string()),
                        cost_s_per_s: f64::NAN,
                    };
                }
            }
        }
        best = best.min(t.elapsed().as_secs_f64());
        let _ = pass;
    }
    Row {
        settings: s,
        errors: Some(errors),
        rejected: None,
        cost_s_per_s: best / (16.0 * reference.len() as f64),
    }
}

/// The table as Markdown.
pub fn markdown(rows: &[Row], defaults: Settings) -> String {
    let mut s = String::from(
        "| dt (ms) | substeps | PGS iterations | max abs. radius error | worst beta | cost per simulated second (ms) | |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let st = r.settings;
        let mark = if st == defaults { "default" } else { "" };
        match (&r.errors, &r.rejected) {
            (Some(e), _) => {
                let (k, worst) = e
                    .iter()
                    .enumerate()
                    .map(|(k, v)| (k, v.abs()))
                    .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
                s.push_str(&format!(
                    "| {} | {} | {} | {:.3}% | {:.1}pi | {:.2} | {mark} |\n",
                    st.dt_s * 1e3,
                    st.substeps,
                    st.pgs,
                    100.0 * worst,
                    k as f64 * 0.1,
                    1e3 * r.cost_s_per_s
                ));
            }
            (None, Some(why)) => {
                let why = why.split(": field").last().unwrap_or(why);
                s.push_str(&format!(
                    "| {} | {} | {} | rejected | | | {} |\n",
                    st.dt_s * 1e3,
                    st.substeps,
                    st.pgs,
                    why.replace('|', "/")
                ));
            }
            _ => {}
        }
    }
    s
}

/// The settings a scene with the explicit integrator gets when it sets no others.
pub fn defaults() -> Settings {
    let mut spec = scene(0.0, None, GroundKind::Patch);
    spec.sim.integrator = Some(Integrator::Explicit);
    let m = compile_generated("fig7-point.toml", &spec, &[]).expect("the accuracy scene compiles");
    Settings {
        dt_s: m.sim.dt_s,
        substeps: m.sim.solver_iterations,
        pgs: m.sim.pgs_iterations,
    }
}
