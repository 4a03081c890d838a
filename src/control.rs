//! Controllers: what the robot is told to do, called once per step before the forces.
//!
//! A controller returns a [`Command`]: the configuration angle to hold and the two belt
//! speeds. The joint actuators (PD with a torque limit, in [`crate::sim`]) track the
//! commanded angle; the belts run at the commanded speeds. Closed-loop manoeuvres
//! implement the same trait.

use crate::ground::BodyState;
use crate::scene::Ramp;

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
        plans: Vec<crate::manoeuvre::TurnPlan>,
        /// Joint to track centre distance a (m).
        arm_m: f64,
        /// Joint spacing d (m).
        d_m: f64,
        /// If set: the segment to stop on (before its corner), with the link's offset
        /// from its right wall, and the stopping distance before its end (m).
        stop: Option<(crate::corridor::Segment, f64, f64)>,
        /// Belt speed (m/s).
        v_t_m_s: f64,
    },
    /// The closed-loop corner manoeuvre; `arm_m`, `d_m` of the robot for its steering law.
    Turn {
        /// The plan.
        plan: crate::manoeuvre::TurnPlan,
        /// Joint to track centre distance a (m).
        arm_m: f64,
        /// Joint spacing d (m).
        d_m: f64,
    },
}

impl ControlProgram {
    /// A fresh controller for one run.
    pub fn instantiate(&self) -> Box<dyn Controller> {
        match self {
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
            } => {
                use crate::manoeuvre::{DriveController, TurnController};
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
                            *seg, *d, *v_t_m_s, *before, *arm_m, *d_m,
                        )),
                    }
                }
                Box::new(DriveController::new(turns))
            }
            ControlProgram::Turn { plan, arm_m, d_m } => {
                Box::new(crate::manoeuvre::TurnController::new(plan.clone(), *arm_m, *d_m))
            }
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
