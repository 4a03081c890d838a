//! Controllers: what the robot is told to do, called once per step before the forces.
//!
//! [`instantiate`] makes the controller of a [`ControlProgram`] (the plan, in
//! [`crate::data::plan`]); [`crate::sim`] calls it once per step through [`Controller`].
//! A controller returns a [`Command`]: the configuration angle to hold and the two belt
//! speeds. The joint actuators (PD with a torque limit, in [`crate::sim`]) track the
//! commanded angle; the belts run at the commanded speeds. Closed-loop manoeuvres
//! implement the same trait.
//!
//! Layer 5 of docs/ARCHITECTURE.md, below [`crate::sim`]: imports `data` and `spec`. A new
//! controller implements [`Controller`] here and gets one line in [`instantiate`].

use crate::data::plan::{Command, ControlProgram, Phase};
use crate::data::state::BodyState;
use crate::spec::scene::Ramp;

pub mod turn;

/// What a controller may look at.
#[derive(Clone, Copy, Debug)]
pub struct Observation {
    /// Simulated time (s).
    pub time_s: f64,
    /// Measured configuration angle (rad).
    pub beta_rad: f64,
    /// Link module state.
    pub link: BodyState,
}

/// A controller, called at a fixed point of every step.
pub trait Controller: Send {
    /// The command for the step starting at `obs.time_s`.
    fn command(&mut self, obs: &Observation) -> Command;

    /// Name of the current phase (`fold`, `turn`, ...), if the controller has phases.
    fn phase(&self) -> Option<&str> {
        None
    }
}

/// Constant inputs.
#[derive(Clone, Debug)]
pub struct Constant(pub Command);

impl Controller for Constant {
    fn command(&mut self, _obs: &Observation) -> Command {
        self.0
    }
}

/// Piecewise-constant or linearly ramped phases.
#[derive(Clone, Debug)]
pub struct Schedule {
    phases: Vec<Phase>,
    current: usize,
}

impl Controller for Schedule {
    fn command(&mut self, obs: &Observation) -> Command {
        let t = obs.time_s;
        while self.current + 1 < self.phases.len() && t >= self.phases[self.current].end_s {
            self.current += 1;
        }
        let Some(ph) = self.phases.get(self.current) else {
            return Command {
                beta_rad: obs.beta_rad,
                v1t_m_s: 0.0,
                v2t_m_s: 0.0,
            };
        };
        match ph.ramp {
            Ramp::Step => ph.to,
            Ramp::Linear => {
                let span = ph.end_s - ph.start_s;
                let u = if span > 0.0 {
                    ((t - ph.start_s) / span).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let lerp = |a: f64, b: f64| a + (b - a) * u;
                Command {
                    beta_rad: lerp(ph.from.beta_rad, ph.to.beta_rad),
                    v1t_m_s: lerp(ph.from.v1t_m_s, ph.to.v1t_m_s),
                    v2t_m_s: lerp(ph.from.v2t_m_s, ph.to.v2t_m_s),
                }
            }
        }
    }

    fn phase(&self) -> Option<&str> {
        self.phases.get(self.current).map(|p| p.name.as_str())
    }
}

/// A fresh controller for one run of `program`.
pub fn instantiate(program: &ControlProgram) -> Box<dyn Controller> {
    match program {
        ControlProgram::Constant(c) => Box::new(Constant(*c)),
        ControlProgram::Schedule(p) => Box::new(Schedule {
            phases: p.clone(),
            current: 0,
        }),
        ControlProgram::Drive {
            plans,
            arm_m,
            d_m,
            stop,
            v_t_m_s,
            tuning,
        } => {
            use crate::control::turn::{DriveController, TurnController};
            let mut turns: Vec<TurnController> = plans
                .iter()
                .map(|p| TurnController::new(p.clone(), *arm_m, *d_m))
                .collect();
            if let Some((seg, d, before)) = stop {
                match turns.last_mut() {
                    // The last corner's depart stops early on the segment before the
                    // impossible corner.
                    Some(_) => {
                        let mut p = plans.last().cloned().expect("non-empty");
                        p.stop_before_end_m = *before;
                        let k = turns.len() - 1;
                        turns[k] = TurnController::new(p, *arm_m, *d_m);
                    }
                    None => turns.push(DriveController::hold_and_stop(
                        *seg, *d, *v_t_m_s, *before, *arm_m, *d_m, *tuning,
                    )),
                }
            }
            Box::new(DriveController::new(turns))
        }
        ControlProgram::Turn { plan, arm_m, d_m } => {
            Box::new(crate::control::turn::TurnController::new(plan.clone(), *arm_m, *d_m))
        }
    }
}
