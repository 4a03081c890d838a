//! Scene files: what the user wrote (the spec), before any checks.
//!
//! A scene is a TOML file (`scenes/*.toml`). [`load`] parses it (syntax, unknown keys and
//! types are reported with file, line and column), applies `--set path=value` overrides,
//! and keeps a [`Source`] so that the compile step can point at the line of any field it
//! rejects. Semantic checks (ranges, geometry, stability) all live in
//! [`crate::model::compile`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::angle::Angle;
use crate::error::InputError;

/// A whole scene file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// Short name shown in summaries (default: the file stem).
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// The robot: a preset and any overridden fields.
    pub robot: RobotSpec,
    /// Track-ground force model and its coefficients.
    #[serde(default)]
    pub ground: GroundSpec,
    /// What drives the robot.
    pub control: ControlSpec,
    /// Time step, duration, solver settings.
    #[serde(default)]
    pub sim: SimSpec,
    /// Where and how the robot starts.
    #[serde(default)]
    pub initial: InitialSpec,
    /// Settings of the measurements (steady-turn fit window).
    #[serde(default)]
    pub measure: MeasureSpec,
    /// Optional expectations; a failed one makes `ameoba run` exit with code 1.
    pub expect: Option<ExpectSpec>,
    /// Optional corridor walls.
    pub corridor: Option<crate::corridor::CorridorSpec>,
}

/// Robot parameters: `preset` (a robot in `assets/robots/`) or `file` (a robot file
/// relative to the scene), then any field overridden. Robot files use the same fields,
/// without `preset` and `file`.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Name of a bundled robot: `prototype` or `paper-sim`.
    pub preset: Option<String>,
    /// Path of a robot file (same fields as this table), relative to the scene file.
    pub file: Option<String>,
    /// Human name of the robot.
    pub name: Option<String>,
    /// Track contact length l (m).
    pub track_length_m: Option<f64>,
    /// Track width b (m).
    pub track_width_m: Option<f64>,
    /// Effective pitch arm length p, joint to track end (m).
    pub pitch_length_m: Option<f64>,
    /// Distance d between the two joints on the link module (m).
    pub joint_spacing_m: Option<f64>,
    /// Width of the link module's footprint (m; default: the track width).
    pub link_width_m: Option<f64>,
    /// Width of the pitch arm's footprint (m; default 0.05).
    pub arm_width_m: Option<f64>,
    /// Mass of each drive module m1 = m2 (kg).
    pub drive_mass_kg: Option<f64>,
    /// Mass of the link module m3 (kg).
    pub link_mass_kg: Option<f64>,
    /// Inertia of a drive module about its centre (kg m^2; default m l^2 / 12, eq. 19).
    pub drive_inertia_kg_m2: Option<f64>,
    /// Inertia of the link module about its centre (kg m^2; default m3 d^2 / 12, eq. 19).
    pub link_inertia_kg_m2: Option<f64>,
    /// Joint actuators.
    pub joint: Option<JointSpec>,
    /// Drive train: `{ efficiency, internal_loss_torque_nm, sprocket_radius_m }`.
    pub drive: Option<DriveSpec>,
}

/// Drive train of the energy model.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    /// Transmission efficiency eta in (0, 1] (default 1).
    pub efficiency: Option<f64>,
    /// Internal friction torque tau_ci of a track drive (N m, default 0).
    pub internal_loss_torque_nm: Option<f64>,
    /// Drive sprocket radius (m, default 0.04).
    pub sprocket_radius_m: Option<f64>,
}

/// Joint actuator (PD position control with a torque limit) and joint limits.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Proportional gain (N m / rad).
    pub kp_nm_rad: Option<f64>,
    /// Derivative gain (N m s / rad).
    pub kd_nm_s_rad: Option<f64>,
    /// Integral gain (N m / (rad s)), with anti-windup at the torque limit.
    pub ki_nm_rad_s: Option<f64>,
    /// Actuator torque limit (N m).
    pub max_torque_nm: Option<f64>,
    /// Joint limit |q| <= limit (rad or pi multiple).
    pub limit: Option<Angle>,
    /// Fold speed limit of the target: the commanded beta moves at most this fast
    /// (rad/s; 0 = jump).
    pub max_fold_rate_rad_s: Option<f64>,
}

/// Which track-ground force model.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum GroundKind {
    /// Model A: contact patch split into `n_l x n_b` elements.
    #[default]
    Patch,
    /// Model B: the paper's lumped equations.
    Lumped,
}

/// Ground model and coefficients (MODEL.md section 5).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GroundSpec {
    /// `patch` (model A, default) or `lumped` (model B).
    pub model: Option<GroundKind>,
    /// Longitudinal track resistance coefficient (default 0.2).
    pub mu_x: Option<f64>,
    /// Lateral resistance coefficient (default 0.25).
    pub mu_y: Option<f64>,
    /// Adhesion coefficient (default 0.5).
    pub mu_d: Option<f64>,
    /// Slip exponent k (default 3.5).
    pub k: Option<f64>,
    /// Friction coefficient of the turning moment, eq. 3, model B (default: mu_y).
    pub mu_r: Option<f64>,
    /// Lateral resistance coefficient of the link module's wheels (default: mu_y).
    pub link_mu_y: Option<f64>,
    /// Gravity setting the normal loads (m/s^2, default 9.81).
    pub g_m_s2: Option<f64>,
    /// Patch elements along the track (default 20).
    pub n_l: Option<i64>,
    /// Patch elements across the track (default 4).
    pub n_b: Option<i64>,
    /// Floor of the slip-ratio denominator (m/s, default 0.05).
    pub v_floor_m_s: Option<f64>,
    /// Regularisation speed of the Coulomb sign terms, `tanh(v / v_eps)` (m/s, default 0.01).
    pub v_eps_m_s: Option<f64>,
}

/// Controller type.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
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
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControlSpec {
    /// `constant` or `schedule`.
    #[serde(rename = "type")]
    pub kind: ControlKind,
    /// Configuration angle (constant controller).
    pub beta: Option<Angle>,
    /// Both track speeds (constant controller).
    pub v_t_m_s: Option<f64>,
    /// Track 1 belt speed (constant controller).
    pub v1t_m_s: Option<f64>,
    /// Track 2 belt speed (constant controller).
    pub v2t_m_s: Option<f64>,
    /// Phases of a schedule, in order.
    #[serde(default)]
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
    /// Turn: `stopped` (default: fold and unfold with the tracks stopped) or `driving`.
    pub fold: Option<String>,
    /// Turn: track 2's belt speed as a fraction of track 1's during the turn (default 1;
    /// in [-1, 1]), the differential steering of Fig. 9.
    pub turn_v2t_ratio: Option<f64>,
    /// Drive: one plan per corner driven through.
    #[serde(default)]
    pub plan: Vec<CornerPlanSpec>,
    /// Drive: stop on the segment before this corner (an impossible one).
    pub stop_before_corner: Option<i64>,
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
        }
    }
}

/// How to turn through one corner of a drive.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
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
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Ramp {
    /// Jump at the phase start.
    #[default]
    Step,
    /// Linear interpolation over the phase.
    Linear,
}

/// One phase of a schedule; unset inputs keep the previous phase's values.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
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
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    /// Time step (s, default 0.001).
    pub dt_s: Option<f64>,
    /// Simulated time (s, default 10).
    pub duration_s: Option<f64>,
    /// rapier solver iterations per step, i.e. substeps (default 1; see docs/PERFORMANCE.md).
    pub solver_iterations: Option<i64>,
    /// rapier PGS iterations inside each substep (default 1).
    pub pgs_iterations: Option<i64>,
    /// End the run once the controller is `done` and every body has come to rest (default
    /// false).
    pub stop_when_done: Option<bool>,
    /// End the run at the first wall contact (default false).
    pub stop_at_contact: Option<bool>,
    /// Record a trajectory sample every this many steps (default 10).
    pub record_every: Option<i64>,
}

/// Initial pose of the link module and initial configuration.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Link centre x (m, default 0).
    pub x_m: Option<f64>,
    /// Link centre y (m, default 0).
    pub y_m: Option<f64>,
    /// Heading of the link's +x axis (rad or pi multiple, default 0).
    pub heading: Option<Angle>,
    /// Initial configuration angle (default: the controller's first beta).
    pub beta: Option<Angle>,
}

/// Measurement settings.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeasureSpec {
    /// Start of the steady-turn fit window (s, default: half the duration).
    pub fit_from_s: Option<f64>,
    /// End of the fit window (s, default: the duration).
    pub fit_to_s: Option<f64>,
}

/// A measured value with a tolerance.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Expected value.
    pub value: f64,
    /// Allowed relative deviation (fraction of `value`).
    pub rel_tol: Option<f64>,
    /// Allowed absolute deviation.
    pub abs_tol: Option<f64>,
}

/// Expectations checked after the run.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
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
}

/// Lower and/or upper bounds.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Lower bound.
    pub min: Option<f64>,
    /// Upper bound.
    pub max: Option<f64>,
}

/// Where a scene came from: its path, its text and the overrides applied to it, so that
/// errors can name the file, line and column of a field (or the `--set` that set it).
#[derive(Clone, Debug)]
pub struct Source {
    /// Path of the scene file as given.
    pub path: PathBuf,
    /// The file's text.
    pub text: String,
    /// `--set` overrides, as `(path, value)` in the order given.
    pub overrides: Vec<(String, String)>,
}

/// A location in a scene: where a field was written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    /// In the file, at 1-based line and column.
    File {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
    },
    /// Set on the command line by `--set path=value`.
    Override(String),
    /// Not written anywhere: a default or a preset value.
    Default,
}

impl Source {
    /// A source for text that did not come from a file (tests, generated scenes).
    pub fn inline(name: &str, text: &str) -> Self {
        Self {
            path: PathBuf::from(name),
            text: text.to_owned(),
            overrides: Vec::new(),
        }
    }

    /// Where the field at dotted `path` (e.g. `control.phase[1].beta`) was written.
    /// Looks for the longest written prefix, so a missing field points at its table.
    pub fn origin(&self, path: &str) -> Origin {
        if let Some((p, v)) = self.overrides.iter().rev().find(|(p, _)| path_covers(p, path)) {
            return Origin::Override(format!("{p}={v}"));
        }
        let Ok(root) = toml::de::DeTable::parse(&self.text) else {
            return Origin::Default;
        };
        let segments = split_path(path);
        let mut span: Option<std::ops::Range<usize>> = None;
        let mut table = root.get_ref();
        let mut value: Option<&toml::de::DeValue<'_>> = None;
        for (key, index) in &segments {
            let current = match value {
                None => Some(table),
                Some(toml::de::DeValue::Table(t)) => Some(t),
                _ => None,
            };
            let Some(t) = current else { break };
            let Some((k, v)) = t.get_key_value(key.as_str()) else {
                break;
            };
            span = Some(k.span());
            table = t;
            let mut v = v;
            if let Some(i) = index {
                match v.get_ref() {
                    toml::de::DeValue::Array(items) if *i < items.len() => {
                        v = &items[*i];
                        span = Some(v.span());
                    }
                    _ => break,
                }
            }
            value = Some(v.get_ref());
        }
        match span {
            Some(s) => {
                let (line, col) = line_col(&self.text, s.start);
                Origin::File { line, col }
            }
            None => Origin::Default,
        }
    }

    /// `file:line:col` (or `file (--set ..)`) for messages.
    pub fn locate(&self, path: &str) -> String {
        match self.origin(path) {
            Origin::File { line, col } => format!("{}:{line}:{col}", self.path.display()),
            Origin::Override(o) => format!("{} (--set {o})", self.path.display()),
            Origin::Default => self.path.display().to_string(),
        }
    }
}

fn path_covers(set_path: &str, field: &str) -> bool {
    field == set_path
        || field
            .strip_prefix(set_path)
            .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
}

/// Splits `a.b[2].c` into `[("a", None), ("b", Some(2)), ("c", None)]`.
fn split_path(path: &str) -> Vec<(String, Option<usize>)> {
    path.split('.')
        .map(|seg| match seg.split_once('[') {
            Some((k, rest)) => (k.to_owned(), rest.trim_end_matches(']').parse().ok()),
            None => (seg.to_owned(), None),
        })
        .collect()
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Reads and parses a scene file, then applies `--set` overrides (`path=value`).
pub fn load(path: &Path, overrides: &[String]) -> Result<(SceneSpec, Source), InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| InputError::Io {
        path: path.to_owned(),
        message: format!("cannot read scene file: {e}"),
    })?;
    let source = Source {
        path: path.to_owned(),
        text,
        overrides: parse_overrides(overrides)?,
    };
    let spec = parse(&source)?;
    Ok((spec, source))
}

/// Splits `--set` arguments `path=value` into `(path, value)` pairs.
pub fn parse_overrides(overrides: &[String]) -> Result<Vec<(String, String)>, InputError> {
    let mut out = Vec::with_capacity(overrides.len());
    for o in overrides {
        let (p, v) = o.split_once('=').ok_or_else(|| InputError::Cli {
            flag: "--set".into(),
            message: format!("`{o}` is not of the form path=value (e.g. control.beta=0.5pi)"),
        })?;
        let p = p.trim();
        if p.is_empty() || split_path(p).iter().any(|(k, _)| k.is_empty()) {
            return Err(InputError::Cli {
                flag: "--set".into(),
                message: format!("`{o}`: `{p}` is not a dotted field path"),
            });
        }
        out.push((p.to_owned(), v.trim().to_owned()));
    }
    Ok(out)
}

/// Parses the source's text and applies its overrides.
pub fn parse(source: &Source) -> Result<SceneSpec, InputError> {
    let spec: SceneSpec = toml::from_str(&source.text).map_err(|e| toml_error(source, &e))?;
    if source.overrides.is_empty() {
        return Ok(spec);
    }
    let mut table: toml::Table = toml::from_str(&source.text).map_err(|e| toml_error(source, &e))?;
    for (p, v) in &source.overrides {
        set_path(&mut table, p, parse_value(v)).map_err(|message| InputError::Cli {
            flag: "--set".into(),
            message: format!("`{p}={v}`: {message}"),
        })?;
    }
    toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| InputError::Cli {
            flag: "--set".into(),
            message: format!(
                "{}: after applying {}: {}",
                source.path.display(),
                source
                    .overrides
                    .iter()
                    .map(|(p, v)| format!("{p}={v}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                e.message()
            ),
        })
}

/// A `--set` value: TOML if it parses as a TOML value (`0.3`, `true`, `"x"`, `[1, 2]`),
/// otherwise the bare text as a string (`prototype`, `0.5pi`).
fn parse_value(text: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(text.to_owned())),
        Err(_) => toml::Value::String(text.to_owned()),
    }
}

fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let segments = split_path(path);
    let mut current = table;
    for (n, (key, index)) in segments.iter().enumerate() {
        let last = n + 1 == segments.len();
        match index {
            None if last => {
                current.insert(key.clone(), value);
                return Ok(());
            }
            None => {
                let entry = current
                    .entry(key.clone())
                    .or_insert_with(|| toml::Value::Table(Default::default()));
                current = entry.as_table_mut().ok_or_else(|| format!("`{key}` is not a table"))?;
            }
            Some(i) => {
                let arr = current
                    .get_mut(key)
                    .and_then(|v| v.as_array_mut())
                    .ok_or_else(|| format!("`{key}` is not an array in the scene"))?;
                let len = arr.len();
                let item = arr
                    .get_mut(*i)
                    .ok_or_else(|| format!("`{key}[{i}]` does not exist ({len} entries)"))?;
                if last {
                    *item = value;
                    return Ok(());
                }
                current = item
                    .as_table_mut()
                    .ok_or_else(|| format!("`{key}[{i}]` is not a table"))?;
            }
        }
    }
    Ok(())
}

fn toml_error(source: &Source, e: &toml::de::Error) -> InputError {
    let (line, col) = e.span().map_or((0, 0), |s| line_col(&source.text, s.start));
    let message = e.message().trim().to_owned();
    let message = match e.span().and_then(|s| field_at(&source.text, s.start)) {
        Some(field) if !message.contains(&format!("`{field}`")) => {
            format!("field `{field}`: {message}")
        }
        _ => message,
    };
    InputError::Syntax {
        path: source.path.clone(),
        line,
        col,
        message,
    }
}

/// Dotted path of the innermost key whose value spans byte `offset` of `text`.
pub fn field_at(text: &str, offset: usize) -> Option<String> {
    fn contains(span: &std::ops::Range<usize>, offset: usize) -> bool {
        span.start <= offset && offset < span.end.max(span.start + 1)
    }
    fn walk(t: &toml::de::DeTable<'_>, offset: usize, prefix: &str, best: &mut Option<String>) {
        for (k, v) in t.iter() {
            let path = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            match v.get_ref() {
                toml::de::DeValue::Table(sub) => walk(sub, offset, &path, best),
                toml::de::DeValue::Array(items) => {
                    for (i, item) in items.iter().enumerate() {
                        let ipath = format!("{path}[{i}]");
                        if contains(&item.span(), offset) {
                            *best = Some(ipath.clone());
                        }
                        if let toml::de::DeValue::Table(sub) = item.get_ref() {
                            walk(sub, offset, &ipath, best);
                        }
                    }
                }
                _ if contains(&v.span(), offset) => *best = Some(path),
                _ => {}
            }
        }
    }
    let root = toml::de::DeTable::parse(text).ok()?;
    let mut best = None;
    walk(root.get_ref(), offset, "", &mut best);
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"t\"\n[robot]\npreset = \"prototype\"\n\n[control]\ntype = \"schedule\"\n[[control.phase]]\nduration_s = 1\n[[control.phase]]\nduration_s = 2\nbeta = \"pi/2\"\n";

    #[test]
    fn origin_points_at_key() {
        let s = Source::inline("t.toml", TEXT);
        assert_eq!(s.origin("robot.preset"), Origin::File { line: 3, col: 1 });
        assert_eq!(s.origin("control.phase[1].beta"), Origin::File { line: 11, col: 1 });
        // A missing field points at the closest written parent.
        assert_eq!(s.origin("control.phase[1].v1t_m_s"), Origin::File { line: 9, col: 1 });
        assert_eq!(s.origin("sim.dt_s"), Origin::Default);
    }

    #[test]
    fn overrides_apply_and_are_located() {
        let mut s = Source::inline("t.toml", TEXT);
        s.overrides.push(("control.phase[0].beta".into(), "0.5pi".into()));
        s.overrides.push(("sim.dt_s".into(), "0.002".into()));
        let spec = parse(&s).unwrap();
        assert_eq!(spec.control.phase[0].beta, Some(Angle::from_pi(0.5)));
        assert_eq!(spec.sim.dt_s, Some(0.002));
        assert_eq!(s.origin("sim.dt_s"), Origin::Override("sim.dt_s=0.002".into()));
    }

    #[test]
    fn unknown_key_is_located() {
        let s = Source::inline(
            "t.toml",
            "[robot]\npreset = \"prototype\"\nmass = 3\n[control]\ntype=\"constant\"\n",
        );
        match parse(&s) {
            Err(InputError::Syntax { line, message, .. }) => {
                assert_eq!(line, 3);
                assert!(message.contains("mass"), "{message}");
            }
            other => panic!("expected a syntax error, got {other:?}"),
        }
    }
}
