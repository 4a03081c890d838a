//! A learning environment: episodes in seeded corridors that the agent drives by belt
//! speeds and the fold, stepped in the rapier world like every other run. The Python
//! package wraps it as a Gymnasium environment (`ameoba.gym`) and a vector environment
//! that steps many robots in parallel ([`vector`]); docs/PYTHON.md sets out its spaces,
//! reward, termination and seeding.
//!
//! Each step holds the agent's command for `control_period_s` of simulated time (several
//! simulation steps); the joints track the commanded beta at the robot's fold rate and
//! torque limits, the belts run at the commanded speeds. The expert runs the same
//! episodes under the drive controller, each corner's turn chosen by the optimiser.

use std::f64::consts::PI;

use rapier2d::prelude::{Pose, SharedShape};

use crate::analysis::design::nsga::Rng;
use crate::data::plan::Command;
use crate::data::robot::Robot;
use crate::error::InputError;
use crate::sim::{Ledger, Observer, Simulation, StepInfo};
use crate::spec::scene::{InitialSpec, RobotSpec};
use crate::spec::source::Source;

pub mod corridors;
pub mod observe;
pub mod render;
pub mod vector;

pub use corridors::CorridorDistribution;
use observe::{Centreline, Ray};

/// The settings of an environment.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvConfig {
    /// The robot (default: the prototype).
    pub robot: RobotSpec,
    /// The corridors episodes are drawn from.
    pub corridors: CorridorDistribution,
    /// Number of wall-distance rays.
    pub rays: usize,
    /// Longest ray (m): farther walls read as this.
    pub ray_range_m: f64,
    /// Simulated time one step holds its command (s).
    pub control_period_s: f64,
    /// Simulated time after which an episode is truncated (s).
    pub time_limit_s: f64,
    /// Belt speed at action +-1 (m/s).
    pub max_belt_m_s: f64,
    /// Reward lost per joule of motor energy (1/J).
    pub energy_weight_per_j: f64,
    /// Reward lost per step that touches a wall.
    pub contact_penalty: f64,
    /// In contact this long (s) with less than 5 cm of progress: wedged, the episode ends.
    pub wedged_after_s: f64,
    /// The exit: this far before the end of the last segment (m).
    pub exit_margin_m: f64,
    /// Drive each episode with the optimiser's turns instead of the agent's actions.
    pub expert: bool,
    /// With `expert`: the optimiser's quick search (beta by 0.1 pi, no refinement).
    pub expert_quick: bool,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            robot: RobotSpec::preset("prototype"),
            corridors: CorridorDistribution::default(),
            rays: 16,
            ray_range_m: 3.0,
            control_period_s: 0.02,
            time_limit_s: 40.0,
            max_belt_m_s: 1.0,
            energy_weight_per_j: 0.01,
            contact_penalty: 0.1,
            wedged_after_s: 2.0,
            exit_margin_m: 1.0,
            expert: false,
            expert_quick: true,
        }
    }
}

/// Observation entries before the rays, in order (docs/PYTHON.md).
pub const OBS_NAMES: [&str; 13] = [
    "lateral_offset",
    "heading_error_sin",
    "heading_error_cos",
    "to_corner_m",
    "next_turn_rad",
    "width_m",
    "next_width_m",
    "beta_rad",
    "beta_rate_rad_s",
    "v1t_m_s",
    "v2t_m_s",
    "forward_speed_m_s",
    "yaw_rate_rad_s",
];

/// Each observation entry's bounds (the rays' after [`OBS_NAMES`]'); values are clipped
/// to them.
pub fn obs_bounds(cfg: &EnvConfig) -> (Vec<f32>, Vec<f32>) {
    let v = cfg.max_belt_m_s as f32;
    let mut lo = vec![
        -4.0, -1.0, -1.0, -5.0, -PI as f32, 0.0, 0.0, 0.0, -20.0, -v, -v, -5.0, -20.0,
    ];
    let mut hi = vec![
        4.0,
        1.0,
        1.0,
        25.0,
        PI as f32,
        5.0,
        5.0,
        2.0 * PI as f32,
        20.0,
        v,
        v,
        5.0,
        20.0,
    ];
    lo.extend(std::iter::repeat_n(0.0, cfg.rays));
    hi.extend(std::iter::repeat_n(cfg.ray_range_m as f32, cfg.rays));
    (lo, hi)
}

/// What a step reports beside the observation and reward.
#[derive(Clone, Debug, PartialEq)]
pub struct StepReport {
    /// Reached the exit.
    pub success: bool,
    /// In contact too long without progress.
    pub wedged: bool,
    /// The simulation fault that ended the episode, if one did.
    pub fault: Option<String>,
    /// Arc length reached along the centreline (m).
    pub progress_m: f64,
    /// Centreline length of the corridor (m).
    pub length_m: f64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Motor energy of the episode so far (J, eq. 25 with the drive efficiency).
    pub electrical_j: f64,
    /// The energy ledger of the episode so far.
    pub ledger: Ledger,
    /// A wall touched during this step.
    pub contact: bool,
    /// Contacts begun so far this episode.
    pub contacts: usize,
    /// Smallest wall clearance so far (m; negative: penetration).
    pub min_clearance_m: f64,
    /// The command the belts and joints ran during this step.
    pub command: Command,
}

/// One step's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The observation after the step.
    pub obs: Vec<f32>,
    /// The reward of the step.
    pub reward: f64,
    /// The episode ended: exit, wedged or a fault.
    pub terminated: bool,
    /// The time limit ended the episode.
    pub truncated: bool,
    /// The rest.
    pub report: StepReport,
}

/// An episode under way.
struct Episode {
    sim: Simulation,
    line: Centreline,
    walls: Vec<(Pose, SharedShape)>,
    s_m: f64,
    beta_rad: f64,
    command: Command,
    /// (time, arc length) when the current contact began.
    contact_since: Option<(f64, f64)>,
    done: bool,
    recorder: Option<crate::output::record::Recorder>,
    touched: bool,
}

/// Watches the steps of one agent step: wall contact, the command, the recording.
struct StepWatch<'a> {
    touched: bool,
    command: Option<Command>,
    recorder: Option<&'a mut crate::output::record::Recorder>,
}

impl Observer for StepWatch<'_> {
    fn start(&mut self, sim: &Simulation) {
        if let Some(r) = self.recorder.as_deref_mut() {
            r.start(sim);
        }
    }
    fn step(&mut self, sim: &Simulation, info: &StepInfo) {
        self.touched |= sim.contacts().is_some_and(|m| m.deepest_now().is_some());
        self.command = Some(info.command);
        if let Some(r) = self.recorder.as_deref_mut() {
            r.step(sim, info);
        }
    }
    fn phase(&mut self, time_s: f64, name: &str) {
        if let Some(r) = self.recorder.as_deref_mut() {
            r.phase(time_s, name);
        }
    }
}

/// A learning environment: one robot, one corridor per episode.
pub struct Env {
    cfg: EnvConfig,
    robot: Robot,
    rays: Vec<Ray>,
    substeps: u64,
    fold_half_range_rad: f64,
    rng: Rng,
    /// Boxed: taken out and put back at every step without copying the rapier world.
    episode: Option<Box<Episode>>,
    record_next: Option<crate::output::record::RecordOptions>,
    ray_scratch: Vec<f64>,
    bounds: (Vec<f32>, Vec<f32>),
}

fn bad(field: &str, message: String) -> InputError {
    InputError::Field {
        location: "environment settings".into(),
        field: field.into(),
        message,
    }
}

impl Env {
    /// An environment with settings `cfg`, checked.
    pub fn new(cfg: EnvConfig) -> Result<Self, InputError> {
        cfg.corridors
            .check()
            .map_err(|(f, m)| bad(&format!("corridors.{f}"), m))?;
        let range = |name: &str, v: f64, lo: f64, hi: f64, unit: &str| {
            if v.is_finite() && lo <= v && v <= hi {
                Ok(())
            } else {
                Err(bad(name, format!("{v}: allowed [{lo}, {hi}] {unit}")))
            }
        };
        if !(1..=256).contains(&cfg.rays) {
            return Err(bad("rays", format!("{}: allowed 1 to 256", cfg.rays)));
        }
        range("ray_range_m", cfg.ray_range_m, 0.1, 50.0, "m")?;
        range("control_period_s", cfg.control_period_s, 0.001, 1.0, "s")?;
        range("time_limit_s", cfg.time_limit_s, 0.1, 3600.0, "s")?;
        range("max_belt_m_s", cfg.max_belt_m_s, 0.01, 5.0, "m/s")?;
        range("energy_weight_per_j", cfg.energy_weight_per_j, 0.0, 100.0, "1/J")?;
        range("contact_penalty", cfg.contact_penalty, 0.0, 100.0, "")?;
        range("wedged_after_s", cfg.wedged_after_s, 0.1, 3600.0, "s")?;
        range(
            "exit_margin_m",
            cfg.exit_margin_m,
            0.0,
            cfg.corridors.length_m.0,
            "m (the shortest segment)",
        )?;
        let robot = crate::analysis::scenes::robot_of(&cfg.robot, &[])?;
        // One probe scene for the step size: the simulation step the scene gets.
        let probe = Self::compile(&cfg, &robot, CorridorDistribution::default().draw(&mut Rng::new(0)))?;
        let dt = probe.sim.dt_s;
        let substeps = (cfg.control_period_s / dt).round().max(1.0) as u64;
        if ((substeps as f64) * dt - cfg.control_period_s).abs() > 1e-9 {
            return Err(bad(
                "control_period_s",
                format!(
                    "{}: must be a whole number of simulation steps ({dt} s)",
                    cfg.control_period_s
                ),
            ));
        }
        let fold_half_range_rad = (0.75 * PI).min(2.0 * robot.joint.limit_rad - 0.05);
        Ok(Self {
            rays: observe::ray_layout(cfg.rays),
            substeps,
            fold_half_range_rad,
            robot,
            rng: Rng::new(0),
            episode: None,
            record_next: None,
            ray_scratch: Vec::new(),
            bounds: obs_bounds(&cfg),
            cfg,
        })
    }

    fn half_length_m(robot: &Robot) -> f64 {
        0.5 * robot.joint_spacing_m + robot.track_length_m + robot.pitch_length_m
    }

    fn compile(
        cfg: &EnvConfig,
        robot: &Robot,
        segments: Vec<crate::spec::corridor::SegmentSpec>,
    ) -> Result<crate::model::Model, InputError> {
        let mut spec = corridors::episode_scene(&cfg.robot, segments, cfg.time_limit_s + 1.0);
        let source = Source::generated("episode", &[])?;
        if cfg.expert {
            spec.control.v_t_m_s = Some(cfg.max_belt_m_s);
            let plan = crate::analysis::drive::plan_drive(spec, &source, cfg.expert_quick)?;
            spec = plan.spec;
            spec.sim.duration_s = Some(cfg.time_limit_s + 1.0);
            spec.initial = InitialSpec::default();
        } else {
            spec.initial = corridors::start_pose(Self::half_length_m(robot));
        }
        crate::model::compile(&spec, &source)
    }

    /// The settings.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// Length of an observation.
    pub fn obs_len(&self) -> usize {
        OBS_NAMES.len() + self.cfg.rays
    }

    /// Simulation steps per agent step.
    pub fn substeps(&self) -> u64 {
        self.substeps
    }

    /// Record the next episode (started by the next [`Env::reset`]) to `opts`' sink.
    pub fn record_next(&mut self, opts: Option<crate::output::record::RecordOptions>) {
        self.record_next = opts;
    }

    /// Starts an episode: with `seed`, the corridor stream starts again from it; without,
    /// it goes on. Returns the first observation and the report.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<(Vec<f32>, StepReport), InputError> {
        self.finish_recording()?;
        if let Some(s) = seed {
            self.rng = Rng::new(s);
        }
        // Draw until the chain's walls do not cross (the compile step's own check).
        let mut tries = 0;
        let model = loop {
            let segments = self.cfg.corridors.draw(&mut self.rng);
            match Self::compile(&self.cfg, &self.robot, segments) {
                Ok(m) => break m,
                Err(e) if tries < 100 && e.to_string().contains("corridor") => tries += 1,
                Err(e) => return Err(e),
            }
        };
        let sim = Simulation::new(&model);
        let corridor = model.corridor.as_ref().expect("an episode has a corridor");
        let line = Centreline::new(corridor);
        let walls = observe::walls_of(&sim.colliders);
        let recorder = match self.record_next.take() {
            Some(opts) => Some(crate::output::record::Recorder::start(&model, &opts)?),
            None => None,
        };
        let start = line.locate(sim.states()[2].pos);
        let mut ep = Box::new(Episode {
            s_m: start.s_m,
            line,
            walls,
            beta_rad: sim.beta_rad(),
            command: Command {
                beta_rad: PI,
                v1t_m_s: 0.0,
                v2t_m_s: 0.0,
            },
            contact_since: None,
            done: false,
            recorder,
            touched: false,
            sim,
        });
        if let Some(r) = ep.recorder.as_mut() {
            r.start(&ep.sim);
        }
        let obs = self.observe(&ep, start, 0.0);
        let report = self.report(&ep, false, false, None);
        self.episode = Some(ep);
        Ok((obs, report))
    }

    /// The command of action `a` (each entry in [-1, 1]): module 1's belt, module 2's
    /// belt, the fold (0 = line configuration).
    pub fn command_of(&self, a: [f32; 3]) -> Command {
        let c = |x: f32| f64::from(x).clamp(-1.0, 1.0);
        Command {
            v1t_m_s: c(a[0]) * self.cfg.max_belt_m_s,
            v2t_m_s: c(a[1]) * self.cfg.max_belt_m_s,
            beta_rad: PI + c(a[2]) * self.fold_half_range_rad,
        }
    }

    /// One agent step: `action` held for the control period (ignored by the expert).
    pub fn step(&mut self, action: [f32; 3]) -> Result<Step, InputError> {
        if let Some(i) = action.iter().position(|x| !x.is_finite()) {
            return Err(bad(
                &format!("action[{i}]"),
                format!("{}: must be finite, in [-1, 1]", action[i]),
            ));
        }
        let cmd = self.command_of(action);
        let mut ep = match self.episode.take() {
            Some(ep) if !ep.done => ep,
            other => {
                self.episode = other;
                return Err(bad(
                    "step",
                    "the episode has ended (or none began): call reset first".into(),
                ));
            }
        };
        let before = ep.sim.ledger().electrical_j(self.robot.drive.efficiency);
        let s_before = ep.s_m;
        let beta_before = ep.beta_rad;
        let mut watch = StepWatch {
            touched: false,
            command: None,
            recorder: ep.recorder.as_mut(),
        };
        let mut fault = None;
        for _ in 0..self.substeps {
            let r = if self.cfg.expert {
                ep.sim.step(&mut watch)
            } else {
                ep.sim.step_with(cmd, &mut watch)
            };
            if let Err(e) = r {
                fault = Some(e);
                break;
            }
        }
        let touched = watch.touched;
        ep.command = watch.command.unwrap_or(cmd);
        ep.touched = touched;
        let states = ep.sim.states();
        let place = ep.line.locate(states[2].pos);
        ep.s_m = place.s_m;
        ep.beta_rad = ep.sim.beta_rad();
        let t = ep.sim.time_s();
        let wedged = if touched {
            let (t0, s0) = *ep.contact_since.get_or_insert((t, ep.s_m));
            t - t0 >= self.cfg.wedged_after_s && ep.s_m - s0 < 0.05
        } else {
            ep.contact_since = None;
            false
        };
        let success = place.piece + 1 == ep.line.len() && ep.s_m >= ep.line.length_m - self.cfg.exit_margin_m;
        let energy = ep.sim.ledger().electrical_j(self.robot.drive.efficiency) - before;
        let reward = (ep.s_m - s_before)
            - self.cfg.energy_weight_per_j * energy
            - if touched { self.cfg.contact_penalty } else { 0.0 };
        let terminated = success || wedged || fault.is_some();
        let truncated = !terminated && t >= self.cfg.time_limit_s - 1e-9;
        let period = self.substeps as f64 * ep.sim.model().sim.dt_s;
        let obs = self.observe(&ep, place, (ep.beta_rad - beta_before) / period);
        let fault_text = fault.as_ref().map(|e| e.to_string());
        let mut report = self.report(&ep, success, wedged, fault_text);
        report.contact = touched;
        ep.done = terminated || truncated;
        self.episode = Some(ep);
        if terminated || truncated {
            self.finish_recording_with(fault.as_ref())?;
        }
        Ok(Step {
            obs,
            reward,
            terminated,
            truncated,
            report,
        })
    }

    fn finish_recording(&mut self) -> Result<(), InputError> {
        self.finish_recording_with(None)
    }

    fn finish_recording_with(&mut self, fault: Option<&crate::error::SimError>) -> Result<(), InputError> {
        if let Some(r) = self.episode.as_mut().and_then(|e| e.recorder.take()) {
            r.finish(fault)?;
        }
        Ok(())
    }

    /// Ends the episode's recording, if one is being made.
    pub fn close(&mut self) -> Result<(), InputError> {
        self.finish_recording()
    }

    fn report(&self, ep: &Episode, success: bool, wedged: bool, fault: Option<String>) -> StepReport {
        let ledger = *ep.sim.ledger();
        let m = ep.sim.contacts();
        StepReport {
            success,
            wedged,
            fault,
            progress_m: ep.s_m,
            length_m: ep.line.length_m,
            time_s: ep.sim.time_s(),
            electrical_j: ledger.electrical_j(self.robot.drive.efficiency),
            ledger,
            contact: ep.touched,
            contacts: m.map_or(0, |m| m.events.len()),
            min_clearance_m: m.map_or(f64::INFINITY, |m| m.min_clearance().overall),
            command: ep.command,
        }
    }

    /// The observation of `ep` with its link at `place` on the centreline.
    fn observe(&mut self, ep: &Episode, place: observe::Place, beta_rate_rad_s: f64) -> Vec<f32> {
        let s = ep.sim.states();
        let link = &s[2];
        let k = place.piece;
        let w = ep.line.width_m(k);
        let err = link.angle_rad - ep.line.heading_rad(k);
        let forward = link.vel.x * link.angle_rad.cos() + link.vel.y * link.angle_rad.sin();
        let mut obs = Vec::with_capacity(self.obs_len());
        obs.extend_from_slice(&[
            place.lateral_m / (0.5 * w),
            err.sin(),
            err.cos(),
            ep.line.end_s_m(k) - place.s_m,
            ep.line.turn_after_rad(k),
            w,
            ep.line.next_width_m(k),
            ep.beta_rad,
            beta_rate_rad_s,
            ep.command.v1t_m_s,
            ep.command.v2t_m_s,
            forward,
            link.omega_rad_s,
        ]);
        observe::cast_rays(&self.rays, &s, &ep.walls, self.cfg.ray_range_m, &mut self.ray_scratch);
        obs.extend_from_slice(&self.ray_scratch);
        let (lo, hi) = &self.bounds;
        obs.iter()
            .zip(lo.iter().zip(hi.iter()))
            .map(|(&v, (&l, &h))| if v.is_finite() { (v as f32).clamp(l, h) } else { h })
            .collect()
    }

    /// The corridor's walls and the robot's five rectangles now, for pictures.
    pub fn scene_now(&self) -> Option<(Vec<Vec<nalgebra::Vector2<f64>>>, [crate::data::footprint::Rect; 5])> {
        let ep = self.episode.as_ref()?;
        let walls = ep
            .sim
            .model()
            .corridor
            .iter()
            .flat_map(|c| c.walls.iter().map(|w| w.points.clone()))
            .collect();
        Some((
            walls,
            crate::data::footprint::robot_rects(&self.robot, &ep.sim.states()),
        ))
    }

    /// The bodies' states now (module 1, module 2, link).
    pub fn states(&self) -> Option<[crate::data::state::BodyState; 3]> {
        Some(self.episode.as_ref()?.sim.states())
    }

    /// The episode's corridor segments as drawn: (length, width, turn before) each.
    pub fn corridor_now(&self) -> Option<&crate::data::corridor::Corridor> {
        self.episode.as_ref()?.sim.model().corridor.as_ref()
    }
}

#[cfg(test)]
mod tests;
