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

use crate::control::{Controller, Observation};
use crate::data::corridor::{Corner, Segment};
use crate::data::plan::{Command, FoldMode, TurnPlan, TurnTuning};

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
        let k = &self.plan.tuning;
        let kappa = -k.path_gain_y_per_m2 * e_y - k.path_gain_psi_per_m * e_psi;
        PI + (2.0 * self.steer_arm_m * kappa).clamp(-k.max_steer_rad, k.max_steer_rad)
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
        let k = self.plan.tuning;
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
                    if remaining <= k.stop_tolerance_m {
                        self.heading_start = Some(heading);
                        self.enter(TurnPhase::Fold, t);
                        continue;
                    }
                    let f = if driving {
                        1.0
                    } else {
                        (remaining / k.slow_down_m).clamp(k.crawl_fraction, 1.0)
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
                    // Settled: within the tolerance and, stopped, slow enough for the
                    // settle time (or the timeout passed: a fold that cannot finish does
                    // not stall the run). A driving fold moves on when it first comes
                    // within the tolerance: it crosses it at a rate well away from zero,
                    // so the moment is a smooth function of the motion. A threshold on
                    // the rate, which falls to zero as the fold ends, would be crossed
                    // late and at a moment any change of the scheme moves by tens of
                    // milliseconds (docs/MODEL.md section 8.3).
                    let slow = driving || beta_rate < k.settle_rate_rad_s;
                    if (obs.beta_rad - target).abs() < k.settle_tolerance_rad && slow {
                        self.settled_since_s.get_or_insert(t);
                    } else {
                        self.settled_since_s = None;
                    }
                    let settle = if driving { 0.0 } else { k.settle_time_s };
                    let settled = self.settled_since_s.is_some_and(|s| t - s >= settle)
                        || t - self.phase_start_s > k.fold_timeout_s;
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
                    if remaining <= k.stop_tolerance_rad + lead {
                        self.enter(TurnPhase::Unfold, t);
                        continue;
                    }
                    let f = if driving {
                        1.0
                    } else {
                        (remaining / k.slow_down_rad).clamp(k.crawl_fraction, 1.0)
                    };
                    let mut c = drive(self.plan.beta_rad, f);
                    c.v2t_m_s *= self.plan.turn_v2t_ratio;
                    return c;
                }
                TurnPhase::Depart => {
                    let seg = self.plan.seg2;
                    let remaining = seg.along_m(seg.end) - self.plan.stop_before_end_m - seg.along_m(obs.link.pos);
                    if remaining <= k.stop_tolerance_m {
                        self.enter(TurnPhase::Done, t);
                        continue;
                    }
                    let f = (remaining / k.slow_down_m).clamp(k.crawl_fraction, 1.0);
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
        tuning: TurnTuning,
    ) -> TurnController {
        // A plan whose segment 2 is `seg`, entered directly in the depart phase.
        let corner = Corner {
            alpha_rad: -1e-3,
            inner: seg.start,
            outer: seg.start,
        };
        let mut plan = TurnPlan::new(seg, seg, corner, 0.5 * PI, v_t_m_s, d_m, d_m, 1.0).with_tuning(tuning);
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
