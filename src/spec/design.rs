//! Design studies: which robot geometry to build for the corridors it must pass.
//!
//! A study file (TOML, `scenes/design/*.toml`):
//!
//! ```toml
//! name = "prototype-corridors"
//!
//! [robot]                      # the base robot, as a scene's [robot]
//! preset = "prototype"
//!
//! [[variable]]                 # a robot field and its bounds
//! field = "track_length_m"
//! min = 0.21
//! max = 0.49
//!
//! [scaling]                    # how the dependent quantities follow (these are the defaults)
//! masses = "proportional"      # drive modules with track length, link with joint spacing
//! inertias = "boxes"           # each module's inertia as its mass times its length squared
//!
//! [[corner]]                   # the corners every design must pass
//! b1_m = 0.45
//! alpha = "pi/2"
//!
//! corridor = ["../regression/drive-three-corners.toml"]   # and every corner of these
//!
//! [[objective]]
//! name = "min_width_m"         # see OBJECTIVES
//! alpha = "pi/2"
//!
//! [[objective]]
//! name = "turn_energy_j"
//!
//! [[constraint]]               # a bound on any objective (every corner passable is always one)
//! objective = "mass_kg"
//! max = 15.0
//!
//! [search]
//! population = 20
//! generations = 12
//! seed = 1
//! ```

use serde::{Deserialize, Serialize};

use crate::spec::angle::Angle;
use crate::spec::scene::RobotSpec;

/// The objectives a study can name: `(name, unit, what it is)`.
pub const OBJECTIVES: [(&str, &str, &str); 5] = [
    (
        "min_width_m",
        "m",
        "the narrowest corridor (both widths the same) at the objective's `alpha` that the robot turns through with no wall contact, found by simulation: a bisection over the width, each width judged by the optimiser",
    ),
    (
        "turn_energy_j",
        "J",
        "the energy-optimal turns' eq. 30 objective (docs/MODEL.md section 8.3) summed over the study's corners",
    ),
    (
        "turn_time_s",
        "s",
        "the same turns' time from the start of the fold to the exit gate, summed over the corners",
    ),
    (
        "line_length_m",
        "m",
        "the robot's length in line configuration, end of one track to end of the other: the usual proxy for the gaps and steps a tracked robot crosses",
    ),
    ("mass_kg", "kg", "the robot's mass, two drive modules and the link"),
];

/// The robot fields a study can vary.
pub const VARIABLE_FIELDS: [&str; 6] = [
    "track_length_m",
    "track_width_m",
    "pitch_length_m",
    "joint_spacing_m",
    "link_width_m",
    "arm_width_m",
];

/// A design study.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Name of the study (default: the file stem).
    pub name: Option<String>,
    /// The base robot: a preset or a robot file (relative to the study file), then any
    /// field overridden, as a scene's `[robot]`.
    #[serde(default)]
    pub robot: RobotSpec,
    /// The design variables: robot fields with bounds.
    #[serde(default)]
    pub variable: Vec<VariableSpec>,
    /// How masses and inertias follow the geometry.
    pub scaling: Option<ScalingSpec>,
    /// The corners every design must pass.
    #[serde(default)]
    pub corner: Vec<CornerSpec>,
    /// Scene files (relative to the study file) with a segment-chain corridor every design
    /// must pass: each of its corners (the widths before and after, the angle) is a corner
    /// of the study, after the `[[corner]]` ones.
    #[serde(default)]
    pub corridor: Vec<String>,
    /// The objectives (two to five; NSGA-III searches when there are more than three).
    #[serde(default)]
    pub objective: Vec<ObjectiveSpec>,
    /// Bounds on objectives.
    #[serde(default)]
    pub constraint: Vec<ConstraintSpec>,
    /// The search.
    pub search: Option<SearchSpec>,
}

/// A design variable.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VariableSpec {
    /// The robot field: `track_length_m`, `track_width_m`, `pitch_length_m`,
    /// `joint_spacing_m`, `link_width_m` or `arm_width_m`.
    pub field: String,
    /// Lower bound (m), within the field's range (docs/SCENES.md).
    pub min: f64,
    /// Upper bound (m), above `min` and within the field's range.
    pub max: f64,
    /// Resolution (m), for a length that comes in steps (a belt's pitch, a stock
    /// length): the variable takes only `min + k step`, and `max - min` must be a whole
    /// number of steps. Without it the variable is continuous.
    pub step: Option<f64>,
}

/// How masses and inertias follow the geometry.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScalingSpec {
    /// `proportional` (default): each drive module's mass in proportion to its track
    /// length, the link's to its joint spacing; `fixed`: the base robot's masses.
    pub masses: Option<String>,
    /// `boxes` (default): each module's inertia as the base robot's times its mass ratio
    /// times its length ratio squared (eq. 19's m l^2 / 12 keeps that form); `fixed`: the
    /// base robot's inertias.
    pub inertias: Option<String>,
}

/// A corner every design must pass.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CornerSpec {
    /// Width before the corner, B1 (m, (0, 100]).
    pub b1_m: f64,
    /// Width after it, B2 (m; default B1).
    pub b2_m: Option<f64>,
    /// Turn angle alpha (rad or pi multiple, in (0, pi)).
    pub alpha: Angle,
}

/// An objective.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    /// `min_width_m`, `turn_energy_j`, `turn_time_s`, `line_length_m` or `mass_kg`.
    pub name: String,
    /// `min` (default) or `max`.
    pub goal: Option<String>,
    /// For `min_width_m`: the turn angle (rad or pi multiple, in (0, pi); default pi/2).
    pub alpha: Option<Angle>,
}

/// A bound on an objective.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// The objective bounded (any of the list, named as an objective or not).
    pub objective: String,
    /// Lower bound, in the objective's unit.
    pub min: Option<f64>,
    /// Upper bound, in the objective's unit.
    pub max: Option<f64>,
}

/// The evolutionary search.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SearchSpec {
    /// Designs per generation (even, [4, 1000]; default 20).
    #[schemars(range(min = 4, max = 1000))]
    pub population: Option<i64>,
    /// Generations after the initial population ([0, 1000]; default 10).
    #[schemars(range(min = 0, max = 1000))]
    pub generations: Option<i64>,
    /// Seed of the search's random stream ([0, 2^53]; default 1).
    #[schemars(range(min = 0))]
    pub seed: Option<i64>,
}
