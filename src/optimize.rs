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
//! Search: a grid over beta (0.05 pi) and offsets (fractions of the width), then a
//! golden-section refinement of beta around the best safe grid point, each evaluation a
//! simulated manoeuvre; candidates run in parallel, results in a fixed order.

use std::f64::consts::PI;

use rayon::prelude::*;
use serde::Serialize;

use crate::cli::run_model;
use crate::contact::ContactKind;
use crate::error::InputError;
use crate::manoeuvre::FoldMode;
use crate::model::from_str;
use crate::robot::Robot;
use crate::safety::{TurnCase, analyse};
use crate::validate::turn_scene;

/// One corner to turn through.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Corner {
    /// Robot preset.
    pub robot: String,
    /// Ground model.
    pub ground: String,
    /// Width before the corner (m).
    pub b1_m: f64,
    /// Width after (m).
    pub b2_m: f64,
    /// Turn angle (rad, > 0; turned right).
    pub alpha_rad: f64,
    /// Belt speed (m/s).
    pub v_t_m_s: f64,
}

/// One simulated candidate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// Fold mode.
    pub fold: FoldMode,
    /// Configuration angle (rad).
    pub beta_rad: f64,
    /// Offset before the corner (m).
    pub d1_m: f64,
    /// Offset after (m).
    pub d2_m: f64,
    /// No wall contact and the manoeuvre finished.
    pub safe: bool,
    /// Transformation energy (fold + unfold) (J).
    pub transform_j: f64,
    /// Turn energy (J).
    pub turn_j: f64,
    /// Their sum, the objective (J).
    pub total_j: f64,
    /// Time from fold to end of unfold (s).
    pub time_s: f64,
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

impl Default for Search {
    fn default() -> Self {
        Self {
            betas_rad: (1..=19).map(|k| k as f64 * 0.05 * PI).collect(),
            offset_fracs: vec![0.5, 0.65],
            refine_steps: 6,
            fold_modes: vec![FoldMode::Stopped, FoldMode::Driving],
        }
    }
}

fn evaluate(robot: &Robot, c: &Corner, fold: FoldMode, beta: f64, frac: f64) -> Evaluation {
    evaluate_at(robot, c, fold, beta, frac * c.b1_m, frac * c.b2_m, "")
}

/// Simulates one manoeuvre through the corner: fold mode, beta, offsets, and `extra`
/// lines for the `[control]` table (e.g. `turn_v2t_ratio = 0.5`).
pub fn evaluate_at(robot: &Robot, c: &Corner, fold: FoldMode, beta: f64, d1: f64, d2: f64, extra: &str) -> Evaluation {
    let case = TurnCase {
        b1_m: c.b1_m,
        b2_m: c.b2_m,
        alpha_rad: c.alpha_rad,
        beta_rad: beta,
        d1_m: d1,
        d2_m: d2,
        radius_m: robot.kinematic_radius_m(beta),
    };
    let analysis = analyse(robot, &case).ok();
    let mut e = Evaluation {
        fold,
        beta_rad: beta,
        d1_m: d1,
        d2_m: d2,
        safe: false,
        transform_j: f64::NAN,
        turn_j: f64::NAN,
        total_j: f64::INFINITY,
        time_s: f64::NAN,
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
    let fold_name = match fold {
        FoldMode::Stopped => "stopped",
        FoldMode::Driving => "driving",
    };
    let text = turn_scene(&c.robot, &c.ground, &case, None).replace(
        "v_t_m_s = 1.0",
        &format!("v_t_m_s = {}\nfold = \"{fold_name}\"\n{extra}", c.v_t_m_s),
    );
    let model = match from_str("optimize.toml", &text, &[]) {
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
    if let Some(m) = &o.summary.energy.manoeuvre {
        e.transform_j = m.transform_j;
        e.turn_j = m.turn_j;
        e.total_j = m.total_j;
        e.time_s = m.time_s;
    }
    e.reason = match (first, done, &o.fault) {
        (_, _, Some(f)) => Some(format!("simulation fault: {f}")),
        (Some(k), _, _) => Some(format!(
            "{} {} touches the {} at t = {:.2} s",
            k.body, k.part, k.wall, k.time_s
        )),
        (None, false, _) => Some("the manoeuvre did not finish".into()),
        (None, true, _) => None,
    };
    e.safe = e.reason.is_none();
    if !e.safe {
        e.total_j = f64::INFINITY;
    }
    e
}

/// Finds the least-energy safe manoeuvre for a corner.
pub fn optimize(corner: &Corner, search: &Search) -> Result<Optimum, InputError> {
    let robot = crate::validate::robot_of(&corner.robot, &[])?;
    let grid: Vec<(FoldMode, f64, f64)> = search
        .fold_modes
        .iter()
        .flat_map(|m| {
            search
                .offset_fracs
                .iter()
                .flat_map(move |f| search.betas_rad.iter().map(move |b| (*m, *b, *f)))
        })
        .collect();
    let mut evaluated: Vec<Evaluation> = grid
        .par_iter()
        .map(|(m, b, f)| evaluate(&robot, corner, *m, *b, *f))
        .collect();
    let best_grid = evaluated
        .iter()
        .filter(|e| e.safe)
        .min_by(|a, b| a.total_j.total_cmp(&b.total_j))
        .cloned();
    if let Some(g) = &best_grid {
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

/// The paper's Table 2 (`assets/paper/table2.csv`): optimal beta in units of pi per
/// width and turn angle; `None` = no safe turn.
pub const PAPER_TABLE2: &str = include_str!("../assets/paper/table2.csv");

/// Parses the paper's table: rows `(B, [beta/pi or None; 4])` for alpha = pi/6, pi/3,
/// pi/2, 2pi/3.
pub fn paper_table() -> Vec<(f64, [Option<f64>; 4])> {
    PAPER_TABLE2
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("B_m") && !l.trim().is_empty())
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let b = f.first()?.trim().parse().ok()?;
            let mut v = [None; 4];
            for (k, x) in f.iter().skip(1).take(4).enumerate() {
                v[k] = x.trim().parse().ok();
            }
            Some((b, v))
        })
        .collect()
}

/// One row of the strategy comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Strategy {
    /// What was done.
    pub name: String,
    /// Its simulated manoeuvre.
    pub result: Evaluation,
}

/// The paper's conclusions (b), (c) measured on one corner: the energy-optimal
/// line-configuration turn, a fixed-beta turn, a side-by-side skid turn (beta = 0, as far
/// from the inner wall as the link allows), and differential track speeds at the fixed
/// beta (Fig. 9).
pub fn compare(
    corner: &Corner,
    fixed_beta_rad: f64,
    v2_ratio: f64,
    search: &Search,
) -> Result<Vec<Strategy>, InputError> {
    let robot = crate::validate::robot_of(&corner.robot, &[])?;
    let opt = optimize(corner, search)?;
    let (c1, c2) = (0.5 * corner.b1_m, 0.5 * corner.b2_m);
    // Side by side the robot spins about the midpoint of its tracks, a = l/2 + p from the
    // link towards the inner wall: put that centre on the corridor's centreline (as far
    // out as line configuration allows).
    let outer = |b: f64| {
        (0.5 * b + robot.arm_m())
            .min(b - 0.5 * robot.track_width_m.max(robot.link_width_m) - 0.05)
            .max(0.5 * b)
    };
    let jobs: Vec<(String, FoldMode, f64, f64, f64, String)> = vec![
        (
            format!("fixed beta {:.2}pi, stopped fold", fixed_beta_rad / PI),
            FoldMode::Stopped,
            fixed_beta_rad,
            c1,
            c2,
            String::new(),
        ),
        (
            format!("fixed beta {:.2}pi, driving fold", fixed_beta_rad / PI),
            FoldMode::Driving,
            fixed_beta_rad,
            c1,
            c2,
            String::new(),
        ),
        (
            "side by side (beta = 0), skid turn".into(),
            FoldMode::Stopped,
            0.0,
            outer(corner.b1_m),
            outer(corner.b2_m),
            String::new(),
        ),
        (
            format!(
                "fixed beta {:.2}pi, v2t = {v2_ratio} v1t in the turn",
                fixed_beta_rad / PI
            ),
            FoldMode::Stopped,
            fixed_beta_rad,
            c1,
            c2,
            format!("turn_v2t_ratio = {v2_ratio}"),
        ),
    ];
    let mut out = Vec::new();
    match opt.best {
        Some(b) => out.push(Strategy {
            name: "energy-optimal line configuration".into(),
            result: b,
        }),
        None => out.push(Strategy {
            name: "energy-optimal line configuration".into(),
            result: Evaluation {
                reason: Some(format!("no safe turn found: {}", opt.why_none.unwrap_or_default())),
                ..evaluate_at(&robot, corner, FoldMode::Stopped, fixed_beta_rad, c1, c2, "")
            },
        }),
    }
    let rest: Vec<Strategy> = jobs
        .into_par_iter()
        .map(|(name, fold, beta, d1, d2, extra)| Strategy {
            name,
            result: evaluate_at(&robot, corner, fold, beta, d1, d2, &extra),
        })
        .collect();
    out.extend(rest);
    Ok(out)
}
