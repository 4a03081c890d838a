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
    /// The ground law's dissipation measured where it acts, beside the law's remainder.
    pub law: LawFacts,
    /// Per controller phase.
    pub phases: Vec<PhaseEnergy>,
    /// For runs with `fold` and `unfold` phases (and usually `turn`): the manoeuvre's energy split.
    pub manoeuvre: Option<ManoeuvreEnergy>,
}

/// The ground law's dissipation measured element by element and term by term, each step
/// where the law was evaluated (docs/MODEL.md section 8.2), and the verdict on it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LawFacts {
    /// Measured total: slip, rolling, lateral and turning of the tracks, and the link (J).
    pub measured_j: f64,
    /// Belt-ground slip, `sum |F_e| |s_e|` (J).
    pub slip_j: f64,
    /// Rolling resistance of the tracks (J).
    pub rolling_j: f64,
    /// Lateral resistance of the tracks, model B (J).
    pub lateral_j: f64,
    /// Turning resistance moment, model B (J).
    pub turning_j: f64,
    /// Lateral resistance of the link (J).
    pub link_j: f64,
    /// The remainder of the law's wrench at the same velocities (J).
    pub remainder_j: f64,
    /// `|measured - remainder| / remainder`.
    pub relative_gap: f64,
    /// The ledger's dissipation minus that remainder: the step's discretisation (J).
    pub discretisation_j: f64,
    /// Smallest signed power `-F . s` of one element or term (W); `None` before a step.
    pub min_power_w: Option<f64>,
    /// Where it was: term (`slip`, `rolling`, `lateral`, `turning`), body and time (s).
    pub min_at: Option<(String, String, f64)>,
    /// `true` when every element and term dissipated ([`MIN_LAW_POWER_W`]) and the
    /// measured total is the remainder ([`MAX_LAW_GAP`]).
    pub dissipative: bool,
    /// The verdict in words, with the numbers it was judged on.
    pub verdict: String,
}

/// The most negative power one element or term may have and still count as dissipating
/// (W): round-off of a sum of moments that cancel (model B's `M_g` at tiny yaw rates).
pub const MIN_LAW_POWER_W: f64 = -1e-12;
/// The largest relative gap between the measured dissipation and the law's remainder.
pub const MAX_LAW_GAP: f64 = 1e-6;

impl LawFacts {
    /// The facts of `law`, judged, with the ledger's dissipation `dissipated_j`.
    pub fn new(law: &crate::sim::ledger::LawLedger, dissipated_j: f64) -> Self {
        let measured_j = law.measured_j();
        let relative_gap = law.relative_gap();
        let min_power_w = law.min_power_w.is_finite().then_some(law.min_power_w);
        let min_at = min_power_w.map(|_| (law.min_term.to_string(), law.min_body.to_string(), law.min_time_s));
        let (dissipative, verdict) = judge_law(relative_gap, min_power_w, min_at.as_ref());
        Self {
            measured_j,
            slip_j: law.slip_j,
            rolling_j: law.rolling_j,
            lateral_j: law.lateral_j,
            turning_j: law.turning_j,
            link_j: law.link_j,
            remainder_j: law.remainder_j,
            relative_gap,
            discretisation_j: dissipated_j - law.remainder_j,
            min_power_w,
            min_at,
            dissipative,
            verdict,
        }
    }
}

/// The verdict on a ground law from its measured dissipation: dissipative when no element
/// or term had a power below [`MIN_LAW_POWER_W`] and the measured total is within
/// [`MAX_LAW_GAP`] of the remainder; `not judged` before a step.
pub fn judge_law(
    relative_gap: f64,
    min_power_w: Option<f64>,
    min_at: Option<&(String, String, f64)>,
) -> (bool, String) {
    let Some(min_w) = min_power_w else {
        return (false, "not judged (no step ran)".into());
    };
    let at = min_at.map_or(String::new(), |(t, b, s)| format!(" ({t}, {b}, t = {s:.3} s)"));
    let signs = if min_w >= MIN_LAW_POWER_W {
        format!("every element and term >= 0 (smallest {min_w:.2e} W{at})")
    } else {
        format!("a force pushes along its slip: {min_w:.3e} W{at}, below {MIN_LAW_POWER_W:.0e} W")
    };
    let gap = if relative_gap <= MAX_LAW_GAP {
        format!("measured = remainder to {relative_gap:.1e} (<= {MAX_LAW_GAP:.0e})")
    } else {
        format!("measured and remainder {relative_gap:.2e} apart (> {MAX_LAW_GAP:.0e}): a force not opposite its slip")
    };
    let ok = min_w >= MIN_LAW_POWER_W && relative_gap <= MAX_LAW_GAP && relative_gap.is_finite();
    (
        ok,
        format!("{}: {signs}; {gap}", if ok { "dissipative" } else { "NOT DISSIPATIVE" }),
    )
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

/// The energy of a turn manoeuvre (eq. 30): transformation plus turn (docs/MODEL.md
/// section 8.3). For the closed-loop manoeuvre, measured from the start of the fold to the
/// exit gate past the turn end, the joints' motor energy the transformation's and the
/// tracks' the turn's; for a schedule, the motor energy of its fold and unfold phases and
/// of its turn phase.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ManoeuvreEnergy {
    /// The transformation: the joints' motor energy (a schedule: the fold and unfold
    /// phases' motor energy) (J).
    pub transform_j: f64,
    /// The turn: the tracks' motor energy (a schedule: the turn phase's) (J).
    pub turn_j: f64,
    /// Transformation plus turn (J).
    pub total_j: f64,
    /// Time from the start of the fold to the exit gate (a schedule: to the end of the
    /// unfold) (s).
    pub time_s: f64,
    /// Time of the turn phase alone (s).
    pub turn_time_s: f64,
    /// Motor energy of the turn phase alone, between the controller's switches (J): to
    /// read the cost of the arc itself, not the objective.
    pub turn_phase_j: f64,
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
    /// A design value (`fixed = true`): `--bless` never rewrites it.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub fixed: bool,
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
            law: LawFacts::new(&l.law, l.dissipated_j()),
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
            let transform_joint_work_j = sum(&["fold", "unfold"], |p| p.joint_work_j);
            let turn_time_s = sum(&["turn"], |p| p.duration_s);
            let turn_phase_j = sum(&["turn"], |p| p.electrical_j);
            energy.manoeuvre = match model.control.exit_gate() {
                // The closed-loop manoeuvre: from the start of the fold (a place: the
                // plan's turn start) to the exit gate (a place: past the turn end), the
                // joints' energy is the transformation's and the tracks' the turn's. No
                // settle detector decides where it ends (docs/MODEL.md section 8.3).
                Some(_) => {
                    let k = run.phases.iter().position(|p| p.1 == "fold");
                    match (k.map(|k| (run.phases[k].0, run.phase_ledgers[k])), &run.exit_gate) {
                        (Some((t0, at_fold)), Some(gate)) => {
                            let joints =
                                |l: &crate::sim::Ledger| l.motor_positive_work_j[2] + l.motor_positive_work_j[3];
                            let tracks = |l: &crate::sim::Ledger| {
                                l.motor_positive_work_j[0] + l.motor_positive_work_j[1] + l.internal_loss_j
                            };
                            let transform = (gate.at(joints) - joints(&at_fold)) / eta;
                            let turn = (gate.at(tracks) - tracks(&at_fold)) / eta;
                            Some(ManoeuvreEnergy {
                                transform_j: transform,
                                turn_j: turn,
                                total_j: transform + turn,
                                time_s: gate.time_s - t0,
                                turn_time_s,
                                turn_phase_j,
                                transform_joint_work_j,
                            })
                        }
                        // The gate was not reached: the manoeuvre did not finish.
                        _ => None,
                    }
                }
                // A schedule: its phases' times are the plan's own.
                None => {
                    let transform = sum(&["fold", "unfold"], |p| p.electrical_j);
                    let turn = sum(&["turn"], |p| p.electrical_j);
                    Some(ManoeuvreEnergy {
                        transform_j: transform,
                        turn_j: turn,
                        total_j: transform + turn,
                        time_s: sum(&["fold", "turn", "unfold"], |p| p.duration_s),
                        turn_time_s,
                        turn_phase_j,
                        transform_joint_work_j,
                    })
                }
            };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::ground::GroundParams;
    use crate::sim::ground::{GroundModel, LumpedModel, PatchModel};
    use crate::sim::{NoObserver, Simulation};

    /// Runs the first 3 s of the bundled steady turn with the ground law `law` and judges
    /// the law's measured dissipation.
    fn judged(integrator: &str, law: impl Fn(&Model) -> Box<dyn GroundModel>) -> LawFacts {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/prototype-turn-half-pi.toml");
        let model = crate::model::load(&path, &[format!("sim.integrator={integrator}")]).unwrap();
        let mut sim = Simulation::with_ground(&model, law(&model));
        while sim.time_s() < 3.0 {
            sim.step(&mut NoObserver).unwrap();
        }
        let facts = LawFacts::new(&sim.ledger().law, sim.ledger().dissipated_j());
        eprintln!("{integrator}: {}", facts.verdict);
        facts
    }

    fn loads(m: &Model) -> (f64, f64, f64, f64) {
        let (r, g) = (&m.robot, m.ground.g_m_s2);
        (
            r.track_length_m,
            r.track_width_m,
            r.drive_mass_kg * g,
            r.link_mass_kg * g,
        )
    }

    fn patch(m: &Model, params: GroundParams) -> PatchModel {
        let (l, b, g1, g3) = loads(m);
        PatchModel::new(params, l, b, g1, g3)
    }

    #[test]
    fn a_ground_law_whose_force_is_not_opposite_its_slip_is_judged_not_dissipative() {
        for integrator in ["explicit", "implicit"] {
            let honest = judged(integrator, |m| Box::new(patch(m, m.ground.clone())));
            assert!(honest.dissipative, "{}", honest.verdict);
            assert!(honest.relative_gap <= MAX_LAW_GAP);

            // Every patch element's force turned 10 degrees from its slip: its power is
            // |F| |s| cos 10 deg, 1.5% short of what the measure books.
            let turned = judged(integrator, |m| {
                let mut p = patch(m, m.ground.clone());
                p.turn_force_rad = 10f64.to_radians();
                Box::new(p)
            });
            assert!(!turned.dissipative, "{}", turned.verdict);
            assert!(turned.relative_gap > 1e-3, "{}", turned.verdict);
            assert!(turned.verdict.contains("not opposite its slip"), "{}", turned.verdict);
            eprintln!("{integrator}, force turned 10 degrees: {}", turned.verdict);

            // The link's lateral resistance with its sign flipped: it pushes along its slip.
            let flipped = judged(integrator, |m| {
                let mut params = m.ground.clone();
                params.link_mu_y = -params.link_mu_y;
                Box::new(patch(m, params))
            });
            assert!(!flipped.dissipative, "{}", flipped.verdict);
            assert!(flipped.min_power_w.unwrap() < -1e-3, "{}", flipped.verdict);
            let (term, body, _) = flipped.min_at.clone().unwrap();
            assert_eq!((term.as_str(), body.as_str()), ("lateral", "link"));
            eprintln!("{integrator}, link lateral sign flipped: {}", flipped.verdict);

            // Model B: its tracks' lateral resistance flipped.
            let lumped = judged(integrator, |m| {
                let (l, b, g1, g3) = loads(m);
                Box::new(LumpedModel::new(m.ground.clone(), l, b, g1, g3))
            });
            assert!(lumped.dissipative, "{}", lumped.verdict);
            let lumped_flipped = judged(integrator, |m| {
                let (l, b, g1, g3) = loads(m);
                let mut params = m.ground.clone();
                params.mu_y = -params.mu_y;
                Box::new(LumpedModel::new(params, l, b, g1, g3))
            });
            assert!(!lumped_flipped.dissipative, "{}", lumped_flipped.verdict);
            assert_eq!(lumped_flipped.min_at.clone().unwrap().0, "lateral");
            eprintln!("{integrator}, model B lateral sign flipped: {}", lumped_flipped.verdict);
        }
    }

    #[test]
    fn the_law_verdict_flips_on_doctored_numbers_and_is_not_judged_without_a_step() {
        let at = ("slip".to_string(), "module1".to_string(), 1.0);
        assert!(judge_law(1e-12, Some(0.0), Some(&at)).0);
        assert!(!judge_law(2e-6, Some(0.0), Some(&at)).0);
        assert!(!judge_law(1e-12, Some(-1e-6), Some(&at)).0);
        assert!(!judge_law(f64::NAN, Some(0.0), Some(&at)).0);
        let (ok, text) = judge_law(0.0, None, None);
        assert!(!ok);
        assert!(text.starts_with("not judged"), "{text}");
    }
}
