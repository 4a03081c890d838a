//! The paper's conclusions (b), (c) on one corner: the energy-optimal turn against a
//! fixed-beta turn, a side-by-side skid turn and differential track speeds.

use std::f64::consts::PI;

use rayon::prelude::*;
use serde::Serialize;

use crate::analysis::optimize::{Corner, Evaluation, Search, evaluate_at, optimize};
use crate::data::plan::FoldMode;
use crate::data::robot::Robot;
use crate::error::InputError;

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
    let robot = crate::analysis::scenes::robot_of(&corner.robot, &[])?;
    let opt = optimize(corner, search)?;
    let (c1, c2) = (0.5 * corner.b1_m, 0.5 * corner.b2_m);
    let jobs: Vec<(String, FoldMode, f64, f64, f64, Option<f64>)> = vec![
        (
            format!("fixed beta {:.2}pi, stopped fold", fixed_beta_rad / PI),
            FoldMode::Stopped,
            fixed_beta_rad,
            c1,
            c2,
            None,
        ),
        (
            format!("fixed beta {:.2}pi, driving fold", fixed_beta_rad / PI),
            FoldMode::Driving,
            fixed_beta_rad,
            c1,
            c2,
            None,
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
            Some(v2_ratio),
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
                ..evaluate_at(&robot, corner, FoldMode::Stopped, fixed_beta_rad, c1, c2, None)
            },
        }),
    }
    let rest: Vec<Strategy> = jobs
        .into_par_iter()
        .map(|(name, fold, beta, d1, d2, ratio)| Strategy {
            name,
            result: evaluate_at(&robot, corner, fold, beta, d1, d2, ratio),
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
            None,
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
            evaluate_at(robot, corner, FoldMode::Stopped, 0.0, d, d, None)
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
                .unwrap_or_else(|| evaluate_at(robot, corner, FoldMode::Stopped, 0.0, lo, lo, None));
            r.reason = Some(format!(
                "no offset in [{lo:.3}, {hi:.3}] m passes ({}); {room}",
                r.reason.as_deref().unwrap_or("unsafe")
            ));
            r
        }
    };
    Strategy { name, result }
}
