//! The guards run after every step: a non-finite or runaway state, joints coming apart,
//! a wall penetrated too deeply each stop the run with an error naming the step, the
//! body, the quantity, its value and its bound.

use super::*;
use crate::data::robot::BODY_NAMES;

impl Simulation {
    /// Physical bounds on speed (m/s) and yaw rate (rad/s): tracks do not carry a body
    /// faster than their belts, and a fold swings a module's far end at the fold rate
    /// times its reach. Twice that, plus a margin, is a runaway.
    fn runaway_bounds(&self) -> (f64, f64) {
        let r = &self.model.robot;
        let fold_rate = if r.joint.max_fold_rate_rad_s > 0.0 {
            r.joint.max_fold_rate_rad_s
        } else {
            10.0
        };
        let reach = r.arm_m() + 0.5 * r.track_length_m + 0.5 * r.joint_spacing_m;
        let speed = 2.0 * (self.max_belt_m_s + fold_rate * reach) + 1.0;
        let yaw = 2.0 * (self.max_belt_m_s / (0.5 * r.track_width_m) + fold_rate) + 2.0;
        (speed, yaw)
    }

    fn guard_error(
        &self,
        body: &'static str,
        quantity: &'static str,
        value: f64,
        bound: f64,
        hint: &'static str,
    ) -> SimError {
        SimError {
            kind: FaultKind::Guard,
            step: self.step,
            time_s: self.time_s(),
            body,
            quantity,
            value,
            bound,
            hint,
        }
    }

    /// The guards, on the state after a step: non-finite or runaway state, joints
    /// coming apart, a wall penetrated too deeply.
    pub(super) fn guard(&mut self, states: &[BodyState; 3]) -> Result<(), SimError> {
        const STEP_HINT: &str = "the step is probably too large for the forces; lower sim.dt_s";
        let (speed_bound, yaw_bound) = self.runaway_bounds();
        for (i, s) in states.iter().enumerate() {
            let checks: [(&'static str, f64, f64); 4] = [
                ("position_m", s.pos.norm(), 1e5),
                ("speed_m_s", s.vel.norm(), speed_bound),
                ("yaw_rate_rad_s", s.omega_rad_s.abs(), yaw_bound),
                ("angle_rad", s.angle_rad.abs(), 10.0),
            ];
            for (quantity, value, bound) in checks {
                if !value.is_finite() || value > bound {
                    return Err(self.guard_error(BODY_NAMES[i], quantity, value, bound, STEP_HINT));
                }
            }
        }
        let sep = self.joint_separation_m(states);
        for (i, d) in sep.into_iter().enumerate() {
            self.max_joint_separation_m = self.max_joint_separation_m.max(d);
            if !(d <= MAX_JOINT_SEPARATION_M) {
                return Err(self.guard_error(
                    ["joint1", "joint2"][i],
                    "separation_m",
                    d,
                    MAX_JOINT_SEPARATION_M,
                    "the joint constraint cannot hold the modules together; lower sim.dt_s, raise sim.solver_iterations or lower robot.joint gains",
                ));
            }
        }
        if let Some((body, _part, depth)) = self.monitor.as_ref().and_then(|m| m.deepest_now()) {
            if depth > MAX_PENETRATION_M {
                return Err(self.guard_error(
                    BODY_NAMES[body],
                    "wall_penetration_m",
                    depth,
                    MAX_PENETRATION_M,
                    "the robot was driven through a wall; lower sim.dt_s or the speeds",
                ));
            }
        }
        Ok(())
    }
}
