//! Scene files: what the user wrote (the spec), before any checks.
//!
//! A scene is a TOML file (`scenes/*.toml`); these are its types, field for field.
//! [`crate::spec::source::load`] reads one (syntax, unknown keys and types are reported
//! with file, line and column) and applies `--set` overrides. Semantic checks (ranges,
//! geometry, stability) all live in [`crate::model::compile`].

use serde::{Deserialize, Serialize};

use crate::spec::angle::Angle;

/// Whether `t` is its type's default (a table left out when a scene is written).
fn is_default<T: Default + PartialEq>(t: &T) -> bool {
    *t == T::default()
}

/// A whole scene file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// Short name shown in summaries (default: the file stem).
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// The robot: a preset and any overridden fields.
    pub robot: RobotSpec,
    /// Track-ground force model and its coefficients.
    #[serde(default, skip_serializing_if = "is_default")]
    pub ground: GroundSpec,
    /// What drives the robot.
    pub control: ControlSpec,
    /// Time step, duration, solver settings.
    #[serde(default, skip_serializing_if = "is_default")]
    pub sim: SimSpec,
    /// Where and how the robot starts.
    #[serde(default, skip_serializing_if = "is_default")]
    pub initial: InitialSpec,
    /// Settings of the measurements (steady-turn fit window).
    #[serde(default, skip_serializing_if = "is_default")]
    pub measure: MeasureSpec,
    /// Optional expectations; a failed one makes `ameoba run` exit with code 1.
    pub expect: Option<ExpectSpec>,
    /// Optional corridor walls.
    pub corridor: Option<crate::spec::corridor::CorridorSpec>,
}

/// Robot parameters: `preset` (a robot in `assets/robots/`) or `file` (a robot file
/// relative to the scene), then any field overridden. Robot files use the same fields,
/// without `preset` and `file`.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Name of a bundled robot: `prototype` or `paper-sim`.
    pub preset: Option<String>,
    /// Path of a robot file (same fields as this table), relative to the scene file.
    pub file: Option<String>,
    /// Human name of the robot.
    pub name: Option<String>,
    /// Track contact length l (m; default: the preset's, required without a preset).
    #[schemars(range(min = 0.05, max = 3))]
    pub track_length_m: Option<f64>,
    /// Track width b (m; default: the preset's, required without a preset).
    #[schemars(range(min = 0.01, max = 1.5))]
    pub track_width_m: Option<f64>,
    /// Effective pitch arm length p, joint to track end (m; default: the preset's, required
    /// without a preset).
    #[schemars(range(min = 0.005, max = 2))]
    pub pitch_length_m: Option<f64>,
    /// Distance d between the two joints on the link module (m; default: the preset's,
    /// required without a preset).
    #[schemars(range(min = 0.01, max = 3))]
    pub joint_spacing_m: Option<f64>,
    /// Width of the link module's footprint (m; default: the track width).
    #[schemars(range(min = 0.01, max = 1.5))]
    pub link_width_m: Option<f64>,
    /// Width of the pitch arm's footprint (m; default 0.05).
    #[schemars(range(min = 0.005, max = 1))]
    pub arm_width_m: Option<f64>,
    /// Mass of each drive module m1 = m2 (kg; default: the preset's, required without a preset).
    #[schemars(range(min = 0.1, max = 500))]
    pub drive_mass_kg: Option<f64>,
    /// Mass of the link module m3 (kg; default: the preset's, required without a preset).
    #[schemars(range(min = 0.05, max = 500))]
    pub link_mass_kg: Option<f64>,
    /// Inertia of a drive module about its centre (kg m^2; default m l^2 / 12, eq. 19);
    /// at most `m R^2`, `R` the farthest point of the module's footprint from its centre.
    #[schemars(range(min = 1e-5, max = 500))]
    pub drive_inertia_kg_m2: Option<f64>,
    /// Inertia of the link module about its centre (kg m^2; default m3 d^2 / 12, eq. 19);
    /// at most `m3 R^2`, `R` the farthest point of the link's footprint from its centre.
    #[schemars(range(min = 1e-5, max = 500))]
    pub link_inertia_kg_m2: Option<f64>,
    /// Joint actuators.
    pub joint: Option<JointSpec>,
    /// Drive train: `{ efficiency, internal_loss_torque_nm, sprocket_radius_m }`.
    pub drive: Option<DriveSpec>,
}

/// Drive train of the energy model.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    /// Transmission efficiency eta in [0.05, 1] (default 1).
    #[schemars(range(min = 0.05, max = 1))]
    pub efficiency: Option<f64>,
    /// Internal friction torque tau_ci of a track drive (N m, default 0).
    #[schemars(range(min = 0, max = 50))]
    pub internal_loss_torque_nm: Option<f64>,
    /// Drive sprocket radius (m, default 0.04).
    #[schemars(range(min = 0.005, max = 0.5))]
    pub sprocket_radius_m: Option<f64>,
}

/// Joint actuator (PD position control with a torque limit) and joint limits.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Proportional gain (N m/rad; default 400).
    #[schemars(range(min = 1, max = 1e5))]
    pub kp_nm_rad: Option<f64>,
    /// Derivative gain (N m s/rad; default 4).
    #[schemars(range(min = 0, max = 1000))]
    pub kd_nm_s_rad: Option<f64>,
    /// Integral gain (N m/(rad s); default 2000), with anti-windup at the torque limit.
    #[schemars(range(min = 0, max = 1e5))]
    pub ki_nm_rad_s: Option<f64>,
    /// Actuator torque limit (N m; default 30).
    #[schemars(range(min = 0.01, max = 5000))]
    pub max_torque_nm: Option<f64>,
    /// Joint limit |q| <= limit, in (0, pi] (rad; default 0.55pi).
    pub limit: Option<Angle>,
    /// Fold speed limit of the target: the commanded beta moves at most this fast
    /// (rad/s; default 0: no limit, the target jumps).
    #[schemars(range(min = 0, max = 20))]
    pub max_fold_rate_rad_s: Option<f64>,
}

/// Which track-ground force model.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum GroundKind {
    /// Model A: contact patch split into `n_l x n_b` elements.
    #[default]
    Patch,
    /// Model B: the paper's lumped equations.
    Lumped,
}

/// How the stiff forces (ground, joint actuators) are integrated over a step.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Ground forces and actuator torques computed from the velocities at the start of the
    /// step and held over it (stable only below the compile step's `dt_s` limits; default
    /// step 1 ms). The scheme of the figures published before the implicit integrator
    /// became the default (docs/MODEL.md section 10.1).
    Explicit,
    /// Linearised backward Euler on the ground forces and the joint actuators, solved with
    /// the joints' coupling (docs/MODEL.md section 10.2); default step 5 ms, chosen by
    /// `ameoba accuracy --widened` (docs/PERFORMANCE.md).
    #[default]
    Implicit,
}

impl Integrator {
    /// The step a scene gets when it sets none (s): the explicit integrator's 1 ms, and for
    /// the implicit one the largest step on a 0.5 ms grid within every bound of `ameoba
    /// accuracy --widened` that divides 0.1 s (docs/PERFORMANCE.md).
    pub fn default_dt_s(self) -> f64 {
        match self {
            Integrator::Explicit => 0.001,
            Integrator::Implicit => 0.005,
        }
    }

    /// The scene-file name.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Explicit => "explicit",
            Integrator::Implicit => "implicit",
        }
    }
}

/// Ground model and coefficients (docs/MODEL.md section 5).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GroundSpec {
    /// `patch` (model A, default) or `lumped` (model B).
    pub model: Option<GroundKind>,
    /// Longitudinal track resistance coefficient (default 0.2).
    #[schemars(range(min = 0, max = 5))]
    pub mu_x: Option<f64>,
    /// Lateral resistance coefficient (default 0.25).
    #[schemars(range(min = 0, max = 5))]
    pub mu_y: Option<f64>,
    /// Adhesion coefficient (default 0.5).
    #[schemars(range(max = 5), extend("exclusiveMinimum" = 0))]
    pub mu_d: Option<f64>,
    /// Slip exponent k (default 3.5).
    #[schemars(range(max = 100), extend("exclusiveMinimum" = 0))]
    pub k: Option<f64>,
    /// Friction coefficient of the turning moment, eq. 3, model B (default: mu_y).
    #[schemars(range(min = 0, max = 5))]
    pub mu_r: Option<f64>,
    /// Lateral resistance coefficient of the link module's wheels (default: mu_y).
    #[schemars(range(min = 0, max = 5))]
    pub link_mu_y: Option<f64>,
    /// Gravity setting the normal loads (m/s^2, default 9.81).
    #[schemars(range(max = 100), extend("exclusiveMinimum" = 0))]
    pub g_m_s2: Option<f64>,
    /// Patch elements along the track (default 20).
    #[schemars(range(min = 1, max = 1000))]
    pub n_l: Option<i64>,
    /// Patch elements across the track (default 4).
    #[schemars(range(min = 1, max = 100))]
    pub n_b: Option<i64>,
    /// Floor of the slip-ratio denominator (m/s, default 0.05).
    #[schemars(range(max = 10), extend("exclusiveMinimum" = 0))]
    pub v_floor_m_s: Option<f64>,
    /// Regularisation speed of the Coulomb sign terms, `tanh(v / v_eps)` (m/s, default 0.01).
    #[schemars(range(max = 1), extend("exclusiveMinimum" = 0))]
    pub v_eps_m_s: Option<f64>,
}

/// Controller type.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ControlKind {
    /// Constant inputs: `beta`, `v1t_m_s`, `v2t_m_s` (or `v_t_m_s` for both).
    Constant,
    /// The closed-loop corner manoeuvre (needs a segment-chain corridor): `beta`,
    /// `v_t_m_s`, `corner`, `d1_m`, `d2_m`, `radius_model`.
    Turn,
    /// A whole segment-chain corridor: one `[[control.plan]]` per corner (`ameoba drive`
    /// fills them with the optimiser), optionally `stop_before_corner`.
    Drive,
    /// Piecewise-constant or ramped phases: `[[control.phase]]`.
    Schedule,
}

/// The controller.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControlSpec {
    /// `constant` (commands held), `schedule` (timed phases), `turn` (one corner, closed
    /// loop) or `drive` (every corner of a segment chain, closed loop).
    #[serde(rename = "type")]
    pub kind: ControlKind,
    /// Configuration angle (rad; default: none, required by `constant`, and by `turn`
    /// in (0, pi)).
    pub beta: Option<Angle>,
    /// Both belt speeds (m/s; default: none, required by `turn` and `drive`, and by
    /// `constant` unless `v1t_m_s` and `v2t_m_s` are given).
    pub v_t_m_s: Option<f64>,
    /// Track 1 belt speed, with `v2t_m_s` (`constant`).
    pub v1t_m_s: Option<f64>,
    /// Track 2 belt speed, with `v1t_m_s` (`constant`).
    pub v2t_m_s: Option<f64>,
    /// Phases of a schedule, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phase: Vec<PhaseSpec>,
    /// Turn: index of the corridor corner (default 0).
    pub corner: Option<i64>,
    /// Turn: offset of the link centre from the inner wall before the turn (m; default
    /// half the width).
    pub d1_m: Option<f64>,
    /// Turn: offset from the inner wall after the turn (m; default half the width).
    pub d2_m: Option<f64>,
    /// Turn: `kinematic` (default) or `calibrated`.
    pub radius_model: Option<String>,
    /// Turn: calibration file for `radius_model = "calibrated"`, relative to the scene.
    pub calibration: Option<String>,
    /// Turn: `stopped` (fold and unfold with the tracks stopped; the default) or `driving`
    /// (fold while the tracks run).
    pub fold: Option<String>,
    /// Turn: track 2's belt speed as a fraction of track 1's during the turn (default 1;
    /// in [-1, 1]), the differential steering of Fig. 9.
    #[schemars(range(min = -1, max = 1))]
    pub turn_v2t_ratio: Option<f64>,
    /// Drive: one plan per corner driven through.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plan: Vec<CornerPlanSpec>,
    /// Drive: stop on the segment before this corner (an impossible one).
    pub stop_before_corner: Option<i64>,
    /// Turn and drive: the manoeuvre controller's tuning (`[control.tuning]`).
    pub tuning: Option<TuningSpec>,
}

/// `[control.tuning]`: the turn controller's constants, each defaulting to the value
/// every published result was made with (docs/SCENES.md, "The turn controller").
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TuningSpec {
    /// Path-holding gain on the lateral error (1/m^2, default 6).
    #[schemars(range(min = 0, max = 1000))]
    pub path_gain_y_per_m2: Option<f64>,
    /// Path-holding gain on the heading error (1/m, default 4).
    #[schemars(range(min = 0, max = 1000))]
    pub path_gain_psi_per_m: Option<f64>,
    /// Limit of the path-holding correction of beta (rad, default 0.15).
    #[schemars(range(min = 0, max = 1.5707963267948966))]
    pub max_steer_rad: Option<f64>,
    /// Distance before a stop over which the belts slow down (m, default 0.3).
    #[schemars(range(max = 100), extend("exclusiveMinimum" = 0))]
    pub slow_down_m: Option<f64>,
    /// Heading before the end of a stopped-fold turn over which it slows down (rad,
    /// default 0.3).
    #[schemars(range(max = 3.141592653589793), extend("exclusiveMinimum" = 0))]
    pub slow_down_rad: Option<f64>,
    /// Slowest belt speed of a slow-down, a fraction of the belt speed (default 0.08; 1 =
    /// no slow-down).
    #[schemars(range(max = 1), extend("exclusiveMinimum" = 0))]
    pub crawl_fraction: Option<f64>,
    /// Distance within which a target point counts as reached (m, default 0.002).
    #[schemars(range(max = 1), extend("exclusiveMinimum" = 0))]
    pub stop_tolerance_m: Option<f64>,
    /// Heading within which the turn counts as done (rad, default 0.002).
    #[schemars(range(max = 0.5), extend("exclusiveMinimum" = 0))]
    pub stop_tolerance_rad: Option<f64>,
    /// A fold counts as settled within this of its target (rad; default 0.01); a stopped
    /// one also moving slower than `settle_rate_rad_s`, for `settle_time_s`. A driving
    /// fold moves on when it first comes within it.
    #[schemars(range(max = 0.5), extend("exclusiveMinimum" = 0))]
    pub settle_tolerance_rad: Option<f64>,
    /// A stopped fold counts as settled when it moves slower than this (rad/s; default
    /// 0.05).
    #[schemars(range(max = 10), extend("exclusiveMinimum" = 0))]
    pub settle_rate_rad_s: Option<f64>,
    /// How long a stopped fold must stay settled before the manoeuvre moves on (s;
    /// default 0.1).
    #[schemars(range(min = 0, max = 100))]
    pub settle_time_s: Option<f64>,
    /// A fold not settled after this long moves on anyway (s, default 10).
    #[schemars(range(max = 1e4), extend("exclusiveMinimum" = 0))]
    pub fold_timeout_s: Option<f64>,
    /// Where the run stops before the end of the last segment (m, default 0.6).
    #[schemars(range(min = 0, max = 100))]
    pub stop_margin_m: Option<f64>,
    /// Fold rate for timing a driving fold when the robot's joints have no fold rate
    /// limit (rad/s, default 2).
    #[schemars(range(max = 100), extend("exclusiveMinimum" = 0))]
    pub fallback_fold_rate_rad_s: Option<f64>,
}

impl SceneSpec {
    /// A scene of `robot` driven by `control`, every other table at its defaults: the
    /// start of a scene built in code.
    pub fn new(robot: RobotSpec, control: ControlSpec) -> Self {
        Self {
            name: None,
            description: None,
            robot,
            ground: GroundSpec::default(),
            control,
            sim: SimSpec::default(),
            initial: InitialSpec::default(),
            measure: MeasureSpec::default(),
            expect: None,
            corridor: None,
        }
    }
}

impl RobotSpec {
    /// A bundled robot (`prototype`, `paper-sim`) with no field overridden.
    pub fn preset(name: &str) -> Self {
        Self {
            preset: Some(name.to_owned()),
            ..Self::default()
        }
    }
}

impl GroundKind {
    /// As written in scene files (`ground.model`).
    pub fn as_str(self) -> &'static str {
        match self {
            GroundKind::Patch => "patch",
            GroundKind::Lumped => "lumped",
        }
    }

    /// The model named `name` as written in scene files and on the command line.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "patch" => Some(GroundKind::Patch),
            "lumped" => Some(GroundKind::Lumped),
            _ => None,
        }
    }
}

impl ControlSpec {
    /// A controller spec of `kind` with every optional field unset.
    pub fn empty(kind: ControlKind) -> Self {
        Self {
            kind,
            beta: None,
            v_t_m_s: None,
            v1t_m_s: None,
            v2t_m_s: None,
            phase: Vec::new(),
            corner: None,
            d1_m: None,
            d2_m: None,
            radius_model: None,
            calibration: None,
            fold: None,
            turn_v2t_ratio: None,
            plan: Vec::new(),
            stop_before_corner: None,
            tuning: None,
        }
    }
}

/// How to turn through one corner of a drive.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CornerPlanSpec {
    /// Configuration angle of the turn, in [0, pi).
    pub beta: Angle,
    /// Offset of the link centre from the corner's inner wall before it (m).
    pub d1_m: f64,
    /// Offset after it (m).
    pub d2_m: f64,
    /// `stopped` (default) or `driving`.
    pub fold: Option<String>,
}

/// How a phase moves from the previous phase's values to its own.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Ramp {
    /// Jump at the phase start.
    #[default]
    Step,
    /// Linear interpolation over the phase.
    Linear,
}

/// One phase of a schedule; unset inputs keep the previous phase's values.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// Name shown in events (e.g. `fold`, `turn`, `unfold`).
    pub name: Option<String>,
    /// Length of the phase (s).
    pub duration_s: f64,
    /// Configuration angle at the end of the phase.
    pub beta: Option<Angle>,
    /// Both track speeds.
    pub v_t_m_s: Option<f64>,
    /// Track 1 belt speed.
    pub v1t_m_s: Option<f64>,
    /// Track 2 belt speed.
    pub v2t_m_s: Option<f64>,
    /// `step` (default) or `linear`.
    pub ramp: Option<Ramp>,
}

/// Simulation settings.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    /// `implicit` (default) or `explicit`.
    pub integrator: Option<Integrator>,
    /// Time step (s, default 0.005 implicit, 0.001 explicit).
    #[schemars(range(max = 0.01), extend("exclusiveMinimum" = 0))]
    pub dt_s: Option<f64>,
    /// Simulated time (s, default 10).
    #[schemars(range(max = 1e5), extend("exclusiveMinimum" = 0))]
    pub duration_s: Option<f64>,
    /// rapier solver iterations per step, i.e. substeps (default 1; see docs/PERFORMANCE.md).
    #[schemars(range(min = 1, max = 64))]
    pub solver_iterations: Option<i64>,
    /// rapier PGS iterations inside each substep (default 1 explicit, 4 implicit).
    #[schemars(range(min = 1, max = 64))]
    pub pgs_iterations: Option<i64>,
    /// End the run once the controller is `done` and every body has come to rest (default
    /// false).
    pub stop_when_done: Option<bool>,
    /// End the run at the first wall contact (default false).
    pub stop_at_contact: Option<bool>,
    /// Record a trajectory sample every this many steps (default 10).
    #[schemars(range(min = 1, max = 1_000_000))]
    pub record_every: Option<i64>,
}

impl SimSpec {
    /// Takes `from`'s integrator, step, substeps and PGS iterations where it sets them
    /// (the solver settings a generated scene is run with).
    pub fn take_solver_settings(&mut self, from: &SimSpec) {
        self.integrator = from.integrator.or(self.integrator);
        self.dt_s = from.dt_s.or(self.dt_s);
        self.solver_iterations = from.solver_iterations.or(self.solver_iterations);
        self.pgs_iterations = from.pgs_iterations.or(self.pgs_iterations);
    }
}

/// Initial pose of the link module and initial configuration.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Link centre x (m, default 0).
    #[schemars(range(min = -1e4, max = 1e4))]
    pub x_m: Option<f64>,
    /// Link centre y (m, default 0).
    #[schemars(range(min = -1e4, max = 1e4))]
    pub y_m: Option<f64>,
    /// Heading of the link's +x axis (rad or pi multiple, default 0).
    pub heading: Option<Angle>,
    /// Initial configuration angle (default: the controller's first beta).
    pub beta: Option<Angle>,
}

/// Measurement settings.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MeasureSpec {
    /// Start of the steady-turn fit window (s, default: half the duration).
    pub fit_from_s: Option<f64>,
    /// End of the fit window (s, default: the duration).
    pub fit_to_s: Option<f64>,
}

/// A measured value with a tolerance.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Expected value.
    pub value: f64,
    /// Allowed relative deviation (fraction of `value`).
    pub rel_tol: Option<f64>,
    /// Allowed absolute deviation.
    pub abs_tol: Option<f64>,
    /// A design value (from the independent steady-state solver, the corridor's geometry,
    /// a measurement or the paper), not a snapshot of the code: `ameoba check --bless`
    /// never rewrites it, and reports it when it fails (default false).
    pub fixed: Option<bool>,
}

/// Expectations checked after the run.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExpectSpec {
    /// Steady-turn radius of the link centre (m).
    pub radius_m: Option<Tolerance>,
    /// Steady yaw rate (rad/s).
    pub omega_rad_s: Option<Tolerance>,
    /// Mean speed of the link centre over the fit window (m/s).
    pub speed_m_s: Option<Tolerance>,
    /// Final link centre x (m).
    pub final_x_m: Option<Tolerance>,
    /// Final link centre y (m).
    pub final_y_m: Option<Tolerance>,
    /// Final heading of the link (rad).
    pub final_heading_rad: Option<Tolerance>,
    /// Upper bound of the energy identity's relative residual.
    pub max_identity_residual: Option<f64>,
    /// Whether the robot touches a wall (`true`) or not (`false`).
    pub collision: Option<bool>,
    /// Which body touches a wall first (`module1`, `module2`, `link`).
    pub first_contact: Option<String>,
    /// Bounds on the minimum clearance to the walls over the run (m).
    pub min_clearance_m: Option<Bounds>,
    /// Heading change of the link from start to end (rad; e.g. -pi/2 for a right turn).
    pub heading_change_rad: Option<Tolerance>,
    /// Energy drawn by the motors over the run (J).
    pub electrical_j: Option<Tolerance>,
    /// The whole path against a golden trajectory CSV.
    pub trajectory: Option<TrajectoryExpect>,
}

/// `trajectory = { file = "golden/x.csv", tol_m = 0.005, tol_rad = 0.01 }`: the run's
/// poses at the golden file's times (interpolated) within these tolerances.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryExpect {
    /// The golden trajectory CSV, relative to the scene file.
    pub file: String,
    /// Allowed position deviation of every body in the file (m).
    pub tol_m: f64,
    /// Allowed heading deviation (rad).
    pub tol_rad: f64,
}

/// Lower and/or upper bounds.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Lower bound.
    pub min: Option<f64>,
    /// Upper bound.
    pub max: Option<f64>,
}
