//! The verdict of a driven route: reached, or why not and where (docs/MODEL.md section
//! 12.3).

use nalgebra::Vector2;

use super::{GOAL_TOLERANCE_M, RoutePlan};

/// The verdict of a driven route.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// Whether the robot reached the goal: planned through, no wall contact, no fault,
    /// stopped within [`GOAL_TOLERANCE_M`] of the goal.
    pub reached: bool,
    /// Why not, with where.
    pub why: Option<String>,
    /// Where the link's centre stopped (m).
    pub end: Vector2<f64>,
    /// Its distance from the goal (m).
    pub miss_m: f64,
}

/// Judges a drive of `plan` by its outcome (`None`: nothing was driven).
pub fn judge(plan: &RoutePlan, outcome: Option<&crate::run::Outcome>) -> Verdict {
    let goal = Vector2::new(plan.request.goal[0], plan.request.goal[1]);
    let start = Vector2::new(plan.request.start[0], plan.request.start[1]);
    let Some(o) = outcome else {
        let why = plan.blocked.as_ref().map(|b| b.1.clone());
        return Verdict {
            reached: false,
            why,
            end: start,
            miss_m: (goal - start).norm(),
        };
    };
    let end = o.run.samples.last().map_or(start, |s| s.bodies[2].pos);
    let miss = (end - goal).norm();
    let first_contact = o
        .run
        .contacts
        .iter()
        .find(|c| c.kind == crate::sim::contact::ContactKind::Start);
    let why = if let Some((_, why)) = &plan.blocked {
        Some(why.clone())
    } else if let Some(f) = &o.fault {
        Some(format!("the simulation failed: {f}"))
    } else if let Some(c) = first_contact {
        Some(format!(
            "{} touched `{}` at ({:.2}, {:.2}) at t = {:.2} s",
            c.who(),
            c.wall,
            c.point_m[0],
            c.point_m[1],
            c.time_s
        ))
    } else if miss > GOAL_TOLERANCE_M {
        Some(format!(
            "the robot stopped at ({:.2}, {:.2}), {miss:.2} m from the goal (allowed {GOAL_TOLERANCE_M} m)",
            end.x, end.y
        ))
    } else {
        None
    };
    Verdict {
        reached: why.is_none(),
        why,
        end,
        miss_m: miss,
    }
}
