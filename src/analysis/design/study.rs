//! A design study compiled: the base robot, the variables and their bounds, the scaling
//! rule, the corners, the objectives and constraints, the search; and the robot a design
//! (a vector of the variables) stands for.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use crate::analysis::design::nsga::Settings;
use crate::data::robot::Robot;
use crate::error::InputError;
use crate::spec::design::{DesignSpec, OBJECTIVES, VARIABLE_FIELDS};
use crate::spec::scene::RobotSpec;

/// What a study measures of a design.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Measure {
    /// The narrowest corridor it turns through (m).
    MinWidth,
    /// The energy-optimal turns' objective summed over the corners (J).
    TurnEnergy,
    /// Their time summed over the corners (s).
    TurnTime,
    /// Length in line configuration (m).
    LineLength,
    /// Mass (kg).
    Mass,
}

impl Measure {
    /// By name, as a study file names it.
    pub fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "min_width_m" => Self::MinWidth,
            "turn_energy_j" => Self::TurnEnergy,
            "turn_time_s" => Self::TurnTime,
            "line_length_m" => Self::LineLength,
            "mass_kg" => Self::Mass,
            _ => return None,
        })
    }

    /// The name a study file and the outputs use.
    pub fn name(self) -> &'static str {
        match self {
            Self::MinWidth => "min_width_m",
            Self::TurnEnergy => "turn_energy_j",
            Self::TurnTime => "turn_time_s",
            Self::LineLength => "line_length_m",
            Self::Mass => "mass_kg",
        }
    }
}

/// An objective of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct Objective {
    /// What is measured.
    pub measure: Measure,
    /// Maximised (else minimised).
    pub maximise: bool,
    /// For `min_width_m`: the turn angle (rad).
    pub alpha_rad: f64,
}

impl Objective {
    /// Its column name in the outputs (`min_width_m@0.50pi` for a width at an angle).
    pub fn column(&self) -> String {
        match self.measure {
            Measure::MinWidth => format!("min_width_m@{:.2}pi", self.alpha_rad / PI),
            m => m.name().to_owned(),
        }
    }
}

/// A bound on a measure.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// What is bounded (a width at pi/2 when it is `min_width_m`).
    pub objective: Objective,
    /// Lower bound.
    pub min: Option<f64>,
    /// Upper bound.
    pub max: Option<f64>,
}

/// A corner every design must pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StudyCorner {
    /// Width before (m).
    pub b1_m: f64,
    /// Width after (m).
    pub b2_m: f64,
    /// Turn angle (rad).
    pub alpha_rad: f64,
}

/// A compiled study.
#[derive(Clone, Debug)]
pub struct Study {
    /// Its name.
    pub name: String,
    /// The study file.
    pub path: PathBuf,
    /// The base robot, every field given.
    pub base_table: RobotSpec,
    /// The base robot.
    pub base: Robot,
    /// The variables: field and bounds (m).
    pub variables: Vec<(String, f64, f64)>,
    /// Masses in proportion to the lengths (else fixed).
    pub masses_proportional: bool,
    /// Inertias follow mass and length (else fixed).
    pub inertias_boxes: bool,
    /// The corners.
    pub corners: Vec<StudyCorner>,
    /// The objectives.
    pub objectives: Vec<Objective>,
    /// The constraints on measures.
    pub constraints: Vec<Constraint>,
    /// The search's settings.
    pub search: Settings,
}

/// Reads and checks a study file.
pub fn load(path: &Path) -> Result<Study, InputError> {
    let text = crate::spec::source::read_input(path).map_err(|e| InputError::Io {
        path: path.to_owned(),
        message: format!("cannot read the design study: {e}"),
    })?;
    let spec: DesignSpec = toml::from_str(&text).map_err(|e| crate::spec::source::syntax_error(path, &text, &e))?;
    compile(&spec, path)
}

/// The most objectives a study may have: NSGA-III's reference points grow as
/// `C(m + p - 1, p)`, and the exact hypervolume of the outputs as the front's size to the
/// power `m - 1`.
pub const MAX_OBJECTIVES: usize = 5;

/// Checks a study and compiles it; `path` names it in errors and places its robot file.
pub fn compile(spec: &DesignSpec, path: &Path) -> Result<Study, InputError> {
    let bad = |field: &str, message: String| InputError::Field {
        location: path.display().to_string(),
        field: field.into(),
        message,
    };
    // The base robot, its file relative to the study.
    let mut robot = spec.robot.clone();
    if let Some(f) = &robot.file {
        let dir = path.parent().unwrap_or(Path::new("."));
        robot.file = Some(dir.join(f).to_string_lossy().into_owned());
    }
    if robot.preset.is_none() && robot.file.is_none() && robot.track_length_m.is_none() {
        return Err(bad(
            "robot",
            "name the base robot: robot.preset (prototype, paper-sim), robot.file, or every field".into(),
        ));
    }
    let scene = crate::spec::scene::SceneSpec::new(robot, crate::analysis::scenes::constant(PI, 0.0));
    let base = crate::model::compile_generated(&format!("{} [robot]", path.display()), &scene, &[])?.robot;
    let base_table = crate::model::robot_spec_of(&base);

    if spec.variable.is_empty() {
        return Err(bad(
            "variable",
            "give at least one [[variable]] (a robot field and its bounds)".into(),
        ));
    }
    let mut variables = Vec::new();
    let mut steps = Vec::new();
    for (k, v) in spec.variable.iter().enumerate() {
        let f = format!("variable[{k}]");
        if !VARIABLE_FIELDS.contains(&v.field.as_str()) {
            return Err(bad(
                &format!("{f}.field"),
                format!("`{}`: allowed {}", v.field, VARIABLE_FIELDS.join(", ")),
            ));
        }
        if variables.iter().any(|(n, _, _): &(String, f64, f64)| *n == v.field) {
            return Err(bad(
                &format!("{f}.field"),
                format!("`{}` is already a variable", v.field),
            ));
        }
        if !(v.min.is_finite() && v.max.is_finite() && v.min > 0.0 && v.max > v.min) {
            return Err(bad(
                &format!("{f}.max"),
                format!("bounds [{}, {}] m: allowed 0 < min < max", v.min, v.max),
            ));
        }
        // Both bounds must give a robot the ranges accept.
        for (end, value) in [("min", v.min), ("max", v.max)] {
            let set = format!("robot.{}={value}", v.field);
            let table =
                crate::spec::scene::SceneSpec::new(base_table.clone(), crate::analysis::scenes::constant(PI, 0.0));
            if let Err(e) = crate::model::compile_generated("design variable", &table, &[set]) {
                return Err(bad(&format!("{f}.{end}"), format!("{value} m: {e}")));
            }
        }
        if let Some(step) = v.step {
            let k = (v.max - v.min) / step;
            if !(step.is_finite() && step > 0.0 && k >= 1.0 && (k - k.round()).abs() <= 1e-6 * k.max(1.0)) {
                return Err(bad(
                    &format!("{f}.step"),
                    format!(
                        "{step} m: allowed > 0 and dividing max - min = {} m into a whole number of steps",
                        v.max - v.min
                    ),
                ));
            }
        }
        steps.push(v.step);
        variables.push((v.field.clone(), v.min, v.max));
    }
    let scaling = spec.scaling.clone().unwrap_or_default();
    let masses_proportional = match scaling.masses.as_deref().unwrap_or("proportional") {
        "proportional" => true,
        "fixed" => false,
        o => return Err(bad("scaling.masses", format!("`{o}`: allowed proportional, fixed"))),
    };
    let inertias_boxes = match scaling.inertias.as_deref().unwrap_or("boxes") {
        "boxes" => true,
        "fixed" => false,
        o => return Err(bad("scaling.inertias", format!("`{o}`: allowed boxes, fixed"))),
    };
    let mut corners = Vec::new();
    for (k, c) in spec.corner.iter().enumerate() {
        let b2 = c.b2_m.unwrap_or(c.b1_m);
        for (field, w) in [("b1_m", c.b1_m), ("b2_m", b2)] {
            if !(w.is_finite() && w > 0.0 && w <= 100.0) {
                return Err(bad(
                    &format!("corner[{k}].{field}"),
                    format!("{w} m: allowed (0, 100] m"),
                ));
            }
        }
        if !(c.alpha.rad > 0.0 && c.alpha.rad < PI) {
            return Err(bad(
                &format!("corner[{k}].alpha"),
                format!("{:.4} rad: allowed (0, pi)", c.alpha.rad),
            ));
        }
        corners.push(StudyCorner {
            b1_m: c.b1_m,
            b2_m: b2,
            alpha_rad: c.alpha.rad,
        });
    }
    for (k, file) in spec.corridor.iter().enumerate() {
        let field = format!("corridor[{k}]");
        let scene = path.parent().unwrap_or(Path::new("")).join(file);
        let model = crate::model::load(&scene, &[]).map_err(|e| bad(&field, format!("`{file}`: {e}")))?;
        let Some(c) = model.corridor.as_ref().filter(|c| !c.corners.is_empty()) else {
            return Err(bad(
                &field,
                format!(
                    "`{file}` has no segment-chain corridor with a corner: allowed a scene whose [corridor] is [[corridor.segment]]s"
                ),
            ));
        };
        for (i, corner) in c.corners.iter().enumerate() {
            let alpha = corner.alpha_rad.abs();
            if !(alpha > 0.0 && alpha < PI) {
                return Err(bad(
                    &field,
                    format!("`{file}`: corner {} turns {alpha:.4} rad: allowed (0, pi)", i + 1),
                ));
            }
            corners.push(StudyCorner {
                b1_m: c.segments[i].width_m,
                b2_m: c.segments[i + 1].width_m,
                alpha_rad: alpha,
            });
        }
    }
    let objective = |k: &str, name: &str, goal: Option<&str>, alpha: Option<f64>| -> Result<Objective, InputError> {
        let measure = Measure::parse(name).ok_or_else(|| {
            let names: Vec<&str> = OBJECTIVES.iter().map(|o| o.0).collect();
            bad(&format!("{k}"), format!("`{name}`: allowed {}", names.join(", ")))
        })?;
        let maximise = match goal.unwrap_or("min") {
            "min" => false,
            "max" => true,
            o => return Err(bad(&format!("{k}.goal"), format!("`{o}`: allowed min, max"))),
        };
        let alpha_rad = alpha.unwrap_or(0.5 * PI);
        if !(alpha_rad > 0.0 && alpha_rad < PI) {
            return Err(bad(
                &format!("{k}.alpha"),
                format!("{alpha_rad:.4} rad: allowed (0, pi)"),
            ));
        }
        Ok(Objective {
            measure,
            maximise,
            alpha_rad,
        })
    };
    let mut objectives = Vec::new();
    for (k, o) in spec.objective.iter().enumerate() {
        let ob = objective(
            &format!("objective[{k}].name"),
            &o.name,
            o.goal.as_deref(),
            o.alpha.map(|a| a.rad),
        )?;
        if objectives.iter().any(|x: &Objective| x.column() == ob.column()) {
            return Err(bad(
                &format!("objective[{k}]"),
                format!("`{}` is already an objective", ob.column()),
            ));
        }
        objectives.push(ob);
    }
    if !(2..=MAX_OBJECTIVES).contains(&objectives.len()) {
        return Err(bad(
            "objective",
            format!(
                "{} objectives: allowed 2 to {MAX_OBJECTIVES} (NSGA-II for two or three, NSGA-III beyond)",
                objectives.len()
            ),
        ));
    }
    let needs_corners = objectives
        .iter()
        .any(|o| matches!(o.measure, Measure::TurnEnergy | Measure::TurnTime));
    if needs_corners && corners.is_empty() {
        return Err(bad(
            "corner",
            "turn_energy_j and turn_time_s sum over the corners: give at least one [[corner]]".into(),
        ));
    }
    let mut constraints = Vec::new();
    for (k, c) in spec.constraint.iter().enumerate() {
        let ob = objective(&format!("constraint[{k}].objective"), &c.objective, None, None)?;
        if c.min.is_none() && c.max.is_none() {
            return Err(bad(&format!("constraint[{k}]"), "give min, max or both".into()));
        }
        if let (Some(lo), Some(hi)) = (c.min, c.max) {
            if !(lo < hi) {
                return Err(bad(
                    &format!("constraint[{k}].max"),
                    format!("[{lo}, {hi}]: allowed min < max"),
                ));
            }
        }
        constraints.push(Constraint {
            objective: ob,
            min: c.min,
            max: c.max,
        });
    }
    let s = spec.search.clone().unwrap_or_default();
    let population = s.population.unwrap_or(20);
    if !(4..=1000).contains(&population) || population % 2 != 0 {
        return Err(bad(
            "search.population",
            format!("{population}: allowed an even number in [4, 1000]"),
        ));
    }
    let generations = s.generations.unwrap_or(10);
    if !(0..=1000).contains(&generations) {
        return Err(bad("search.generations", format!("{generations}: allowed [0, 1000]")));
    }
    let seed = s.seed.unwrap_or(1);
    if !(0..=(1i64 << 53)).contains(&seed) {
        return Err(bad("search.seed", format!("{seed}: allowed [0, 2^53]")));
    }
    let name = spec.name.clone().unwrap_or_else(|| {
        path.file_stem()
            .map_or("design".into(), |s| s.to_string_lossy().into_owned())
    });
    Ok(Study {
        name,
        path: path.to_owned(),
        base_table,
        base,
        variables,
        masses_proportional,
        inertias_boxes,
        corners,
        objectives,
        constraints,
        search: Settings {
            steps,
            ..Settings::new(population as usize, generations as usize, seed as u64)
        },
    })
}

impl Study {
    /// The base robot's values of the variables.
    pub fn base_x(&self) -> Vec<f64> {
        self.variables.iter().map(|(f, _, _)| field(&self.base, f)).collect()
    }

    /// The bounds of the variables.
    pub fn bounds(&self) -> Vec<(f64, f64)> {
        self.variables.iter().map(|(_, lo, hi)| (*lo, *hi)).collect()
    }

    /// The robot a design stands for, every field given: the base robot with the
    /// variables set and the masses and inertias following by the study's rule. `Err`
    /// says why no such robot exists (a field out of its range).
    pub fn robot(&self, x: &[f64]) -> Result<(RobotSpec, Robot), String> {
        let b = &self.base;
        let mut r = b.clone();
        for ((f, _, _), v) in self.variables.iter().zip(x) {
            set_field(&mut r, f, *v);
        }
        if self.masses_proportional {
            r.drive_mass_kg = b.drive_mass_kg * r.track_length_m / b.track_length_m;
            r.link_mass_kg = b.link_mass_kg * r.joint_spacing_m / b.joint_spacing_m;
        }
        if self.inertias_boxes {
            let l = r.track_length_m / b.track_length_m;
            let d = r.joint_spacing_m / b.joint_spacing_m;
            r.drive_inertia_kg_m2 = b.drive_inertia_kg_m2 * (r.drive_mass_kg / b.drive_mass_kg) * l * l;
            r.link_inertia_kg_m2 = b.link_inertia_kg_m2 * (r.link_mass_kg / b.link_mass_kg) * d * d;
        }
        let table = crate::model::robot_spec_of(&r);
        let compiled = crate::analysis::scenes::robot_of(&table, &[]).map_err(|e| e.to_string())?;
        Ok((table, compiled))
    }
}

/// A geometric field of a robot by name.
pub fn field(r: &Robot, name: &str) -> f64 {
    match name {
        "track_length_m" => r.track_length_m,
        "track_width_m" => r.track_width_m,
        "pitch_length_m" => r.pitch_length_m,
        "joint_spacing_m" => r.joint_spacing_m,
        "link_width_m" => r.link_width_m,
        "arm_width_m" => r.arm_width_m,
        _ => f64::NAN,
    }
}

fn set_field(r: &mut Robot, name: &str, v: f64) {
    match name {
        "track_length_m" => r.track_length_m = v,
        "track_width_m" => r.track_width_m = v,
        "pitch_length_m" => r.pitch_length_m = v,
        "joint_spacing_m" => r.joint_spacing_m = v,
        "link_width_m" => r.link_width_m = v,
        "arm_width_m" => r.arm_width_m = v,
        _ => {}
    }
}
