//! Validation of the analytic safe-turn verdicts against simulated manoeuvres, and the
//! radius calibration: grids of simulations run in parallel (rayon), results in grid
//! order whatever the thread count.

use std::f64::consts::PI;
use std::fmt::Write as _;

use rayon::prelude::*;
use serde::Serialize;

use crate::analysis::safety::{Analysis, TurnCase, analyse};
use crate::analysis::scenes::{calibration_scene, turn_scene};
use crate::data::plan::{Calibration, FoldMode};
use crate::data::robot::Robot;
use crate::error::InputError;
use crate::model::{Model, compile_generated};
use crate::run::run_model;
use crate::sim::contact::ContactKind;
use crate::spec::scene::{GroundKind, RobotSpec};

/// What the simulated manoeuvre did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimOutcome {
    /// Wall contacts (starts).
    pub contacts: usize,
    /// Body that touched first.
    pub first_contact: Option<String>,
    /// Minimum clearance over the run (m).
    pub min_clearance_m: f64,
    /// Whether the controller reached its last phase.
    pub completed: bool,
    /// Final heading change (rad).
    pub heading_change_rad: f64,
    /// No contact and completed.
    pub safe: bool,
    /// An error, if the scene did not compile or the run failed.
    pub error: Option<String>,
}

impl SimOutcome {
    /// A manoeuvre that was not simulated, and why.
    pub fn not_run(why: &str) -> Self {
        SimOutcome {
            contacts: 0,
            first_contact: None,
            min_clearance_m: f64::NAN,
            completed: false,
            heading_change_rad: f64::NAN,
            safe: false,
            error: Some(why.to_owned()),
        }
    }
}

/// One validated grid point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The analysis (paper, exact, swept).
    pub analysis: Analysis,
    /// The simulation.
    pub sim: SimOutcome,
}

/// Simulates the manoeuvre of a case, folding as `fold` says.
pub fn simulate(robot_table: &RobotSpec, ground: GroundKind, case: &TurnCase, fold: FoldMode) -> SimOutcome {
    let mut scene = turn_scene(robot_table, ground, case, None);
    if fold == FoldMode::Driving {
        scene.control.fold = Some(fold.as_str().to_owned());
    }
    let model: Model = match compile_generated("validate.toml", &scene, &[]) {
        Ok(m) => m,
        Err(e) => return SimOutcome::not_run(&e.to_string()),
    };
    let o = run_model(model);
    let starts: Vec<_> = o
        .summary
        .collisions
        .iter()
        .filter(|c| c.kind == ContactKind::Start)
        .collect();
    let completed = o.summary.phases.last().is_some_and(|p| p.1 == "done");
    SimOutcome {
        contacts: starts.len(),
        first_contact: starts.first().map(|c| c.body.to_owned()),
        min_clearance_m: o.summary.min_clearance_m.map_or(f64::NAN, |c| c.overall),
        completed,
        heading_change_rad: o.summary.final_pose.heading_rad - o.summary.initial_heading_rad,
        safe: starts.is_empty() && completed && o.fault.is_none(),
        error: o.fault.map(|f| f.to_string()),
    }
}

/// The validation grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Corridor widths (B1 = B2) (m).
    pub widths_m: Vec<f64>,
    /// Turn angles (rad).
    pub alphas_rad: Vec<f64>,
    /// Configuration angles (rad).
    pub betas_rad: Vec<f64>,
    /// Offsets d1 = d2 as fractions of the width.
    pub d1_fracs: Vec<f64>,
}

impl Grid {
    /// The cases, in grid order (width, alpha, beta, d1).
    pub fn cases(&self, robot: &Robot) -> Vec<TurnCase> {
        let mut out = Vec::new();
        for &b in &self.widths_m {
            for &a in &self.alphas_rad {
                for &beta in &self.betas_rad {
                    for &f in &self.d1_fracs {
                        let d = f * b;
                        out.push(TurnCase {
                            b1_m: b,
                            b2_m: b,
                            alpha_rad: a,
                            beta_rad: beta,
                            d1_m: d,
                            d2_m: d,
                            radius_m: robot.kinematic_radius_m(beta),
                        });
                    }
                }
            }
        }
        out
    }
}

/// Runs the analysis and the simulation for every case, in parallel; rows in case order.
pub fn validate(
    robot_table: &RobotSpec,
    ground: GroundKind,
    robot: &Robot,
    cases: &[TurnCase],
    fold: FoldMode,
) -> Vec<Row> {
    cases
        .par_iter()
        .map(|c| {
            let analysis = analyse(robot, c).expect("grid cases are valid corners");
            // A robot that cannot even drive at offset d1 in line configuration is not a
            // turn to simulate: both walls within half a track width.
            let sim = if !(robot.fits_in_line(c.d1_m, c.b1_m) && robot.fits_in_line(c.d2_m, c.b2_m)) {
                SimOutcome::not_run("the robot does not fit at this offset in line configuration")
            } else {
                simulate(robot_table, ground, c, fold)
            };
            Row { analysis, sim }
        })
        .collect()
}

/// A confusion matrix of an analytic verdict against the simulation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Confusion {
    /// Analytic safe, simulation safe.
    pub safe_safe: usize,
    /// Analytic safe, simulation unsafe (the dangerous kind).
    pub safe_unsafe: usize,
    /// Analytic unsafe, simulation safe (conservative).
    pub unsafe_safe: usize,
    /// Analytic unsafe, simulation unsafe.
    pub unsafe_unsafe: usize,
}

impl Confusion {
    /// Tallies `(analytic, simulated)` verdicts.
    pub fn of(pairs: impl Iterator<Item = (bool, bool)>) -> Self {
        let mut c = Confusion::default();
        for (a, s) in pairs {
            match (a, s) {
                (true, true) => c.safe_safe += 1,
                (true, false) => c.safe_unsafe += 1,
                (false, true) => c.unsafe_safe += 1,
                (false, false) => c.unsafe_unsafe += 1,
            }
        }
        c
    }

    /// Fraction of agreeing verdicts.
    pub fn agreement(&self) -> f64 {
        let n = self.safe_safe + self.safe_unsafe + self.unsafe_safe + self.unsafe_unsafe;
        if n == 0 {
            0.0
        } else {
            (self.safe_safe + self.unsafe_unsafe) as f64 / n as f64
        }
    }

    /// A small text table.
    pub fn table(&self, name: &str) -> String {
        format!(
            "{name:<7} analytic safe:   sim safe {:>5}   sim unsafe {:>5}\n{:<7} analytic unsafe: sim safe {:>5}   sim unsafe {:>5}   agreement {:.1}%\n",
            self.safe_safe,
            self.safe_unsafe,
            "",
            self.unsafe_safe,
            self.unsafe_unsafe,
            100.0 * self.agreement()
        )
    }
}

/// The CSV of validation rows.
pub fn csv(rows: &[Row]) -> String {
    let mut o = String::from(
        "B_m,alpha_rad,beta_rad,d1_m,d2_m,r0_m,paper_safe,paper_inner_margin_m,paper_outer_margin_m,paper_fold_margin_m,\
         exact_safe,exact_inner_margin_m,exact_outer_margin_m,exact_fold_margin_m,swept_safe,swept_clearance_m,\
         sim_safe,sim_contacts,sim_first_contact,sim_min_clearance_m,sim_completed,sim_heading_change_rad,sim_error\n",
    );
    for r in rows {
        let a = &r.analysis;
        let c = &a.case;
        let _ = writeln!(
            o,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            c.b1_m,
            c.alpha_rad,
            c.beta_rad,
            c.d1_m,
            c.d2_m,
            a.r0_m,
            a.paper.safe,
            a.paper.inner.margin_m,
            a.paper.outer.margin_m,
            a.paper.fold.margin_m,
            a.exact.safe,
            a.exact.inner.margin_m,
            a.exact.outer.margin_m,
            a.exact.fold.margin_m,
            a.swept.safe,
            a.swept.clearance_m,
            r.sim.safe,
            r.sim.contacts,
            r.sim.first_contact.as_deref().unwrap_or(""),
            r.sim.min_clearance_m,
            r.sim.completed,
            r.sim.heading_change_rad,
            r.sim.error.as_deref().unwrap_or("").replace(',', ";")
        );
    }
    o
}

/// Steady-turn radii over a beta grid, in parallel: the calibration of the turn planner.
pub fn calibrate(
    robot_table: &RobotSpec,
    ground: GroundKind,
    v_t_m_s: f64,
    betas_rad: &[f64],
) -> Result<Calibration, InputError> {
    let models: Vec<Model> = betas_rad
        .iter()
        .map(|b| {
            compile_generated(
                "calibrate.toml",
                &calibration_scene(robot_table, ground, v_t_m_s, *b),
                &[],
            )
        })
        .collect::<Result<_, _>>()?;
    let radii: Vec<Result<f64, String>> = models
        .into_par_iter()
        .map(|m| {
            let beta = match &m.control {
                crate::data::plan::ControlProgram::Constant(c) => c.beta_rad,
                _ => f64::NAN,
            };
            let o = run_model(m);
            o.summary
                .turn
                .as_ref()
                .and_then(|t| t.metrics.radius_m)
                .ok_or_else(|| format!("no steady turn at beta = {:.4}pi", beta / PI))
        })
        .collect();
    let radius_m = radii
        .into_iter()
        .collect::<Result<Vec<f64>, String>>()
        .map_err(|m| InputError::Cli {
            flag: "--betas".into(),
            message: m,
        })?;
    Ok(Calibration {
        robot: crate::analysis::scenes::robot_label(robot_table),
        ground: ground.as_str().to_owned(),
        v_t_m_s,
        beta_rad: betas_rad.to_vec(),
        radius_m,
        note: Some("steady-turn radius of the link centre, 16 s runs fitted over 6-16 s, 1 ms step".into()),
    })
}
