//! The simulation: the compiled model in a rapier2d world, stepped at a fixed order.
//!
//! Each step: read body states -> guards -> controller -> joint actuators (PD torques,
//! equal and opposite on link and module) -> ground forces -> reset + add forces ->
//! `PhysicsPipeline::step` -> energy ledger -> observers.
//!
//! Bodies: module 1, module 2 (drive modules, mass at the track centre, collider =
//! track + pitch arm), module 3 (the link). Revolute joints at `(-d/2, 0)`, `(+d/2, 0)`
//! of the link, with limits; the joint only constrains, the actuator torque is ours.
//!
//! Layer 6 of docs/ARCHITECTURE.md: imports `control`, `model`, `data`, `spec` and the base.
//! A new ground model implements [`ground::GroundModel`] and is picked in `world.rs`.

use nalgebra::Vector2;
use rapier2d::prelude::*;

use crate::control::{Controller, Observation};
use crate::data::plan::Command;
use crate::data::robot::{beta_from_joints, joint_angles};
use crate::data::state::BodyState;
use crate::error::{FaultKind, SimError};
use crate::model::Model;
use crate::sim::contact::{Clearance, ContactEvent, ContactMonitor};
use crate::sim::ground::{GroundModel, LumpedModel, PatchModel, Wrench};
use crate::spec::scene::{GroundKind, Integrator};

pub mod constraint;
pub mod contact;
pub mod ground;
mod guard;
pub mod implicit;
pub mod ledger;
pub mod profile;
mod run;
mod world;

pub use ledger::Ledger;
pub use profile::Profile;
pub use run::{NoObserver, Run, run, run_until};

/// Collision group of the robot's colliders.
pub const ROBOT_GROUP: Group = Group::GROUP_1;
/// Collision group of walls (corridors).
pub const WALL_GROUP: Group = Group::GROUP_2;

/// One recorded trajectory sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Simulated time (s).
    pub time_s: f64,
    /// States of module 1, module 2, link.
    pub bodies: [BodyState; 3],
    /// Commanded inputs.
    pub command: Command,
    /// Measured configuration angle (rad).
    pub beta_rad: f64,
    /// Phase index of the controller at this sample (index into `Run::phases`).
    pub phase: usize,
}

/// Everything the step computed, for observers (recording, metrics).
#[derive(Clone, Debug)]
pub struct StepInfo {
    /// Step index (after the step).
    pub step: u64,
    /// Time after the step (s).
    pub time_s: f64,
    /// Body states after the step.
    pub bodies: [BodyState; 3],
    /// Ground wrenches applied during the step (module 1, module 2, link).
    pub wrenches: [Wrench; 3],
    /// Joint actuator torques (N m).
    pub joint_torque_nm: [f64; 2],
    /// Command of the step.
    pub command: Command,
    /// Rate-limited beta target the joints tracked (rad).
    pub beta_target_rad: f64,
    /// Measured beta after the step (rad).
    pub beta_rad: f64,
    /// Energy ledger after the step.
    pub ledger: Ledger,
}

/// Called at the end of every step.
pub trait Observer {
    /// Before the first step, with the initial state.
    fn start(&mut self, _sim: &Simulation) {}
    /// After each step.
    fn step(&mut self, sim: &Simulation, info: &StepInfo);
    /// When the controller enters a new phase.
    fn phase(&mut self, _time_s: f64, _name: &str) {}
}

/// A mutable simulation of one compiled model.
pub struct Simulation {
    pipeline: PhysicsPipeline,
    params: IntegrationParameters,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    /// The rigid bodies; read through [`Simulation::bodies`]: the states below are
    /// read from them once per step.
    bodies: RigidBodySet,
    /// The colliders.
    pub colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    /// Handles of module 1, module 2, link.
    pub handles: [RigidBodyHandle; 3],
    /// States of module 1, module 2, link, read from `bodies` after every step (one read
    /// per step serves the step's end and the next step's start).
    state: [BodyState; 3],
    ground: Box<dyn GroundModel>,
    controller: Box<dyn Controller>,
    model: Model,
    masses: [(f64, f64); 3],
    step: u64,
    beta_target: f64,
    /// Integral of the joint angle errors (rad s).
    joint_integral: [f64; 2],
    ledger: Ledger,
    last_phase: Option<String>,
    monitor: Option<ContactMonitor>,
    /// Largest belt speed commanded so far (m/s), for the runaway bounds.
    max_belt_m_s: f64,
    /// Largest distance between the two halves of a joint so far (m).
    max_joint_separation_m: f64,
    /// Joint anchors in body frames: joint i joins module i at `(anchor_module[i], 0)`
    /// to the link at `(anchor_link[i], 0)`.
    anchor_module_m: [f64; 2],
    anchor_link_m: [f64; 2],
    /// The two revolute joints (link = body 1, module i = body 2).
    joint_handles: [ImpulseJointHandle; 2],
    /// Scratch list of the step's contact impulses.
    contact_scratch: Vec<constraint::ContactImpulse>,
    /// Where the time goes, when asked for ([`Simulation::enable_profile`]).
    profile: Option<Box<Profile>>,
}

/// A joint whose two halves are farther apart than this has come apart (m).
pub const MAX_JOINT_SEPARATION_M: f64 = 0.01;
/// A wall penetrated deeper than this has been driven through (m).
pub const MAX_PENETRATION_M: f64 = 0.05;

fn state_of(rb: &RigidBody) -> BodyState {
    let t = rb.translation();
    let v = rb.linvel();
    BodyState {
        pos: Vector2::new(t.x as f64, t.y as f64),
        angle_rad: rb.rotation().angle() as f64,
        vel: Vector2::new(v.x as f64, v.y as f64),
        omega_rad_s: rb.angvel() as f64,
    }
}

fn wrap(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a < -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

fn v2(v: Vector2<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32)
}

impl Simulation {
    /// The compiled model this simulation runs.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.model.sim.dt_s
    }

    /// Energy ledger so far.
    pub fn ledger(&self) -> &Ledger {
        &self.ledger
    }

    /// Starts timing every stage of the step (rapier's counters included); see
    /// [`Profile`]. Timing reads the clock a few times per step and changes no result.
    pub fn enable_profile(&mut self) {
        self.pipeline.counters.enable();
        self.profile = Some(Box::default());
    }

    /// The time spent so far in each stage, if [`Simulation::enable_profile`] was called.
    pub fn profile(&self) -> Option<&Profile> {
        self.profile.as_deref()
    }

    /// The wall contact monitor, when the scene has a corridor.
    pub fn contacts(&self) -> Option<&ContactMonitor> {
        self.monitor.as_ref()
    }

    /// Current clearance of each body to the walls (m), when the scene has a corridor.
    pub fn clearance_now(&self) -> Option<[f64; 3]> {
        self.monitor.as_ref().map(|m| m.clearance_now(&self.colliders))
    }

    /// The ground model.
    pub fn ground(&self) -> &dyn GroundModel {
        self.ground.as_ref()
    }

    /// A [`StepInfo`] for the current state with no forces applied yet (for the
    /// initial frame of a recording).
    pub fn info_now(&self) -> StepInfo {
        let beta = self.beta_rad();
        StepInfo {
            step: self.step,
            time_s: self.time_s(),
            bodies: self.states(),
            wrenches: [Wrench::default(); 3],
            joint_torque_nm: [0.0; 2],
            command: Command {
                beta_rad: self.beta_target,
                v1t_m_s: 0.0,
                v2t_m_s: 0.0,
            },
            beta_target_rad: self.beta_target,
            beta_rad: beta,
            ledger: self.ledger,
        }
    }

    /// Current name of the controller's phase.
    pub fn phase(&self) -> Option<&str> {
        self.controller.phase()
    }

    /// The rapier bodies (module 1, module 2 and the link: see `handles`).
    pub fn bodies(&self) -> &RigidBodySet {
        &self.bodies
    }

    /// Current states of module 1, module 2, link.
    pub fn states(&self) -> [BodyState; 3] {
        self.state
    }

    fn read_states(&self) -> [BodyState; 3] {
        self.handles.map(|h| state_of(&self.bodies[h]))
    }

    /// Measured joint angles `(q1, q2)` (module relative to link, rad).
    pub fn joint_angles(&self) -> (f64, f64) {
        let s = self.states();
        (
            wrap(s[0].angle_rad - s[2].angle_rad),
            wrap(s[1].angle_rad - s[2].angle_rad),
        )
    }

    /// Measured configuration angle (rad).
    pub fn beta_rad(&self) -> f64 {
        let (q1, q2) = self.joint_angles();
        beta_from_joints(q1, q2)
    }

    /// Kinetic energy of the three bodies, eq. 26 (J).
    pub fn kinetic_energy_j(&self) -> f64 {
        kinetic(&self.states(), &self.masses)
    }

    /// Distance between the two halves of each joint (m): the anchor on the module and
    /// the anchor on the link, in world coordinates. Rapier holds them together with an
    /// impulse constraint, so they drift apart by a little, not by much.
    pub fn joint_separation_m(&self, s: &[BodyState; 3]) -> [f64; 2] {
        let h = s.map(|b| b.heading());
        let world = |i: usize, x: f64| s[i].pos + x * h[i];
        std::array::from_fn(|i| (world(i, self.anchor_module_m[i]) - world(2, self.anchor_link_m[i])).norm())
    }

    /// Largest joint separation so far (m).
    pub fn max_joint_separation_m(&self) -> f64 {
        self.max_joint_separation_m
    }

    /// Advances one step, calling `observer` at its end.
    pub fn step(&mut self, observer: &mut dyn Observer) -> Result<(), SimError> {
        self.advance(None, observer)
    }

    /// Advances one step with `command` in place of the controller's (an agent outside
    /// the simulation driving it, as the learning environment does). The joints still
    /// track the commanded beta at the robot's fold-rate and torque limits.
    pub fn step_with(&mut self, command: Command, observer: &mut dyn Observer) -> Result<(), SimError> {
        self.advance(Some(command), observer)
    }

    fn advance(&mut self, given: Option<Command>, observer: &mut dyn Observer) -> Result<(), SimError> {
        let dt = self.model.sim.dt_s;
        if crate::interrupt::requested() {
            return Err(SimError {
                kind: FaultKind::Interrupted,
                step: self.step,
                time_s: self.time_s(),
                body: "",
                quantity: "a signal",
                value: f64::NAN,
                bound: f64::NAN,
                hint: "",
            });
        }
        let clock = self.profile.as_ref().map(|_| std::time::Instant::now());
        let pre = self.states();
        if self.step == 0 {
            crate::interrupt::defer();
            self.guard(&pre)?;
        }
        let (q1, q2) = (
            wrap(pre[0].angle_rad - pre[2].angle_rad),
            wrap(pre[1].angle_rad - pre[2].angle_rad),
        );
        let obs = Observation {
            time_s: self.time_s(),
            beta_rad: beta_from_joints(q1, q2),
            link: pre[2],
        };
        let cmd = match given {
            Some(cmd) => cmd,
            None => {
                let cmd = self.controller.command(&obs);
                if self.controller.phase() != self.last_phase.as_deref() {
                    self.last_phase = self.controller.phase().map(str::to_owned);
                    if let Some(p) = &self.last_phase {
                        observer.phase(obs.time_s, p);
                    }
                }
                cmd
            }
        };
        self.max_belt_m_s = self.max_belt_m_s.max(cmd.v1t_m_s.abs()).max(cmd.v2t_m_s.abs());

        // Joint actuators: PD toward the (rate-limited) target, torque-limited.
        let j = &self.model.robot.joint;
        let max_step = j.max_fold_rate_rad_s * dt;
        self.beta_target = if max_step > 0.0 {
            self.beta_target + (cmd.beta_rad - self.beta_target).clamp(-max_step, max_step)
        } else {
            cmd.beta_rad
        };
        let (t1, t2) = joint_angles(self.beta_target);
        let mut tau = [0.0; 2];
        let mut actuators = [implicit::Actuator {
            tau0_nm: 0.0,
            c_nm_s_rad: j.kp_nm_rad * dt + j.kd_nm_s_rad,
            max_nm: j.max_torque_nm,
        }; 2];
        for (i, (target, q)) in [(t1, q1), (t2, q2)].into_iter().enumerate() {
            let err = target - q;
            let qdot = pre[i].omega_rad_s - pre[2].omega_rad_s;
            // PID; the integral is clamped so that its torque alone stays within the
            // limit (anti-windup).
            let i_max = if j.ki_nm_rad_s > 0.0 {
                j.max_torque_nm / j.ki_nm_rad_s
            } else {
                0.0
            };
            self.joint_integral[i] = (self.joint_integral[i] + err * dt).clamp(-i_max, i_max);
            let pid = j.kp_nm_rad * err + j.ki_nm_rad_s * self.joint_integral[i] - j.kd_nm_s_rad * qdot;
            tau[i] = pid.clamp(-j.max_torque_nm, j.max_torque_nm);
            // Implicit: the spring acts at the end of the step's angle.
            actuators[i].tau0_nm = pid - j.kp_nm_rad * dt * qdot;
        }

        let t_control = clock.map(|_| std::time::Instant::now());
        // Ground forces.
        // `remainder`: each body's remainder of the law's wrench where the law was
        // evaluated, to set beside the law's measured dissipation (`Wrench::law`).
        let (w, remainder) = match self.model.sim.integrator {
            Integrator::Explicit => {
                let w = [
                    self.ground.track(&pre[0], cmd.v1t_m_s),
                    self.ground.track(&pre[1], cmd.v2t_m_s),
                    self.ground.link(&pre[2]),
                ];
                let remainder: [f64; 3] = std::array::from_fn(|i| {
                    let (slip, res) = w[i].dissipation_at(pre[i].vel, pre[i].omega_rad_s);
                    slip + res
                });
                (w, remainder)
            }
            Integrator::Implicit => {
                let u: [_; 3] = std::array::from_fn(|i| implicit::velocity_before(&pre[i], dt));
                let lin = [
                    self.ground.track_linear(u[0], cmd.v1t_m_s),
                    self.ground.track_linear(u[1], cmd.v2t_m_s),
                    self.ground.link_linear(u[2]),
                ];
                let v_t = [cmd.v1t_m_s, cmd.v2t_m_s, 0.0];
                let remainder: [f64; 3] = std::array::from_fn(|i| {
                    let (slip, res) = lin[i].remainder_at(u[i], v_t[i]);
                    slip + res
                });
                let joints = implicit::Joints {
                    link_m: self.anchor_link_m,
                    module_m: self.anchor_module_m,
                };
                let applied = implicit::solve(
                    &pre,
                    &self.masses,
                    dt,
                    &lin,
                    [cmd.v1t_m_s, cmd.v2t_m_s],
                    &actuators,
                    &joints,
                );
                tau = applied.tau_nm;
                (applied.wrenches, remainder)
            }
        };
        let torques = [
            w[0].torque_nm() + tau[0],
            w[1].torque_nm() + tau[1],
            w[2].torque_nm() - tau[0] - tau[1],
        ];
        for i in 0..3 {
            let rb = &mut self.bodies[self.handles[i]];
            rb.reset_forces(false);
            rb.reset_torques(false);
            rb.add_force(v2(w[i].force_n()), false);
            rb.add_torque(torques[i] as f32, false);
        }

        let t_ground = clock.map(|_| std::time::Instant::now());
        self.pipeline.step(
            Vector::ZERO,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            match &self.monitor {
                Some(m) => m.collector() as &dyn EventHandler,
                None => &(),
            },
        );
        let t_rapier = clock.map(|_| std::time::Instant::now());
        self.step += 1;
        self.state = self.read_states();
        let post = self.state;
        let time = self.time_s();
        if let Some(m) = &mut self.monitor {
            m.after_step(&self.narrow_phase, &self.colliders, time, self.step, dt, &post);
        }
        self.guard(&post)?;
        let t_contacts = clock.map(|_| std::time::Instant::now());

        // Energy ledger, trapezoid between pre- and post-step velocities.
        let l = &mut self.ledger;
        let drive = &self.model.robot.drive;
        for i in 0..2 {
            let track = w[i].track_power_w() * dt;
            l.track_work_j[i] += track;
            let qdot_pre = pre[i].omega_rad_s - pre[2].omega_rad_s;
            let qdot_post = post[i].omega_rad_s - post[2].omega_rad_s;
            let joint = tau[i] * 0.5 * (qdot_pre + qdot_post) * dt;
            l.joint_work_j[i] += joint;
            l.motor_positive_work_j[i] += track.max(0.0);
            l.motor_positive_work_j[2 + i] += joint.max(0.0);
            l.internal_loss_j += drive.internal_loss_torque_nm * (w[i].v_t_m_s / drive.sprocket_radius_m).abs() * dt;
        }
        for i in 0..3 {
            // The remainder of the applied wrench at both ends of the step: whatever the
            // law, this closes the identity (docs/MODEL.md section 8.2). The law's own
            // dissipation is measured beside it.
            let (slip_pre, res_pre) = w[i].dissipation_at(pre[i].vel, pre[i].omega_rad_s);
            let (slip_post, res_post) = w[i].dissipation_at(post[i].vel, post[i].omega_rad_s);
            let slip = 0.5 * (slip_pre + slip_post) * dt;
            let res = 0.5 * (res_pre + res_post) * dt;
            l.law.add(i, &w[i].law, remainder[i], dt, time);
            l.slip_j += slip;
            if i < 2 {
                l.track_resistance_j += res;
            } else {
                l.link_resistance_j += res;
            }
        }
        l.kinetic_j = kinetic(&post, &self.masses);

        // What rapier's solver applied: joint constraint and wall contact impulses, booked
        // at the trapezoid velocities (exact for impulses), and checked against the
        // impulse each body's momentum change implies.
        let mut booked = [constraint::Impulse::default(); 3];
        for i in 0..2 {
            let Some(joint) = self.impulse_joints.get(self.joint_handles[i]) else {
                continue;
            };
            let (locked, limit) = constraint::written_back(joint);
            let (m_link, i_link) = self.masses[2];
            let (m_mod, i_mod) = self.masses[i];
            let (on_link, on_module) = constraint::joint_impulses(
                locked,
                limit,
                &pre[2],
                &pre[i],
                (self.anchor_link_m[i], self.anchor_module_m[i]),
                (1.0 / m_link, 1.0 / i_link, 1.0 / m_mod, 1.0 / i_mod),
            );
            l.joint_constraint_work_j[i] += on_link.work_j(&pre[2], &post[2]) + on_module.work_j(&pre[i], &post[i]);
            booked[2].add(on_link);
            booked[i].add(on_module);
        }
        if let Some(monitor) = &self.monitor {
            let mut contacts = std::mem::take(&mut self.contact_scratch);
            constraint::contact_impulses(&self.narrow_phase, &self.colliders, monitor, &mut contacts);
            for c in &contacts {
                let b = c.body;
                l.contact_normal_work_j += c.normal.work_j(&pre[b], &post[b]);
                l.contact_friction_work_j += c.friction.work_j(&pre[b], &post[b]);
                booked[b].add(c.normal);
                booked[b].add(c.friction);
            }
            self.contact_scratch = contacts;
        }
        let length = self.model.robot.arm_m();
        for i in 0..3 {
            let (m, inertia) = self.masses[i];
            let implied = constraint::Impulse {
                linear: m * (post[i].vel - pre[i].vel) - w[i].force_n() * dt,
                angular: inertia * (post[i].omega_rad_s - pre[i].omega_rad_s) - torques[i] * dt,
            };
            let miss = constraint::Impulse {
                linear: implied.linear - booked[i].linear,
                angular: implied.angular - booked[i].angular,
            };
            l.max_impulse_mismatch_n_s = l.max_impulse_mismatch_n_s.max(miss.size(length));
            l.max_constraint_impulse_n_s = l.max_constraint_impulse_n_s.max(implied.size(length));
        }

        if let (Some(p), Some(t0), Some(tc), Some(tg), Some(tr), Some(tm)) = (
            self.profile.as_deref_mut(),
            clock,
            t_control,
            t_ground,
            t_rapier,
            t_contacts,
        ) {
            let now = std::time::Instant::now();
            p.add_step(
                [tc - t0, tg - tc, tr - tg, tm - tr, now - tm],
                &self.pipeline.counters,
                if self.monitor.is_some() {
                    self.contact_scratch.len()
                } else {
                    0
                },
            );
        }
        let (pq1, pq2) = (
            wrap(post[0].angle_rad - post[2].angle_rad),
            wrap(post[1].angle_rad - post[2].angle_rad),
        );
        let info = StepInfo {
            step: self.step,
            time_s: self.time_s(),
            bodies: post,
            wrenches: w,
            joint_torque_nm: tau,
            command: cmd,
            beta_target_rad: self.beta_target,
            beta_rad: beta_from_joints(pq1, pq2),
            ledger: self.ledger,
        };
        observer.step(self, &info);
        Ok(())
    }
}

fn kinetic(states: &[BodyState; 3], masses: &[(f64, f64); 3]) -> f64 {
    states
        .iter()
        .zip(masses)
        .map(|(s, (m, i))| 0.5 * m * s.vel.norm_squared() + 0.5 * i * s.omega_rad_s * s.omega_rad_s)
        .sum()
}
