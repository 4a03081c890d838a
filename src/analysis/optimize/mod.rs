//! The energy-optimal turn (eq. 30): choose the configuration angle beta and the approach
//! offsets d1, d2 that turn through a corner with the least motor energy (transformation
//! plus turn, from the simulation's ledger), subject to a collision-free simulated
//! manoeuvre.
//!
//! The simulation decides both the energy and the safety. Analytic screening only prunes
//! candidates that cannot work whatever the dynamics: a robot that does not fit at the
//! offset in line configuration. (The exact safe-turn analysis is conservative against
//! the simulation, see `ameoba validate`, so it is reported but never used to reject.)
//!
//! Search: a grid over beta (0.05 pi to 0.95 pi by 0.1 pi) and offsets (fractions of the width), then a
//! golden-section refinement of beta within one grid step of the best safe grid point
//! (on Table 2 the 0.1 pi grid finds the same feasible cells as a 0.05 pi grid, and a best
//! point within 0.05 pi of its best), each evaluation a
//! simulated manoeuvre; candidates run in parallel, results in a fixed order.

use std::f64::consts::PI;

use rayon::prelude::*;
use serde::Serialize;

use crate::analysis::safety::{TurnCase, analyse};
use crate::data::plan::FoldMode;
use crate::data::robot::Robot;
use crate::error::InputError;
use crate::model::compile_generated;
use crate::run::run_model;
use crate::sim::contact::ContactKind;
use crate::spec::scene::{GroundKind, RobotSpec, SceneSpec, SimSpec, TuningSpec};

pub mod compare;
pub mod table2;

/// One corner to turn through.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Corner {
    /// The robot: a preset, a robot file or every field (`analysis::scenes::robot_choice`).
    #[serde(serialize_with = "crate::analysis::optimize::serialize_robot")]
    pub robot: RobotSpec,
    /// Ground model.
    pub ground: GroundKind,
    /// Width before the corner (m).
    pub b1_m: f64,
    /// Width after (m).
    pub b2_m: f64,
    /// Turn angle (rad, > 0; turned right).
    pub alpha_rad: f64,
    /// Belt speed (m/s).
    pub v_t_m_s: f64,
    /// The turn controller's tuning, if not its defaults (`[control.tuning]` of every
    /// candidate's scene).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tuning: Option<TuningSpec>,
    /// Simulation settings of every candidate's scene (integrator, step, solver
    /// iterations), if not the defaults: what `ameoba accuracy` varies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sim: Option<SimSpec>,
}

/// A corner's robot in JSON: the preset's name when it is a preset as it stands, else the
/// whole robot table.
pub fn serialize_robot<S: serde::Serializer>(robot: &RobotSpec, s: S) -> Result<S::Ok, S::Error> {
    match &robot.preset {
        Some(p) if *robot == RobotSpec::preset(p) => s.serialize_str(p),
        _ => robot.serialize(s),
    }
}

/// One simulated candidate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// Fold mode.
    pub fold: FoldMode,
    /// Configuration angle (rad).
    pub beta_rad: f64,
    /// The deepest configuration angle the simulated fold reached (rad).
    pub beta_reached_rad: f64,
    /// Belt speed of both tracks (m/s).
    pub v_t_m_s: f64,
    /// Offset before the corner (m).
    pub d1_m: f64,
    /// Offset after (m).
    pub d2_m: f64,
    /// No wall contact, the manoeuvre finished, and the fold reached beta.
    pub safe: bool,
    /// Transformation energy: the joints' motor energy from the fold's start to the exit
    /// gate (docs/MODEL.md section 8.3) (J).
    pub transform_j: f64,
    /// Turn energy: the tracks' over the same stretch (J).
    pub turn_j: f64,
    /// Their sum, the objective (J).
    pub total_j: f64,
    /// Motor energy of the whole simulated run (eq. 25, approach and departure included)
    /// (J).
    pub run_motor_j: f64,
    /// Time from the start of the fold to the exit gate (s), docs/MODEL.md section 8.3.
    pub time_s: f64,
    /// Time of the turn phase (s).
    pub turn_time_s: f64,
    /// Motor energy of the turn phase alone (J): the arc's cost, not part of the
    /// objective.
    pub turn_phase_j: f64,
    /// Minimum clearance to the walls (m).
    pub min_clearance_m: f64,
    /// Why it is not safe (first contact, or unfinished), or why it was not simulated.
    pub reason: Option<String>,
    /// The exact analytic verdict, for reference.
    pub exact_safe: bool,
    /// The paper's analytic verdict, for reference.
    pub paper_safe: bool,
}

/// The result for one corner.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Optimum {
    /// The corner.
    pub corner: Corner,
    /// The least-energy safe candidate, if any.
    pub best: Option<Evaluation>,
    /// Every candidate evaluated, in search order.
    pub evaluated: Vec<Evaluation>,
    /// For a corner with no safe manoeuvre: the most common reason.
    pub why_none: Option<String>,
}

/// Search settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Search {
    /// Beta grid (rad).
    pub betas_rad: Vec<f64>,
    /// Offsets d1 = d2 as fractions of the width.
    pub offset_fracs: Vec<f64>,
    /// Golden-section refinement steps after the grid (0 = grid only).
    pub refine_steps: usize,
    /// Fold modes to consider.
    pub fold_modes: Vec<FoldMode>,
}

impl Search {
    /// The grid's candidates in search order: fold mode, then offset, then beta.
    fn grid(&self) -> Vec<(FoldMode, f64, f64)> {
        self.fold_modes
            .iter()
            .flat_map(|m| {
                self.offset_fracs
                    .iter()
                    .flat_map(move |f| self.betas_rad.iter().map(move |b| (*m, *b, *f)))
            })
            .collect()
    }

    /// A quick search: beta 0.1pi to 0.9pi by 0.1pi, centred, both fold modes, no
    /// refinement (`ameoba drive --quick`, and whether a design study's width is passable).
    pub fn quick() -> Self {
        Self {
            betas_rad: (1..=9).map(|k| k as f64 * 0.1 * PI).collect(),
            offset_fracs: vec![0.5],
            refine_steps: 0,
            ..Self::default()
        }
    }
}

impl Default for Search {
    fn default() -> Self {
        Self {
            betas_rad: (0..10).map(|k| (0.05 + 0.1 * k as f64) * PI).collect(),
            offset_fracs: vec![0.5, 0.65],
            refine_steps: 6,
            fold_modes: vec![FoldMode::Stopped, FoldMode::Driving],
        }
    }
}

fn evaluate(robot: &Robot, c: &Corner, fold: FoldMode, beta: f64, frac: f64) -> Evaluation {
    evaluate_at(robot, c, fold, beta, frac * c.b1_m, frac * c.b2_m, None)
}

/// The scene of one manoeuvre through the corner (what the optimiser simulates, and what
/// `ameoba optimize --write-scene` saves for a replay).
pub fn manoeuvre_scene(c: &Corner, case: &TurnCase, fold: FoldMode, turn_v2t_ratio: Option<f64>) -> SceneSpec {
    let mut s = crate::analysis::scenes::manoeuvre_scene(&c.robot, c.ground, c.v_t_m_s, case, fold, turn_v2t_ratio);
    s.control.tuning = c.tuning.clone();
    if let Some(sim) = &c.sim {
        s.sim.take_solver_settings(sim);
    }
    s
}

/// The case (corner geometry, beta, offsets, kinematic radius) of one candidate.
pub fn turn_case(robot: &Robot, c: &Corner, beta: f64, d1: f64, d2: f64) -> TurnCase {
    TurnCase {
        b1_m: c.b1_m,
        b2_m: c.b2_m,
        alpha_rad: c.alpha_rad,
        beta_rad: beta,
        d1_m: d1,
        d2_m: d2,
        radius_m: robot.kinematic_radius_m(beta),
    }
}

/// How close to the planned beta the deepest simulated fold must come (rad).
const BETA_REACHED_TOL_RAD: f64 = 0.05;

/// Simulates one manoeuvre through the corner: fold mode, beta, offsets, and track 2's
/// belt speed as a fraction of track 1's in the turn (`None`: equal).
pub fn evaluate_at(
    robot: &Robot,
    c: &Corner,
    fold: FoldMode,
    beta: f64,
    d1: f64,
    d2: f64,
    turn_v2t_ratio: Option<f64>,
) -> Evaluation {
    let case = turn_case(robot, c, beta, d1, d2);
    let analysis = analyse(robot, &case).ok();
    let mut e = Evaluation {
        fold,
        beta_rad: beta,
        beta_reached_rad: f64::NAN,
        v_t_m_s: c.v_t_m_s,
        d1_m: d1,
        d2_m: d2,
        safe: false,
        transform_j: f64::NAN,
        turn_j: f64::NAN,
        total_j: f64::INFINITY,
        run_motor_j: f64::NAN,
        time_s: f64::NAN,
        turn_time_s: f64::NAN,
        turn_phase_j: f64::NAN,
        min_clearance_m: f64::NAN,
        reason: None,
        exact_safe: analysis.as_ref().is_some_and(|a| a.exact.safe),
        paper_safe: analysis.as_ref().is_some_and(|a| a.paper.safe),
    };
    // Screening: the robot must fit at the offsets in line configuration.
    if !(robot.fits_in_line(d1, c.b1_m) && robot.fits_in_line(d2, c.b2_m)) {
        e.reason = Some("does not fit at this offset in line configuration".into());
        return e;
    }
    let model = match compile_generated("optimize.toml", &manoeuvre_scene(c, &case, fold, turn_v2t_ratio), &[]) {
        Ok(m) => m,
        Err(err) => {
            e.reason = Some(err.to_string());
            return e;
        }
    };
    let o = run_model(model);
    e.min_clearance_m = o.summary.min_clearance_m.map_or(f64::NAN, |m| m.overall);
    let first = o.summary.collisions.iter().find(|k| k.kind == ContactKind::Start);
    let done = o.summary.phases.last().is_some_and(|p| p.1 == "done");
    let deepest = o
        .run
        .samples
        .iter()
        .map(|s| (PI - s.beta_rad).abs())
        .fold(0.0, f64::max);
    e.beta_reached_rad = PI - deepest;
    // A fold while driving can turn the corner before it reaches beta: that is the
    // manoeuvre of a shallower beta, not this one.
    let cut_short = deepest < (PI - beta).abs() - BETA_REACHED_TOL_RAD;
    e.run_motor_j = o.summary.energy.electrical_j;
    if let Some(m) = &o.summary.energy.manoeuvre {
        e.transform_j = m.transform_j;
        e.turn_j = m.turn_j;
        e.total_j = m.total_j;
        e.time_s = m.time_s;
        e.turn_time_s = m.turn_time_s;
        e.turn_phase_j = m.turn_phase_j;
    }
    e.reason = match (first, done, &o.fault) {
        (_, _, Some(f)) => Some(format!("simulation fault: {f}")),
        (Some(k), _, _) => Some(format!("{} touches the {} at t = {:.2} s", k.who(), k.wall, k.time_s)),
        (None, false, _) => Some("the manoeuvre did not finish".into()),
        (None, true, _) if cut_short => Some(format!(
            "the corner was turned before the fold reached beta (deepest {:.3}pi)",
            e.beta_reached_rad / PI
        )),
        // Safe, yet with no objective: the run stopped short of its exit gate.
        (None, true, _) if o.summary.energy.manoeuvre.is_none() => {
            Some("the run stopped before the manoeuvre's exit gate: no objective measured".into())
        }
        (None, true, _) => None,
    };
    e.safe = e.reason.is_none();
    if !e.safe {
        e.total_j = f64::INFINITY;
    }
    e
}

/// Whether [`optimize`] with `search` finds a safe manoeuvre for the corner, without
/// finding the best one: its answer is `optimize(corner, search)?.best.is_some()`, since
/// the refinement only starts from a safe grid candidate. The grid's candidates are tried
/// in parallel and the search stops at the first safe one.
pub fn passes(corner: &Corner, search: &Search) -> Result<bool, InputError> {
    let robot = crate::analysis::scenes::robot_of(&corner.robot, &[])?;
    Ok(search
        .grid()
        .par_iter()
        .any(|(m, b, f)| evaluate(&robot, corner, *m, *b, *f).safe))
}

/// Finds the least-energy safe manoeuvre for a corner.
pub fn optimize(corner: &Corner, search: &Search) -> Result<Optimum, InputError> {
    let robot = crate::analysis::scenes::robot_of(&corner.robot, &[])?;
    let mut evaluated: Vec<Evaluation> = search
        .grid()
        .par_iter()
        .map(|(m, b, f)| evaluate(&robot, corner, *m, *b, *f))
        .collect();
    let best_grid = evaluated
        .iter()
        .filter(|e| e.safe)
        .min_by(|a, b| a.total_j.total_cmp(&b.total_j))
        .cloned();
    if let Some(g) = best_grid.as_ref().filter(|_| search.refine_steps > 0) {
        // Golden section on beta within one grid step either side, at the best offset
        // and fold mode.
        let step = search
            .betas_rad
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(0.05 * PI, f64::min);
        let (mode, frac) = (g.fold, g.d1_m / corner.b1_m);
        let ev = |b: f64| evaluate(&robot, corner, mode, b, frac);
        let (mut lo, mut hi) = ((g.beta_rad - step).max(1e-3), (g.beta_rad + step).min(PI - 1e-3));
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        let mut x1 = hi - phi * (hi - lo);
        let mut x2 = lo + phi * (hi - lo);
        let mut f1 = ev(x1);
        let mut f2 = ev(x2);
        for _ in 0..search.refine_steps {
            if f1.total_j <= f2.total_j {
                hi = x2;
                x2 = x1;
                evaluated.push(f2);
                f2 = f1;
                x1 = hi - phi * (hi - lo);
                f1 = ev(x1);
            } else {
                lo = x1;
                x1 = x2;
                evaluated.push(f1);
                f1 = f2;
                x2 = lo + phi * (hi - lo);
                f2 = ev(x2);
            }
        }
        evaluated.push(f1);
        evaluated.push(f2);
    }
    let best = evaluated
        .iter()
        .filter(|e| e.safe)
        .min_by(|a, b| a.total_j.total_cmp(&b.total_j))
        .cloned();
    let why_none = if best.is_none() {
        let mut counts: Vec<(String, usize)> = Vec::new();
        for e in &evaluated {
            let r = e.reason.clone().unwrap_or_default();
            let key = r.split(" at t =").next().unwrap_or("").to_owned();
            match counts.iter_mut().find(|(k, _)| *k == key) {
                Some((_, n)) => *n += 1,
                None => counts.push((key, 1)),
            }
        }
        counts.sort_by(|a, b| b.1.cmp(&a.1));
        counts
            .first()
            .map(|(k, n)| format!("{k} ({n} of {} candidates)", evaluated.len()))
    } else {
        None
    };
    Ok(Optimum {
        corner: corner.clone(),
        best,
        evaluated,
        why_none,
    })
}

/// The optimum with the belt speed free within `speeds_m_s` (the paper fixes it): the full
/// search at each speed, in parallel, the least-energy safe candidate over all of them.
/// One speed is [`optimize`] itself.
pub fn optimize_speeds(corner: &Corner, search: &Search, speeds_m_s: &[f64]) -> Result<Optimum, InputError> {
    if speeds_m_s.len() <= 1 {
        let c = Corner {
            v_t_m_s: speeds_m_s.first().copied().unwrap_or(corner.v_t_m_s),
            ..corner.clone()
        };
        return optimize(&c, search);
    }
    let per: Vec<Optimum> = speeds_m_s
        .par_iter()
        .map(|v| {
            optimize(
                &Corner {
                    v_t_m_s: *v,
                    ..corner.clone()
                },
                search,
            )
        })
        .collect::<Result<_, _>>()?;
    let best = per
        .iter()
        .filter_map(|o| o.best.clone())
        .min_by(|a, b| a.total_j.total_cmp(&b.total_j));
    let why_none = if best.is_none() {
        per.first().and_then(|o| o.why_none.clone())
    } else {
        None
    };
    Ok(Optimum {
        corner: Corner {
            v_t_m_s: best.as_ref().map_or(corner.v_t_m_s, |b| b.v_t_m_s),
            ..corner.clone()
        },
        best,
        evaluated: per.into_iter().flat_map(|o| o.evaluated).collect(),
        why_none,
    })
}
