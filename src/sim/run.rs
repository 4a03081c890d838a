//! A whole run: the simulation stepped to its end (or until it is done and at rest, or
//! at the first contact), its trajectory sampled into a [`Run`], observers called.

use super::*;

/// The result of a whole run.
#[derive(Clone, Debug)]
pub struct Run {
    /// Trajectory samples (every `sim.record_every` steps, plus the first and last).
    pub samples: Vec<Sample>,
    /// Names of the controller's phases in order of entry, with their start times.
    pub phases: Vec<(f64, String)>,
    /// The energy ledger at the start of each phase (aligned with `phases`).
    pub phase_ledgers: Vec<Ledger>,
    /// Final energy ledger.
    pub ledger: Ledger,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Wall contact events (empty without a corridor).
    pub contacts: Vec<ContactEvent>,
    /// Minimum clearance of each body to the walls (`None` without a corridor).
    pub min_clearance: Option<Clearance>,
    /// Why the run ended before its duration (`done`, `contact`), if it did.
    pub stopped: Option<&'static str>,
    /// The ledger at the first step at or after the fit window's start and end (`None`
    /// where the run did not get there), for the energy of the steady turn.
    pub window_ledgers: [Option<Ledger>; 2],
    /// Largest distance between the two halves of a joint over the run (m).
    pub max_joint_separation_m: f64,
    /// A corner manoeuvre's exit gate crossed after its fold began: the ledgers of the
    /// steps before and after the crossing, and where between them it happened (0..1).
    pub exit_gate: Option<GateCrossing>,
}

/// Where a run's link centre crossed a line across a segment: the ledgers of the steps
/// on either side, the fraction of the step at which it crossed, and the time (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GateCrossing {
    /// The ledger after the last step before the crossing.
    pub before: Ledger,
    /// The ledger after the step that crossed.
    pub after: Ledger,
    /// Fraction of that step at which the link centre was on the line.
    pub fraction: f64,
    /// Time of the crossing (s), interpolated.
    pub time_s: f64,
}

impl GateCrossing {
    /// `f(ledger)` at the crossing, linear within the step.
    pub fn at(&self, f: impl Fn(&Ledger) -> f64) -> f64 {
        let (a, b) = (f(&self.before), f(&self.after));
        a + self.fraction * (b - a)
    }
}

struct Recorder<'a> {
    /// The latest step's sample, recorded or not (the last sample of a run that stops early).
    latest: Option<Sample>,
    window_s: [f64; 2],
    window_ledgers: [Option<Ledger>; 2],
    every: u64,
    samples: Vec<Sample>,
    phases: Vec<(f64, String)>,
    /// The ledger when each phase began.
    phase_ledgers: Vec<Ledger>,
    /// The ledger after the last step.
    ledger: Ledger,
    last_step: u64,
    /// The exit gate to watch for (segment, distance along it), and the link's last
    /// distance along it with the ledger and time then.
    gate: Option<(crate::data::corridor::Segment, f64)>,
    gate_last: Option<(f64, Ledger, f64)>,
    crossing: Option<GateCrossing>,
    /// Whether the fold has begun (the gate counts only crossings after it).
    fold_seen: bool,
    extra: &'a mut dyn Observer,
}

impl Observer for Recorder<'_> {
    fn step(&mut self, sim: &Simulation, info: &StepInfo) {
        let sample = Sample {
            time_s: info.time_s,
            bodies: info.bodies,
            command: info.command,
            beta_rad: info.beta_rad,
            phase: self.phases.len().saturating_sub(1),
        };
        if info.step % self.every == 0 || info.step == self.last_step {
            self.samples.push(sample);
            self.latest = None;
        } else {
            self.latest = Some(sample);
        }
        // The exit gate, once the fold has begun.
        if let (Some((seg, gate)), None) = (self.gate, self.crossing) {
            let along = seg.along_m(info.bodies[2].pos);
            if let (true, Some((prev, ledger, t))) = (self.fold_seen, self.gate_last) {
                if prev < gate && along >= gate {
                    let fraction = ((gate - prev) / (along - prev)).clamp(0.0, 1.0);
                    self.crossing = Some(GateCrossing {
                        before: ledger,
                        after: info.ledger,
                        fraction,
                        time_s: t + fraction * (info.time_s - t),
                    });
                }
            }
            self.gate_last = Some((along, info.ledger, info.time_s));
        }
        self.ledger = info.ledger;
        for k in 0..2 {
            if self.window_ledgers[k].is_none() && info.time_s >= self.window_s[k] - 1e-9 {
                self.window_ledgers[k] = Some(info.ledger);
            }
        }
        self.extra.step(sim, info);
    }

    fn start(&mut self, sim: &Simulation) {
        self.ledger = *sim.ledger();
        self.extra.start(sim);
    }

    fn phase(&mut self, time_s: f64, name: &str) {
        self.fold_seen |= name == "fold";
        self.phases.push((time_s, name.to_owned()));
        self.phase_ledgers.push(self.ledger);
        self.extra.phase(time_s, name);
    }
}

/// An observer that does nothing.
pub struct NoObserver;

impl Observer for NoObserver {
    fn step(&mut self, _sim: &Simulation, _info: &StepInfo) {}
}

/// Below these speeds a body counts as at rest (for `sim.stop_when_done`).
const REST_SPEED_M_S: f64 = 1e-3;
const REST_YAW_RATE_RAD_S: f64 = 5e-3;

/// Runs a model for its whole duration, recording the trajectory; `observer` sees every
/// step. On a simulation fault, returns the error with the run so far.
pub fn run(model: &Model, observer: &mut dyn Observer) -> Result<Run, (SimError, Run)> {
    run_until(model, observer, None)
}

/// [`run`], stopped with a [`FaultKind::TimedOut`] fault at the first step boundary after
/// `deadline` (wall time, with the limit in seconds for the message), if one is given.
pub fn run_until(
    model: &Model,
    observer: &mut dyn Observer,
    deadline: Option<(std::time::Instant, f64)>,
) -> Result<Run, (SimError, Run)> {
    let mut sim = Simulation::new(model);
    let first = Sample {
        time_s: 0.0,
        bodies: sim.states(),
        command: Command {
            beta_rad: model.initial.beta_rad,
            v1t_m_s: 0.0,
            v2t_m_s: 0.0,
        },
        beta_rad: sim.beta_rad(),
        phase: 0,
    };
    let mut rec = Recorder {
        latest: None,
        window_s: [model.fit_from_s, model.fit_to_s],
        window_ledgers: [None; 2],
        gate: model.control.exit_gate(),
        gate_last: None,
        crossing: None,
        fold_seen: false,
        every: model.sim.record_every,
        samples: vec![first],
        phases: Vec::new(),
        phase_ledgers: Vec::new(),
        ledger: Ledger::default(),
        last_step: model.sim.steps,
        extra: observer,
    };
    rec.start(&sim);
    let mut stopped = None;
    for _ in 0..model.sim.steps {
        let stepped = sim.step(&mut rec).and_then(|()| match deadline {
            Some((at, limit_s)) if std::time::Instant::now() >= at => Err(SimError {
                kind: FaultKind::TimedOut,
                step: sim.steps(),
                time_s: sim.time_s(),
                body: "",
                quantity: "wall time",
                value: limit_s,
                bound: limit_s,
                hint: "",
            }),
            _ => Ok(()),
        });
        if let Err(e) = stepped {
            // The trajectory ends at the last step completed.
            if let Some(s) = rec.latest.take() {
                rec.samples.push(s);
            }
            let partial = Run {
                samples: rec.samples,
                phases: rec.phases,
                phase_ledgers: rec.phase_ledgers,
                ledger: *sim.ledger(),
                steps: sim.steps(),
                duration_s: sim.time_s(),
                contacts: sim.contacts().map_or_else(Vec::new, |m| m.events.clone()),
                min_clearance: sim.contacts().map(|m| m.min_clearance()),
                window_ledgers: rec.window_ledgers,
                stopped: None,
                max_joint_separation_m: sim.max_joint_separation_m(),
                exit_gate: rec.crossing,
            };
            return Err((e, partial));
        }
        // Done, and come to rest: a robot still sliding after its last command can touch a wall.
        let done = model.sim.stop_when_done
            && rec.phases.last().is_some_and(|p| p.1 == "done")
            && sim
                .states()
                .iter()
                .all(|b| b.vel.norm() < REST_SPEED_M_S && b.omega_rad_s.abs() < REST_YAW_RATE_RAD_S);
        let touched = model.sim.stop_at_contact && sim.contacts().is_some_and(|m| !m.events.is_empty());
        if done || touched {
            if let Some(s) = rec.latest.take() {
                rec.samples.push(s);
            }
            stopped = Some(if touched { "contact" } else { "done" });
            break;
        }
    }
    Ok(Run {
        samples: rec.samples,
        phases: rec.phases,
        phase_ledgers: rec.phase_ledgers,
        ledger: *sim.ledger(),
        steps: sim.steps(),
        duration_s: sim.time_s(),
        contacts: sim.contacts().map_or_else(Vec::new, |m| m.events.clone()),
        min_clearance: sim.contacts().map(|m| m.min_clearance()),
        window_ledgers: [rec.window_ledgers[0], rec.window_ledgers[1].or(Some(*sim.ledger()))],
        stopped,
        max_joint_separation_m: sim.max_joint_separation_m(),
        exit_gate: rec.crossing,
    })
}
