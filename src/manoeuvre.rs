//! The turning manoeuvre of the paper's section 4.1, closed loop: approach along
//! segment 1 in line configuration at offset d1 from the inner wall, stop at the planned
//! point, fold to beta, drive the tracks until the heading has changed by alpha
//! (measured), unfold, and drive on along segment 2 at offset d2.
//!
//! Planning: the link centre turns on a circle of radius r about O, where r comes from a
//! radius model (the kinematic r0, or a table calibrated by simulation). O lies `r - d1`
//! beyond inner wall 1 and `r - d2` beyond inner wall 2; the turn starts where the link
//! centre is `r` from O on segment 1's path.
//!
//! On straight segments the robot holds its path with small beta corrections around pi
//! (in line configuration a track speed difference does not steer): a curvature command
//! `kappa = -k_y e_y - k_psi e_psi` becomes `beta = pi + 2 (a + d/2) kappa`, the
//! small-angle inverse of r0(beta).

use std::f64::consts::PI;

use nalgebra::Vector2;

use crate::control::{Command, Controller, Observation};
use crate::corridor::{Corner, Segment};

/// How the turn's radius is predicted for planning.
#[derive(Clone, Debug, PartialEq)]
pub enum RadiusModel {
    /// The kinematic (no-slip) r0(beta), MODEL.md section 3.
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
            stop_before_end_m: 0.6,
            fold: FoldMode::Stopped,
            fold_rate_rad_s: 2.0,
            turn_v2t_ratio: 1.0,
        }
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
    fn target_lateral(&self, seg: &Segment, d: f64) -> f64 {
        self.inner_side * (0.5 * seg.width_m - d)
    }
}

/// Phases of the manoeuvre.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TurnPhase {
    /// Driving along segment 1 to the turn start.
    Approach,
    /// Folding to beta with the tracks stopped.
    Fold,
    /// Driving the tracks until the heading has changed by alpha.
    Turn,
    /// Unfolding to a straight line with the tracks stopped.
    Unfold,
    /// Driving along segment 2.
    Depart,
    /// Stopped at the end.
    Done,
}

impl TurnPhase {
    fn name(self) -> &'static str {
        match self {
            TurnPhase::Approach => "approach",
            TurnPhase::Fold => "fold",
            TurnPhase::Turn => "turn",
            TurnPhase::Unfold => "unfold",
            TurnPhase::Depart => "depart",
            TurnPhase::Done => "done",
        }
    }
}

/// The closed-loop manoeuvre controller.
#[derive(Clone, Debug)]
pub struct TurnController {
    plan: TurnPlan,
    /// `a + d/2` of the robot (m), for the small-angle steering law.
    steer_arm_m: f64,
    phase: TurnPhase,
    phase_start_s: f64,
    heading_start: Option<f64>,
    last_heading: Option<f64>,
    unwrapped_heading: f64,
    last_beta: f64,
    last_time_s: f64,
    /// Since when the fold or unfold has been within tolerance and still.
    settled_since_s: Option<f64>,
}

/// Gains of the path-holding law (1/m^2 and 1/m) and its beta limit (rad).
const K_Y: f64 = 6.0;
const K_PSI: f64 = 4.0;
const MAX_STEER: f64 = 0.15;
/// Distance and heading over which the speed ramps down to a stop (m, rad).
const SLOW_M: f64 = 0.3;
const SLOW_RAD: f64 = 0.3;
/// Crawl speed fraction near a target, and the stop tolerances.
const CRAWL: f64 = 0.08;
const STOP_M: f64 = 0.002;
const STOP_RAD: f64 = 0.002;

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

impl TurnController {
    /// A controller for `plan` on a robot with joint-to-track-centre distance `arm_m`
    /// and joint spacing `d_m`.
    pub fn new(plan: TurnPlan, arm_m: f64, d_m: f64) -> Self {
        Self {
            plan,
            steer_arm_m: arm_m + 0.5 * d_m,
            phase: TurnPhase::Approach,
            phase_start_s: 0.0,
            heading_start: None,
            last_heading: None,
            unwrapped_heading: 0.0,
            last_beta: PI,
            last_time_s: 0.0,
            settled_since_s: None,
        }
    }

    /// The plan.
    pub fn plan(&self) -> &TurnPlan {
        &self.plan
    }

    fn hold_path(&self, seg: &Segment, d: f64, obs: &Observation, heading: f64) -> f64 {
        let e_y = seg.lateral_m(obs.link.pos) - self.plan.target_lateral(seg, d);
        let e_psi = wrap(heading - seg.heading_rad);
        let kappa = -K_Y * e_y - K_PSI * e_psi;
        PI + (2.0 * self.steer_arm_m * kappa).clamp(-MAX_STEER, MAX_STEER)
    }

    /// Heading still to turn (rad, positive while turning towards the goal). The turn
    /// counts from the segment heading, so that an approach that ended slightly crooked
    /// still leaves along segment 2.
    fn remaining_heading(&self, heading: f64) -> f64 {
        let goal = self.plan.seg1.heading_rad + self.plan.corner.alpha_rad;
        let start = self.heading_start.unwrap_or(heading);
        let goal = start + wrap(goal - start);
        (goal - heading) * self.plan.inner_side
    }

    /// Heading a driving unfold will still turn: the yaw rate falls about linearly to
    /// zero over the unfold.
    fn unfold_lead(&self, obs: &Observation) -> f64 {
        let t_u = (PI - obs.beta_rad).abs() / self.plan.fold_rate_rad_s.max(1e-6);
        0.5 * obs.link.omega_rad_s.abs() * t_u
    }

    fn enter(&mut self, phase: TurnPhase, t: f64) {
        self.phase = phase;
        self.phase_start_s = t;
        self.settled_since_s = None;
    }
}

impl Controller for TurnController {
    fn command(&mut self, obs: &Observation) -> Command {
        let t = obs.time_s;
        let raw = obs.link.angle_rad;
        match self.last_heading {
            None => self.unwrapped_heading = raw,
            Some(prev) => self.unwrapped_heading += wrap(raw - prev),
        }
        self.last_heading = Some(raw);
        let heading = self.unwrapped_heading;
        let dt = t - self.last_time_s;
        let beta_rate = if dt > 0.0 {
            (obs.beta_rad - self.last_beta).abs() / dt
        } else {
            0.0
        };
        self.last_beta = obs.beta_rad;
        self.last_time_s = t;
        let v = self.plan.v_t_m_s;
        let stop = |beta: f64| Command {
            beta_rad: beta,
            v1t_m_s: 0.0,
            v2t_m_s: 0.0,
        };
        let drive = |beta: f64, f: f64| Command {
            beta_rad: beta,
            v1t_m_s: v * f,
            v2t_m_s: v * f,
        };
        loop {
            match self.phase {
                TurnPhase::Approach => {
                    let seg = self.plan.seg1;
                    let driving = self.plan.fold == FoldMode::Driving;
                    // A driving fold starts half its duration early, centred on the plan.
                    let lead = if driving {
                        0.5 * v * self.plan.fold_time_s()
                    } else {
                        0.0
                    };
                    let remaining = seg.along_m(self.plan.turn_start) - lead - seg.along_m(obs.link.pos);
                    if remaining <= STOP_M {
                        self.heading_start = Some(heading);
                        self.enter(TurnPhase::Fold, t);
                        continue;
                    }
                    let f = if driving {
                        1.0
                    } else {
                        (remaining / SLOW_M).clamp(CRAWL, 1.0)
                    };
                    return drive(self.hold_path(&seg, self.plan.d1_m, obs, heading), f);
                }
                TurnPhase::Fold | TurnPhase::Unfold => {
                    let folding = self.phase == TurnPhase::Fold;
                    let target = if folding { self.plan.beta_rad } else { PI };
                    let driving = self.plan.fold == FoldMode::Driving;
                    if driving && folding && self.remaining_heading(heading) <= self.unfold_lead(obs) {
                        // A small turn can be done by the fold alone.
                        self.enter(TurnPhase::Unfold, t);
                        continue;
                    }
                    // Settled: within 0.01 rad and slower than 0.05 rad/s for 0.1 s (or
                    // 10 s passed: a fold that cannot finish does not stall the run).
                    if (obs.beta_rad - target).abs() < 0.01 && beta_rate < 0.05 {
                        self.settled_since_s.get_or_insert(t);
                    } else {
                        self.settled_since_s = None;
                    }
                    let settle = if driving { 0.0 } else { 0.1 };
                    let settled =
                        self.settled_since_s.is_some_and(|s| t - s >= settle) || t - self.phase_start_s > 10.0;
                    if settled {
                        if folding {
                            self.enter(TurnPhase::Turn, t);
                        } else {
                            self.enter(TurnPhase::Depart, t);
                        }
                        continue;
                    }
                    return if driving { drive(target, 1.0) } else { stop(target) };
                }
                TurnPhase::Turn => {
                    let remaining = self.remaining_heading(heading);
                    let driving = self.plan.fold == FoldMode::Driving;
                    let lead = if driving { self.unfold_lead(obs) } else { 0.0 };
                    if remaining <= STOP_RAD + lead {
                        self.enter(TurnPhase::Unfold, t);
                        continue;
                    }
                    let f = if driving {
                        1.0
                    } else {
                        (remaining / SLOW_RAD).clamp(CRAWL, 1.0)
                    };
                    let mut c = drive(self.plan.beta_rad, f);
                    c.v2t_m_s *= self.plan.turn_v2t_ratio;
                    return c;
                }
                TurnPhase::Depart => {
                    let seg = self.plan.seg2;
                    let remaining = seg.along_m(seg.end) - self.plan.stop_before_end_m - seg.along_m(obs.link.pos);
                    if remaining <= STOP_M {
                        self.enter(TurnPhase::Done, t);
                        continue;
                    }
                    let f = (remaining / SLOW_M).clamp(CRAWL, 1.0);
                    return drive(self.hold_path(&seg, self.plan.d2_m, obs, heading), f);
                }
                TurnPhase::Done => return stop(PI),
            }
        }
    }

    fn phase(&self) -> Option<&str> {
        Some(self.phase.name())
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

/// Drives a whole corridor: one planned turn per corner, each depart handing over to the
/// next corner's approach (both hold the same segment's path). With `stop_before` the run
/// ends on the segment before that corner.
#[derive(Clone, Debug)]
pub struct DriveController {
    turns: Vec<TurnController>,
    current: usize,
    label: String,
}

impl DriveController {
    /// A controller for consecutive corner plans (corner k's seg2 is corner k+1's seg1).
    pub fn new(turns: Vec<TurnController>) -> Self {
        let label = Self::label_of(&turns, 0);
        Self {
            turns,
            current: 0,
            label,
        }
    }

    fn label_of(turns: &[TurnController], k: usize) -> String {
        turns
            .get(k)
            .map_or_else(|| "done".into(), |t| format!("corner{} {}", k, t.phase.name()))
    }

    /// A controller that only holds segment `seg`'s path at `d` from its right wall and
    /// stops `stop_before_end_m` before its end.
    pub fn hold_and_stop(
        seg: Segment,
        d_m: f64,
        v_t_m_s: f64,
        stop_before_end_m: f64,
        arm_m: f64,
        d_link_m: f64,
    ) -> TurnController {
        // A plan whose segment 2 is `seg`, entered directly in the depart phase.
        let corner = Corner {
            alpha_rad: -1e-3,
            inner: seg.start,
            outer: seg.start,
        };
        let mut plan = TurnPlan::new(seg, seg, corner, 0.5 * PI, v_t_m_s, d_m, d_m, 1.0);
        plan.stop_before_end_m = stop_before_end_m;
        let mut t = TurnController::new(plan, arm_m, d_link_m);
        t.phase = TurnPhase::Depart;
        t
    }
}

impl Controller for DriveController {
    fn command(&mut self, obs: &Observation) -> Command {
        loop {
            let k = self.current;
            let c = self.turns[k].command(obs);
            if self.turns[k].phase == TurnPhase::Depart && k + 1 < self.turns.len() {
                self.current += 1;
                continue;
            }
            let label = Self::label_of(&self.turns, self.current);
            if label != self.label {
                self.label = label;
            }
            return c;
        }
    }

    fn phase(&self) -> Option<&str> {
        Some(&self.label)
    }
}
