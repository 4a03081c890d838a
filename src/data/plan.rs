//! Controller plans: what a compiled scene tells the robot to do, as data. The
//! controllers that execute them, step by step, are in [`crate::control`].
//!
//! A [`ControlProgram`] is constant inputs, a schedule of phases, or closed-loop corner
//! manoeuvres, each corner a [`TurnPlan`] (the paper's section 4.1): the turn circle of
//! radius r about O, where r comes from a [`RadiusModel`] (the kinematic r0, or a
//! [`Calibration`] measured by simulation).

use std::f64::consts::PI;

use nalgebra::Vector2;

use crate::data::corridor::{Corner, Segment};
use crate::spec::scene::Ramp;

/// Inputs for one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Configuration angle to hold (rad, in (0, 2 pi); pi = straight line).
    pub beta_rad: f64,
    /// Track 1 belt speed (m/s).
    pub v1t_m_s: f64,
    /// Track 2 belt speed (m/s).
    pub v2t_m_s: f64,
}

/// One phase of a schedule, compiled: absolute times, all inputs set.
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    /// Name shown in events.
    pub name: String,
    /// Start time (s).
    pub start_s: f64,
    /// End time (s).
    pub end_s: f64,
    /// Inputs at the start of the phase (the previous phase's end, or the initial state).
    pub from: Command,
    /// Inputs at the end of the phase.
    pub to: Command,
    /// How `from` becomes `to`.
    pub ramp: Ramp,
}

/// A compiled controller description, instantiated per run.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlProgram {
    /// Constant inputs.
    Constant(Command),
    /// Phases in time order; after the last one its end inputs are held.
    Schedule(Vec<Phase>),
    /// A whole corridor, corner after corner.
    Drive {
        /// One plan per corner driven through, in order.
        plans: Vec<TurnPlan>,
        /// Joint to track centre distance a (m).
        arm_m: f64,
        /// Joint spacing d (m).
        d_m: f64,
        /// If set: the segment to stop on (before its corner), with the link's offset
        /// from its right wall, and the stopping distance before its end (m).
        stop: Option<(Segment, f64, f64)>,
        /// Belt speed (m/s).
        v_t_m_s: f64,
        /// The controllers' tuning.
        tuning: TurnTuning,
    },
    /// The closed-loop corner manoeuvre; `arm_m`, `d_m` of the robot for its steering law.
    Turn {
        /// The plan.
        plan: TurnPlan,
        /// Joint to track centre distance a (m).
        arm_m: f64,
        /// Joint spacing d (m).
        d_m: f64,
    },
}

/// How far past the plan's turn end, along segment 2, the manoeuvre's energy is measured
/// (m): beyond the end of a driving unfold (it finishes about half its duration after the
/// turn end) and of a stopped one's settling, short of the stop point (docs/MODEL.md
/// section 8.3).
pub const EXIT_GATE_M: f64 = 1.0;

impl TurnPlan {
    /// The manoeuvre's exit gate: segment 2 and the distance along it
    /// ([`Segment::along_m`]) [`EXIT_GATE_M`] past the planned turn end.
    pub fn exit_gate(&self) -> (Segment, f64) {
        (self.seg2, self.seg2.along_m(self.turn_end) + EXIT_GATE_M)
    }
}

impl ControlProgram {
    /// The exit gate of a single corner manoeuvre ([`TurnPlan::exit_gate`]); `None` for
    /// other programs.
    pub fn exit_gate(&self) -> Option<(Segment, f64)> {
        match self {
            ControlProgram::Turn { plan, .. } => Some(plan.exit_gate()),
            _ => None,
        }
    }

    /// The configuration angle commanded at t = 0.
    pub fn initial_beta_rad(&self) -> f64 {
        match self {
            ControlProgram::Constant(c) => c.beta_rad,
            ControlProgram::Schedule(p) => p.first().map_or(std::f64::consts::PI, |ph| match ph.ramp {
                Ramp::Step => ph.to.beta_rad,
                Ramp::Linear => ph.from.beta_rad,
            }),
            ControlProgram::Turn { .. } | ControlProgram::Drive { .. } => std::f64::consts::PI,
        }
    }

    /// The command held over the whole window `[from_s, to_s]`, when the inputs do not
    /// change in it: constant inputs, or the phases of a schedule active in the window
    /// all giving one command (a linear ramp only where it has reached its end). `None`
    /// for closed-loop controllers, whose commands follow the robot.
    pub fn constant_over(&self, from_s: f64, to_s: f64) -> Option<Command> {
        let phases = match self {
            ControlProgram::Constant(c) => return Some(*c),
            ControlProgram::Schedule(p) => p,
            ControlProgram::Turn { .. } | ControlProgram::Drive { .. } => return None,
        };
        let mut held: Option<Command> = None;
        let n = phases.len();
        for (k, ph) in phases.iter().enumerate() {
            // The schedule moves on from phase k at its end; the last phase lasts forever.
            let start = if k == 0 { f64::NEG_INFINITY } else { ph.start_s };
            let end = if k + 1 == n { f64::INFINITY } else { ph.end_s };
            let (lo, hi) = (start.max(from_s), end.min(to_s));
            if lo > hi || (lo == hi && hi == end) {
                continue;
            }
            let cmd = match ph.ramp {
                Ramp::Step => ph.to,
                Ramp::Linear if ph.from == ph.to => ph.to,
                Ramp::Linear => {
                    if lo >= ph.end_s {
                        ph.to
                    } else if hi <= ph.start_s {
                        ph.from
                    } else {
                        return None;
                    }
                }
            };
            match held {
                None => held = Some(cmd),
                Some(h) if h == cmd => {}
                Some(_) => return None,
            }
        }
        held
    }
}

/// How the turn's radius is predicted for planning.
#[derive(Clone, Debug, PartialEq)]
pub enum RadiusModel {
    /// The kinematic (no-slip) r0(beta), docs/MODEL.md section 3.
    Kinematic,
    /// A table `(beta, radius)` measured by simulation, sorted by beta; linear
    /// interpolation.
    Calibrated(Vec<(f64, f64)>),
}

impl RadiusModel {
    /// Planned radius (m) at `beta` (in (0, pi]); `r0` is the kinematic radius.
    pub fn radius_m(&self, beta_rad: f64, r0: f64) -> f64 {
        match self {
            RadiusModel::Kinematic => r0,
            RadiusModel::Calibrated(t) => {
                let i = t.partition_point(|(b, _)| *b < beta_rad);
                match (i, t.len()) {
                    (_, 0) => r0,
                    (0, _) => t[0].1,
                    (i, n) if i >= n => t[n - 1].1,
                    (i, _) => {
                        let ((b0, r0_), (b1, r1)) = (t[i - 1], t[i]);
                        r0_ + (r1 - r0_) * (beta_rad - b0) / (b1 - b0)
                    }
                }
            }
        }
    }
}

/// The turn controller's tuning (`[control.tuning]`): the path-holding law, the belt
/// slow-down near targets, the stop and settle tolerances. The defaults are the values
/// every published result was made with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnTuning {
    /// Path-holding gain on the lateral error, `kappa = -k_y e_y - k_psi e_psi` (1/m^2).
    pub path_gain_y_per_m2: f64,
    /// Path-holding gain on the heading error (1/m).
    pub path_gain_psi_per_m: f64,
    /// Limit of the path-holding correction of beta around pi (rad).
    pub max_steer_rad: f64,
    /// Distance before a stop over which the belts slow down (m): the approach of a
    /// stopped fold and the end of the depart.
    pub slow_down_m: f64,
    /// Heading still to turn over which a stopped-fold turn slows down (rad).
    pub slow_down_rad: f64,
    /// The slowest belt speed of a slow-down, as a fraction of the belt speed.
    pub crawl_fraction: f64,
    /// Distance within which a target point counts as reached (m).
    pub stop_tolerance_m: f64,
    /// Heading within which the turn counts as done (rad).
    pub stop_tolerance_rad: f64,
    /// A fold or unfold is settled within this of its target beta (rad) ...
    pub settle_tolerance_rad: f64,
    /// ... moving slower than this (rad/s) ...
    pub settle_rate_rad_s: f64,
    /// ... for this long, with the tracks stopped (s; a driving fold moves on at once).
    pub settle_time_s: f64,
    /// A fold or unfold that has not settled after this long moves on anyway (s).
    pub fold_timeout_s: f64,
    /// Where the run stops before the end of the last segment (m).
    pub stop_margin_m: f64,
    /// The fold rate used for timing a driving fold when the robot's joints have no fold
    /// rate limit (rad/s).
    pub fallback_fold_rate_rad_s: f64,
}

impl Default for TurnTuning {
    fn default() -> Self {
        Self {
            path_gain_y_per_m2: 6.0,
            path_gain_psi_per_m: 4.0,
            max_steer_rad: 0.15,
            slow_down_m: 0.3,
            slow_down_rad: 0.3,
            crawl_fraction: 0.08,
            stop_tolerance_m: 0.002,
            stop_tolerance_rad: 0.002,
            settle_tolerance_rad: 0.01,
            settle_rate_rad_s: 0.05,
            settle_time_s: 0.1,
            fold_timeout_s: 10.0,
            stop_margin_m: 0.6,
            fallback_fold_rate_rad_s: 2.0,
        }
    }
}

/// A planned turn, compiled from the scene and the corridor.
#[derive(Clone, Debug, PartialEq)]
pub struct TurnPlan {
    /// Segment before the corner.
    pub seg1: Segment,
    /// Segment after the corner.
    pub seg2: Segment,
    /// The corner.
    pub corner: Corner,
    /// +1 when the inner wall is the left wall (a left turn), -1 for a right turn.
    pub inner_side: f64,
    /// Configuration angle of the turn as commanded (mirrored for left turns), rad.
    pub beta_rad: f64,
    /// Belt speed (m/s).
    pub v_t_m_s: f64,
    /// Offset of the link centre from inner wall 1 before the turn (m).
    pub d1_m: f64,
    /// Offset from inner wall 2 after the turn (m).
    pub d2_m: f64,
    /// Planned radius of the link centre's turn (m).
    pub radius_m: f64,
    /// Planned turn centre O (m).
    pub center: Vector2<f64>,
    /// Where the turn starts (link centre) (m).
    pub turn_start: Vector2<f64>,
    /// Where it ends (m).
    pub turn_end: Vector2<f64>,
    /// Distance before the end of segment 2 where the run stops (m).
    pub stop_before_end_m: f64,
    /// How the robot folds and unfolds.
    pub fold: FoldMode,
    /// Rate of the commanded beta during folds (rad/s), for timing a driving fold.
    pub fold_rate_rad_s: f64,
    /// Track 2's belt speed over track 1's during the turn phase (1 = equal).
    pub turn_v2t_ratio: f64,
    /// The controller's tuning.
    pub tuning: TurnTuning,
}

/// How the robot transforms around the turn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FoldMode {
    /// Stop, fold with the tracks stopped, turn, stop, unfold with the tracks stopped
    /// (the paper's sequence): the modules swing against sliding friction.
    Stopped,
    /// Fold while driving, centred on the planned turn start; unfold while driving,
    /// started early by the heading the unfold itself will turn. With the belts running,
    /// slip is measured against the belt speed, so the swing meets a nearly viscous force.
    Driving,
}

impl FoldMode {
    /// As written in scene files (`control.fold`).
    pub fn as_str(self) -> &'static str {
        match self {
            FoldMode::Stopped => "stopped",
            FoldMode::Driving => "driving",
        }
    }
}

impl std::fmt::Display for FoldMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

fn intersect(p: Vector2<f64>, u: Vector2<f64>, q: Vector2<f64>, v: Vector2<f64>) -> Vector2<f64> {
    let den = u.x * v.y - u.y * v.x;
    let w = q - p;
    p + ((w.x * v.y - w.y * v.x) / den) * u
}

impl TurnPlan {
    /// Plans the turn at `corner` for offsets `d1`, `d2` and radius `r` (m).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        seg1: Segment,
        seg2: Segment,
        corner: Corner,
        beta_fold_rad: f64,
        v_t_m_s: f64,
        d1_m: f64,
        d2_m: f64,
        radius_m: f64,
    ) -> Self {
        let tuning = TurnTuning::default();
        let s = if corner.alpha_rad > 0.0 { 1.0 } else { -1.0 };
        let l1 = seg1.start + s * (0.5 * seg1.width_m - d1_m + radius_m) * seg1.left();
        let l2 = seg2.start + s * (0.5 * seg2.width_m - d2_m + radius_m) * seg2.left();
        let center = intersect(l1, seg1.dir(), l2, seg2.dir());
        let turn_start = center - s * radius_m * seg1.left();
        let turn_end = center - s * radius_m * seg2.left();
        // A right (clockwise) turn folds to beta < pi; a left turn to the mirror V.
        let beta_rad = if s > 0.0 {
            2.0 * PI - beta_fold_rad
        } else {
            beta_fold_rad
        };
        Self {
            seg1,
            seg2,
            corner,
            inner_side: s,
            beta_rad,
            v_t_m_s,
            d1_m,
            d2_m,
            radius_m,
            center,
            turn_start,
            turn_end,
            stop_before_end_m: tuning.stop_margin_m,
            fold: FoldMode::Stopped,
            fold_rate_rad_s: tuning.fallback_fold_rate_rad_s,
            turn_v2t_ratio: 1.0,
            tuning,
        }
    }

    /// The same plan with another tuning (and its stop margin).
    pub fn with_tuning(mut self, tuning: TurnTuning) -> Self {
        self.tuning = tuning;
        self.stop_before_end_m = tuning.stop_margin_m;
        self
    }

    /// The same plan with another fold mode and fold rate.
    pub fn with_fold(mut self, fold: FoldMode, fold_rate_rad_s: f64) -> Self {
        self.fold = fold;
        self.fold_rate_rad_s = fold_rate_rad_s;
        self
    }

    /// Duration of a fold from pi to the plan's beta at the fold rate (s).
    pub fn fold_time_s(&self) -> f64 {
        (PI - self.beta_rad).abs() / self.fold_rate_rad_s.max(1e-6)
    }

    /// Lateral target of the link centre on a segment: `d` from its inner wall.
    pub fn target_lateral(&self, seg: &Segment, d: f64) -> f64 {
        self.inner_side * (0.5 * seg.width_m - d)
    }
}

/// A radius calibration file (`ameoba calibrate` writes it): steady-turn radii of the
/// link centre measured by simulation over a beta grid, for one robot, ground model and
/// belt speed.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// Robot name it was measured for.
    pub robot: String,
    /// Ground model (`patch` or `lumped`).
    pub ground: String,
    /// Belt speed (m/s).
    pub v_t_m_s: f64,
    /// Configuration angles (rad, increasing, in (0, pi)).
    pub beta_rad: Vec<f64>,
    /// Measured steady radii (m).
    pub radius_m: Vec<f64>,
    /// How it was made.
    pub note: Option<String>,
}

impl Calibration {
    /// Checks the table and turns it into a radius model.
    pub fn to_model(&self) -> Result<RadiusModel, String> {
        if self.beta_rad.len() != self.radius_m.len() || self.beta_rad.len() < 2 {
            return Err(format!(
                "beta_rad and radius_m must have the same length, at least 2 (got {} and {})",
                self.beta_rad.len(),
                self.radius_m.len()
            ));
        }
        if self.beta_rad.windows(2).any(|w| !(w[1] > w[0])) || self.beta_rad.iter().any(|b| !(*b > 0.0 && *b < PI)) {
            return Err("beta_rad must increase strictly within (0, pi)".into());
        }
        if self.radius_m.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
            return Err("radius_m must be finite and positive".into());
        }
        Ok(RadiusModel::Calibrated(
            self.beta_rad
                .iter()
                .copied()
                .zip(self.radius_m.iter().copied())
                .collect(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schedule_is_constant_over_a_window_only_where_its_inputs_hold() {
        let c = |beta_rad: f64, v: f64| Command {
            beta_rad,
            v1t_m_s: v,
            v2t_m_s: v,
        };
        let phase = |start_s: f64, end_s: f64, from: Command, to: Command, ramp: Ramp| Phase {
            name: "p".into(),
            start_s,
            end_s,
            from,
            to,
            ramp,
        };
        // straight 0-1.5, fold (linear) 1.5-2.5, hold 2.5-4.5, unfold (linear) 4.5-5.5.
        let (line, v) = (c(PI, 1.0), c(0.6 * PI, 1.0));
        let p = ControlProgram::Schedule(vec![
            phase(0.0, 1.5, line, line, Ramp::Step),
            phase(1.5, 2.5, line, v, Ramp::Linear),
            phase(2.5, 4.5, v, v, Ramp::Step),
            phase(4.5, 5.5, v, line, Ramp::Linear),
        ]);
        assert_eq!(
            p.constant_over(2.5, 4.5),
            Some(v),
            "the hold, ending where the unfold starts"
        );
        assert_eq!(
            p.constant_over(0.0, 1.5),
            Some(line),
            "the straight, up to the fold's start"
        );
        assert_eq!(p.constant_over(2.0, 3.0), None, "inside the fold's ramp");
        assert_eq!(p.constant_over(4.0, 5.0), None, "into the unfold");
        assert_eq!(p.constant_over(6.0, 9.0), Some(line), "after the last ramp has ended");
        assert_eq!(p.constant_over(1.0, 2.0), None);
        assert_eq!(ControlProgram::Constant(v).constant_over(0.0, 1e9), Some(v));
    }
}
