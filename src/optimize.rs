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
    /// Transformation energy (fold + unfold) (J).
    pub transform_j: f64,
    /// Turn energy (J).
    pub turn_j: f64,
    /// Their sum, the objective (J).
    pub total_j: f64,
    /// Time from fold to end of unfold (s).
    pub time_s: f64,
    /// Time of the turn phase (s).
    pub turn_time_s: f64,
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
            betas_rad: (0..10).map(|k| (0.05 + 0.1 * k as f64) * PI).collect(),
            offset_fracs: vec![0.5, 0.65],
            refine_steps: 6,
            fold_modes: vec![FoldMode::Stopped, FoldMode::Driving],
        }
    }
}

fn evaluate(robot: &Robot, c: &Corner, fold: FoldMode, beta: f64, frac: f64) -> Evaluation {
    evaluate_at(robot, c, fold, beta, frac * c.b1_m, frac * c.b2_m, "")
}

/// The scene of one manoeuvre through the corner (what the optimiser simulates, and what
/// `ameoba optimize --write-scene` saves for a replay): `extra` lines go into `[control]`.
pub fn manoeuvre_scene(c: &Corner, case: &TurnCase, fold: FoldMode, extra: &str) -> String {
    let fold_name = fold.as_str();
    // Only the verdict of a colliding candidate matters: its run ends at the contact. A
    // slower belt needs longer to finish (a finished run ends early anyway).
    let slow = (1.0 / c.v_t_m_s).max(1.0);
    let text: String = turn_scene(&c.robot, &c.ground, case, None)
        .lines()
        .map(
            |l| match l.strip_prefix("duration_s = ").and_then(|v| v.parse::<f64>().ok()) {
                Some(d) => format!("duration_s = {:.1}\n", d * slow),
                None => format!("{l}\n"),
            },
        )
        .collect();
    text.replace(
        "v_t_m_s = 1.0",
        &format!("v_t_m_s = {}\nfold = \"{fold_name}\"\n{extra}", c.v_t_m_s),
    )
    .replace("stop_when_done = true", "stop_when_done = true\nstop_at_contact = true")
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

/// Simulates one manoeuvre through the corner: fold mode, beta, offsets, and `extra`
/// lines for the `[control]` table (e.g. `turn_v2t_ratio = 0.5`).
pub fn evaluate_at(robot: &Robot, c: &Corner, fold: FoldMode, beta: f64, d1: f64, d2: f64, extra: &str) -> Evaluation {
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
        time_s: f64::NAN,
        turn_time_s: f64::NAN,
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
    let text = manoeuvre_scene(c, &case, fold, extra);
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
    if let Some(m) = &o.summary.energy.manoeuvre {
        e.transform_j = m.transform_j;
        e.turn_j = m.turn_j;
        e.total_j = m.total_j;
        e.time_s = m.time_s;
        e.turn_time_s = m.turn_time_s;
    }
    e.reason = match (first, done, &o.fault) {
        (_, _, Some(f)) => Some(format!("simulation fault: {f}")),
        (Some(k), _, _) => Some(format!(
            "{} {} touches the {} at t = {:.2} s",
            k.body, k.part, k.wall, k.time_s
        )),
        (None, false, _) => Some("the manoeuvre did not finish".into()),
        (None, true, _) if cut_short => Some(format!(
            "the corner was turned before the fold reached beta (deepest {:.3}pi)",
            e.beta_reached_rad / PI
        )),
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
    out.insert(3, side_by_side(&robot, corner));
    Ok(out)
}

/// The strategy comparison as a Markdown table (one row per strategy, the note is why a
/// strategy is not safe).
pub fn strategy_table(rows: &[Strategy]) -> String {
    let mut s = String::from(
        "| strategy | beta | d1 (m) | safe | transform (J) | turn (J) | total (J) | time (s) | turn time (s) | clearance (m) | note |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for row in rows {
        let r = &row.result;
        s.push_str(&format!(
            "| {} | {:.3}pi | {:.3} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3} | {} |\n",
            row.name,
            r.beta_rad / PI,
            r.d1_m,
            if r.safe { "yes" } else { "no" },
            r.transform_j,
            r.turn_j,
            r.transform_j + r.turn_j,
            r.time_s,
            r.turn_time_s,
            r.min_clearance_m,
            r.reason.as_deref().unwrap_or("")
        ));
    }
    s
}

/// How far folding to side by side (beta = 0) swings a track towards the inner wall,
/// and unfolding swings it along the corridor from the link centre (m).
pub fn side_by_side_reach_m(robot: &Robot) -> (f64, f64) {
    let tip = robot.arm_m() + 0.5 * robot.track_length_m;
    (tip.hypot(0.5 * robot.track_width_m), 0.5 * robot.joint_spacing_m + tip)
}

/// The side-by-side skid turn: fold to beta = 0 with the tracks stopped, spin about the
/// midpoint of the tracks, unfold. The fold swings both tracks towards the inner wall,
/// so the link must run at least that reach from it; the unfold swings one module back
/// along segment 2, towards the outer wall of segment 1. Offsets d1 = d2 are tried from
/// the fold's reach to the outer wall (six, in parallel); the least-energy safe one wins.
fn side_by_side(robot: &Robot, corner: &Corner) -> Strategy {
    let name = "side by side (beta = 0), skid turn".to_string();
    let (fold_reach, unfold_reach) = side_by_side_reach_m(robot);
    let half = 0.5 * robot.track_width_m.max(robot.link_width_m);
    let margin = 0.02;
    let lo = fold_reach + margin;
    let hi = corner.b1_m.min(corner.b2_m) - half - margin;
    let room = format!(
        "the fold to side by side swings the tracks {fold_reach:.3} m towards the inner wall and the unfold \
         {unfold_reach:.3} m along the corridor"
    );
    if lo > hi {
        let mut result = evaluate_at(
            robot,
            corner,
            FoldMode::Stopped,
            0.0,
            0.5 * corner.b1_m,
            0.5 * corner.b2_m,
            "",
        );
        result.reason = Some(format!(
            "does not fit: {room}; with {half:.3} m to the outer wall that needs B >= {:.3} m",
            lo + half + margin
        ));
        result.safe = false;
        result.total_j = f64::INFINITY;
        return Strategy { name, result };
    }
    let tries: Vec<Evaluation> = (0..6)
        .into_par_iter()
        .map(|k| {
            let d = lo + (hi - lo) * k as f64 / 5.0;
            evaluate_at(robot, corner, FoldMode::Stopped, 0.0, d, d, "")
        })
        .collect();
    let best = tries
        .iter()
        .filter(|e| e.safe)
        .min_by(|a, b| a.total_j.total_cmp(&b.total_j));
    let result = match best {
        Some(b) => b.clone(),
        None => {
            let mut r = tries
                .iter()
                .max_by(|a, b| {
                    a.min_clearance_m
                        .total_cmp(&b.min_clearance_m)
                        .then(b.d1_m.total_cmp(&a.d1_m))
                })
                .cloned()
                .unwrap_or_else(|| evaluate_at(robot, corner, FoldMode::Stopped, 0.0, lo, lo, ""));
            r.reason = Some(format!(
                "no offset in [{lo:.3}, {hi:.3}] m passes ({}); {room}",
                r.reason.as_deref().unwrap_or("unsafe")
            ));
            r
        }
    };
    Strategy { name, result }
}

/// Widths of Table 2 (m): 0.20 to 0.75 by 0.05.
pub fn table2_widths_m() -> Vec<f64> {
    (0..12).map(|k| 0.20 + 0.05 * k as f64).collect()
}

/// Turn angles of Table 2 (rad), the order of the paper's columns.
pub const TABLE2_ALPHAS_RAD: [f64; 4] = [PI / 6.0, PI / 3.0, PI / 2.0, 2.0 * PI / 3.0];

/// One cell of the Table 2 reproduction.
#[derive(Clone, Debug, PartialEq)]
pub struct Table2Cell {
    /// Corridor width B1 = B2 (m).
    pub b_m: f64,
    /// Turn angle (rad).
    pub alpha_rad: f64,
    /// The paper's optimal beta in units of pi (`None`: "-").
    pub paper_beta_pi: Option<f64>,
    /// The optimiser's result.
    pub optimum: Optimum,
    /// Wall time of the cell (s), measured while the other cells ran beside it.
    pub wall_s: f64,
}

/// Objectives the Table 2 comparison tries on the same simulated candidates, to see
/// which one the paper's numbers look like.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    /// Eq. 30 as this project reads it: motor energy of fold + turn + unfold, either fold.
    Eq30,
    /// Eq. 30 with the paper's quasi-static fold only (tracks stopped while folding).
    Eq30Stopped,
    /// The turn phase's energy alone (transformation free), stopped folds.
    TurnOnly,
    /// The deepest fold that passes (smallest safe beta), either fold.
    SmallestSafeBeta,
}

impl Objective {
    /// All objectives, in report order.
    pub const ALL: [Objective; 4] = [
        Objective::Eq30,
        Objective::Eq30Stopped,
        Objective::TurnOnly,
        Objective::SmallestSafeBeta,
    ];

    /// Short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Eq30 => "eq. 30, either fold",
            Objective::Eq30Stopped => "eq. 30, stopped fold",
            Objective::TurnOnly => "turn energy only",
            Objective::SmallestSafeBeta => "smallest safe beta",
        }
    }

    /// The candidate this objective picks among the safe ones.
    pub fn pick(self, o: &Optimum) -> Option<&Evaluation> {
        let safe = o.evaluated.iter().filter(|e| e.safe);
        match self {
            Objective::Eq30 => o.best.as_ref(),
            Objective::Eq30Stopped => safe
                .filter(|e| e.fold == FoldMode::Stopped)
                .min_by(|a, b| a.total_j.total_cmp(&b.total_j)),
            Objective::TurnOnly => safe
                .filter(|e| e.fold == FoldMode::Stopped)
                .min_by(|a, b| a.turn_j.total_cmp(&b.turn_j)),
            Objective::SmallestSafeBeta => safe.min_by(|a, b| a.beta_rad.total_cmp(&b.beta_rad)),
        }
    }
}

/// Runs the optimiser over every Table 2 cell (in parallel; results in table order).
pub fn table2(robot: &str, ground: &str, v_t_m_s: f64, search: &Search) -> Result<Vec<Table2Cell>, InputError> {
    let paper = paper_table();
    let cells: Vec<(f64, usize)> = table2_widths_m()
        .into_iter()
        .flat_map(|b| (0..4).map(move |k| (b, k)))
        .collect();
    cells
        .par_iter()
        .map(|&(b, k)| {
            let t = std::time::Instant::now();
            let corner = Corner {
                robot: robot.to_owned(),
                ground: ground.to_owned(),
                b1_m: b,
                b2_m: b,
                alpha_rad: TABLE2_ALPHAS_RAD[k],
                v_t_m_s,
            };
            let optimum = optimize(&corner, search)?;
            let paper_beta_pi = paper
                .iter()
                .find(|(pb, _)| (pb - b).abs() < 1e-6)
                .and_then(|(_, v)| v[k]);
            Ok(Table2Cell {
                b_m: b,
                alpha_rad: TABLE2_ALPHAS_RAD[k],
                paper_beta_pi,
                optimum,
                wall_s: t.elapsed().as_secs_f64(),
            })
        })
        .collect()
}

/// Agreement of one objective with the paper over the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Agreement {
    /// Cells where both say feasible or both say "-".
    pub feasibility_match: usize,
    /// Cells feasible in both.
    pub both_feasible: usize,
    /// Of those, optimal betas within 0.05 pi of the paper's.
    pub within_005pi: usize,
    /// Mean |beta - paper| over the cells feasible in both (units of pi).
    pub mean_abs_diff_pi: f64,
}

/// How one objective's picks compare with the paper's table.
pub fn agreement(cells: &[Table2Cell], objective: Objective) -> Agreement {
    let mut a = Agreement {
        feasibility_match: 0,
        both_feasible: 0,
        within_005pi: 0,
        mean_abs_diff_pi: 0.0,
    };
    let mut sum = 0.0;
    for c in cells {
        let ours = objective.pick(&c.optimum).map(|e| e.beta_rad / PI);
        if ours.is_some() == c.paper_beta_pi.is_some() {
            a.feasibility_match += 1;
        }
        if let (Some(x), Some(y)) = (ours, c.paper_beta_pi) {
            a.both_feasible += 1;
            sum += (x - y).abs();
            if (x - y).abs() <= 0.05 + 1e-9 {
                a.within_005pi += 1;
            }
        }
    }
    a.mean_abs_diff_pi = if a.both_feasible > 0 {
        sum / a.both_feasible as f64
    } else {
        f64::NAN
    };
    a
}

fn opt_str(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| v.to_string())
}

/// The winners, one row per cell (CSV).
pub fn table2_csv(cells: &[Table2Cell]) -> String {
    let mut csv = String::from(
        "B_m,alpha_rad,fold,beta_pi,d1_m,d2_m,transform_j,turn_j,total_j,time_s,turn_time_s,min_clearance_m,paper_beta_pi,\
         beta_pi_eq30_stopped,beta_pi_turn_only,beta_pi_smallest_safe,why_none,cell_wall_s\n",
    );
    for c in cells {
        let e = c.optimum.best.as_ref();
        let f = |g: fn(&Evaluation) -> f64| e.map_or(String::new(), |e| g(e).to_string());
        let alt = |o: Objective| opt_str(o.pick(&c.optimum).map(|e| e.beta_rad / PI));
        csv.push_str(&format!(
            "{:.2},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.2}\n",
            c.b_m,
            c.alpha_rad,
            e.map_or(String::new(), |e| e.fold.to_string()),
            f(|e| e.beta_rad / PI),
            f(|e| e.d1_m),
            f(|e| e.d2_m),
            f(|e| e.transform_j),
            f(|e| e.turn_j),
            f(|e| e.total_j),
            f(|e| e.time_s),
            f(|e| e.turn_time_s),
            f(|e| e.min_clearance_m),
            opt_str(c.paper_beta_pi),
            alt(Objective::Eq30Stopped),
            alt(Objective::TurnOnly),
            alt(Objective::SmallestSafeBeta),
            c.optimum.why_none.as_deref().unwrap_or("").replace(',', ";"),
            c.wall_s,
        ));
    }
    csv
}

/// Every simulated candidate of every cell (CSV), for other objectives and plots.
pub fn table2_candidates_csv(cells: &[Table2Cell]) -> String {
    let mut csv = String::from(
        "B_m,alpha_rad,fold,beta_pi,beta_reached_pi,d1_m,d2_m,safe,transform_j,turn_j,total_j,time_s,turn_time_s,\
         min_clearance_m,exact_safe,paper_safe,reason\n",
    );
    let num = |v: f64| if v.is_finite() { v.to_string() } else { String::new() };
    for c in cells {
        for e in &c.optimum.evaluated {
            csv.push_str(&format!(
                "{:.2},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                c.b_m,
                c.alpha_rad,
                e.fold.as_str(),
                e.beta_rad / PI,
                num(e.beta_reached_rad / PI),
                e.d1_m,
                e.d2_m,
                e.safe,
                num(e.transform_j),
                num(e.turn_j),
                num(e.total_j),
                num(e.time_s),
                num(e.turn_time_s),
                num(e.min_clearance_m),
                e.exact_safe,
                e.paper_safe,
                e.reason.as_deref().unwrap_or("").replace(',', ";"),
            ));
        }
    }
    csv
}

/// The side-by-side table with the paper's, then each objective's agreement (Markdown).
pub fn table2_md(cells: &[Table2Cell]) -> String {
    let fmt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}pi"));
    let mut md = String::from(
        "| B (m) | pi/6 ours | pi/6 paper | pi/3 ours | pi/3 paper | pi/2 ours | pi/2 paper | 2pi/3 ours | 2pi/3 paper |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for row in cells.chunks(4) {
        md.push_str(&format!("| {:.2} |", row[0].b_m));
        for c in row {
            let ours = c.optimum.best.as_ref().map(|e| e.beta_rad / PI);
            md.push_str(&format!(" {} | {} |", fmt(ours), fmt(c.paper_beta_pi)));
        }
        md.push('\n');
    }
    md.push_str(
        "\nThe same simulated candidates under other objectives (beta in units of pi, grid picks):\n\n\
         | B (m) | alpha | paper | eq. 30, either fold | eq. 30, stopped fold | turn energy only | smallest safe beta |\n\
         |---|---|---|---|---|---|---|\n",
    );
    let alpha_names = ["pi/6", "pi/3", "pi/2", "2pi/3"];
    for (i, c) in cells.iter().enumerate() {
        md.push_str(&format!(
            "| {:.2} | {} | {} |",
            c.b_m,
            alpha_names[i % 4],
            fmt(c.paper_beta_pi)
        ));
        for o in Objective::ALL {
            md.push_str(&format!(" {} |", fmt(o.pick(&c.optimum).map(|e| e.beta_rad / PI))));
        }
        md.push('\n');
    }
    md.push_str(
        "\n| objective | cells matching the paper's feasibility | feasible in both | beta within 0.05pi | mean abs. difference |\n\
         |---|---|---|---|---|\n",
    );
    for o in Objective::ALL {
        let a = agreement(cells, o);
        md.push_str(&format!(
            "| {} | {} of {} | {} | {} | {:.3}pi |\n",
            o.name(),
            a.feasibility_match,
            cells.len(),
            a.both_feasible,
            a.within_005pi,
            a.mean_abs_diff_pi
        ));
    }
    md
}
