//! The simulation: the compiled model in a rapier2d world, stepped at a fixed order.
//!
//! Each step: read body states -> guards -> controller -> joint actuators (PD torques,
//! equal and opposite on link and module) -> ground forces -> reset + add forces ->
//! `PhysicsPipeline::step` -> energy ledger -> observers.
//!
//! Bodies: module 1, module 2 (drive modules, mass at the track centre, collider =
//! track + pitch arm), module 3 (the link). Revolute joints at `(-d/2, 0)`, `(+d/2, 0)`
//! of the link, with limits; the joint only constrains, the actuator torque is ours.

use nalgebra::Vector2;
use rapier2d::prelude::*;

use crate::contact::{Clearance, ContactEvent, ContactMonitor};
use crate::control::{Command, Controller, Observation};
use crate::error::{FaultKind, SimError};
use crate::ground::{BodyState, GroundModel, LumpedModel, PatchModel, Wrench};
use crate::model::Model;
use crate::robot::{beta_from_joints, joint_angles};
use crate::scene::GroundKind;

/// Body index: module 1, module 2, link.
pub const BODY_NAMES: [&str; 3] = ["module1", "module2", "link"];

/// Collision group of the robot's colliders.
pub const ROBOT_GROUP: Group = Group::GROUP_1;
/// Collision group of walls (corridors).
pub const WALL_GROUP: Group = Group::GROUP_2;

/// Running totals of the energy ledger (MODEL.md section 8), all in joules.
///
/// Identity: `track + joint = (kinetic_now - kinetic_start) + slip + resistance + link`.
/// Each power term is integrated with the trapezoid rule between the velocities before
/// and after the step, for the (constant) forces of the step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ledger {
    /// Track motor work `integral v_t F_long dt`, per track.
    pub track_work_j: [f64; 2],
    /// Joint actuator work `integral tau q_dot dt`, per joint.
    pub joint_work_j: [f64; 2],
    /// Belt-ground slip dissipation (patch shear, or traction slip in model B).
    pub slip_j: f64,
    /// Track resistances: rolling (and lateral and turning moment in model B).
    pub track_resistance_j: f64,
    /// Link module lateral resistance.
    pub link_resistance_j: f64,
    /// Kinetic energy at the start.
    pub kinetic_start_j: f64,
    /// Kinetic energy now.
    pub kinetic_j: f64,
    /// Positive part of each motor's mechanical work (tracks 1, 2, joints 1, 2): what a
    /// motor without regeneration draws.
    pub motor_positive_work_j: [f64; 4],
    /// Internal drive losses of eq. 28, `integral tau_ci |sigma| dt` over both tracks.
    pub internal_loss_j: f64,
}

impl Ledger {
    /// Energy drawn by the motors (J): positive mechanical work plus internal losses,
    /// over the drive efficiency eta (eq. 25, no regeneration).
    pub fn electrical_j(&self, efficiency: f64) -> f64 {
        (self.motor_positive_work_j.iter().sum::<f64>() + self.internal_loss_j) / efficiency
    }

    /// The change from `earlier` to `self` of every accumulated term.
    pub fn since(&self, earlier: &Ledger) -> Ledger {
        let d2 = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
        let mut m = [0.0; 4];
        for (k, v) in m.iter_mut().enumerate() {
            *v = self.motor_positive_work_j[k] - earlier.motor_positive_work_j[k];
        }
        Ledger {
            track_work_j: d2(self.track_work_j, earlier.track_work_j),
            joint_work_j: d2(self.joint_work_j, earlier.joint_work_j),
            slip_j: self.slip_j - earlier.slip_j,
            track_resistance_j: self.track_resistance_j - earlier.track_resistance_j,
            link_resistance_j: self.link_resistance_j - earlier.link_resistance_j,
            kinetic_start_j: earlier.kinetic_j,
            kinetic_j: self.kinetic_j,
            motor_positive_work_j: m,
            internal_loss_j: self.internal_loss_j - earlier.internal_loss_j,
        }
    }

    /// Total energy put in by the motors (J).
    pub fn input_j(&self) -> f64 {
        self.track_work_j.iter().sum::<f64>() + self.joint_work_j.iter().sum::<f64>()
    }

    /// Total dissipation (J).
    pub fn dissipated_j(&self) -> f64 {
        self.slip_j + self.track_resistance_j + self.link_resistance_j
    }

    /// `input - delta KE - dissipation` (J): zero for exact integration.
    pub fn residual_j(&self) -> f64 {
        self.input_j() - (self.kinetic_j - self.kinetic_start_j) - self.dissipated_j()
    }

    /// Residual relative to the gross energy flow (the larger of |input| and the
    /// dissipation).
    pub fn relative_residual(&self) -> f64 {
        let scale = self
            .track_work_j
            .iter()
            .chain(&self.joint_work_j)
            .map(|w| w.abs())
            .sum::<f64>()
            .max(self.dissipated_j().abs());
        if scale > 0.0 {
            self.residual_j().abs() / scale
        } else {
            0.0
        }
    }
}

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
    /// Builds the rapier world for a model: three bodies, two joints, ground model,
    /// controller, at the initial pose and configuration, at rest.
    pub fn new(model: &Model) -> Self {
        let model = model.clone();
        let r = &model.robot;
        let init = &model.initial;
        let lay = r.layout(init.beta_rad);
        let (sh, ch) = init.heading_rad.sin_cos();
        let rot = |v: Vector2<f64>| Vector2::new(ch * v.x - sh * v.y, sh * v.x + ch * v.y);
        let origin = Vector2::new(init.x_m, init.y_m);

        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let groups = InteractionGroups::new(ROBOT_GROUP, WALL_GROUP, InteractionTestMode::And);
        let a = r.arm_m();
        let mut make_drive = |c: Vector2<f64>, h: Vector2<f64>| {
            let angle = init.heading_rad + h.y.atan2(h.x);
            let rb = RigidBodyBuilder::dynamic()
                .translation(v2(origin + rot(c)))
                .rotation(angle as f32)
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    r.drive_mass_kg as f32,
                    r.drive_inertia_kg_m2 as f32,
                ))
                .can_sleep(false)
                .build();
            bodies.insert(rb)
        };
        let m1 = make_drive(lay.c1, lay.h1);
        let m2 = make_drive(lay.c2, lay.h2);
        let link = bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(v2(origin))
                .rotation(init.heading_rad as f32)
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    r.link_mass_kg as f32,
                    r.link_inertia_kg_m2 as f32,
                ))
                .can_sleep(false)
                .build(),
        );
        // The robot's colliders exist only to be tested against walls: without a corridor
        // the broad and narrow phases have nothing to do (density 0: no mass either way).
        let monitor = model.corridor.as_ref().map(|corridor| {
            let mut part = |body: RigidBodyHandle, half: (f64, f64), x: f64| {
                let c = ColliderBuilder::cuboid(half.0 as f32, half.1 as f32)
                    .translation(Vector::new(x as f32, 0.0))
                    .density(0.0)
                    .friction(0.0)
                    .collision_groups(groups)
                    .build();
                colliders.insert_with_parent(c, body, &mut bodies)
            };
            let track = (0.5 * r.track_length_m, 0.5 * r.track_width_m);
            let arm = (0.5 * r.pitch_length_m, 0.5 * r.arm_width_m);
            let arm_x = a - 0.5 * r.pitch_length_m;
            let m1_track = part(m1, track, 0.0);
            let m1_arm = part(m1, arm, arm_x);
            let m2_track = part(m2, track, 0.0);
            let m2_arm = part(m2, arm, -arm_x);
            let link_h = part(link, (0.5 * r.joint_spacing_m, 0.5 * r.link_width_m), 0.0);
            let parts = vec![
                (m1_track, 0, "track"),
                (m1_arm, 0, "arm"),
                (m2_track, 1, "track"),
                (m2_arm, 1, "arm"),
                (link_h, 2, "link"),
            ];
            let drive_r = (0.25 * r.track_length_m.powi(2) + 0.25 * r.track_width_m.powi(2))
                .sqrt()
                .max((a.powi(2) + 0.25 * r.arm_width_m.powi(2)).sqrt());
            let link_r = (0.25 * r.joint_spacing_m.powi(2) + 0.25 * r.link_width_m.powi(2)).sqrt();
            ContactMonitor::new(corridor, &mut colliders, parts, [drive_r, drive_r, link_r])
        });

        let mut impulse_joints = ImpulseJointSet::new();
        let lim = r.joint.limit_rad as f32;
        // Joint i joins module i at (anchor_module_m[i], 0) to the link at (anchor_link_m[i], 0).
        let anchor_module_m = [a, -a];
        let anchor_link_m = [-0.5 * r.joint_spacing_m, 0.5 * r.joint_spacing_m];
        for (i, module) in [m1, m2].into_iter().enumerate() {
            let joint = RevoluteJointBuilder::new()
                .local_anchor1(Vector::new(anchor_link_m[i] as f32, 0.0))
                .local_anchor2(Vector::new(anchor_module_m[i] as f32, 0.0))
                .limits([-lim, lim])
                .contacts_enabled(false);
            impulse_joints.insert(link, module, joint, true);
        }

        let params = IntegrationParameters {
            dt: model.sim.dt_s as f32,
            num_solver_iterations: model.sim.solver_iterations,
            num_internal_pgs_iterations: model.sim.pgs_iterations,
            ..IntegrationParameters::default()
        };
        let g = model.ground.g_m_s2;
        let ground: Box<dyn GroundModel> = match model.ground.kind {
            GroundKind::Patch => Box::new(PatchModel::new(
                model.ground.clone(),
                r.track_length_m,
                r.track_width_m,
                r.drive_mass_kg * g,
                r.link_mass_kg * g,
            )),
            GroundKind::Lumped => Box::new(LumpedModel::new(
                model.ground.clone(),
                r.track_length_m,
                r.track_width_m,
                r.drive_mass_kg * g,
                r.link_mass_kg * g,
            )),
        };
        let masses = [
            (r.drive_mass_kg, r.drive_inertia_kg_m2),
            (r.drive_mass_kg, r.drive_inertia_kg_m2),
            (r.link_mass_kg, r.link_inertia_kg_m2),
        ];
        let controller = model.control.instantiate();
        let beta_target = init.beta_rad;
        let mut sim = Self {
            pipeline: PhysicsPipeline::new(),
            params,
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders,
            impulse_joints,
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            handles: [m1, m2, link],
            state: [BodyState::default(); 3],
            ground,
            controller,
            model,
            masses,
            step: 0,
            beta_target,
            joint_integral: [0.0; 2],
            ledger: Ledger::default(),
            last_phase: None,
            monitor,
            max_belt_m_s: 0.0,
            max_joint_separation_m: 0.0,
            anchor_module_m,
            anchor_link_m,
        };
        sim.state = sim.read_states();
        let ke = sim.kinetic_energy_j();
        sim.ledger.kinetic_start_j = ke;
        sim.ledger.kinetic_j = ke;
        sim
    }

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
    fn guard(&mut self, states: &[BodyState; 3]) -> Result<(), SimError> {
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

    /// Advances one step, calling `observer` at its end.
    pub fn step(&mut self, observer: &mut dyn Observer) -> Result<(), SimError> {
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
        let pre = self.states();
        if self.step == 0 {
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
        let cmd = self.controller.command(&obs);
        self.max_belt_m_s = self.max_belt_m_s.max(cmd.v1t_m_s.abs()).max(cmd.v2t_m_s.abs());
        if self.controller.phase() != self.last_phase.as_deref() {
            self.last_phase = self.controller.phase().map(str::to_owned);
            if let Some(p) = &self.last_phase {
                observer.phase(obs.time_s, p);
            }
        }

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
            tau[i] = (j.kp_nm_rad * err + j.ki_nm_rad_s * self.joint_integral[i] - j.kd_nm_s_rad * qdot)
                .clamp(-j.max_torque_nm, j.max_torque_nm);
        }

        // Ground forces.
        let w = [
            self.ground.track(&pre[0], cmd.v1t_m_s),
            self.ground.track(&pre[1], cmd.v2t_m_s),
            self.ground.link(&pre[2]),
        ];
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
        self.step += 1;
        self.state = self.read_states();
        let post = self.state;
        let time = self.time_s();
        if let Some(m) = &mut self.monitor {
            m.after_step(&self.narrow_phase, &self.colliders, time, self.step, dt, &post);
        }
        self.guard(&post)?;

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
            let (slip_post, res_post) = w[i].dissipation_at(post[i].vel, post[i].omega_rad_s);
            let slip = 0.5 * (w[i].slip_power_w + slip_post) * dt;
            let res = 0.5 * (w[i].resistance_power_w + res_post) * dt;
            l.slip_j += slip;
            if i < 2 {
                l.track_resistance_j += res;
            } else {
                l.link_resistance_j += res;
            }
        }
        l.kinetic_j = kinetic(&post, &self.masses);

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
        if let Err(e) = sim.step(&mut rec) {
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
    })
}
