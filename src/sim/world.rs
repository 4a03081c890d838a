//! Building the rapier world of a model: the three bodies at the initial pose and
//! configuration, the two revolute joints with their limits, the colliders of the robot
//! and of the corridor's walls, the ground model and the controller.

use nalgebra::Vector2;
use rapier2d::prelude::*;

use super::*;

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
        let joint_handles = [m1, m2].map(|module| {
            let i = if module == m1 { 0 } else { 1 };
            let joint = RevoluteJointBuilder::new()
                .local_anchor1(Vector::new(anchor_link_m[i] as f32, 0.0))
                .local_anchor2(Vector::new(anchor_module_m[i] as f32, 0.0))
                .limits([-lim, lim])
                .contacts_enabled(false);
            impulse_joints.insert(link, module, joint, true)
        });

        let params = IntegrationParameters {
            dt: model.sim.dt_s as f32,
            num_solver_iterations: model.sim.solver_iterations,
            num_internal_pgs_iterations: model.sim.pgs_iterations,
            // The implicit integrator keeps the velocity that moved the bodies (no unbiased
            // pass after the position update): its solve predicts that velocity, and the
            // ledger's trapezoid needs it (src/sim/implicit.rs).
            num_internal_stabilization_iterations: match model.sim.integrator {
                Integrator::Explicit => 1,
                Integrator::Implicit => 0,
            },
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
        let controller = crate::control::instantiate(&model.control);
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
            joint_handles,
            contact_scratch: Vec::new(),
            profile: None,
        };
        sim.state = sim.read_states();
        let ke = sim.kinetic_energy_j();
        sim.ledger.kinetic_start_j = ke;
        sim.ledger.kinetic_j = ke;
        sim
    }

    /// [`Simulation::new`] with a ground law of the caller's own in place of the model's
    /// (its loads and coefficients are the caller's to set). The energy ledger measures its
    /// dissipation as it does the built-in laws' (docs/MODEL.md section 8.2), so a new law
    /// gets the same checks.
    pub fn with_ground(model: &Model, ground: Box<dyn GroundModel>) -> Self {
        let mut sim = Self::new(model);
        sim.ground = ground;
        sim
    }
}
