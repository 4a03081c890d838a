//! The run summary: the numbers a user looks at, as a human text or one JSON object.

use serde::Serialize;

use crate::measure::fit::{TurnMetrics, turn_metrics};
use crate::model::Model;
use crate::sim::Run;

/// Simulation facts.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SimFacts {
    /// Steps taken.
    pub steps: u64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Time step (s).
    pub dt_s: f64,
    /// `implicit` or `explicit`.
    pub integrator: &'static str,
    /// True when the run ended early on an error.
    pub partial: bool,
    /// The error that ended the run early.
    pub error: Option<String>,
    /// Why a run with `sim.stop_when_done` or `sim.stop_at_contact` ended before its
    /// duration (`done`, `contact`); `None` for a run to its duration.
    pub stopped: Option<&'static str>,
    /// Largest distance between the two halves of a joint over the run (m); the guard
    /// stops a run at `MAX_JOINT_SEPARATION_M`.
    pub max_joint_separation_m: f64,
}

/// Energy ledger totals (J) and the identity residual.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EnergyFacts {
    /// Track motor work `integral (v1t F_long,1 + v2t F_long,2) dt`.
    pub track_work_j: f64,
    /// Track motor work per track.
    pub track_work_per_track_j: [f64; 2],
    /// Joint actuator work `integral (tau1 q1_dot + tau2 q2_dot) dt`.
    pub joint_work_j: f64,
    /// Joint actuator work per joint.
    pub joint_work_per_joint_j: [f64; 2],
    /// Total ground dissipation.
    pub dissipated_j: f64,
    /// Belt-ground slip dissipation.
    pub slip_dissipated_j: f64,
    /// Track resistance losses (rolling; plus lateral and turning moment in model B).
    pub track_resistance_j: f64,
    /// Link module lateral resistance loss.
    pub link_resistance_j: f64,
    /// Kinetic energy at the start.
    pub kinetic_start_j: f64,
    /// Kinetic energy at the end.
    pub kinetic_end_j: f64,
    /// Change of kinetic energy.
    pub kinetic_delta_j: f64,
    /// `|work - dKE - dissipated| / gross energy flow`.
    pub identity_residual: f64,
    /// `work - dKE - dissipated` (J).
    pub identity_residual_j: f64,
    /// Work of rapier's joint constraint impulses per joint (J): its position correction;
    /// zero for ideal joints.
    pub joint_constraint_work_per_joint_j: [f64; 2],
    /// Work of rapier's joint constraint impulses, both joints (J).
    pub joint_constraint_work_j: f64,
    /// Work of the wall contacts' normal impulses (J).
    pub contact_normal_work_j: f64,
    /// Work of the wall contacts' friction impulses (J).
    pub contact_friction_work_j: f64,
    /// The identity's relative residual without the constraint and contact terms.
    pub identity_residual_unbooked: f64,
    /// Largest difference between the impulse a body's momentum change implies and the
    /// constraint and contact impulses booked, over bodies and steps (N s).
    pub max_impulse_mismatch_n_s: f64,
    /// Largest implied constraint and contact impulse on a body in one step (N s).
    pub max_constraint_impulse_n_s: f64,
    /// Internal drive losses, eq. 28 (J).
    pub internal_loss_j: f64,
    /// Energy drawn by the motors: positive mechanical work plus internal losses, over
    /// the efficiency (J).
    pub electrical_j: f64,
    /// Per controller phase.
    pub phases: Vec<PhaseEnergy>,
    /// For runs with `fold` and `unfold` phases (and usually `turn`): the manoeuvre's energy split.
    pub manoeuvre: Option<ManoeuvreEnergy>,
}

/// Energy of one controller phase.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PhaseEnergy {
    /// Phase name.
    pub name: String,
    /// Start (s).
    pub start_s: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// Track work (J).
    pub track_work_j: f64,
    /// Joint work (J).
    pub joint_work_j: f64,
    /// Ground dissipation (J).
    pub dissipated_j: f64,
    /// Energy drawn by the motors (J).
    pub electrical_j: f64,
}

/// The energy of a turn manoeuvre (eq. 30): transformation plus turn.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ManoeuvreEnergy {
    /// Fold and unfold: motor energy, joints and any track work meanwhile (J).
    pub transform_j: f64,
    /// The turn itself (J).
    pub turn_j: f64,
    /// Transformation plus turn (J).
    pub total_j: f64,
    /// Time from the start of the fold to the end of the unfold (s).
    pub time_s: f64,
    /// Time of the turn phase alone (s).
    pub turn_time_s: f64,
    /// Joint work of the transformation alone (J).
    pub transform_joint_work_j: f64,
}

/// Pose of the link at the end.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FinalPose {
    /// x (m).
    pub x_m: f64,
    /// y (m).
    pub y_m: f64,
    /// Heading (rad, unwrapped from the start).
    pub heading_rad: f64,
    /// Measured configuration angle (rad).
    pub beta_rad: f64,
}

fn quantity_name<S: serde::Serializer>(q: &crate::model::Quantity, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(q.name())
}

impl Summary {
    /// The wall contacts that started, in time order (the events also record ends).
    pub fn contact_starts(&self) -> impl Iterator<Item = &crate::sim::contact::ContactEvent> {
        self.collisions
            .iter()
            .filter(|c| c.kind == crate::sim::contact::ContactKind::Start)
    }
}

impl ExpectResult {
    /// The field of `[expect]` (`radius_m`, `collision`, ...).
    pub fn field(&self) -> &'static str {
        self.quantity.name()
    }

    /// What was expected and what happened, in the scene's terms: `collision: expected
    /// false, got true: 2 contacts, the first at t = 5.615 s, module2 track on wall upper`,
    /// `radius_m: expected 0.565341 +- 0.0006, got 0.56536`.
    pub fn describe(&self) -> String {
        format!(
            "{}: expected {}, got {}",
            self.field(),
            self.expected,
            self.measured.as_deref().unwrap_or("nothing measurable")
        )
    }
}

/// One checked expectation.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ExpectResult {
    /// What is compared; serialised as its `[expect]` field name, `field`.
    #[serde(rename = "field", serialize_with = "quantity_name")]
    pub quantity: crate::model::Quantity,
    /// What was expected, as text (`0.56 +- 0.084`, `<= 0`, `module1`).
    pub expected: String,
    /// What was measured, as text (`None` when not measurable).
    pub measured: Option<String>,
    /// The measured number, for numeric quantities.
    pub measured_value: Option<f64>,
    /// Whether it passed.
    pub ok: bool,
    /// For a golden trajectory: the simulated time of the largest deviation (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at_s: Option<f64>,
}

/// The whole summary of a run.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Robot name.
    pub robot: String,
    /// Ground model (`patch` or `lumped`).
    pub ground_model: &'static str,
    /// Simulation facts.
    pub sim: SimFacts,
    /// Steady-turn metrics over the fit window (absent if the run is too short).
    pub turn: Option<TurnOut>,
    /// Energy ledger.
    pub energy: EnergyFacts,
    /// Final pose.
    #[serde(rename = "final")]
    pub final_pose: FinalPose,
    /// Expectations, if the scene has any.
    pub expectations: Vec<ExpectResult>,
    /// Controller phases entered: `(start time s, name)`.
    pub phases: Vec<(f64, String)>,
    /// Heading of the link at the start (rad).
    pub initial_heading_rad: f64,
    /// Wall contact starts and ends (empty without a corridor).
    pub collisions: Vec<crate::sim::contact::ContactEvent>,
    /// Minimum clearance of each body to the walls (absent without a corridor).
    pub min_clearance_m: Option<crate::sim::contact::Clearance>,
}

/// Turn metrics plus the kinematic radius for comparison.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct TurnOut {
    /// Measured metrics.
    #[serde(flatten)]
    pub metrics: TurnMetrics,
    /// Kinematic radius r0 at the measured mean beta (m), docs/MODEL.md section 3; `None`
    /// without a steady turn.
    pub kinematic_r0_m: Option<f64>,
    /// Why the run has no steady turn in its fit window, when it has none: the commands
    /// change in it, or the heading turns less than pi/4. Then the radius, the centre,
    /// `v/omega` and r0 are withheld (null); the fit rms and the centre drift are not.
    pub not_steady: Option<String>,
    /// Mean motor power drawn over the fit window (W).
    pub power_w: Option<f64>,
    /// Motor energy per full turn (2 pi of heading) at that power and yaw rate (J).
    pub energy_per_turn_j: Option<f64>,
    /// Slip dissipation (track shear against the ground) per full turn over the window (J).
    pub slip_per_turn_j: Option<f64>,
}

/// The smallest heading change over the fit window for a steady turn (rad).
pub const MIN_STEADY_TURN_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// Why the fit window of `model` holds no steady turn, or `None` when it holds one: the
/// commanded beta and belt speeds constant over the window, and the heading turning by
/// at least [`MIN_STEADY_TURN_RAD`] in it.
pub fn not_steady(model: &Model, m: &TurnMetrics) -> Option<String> {
    if model.control.constant_over(m.window_s[0], m.window_s[1]).is_none() {
        return Some(format!(
            "the commands change in the fit window {:.2}-{:.2} s",
            m.window_s[0], m.window_s[1]
        ));
    }
    if m.heading_change_rad.abs() < MIN_STEADY_TURN_RAD {
        return Some(format!(
            "the heading turns {:.3} rad in the fit window, less than pi/4",
            m.heading_change_rad.abs()
        ));
    }
    None
}

impl Summary {
    /// Builds the summary of a (possibly partial) run.
    pub fn new(model: &Model, run: &Run, error: Option<&crate::error::SimError>) -> Self {
        let partial = error.is_some();
        let l = &run.ledger;
        let turn = turn_metrics(&run.samples, model.fit_from_s, model.fit_to_s).map(|mut m| {
            let r0 = model.robot.kinematic_radius_m(m.beta_rad);
            let not_steady = not_steady(model, &m);
            if not_steady.is_some() {
                m.radius_m = None;
                m.center_m = None;
                m.radius_v_over_omega_m = None;
            }
            let eta = model.robot.drive.efficiency;
            let span = model.fit_to_s.min(run.duration_s) - model.fit_from_s;
            let window = match run.window_ledgers {
                [Some(a), Some(b)] if span > 0.0 => Some(b.since(&a)),
                _ => None,
            };
            let power_w = window.map(|w| w.electrical_j(eta) / span);
            let turning = !m.straight && m.omega_rad_s.abs() > 1e-9;
            let per_turn = |p: f64| p * 2.0 * std::f64::consts::PI / m.omega_rad_s.abs();
            let slip = window.filter(|_| turning).map(|w| per_turn(w.slip_j / span));
            let per_turn = power_w.filter(|_| turning).map(per_turn);
            TurnOut {
                metrics: m,
                kinematic_r0_m: (r0.is_finite() && not_steady.is_none()).then_some(r0),
                not_steady,
                power_w,
                energy_per_turn_j: per_turn,
                slip_per_turn_j: slip,
            }
        });
        let last = run.samples.last();
        let heading = crate::measure::fit::unwrap_angles(run.samples.iter().map(|s| s.bodies[2].angle_rad));
        let final_pose = FinalPose {
            x_m: last.map_or(model.initial.x_m, |s| s.bodies[2].pos.x),
            y_m: last.map_or(model.initial.y_m, |s| s.bodies[2].pos.y),
            heading_rad: heading.last().copied().unwrap_or(model.initial.heading_rad),
            beta_rad: last.map_or(model.initial.beta_rad, |s| s.beta_rad),
        };
        let energy = EnergyFacts {
            track_work_j: l.track_work_j.iter().sum(),
            track_work_per_track_j: l.track_work_j,
            joint_work_j: l.joint_work_j.iter().sum(),
            joint_work_per_joint_j: l.joint_work_j,
            dissipated_j: l.dissipated_j(),
            slip_dissipated_j: l.slip_j,
            track_resistance_j: l.track_resistance_j,
            link_resistance_j: l.link_resistance_j,
            kinetic_start_j: l.kinetic_start_j,
            kinetic_end_j: l.kinetic_j,
            kinetic_delta_j: l.kinetic_j - l.kinetic_start_j,
            identity_residual: l.relative_residual(),
            identity_residual_j: l.residual_j(),
            joint_constraint_work_per_joint_j: l.joint_constraint_work_j,
            joint_constraint_work_j: l.joint_constraint_work_j.iter().sum(),
            contact_normal_work_j: l.contact_normal_work_j,
            contact_friction_work_j: l.contact_friction_work_j,
            identity_residual_unbooked: l.relative_residual_unbooked(),
            max_impulse_mismatch_n_s: l.max_impulse_mismatch_n_s,
            max_constraint_impulse_n_s: l.max_constraint_impulse_n_s,
            internal_loss_j: l.internal_loss_j,
            electrical_j: l.electrical_j(model.robot.drive.efficiency),
            phases: Vec::new(),
            manoeuvre: None,
        };
        let mut energy = energy;
        let eta = model.robot.drive.efficiency;
        for (k, ((start, name), at)) in run.phases.iter().zip(&run.phase_ledgers).enumerate() {
            let (end_s, end_l) = match (run.phases.get(k + 1), run.phase_ledgers.get(k + 1)) {
                (Some((t, _)), Some(l2)) => (*t, *l2),
                _ => (run.duration_s, *l),
            };
            let d = end_l.since(at);
            energy.phases.push(PhaseEnergy {
                name: name.clone(),
                start_s: *start,
                duration_s: end_s - start,
                track_work_j: d.track_work_j.iter().sum(),
                joint_work_j: d.joint_work_j.iter().sum(),
                dissipated_j: d.dissipated_j(),
                electrical_j: d.electrical_j(eta),
            });
        }
        let sum = |names: &[&str], f: fn(&PhaseEnergy) -> f64| {
            energy
                .phases
                .iter()
                .filter(|p| names.contains(&p.name.as_str()))
                .map(f)
                .sum::<f64>()
        };
        let has = |n: &str| energy.phases.iter().any(|p| p.name == n);
        // A deep fold while driving can turn the whole corner in its fold and unfold: no
        // turn phase, a turn energy of zero.
        if has("fold") && has("unfold") {
            let transform = sum(&["fold", "unfold"], |p| p.electrical_j);
            let turn = sum(&["turn"], |p| p.electrical_j);
            energy.manoeuvre = Some(ManoeuvreEnergy {
                transform_j: transform,
                turn_j: turn,
                total_j: transform + turn,
                time_s: sum(&["fold", "turn", "unfold"], |p| p.duration_s),
                turn_time_s: sum(&["turn"], |p| p.duration_s),
                transform_joint_work_j: sum(&["fold", "unfold"], |p| p.joint_work_j),
            });
        }
        let mut s = Summary {
            scene: model.name.clone(),
            robot: model.robot.name.clone(),
            ground_model: match model.ground.kind {
                crate::spec::scene::GroundKind::Patch => "patch",
                crate::spec::scene::GroundKind::Lumped => "lumped",
            },
            sim: SimFacts {
                steps: run.steps,
                duration_s: run.duration_s,
                dt_s: model.sim.dt_s,
                integrator: model.sim.integrator.name(),
                partial,
                error: error.map(|e| e.to_string()),
                stopped: run.stopped,
                max_joint_separation_m: run.max_joint_separation_m,
            },
            turn,
            energy,
            final_pose,
            expectations: Vec::new(),
            phases: run.phases.clone(),
            collisions: run.contacts.clone(),
            min_clearance_m: run.min_clearance,
            initial_heading_rad: run
                .samples
                .first()
                .map_or(model.initial.heading_rad, |s| s.bodies[2].angle_rad),
        };
        s.expectations = model.expect.iter().map(|e| s.check(e, partial, &run.samples)).collect();
        s
    }
}
