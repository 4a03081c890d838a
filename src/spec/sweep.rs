//! Parameter sweeps: a base scene, a grid over any of its fields, the summary metrics to
//! keep, one CSV row per run.
//!
//! A sweep file (TOML):
//!
//! ```toml
//! name = "fig7"
//! base = "../paper-sim-turn-2pi3.toml"   # relative to the sweep file
//! metrics = ["turn.radius_m", "turn.kinematic_r0_m", "energy.electrical_j"]
//! trajectories = false                   # also write each run's trajectory CSV
//!
//! [set]                                  # fixed overrides, dotted paths
//! "sim.duration_s" = 16.0
//!
//! [[axis]]
//! field = "control.beta"
//! range = { from = 0, to = "9pi/10", step = "pi/10" }   # inclusive; pi multiples
//!
//! [[axis]]
//! field = "ground.model"
//! values = ["patch", "lumped"]
//! ```
//!
//! The grid is the Cartesian product of the axes, the first axis varying slowest; run
//! `i` is row `i`. Metrics are dotted paths into the run's summary (`ameoba run --json`).
//! A run that fails (its scene does not compile, or the simulation faults) is a row with
//! status `error` and the message; a run with any wall contact is `collided`; otherwise
//! `ok`. Runs go in parallel, rows come out in grid order, so the CSV does not depend on
//! the thread count. `--shard I/N` runs the rows with `i % N == I`; `ameoba merge` joins the
//! shards into the file an unsharded run writes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::InputError;

/// A number in a sweep file: a plain number or a string with a pi multiple.
#[derive(Clone, Debug, Deserialize, PartialEq, schemars::JsonSchema)]
#[serde(untagged)]
pub enum Num {
    /// A number.
    Float(f64),
    /// A string such as `"9pi/10"` or `"0.25"`.
    Text(String),
}

/// An inclusive range `from, from + step, ..., to` (or `count` evenly spaced values).
#[derive(Clone, Debug, Deserialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    /// First value.
    pub from: Num,
    /// Last value (included when the steps land on it).
    pub to: Num,
    /// Step (> 0).
    pub step: Option<Num>,
    /// Number of values instead of a step (>= 2).
    pub count: Option<usize>,
}

/// One axis of the grid.
#[derive(Clone, Debug, Deserialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Dotted scene field, e.g. `control.beta`.
    pub field: String,
    /// Values as a list (numbers, strings, booleans).
    #[schemars(with = "Option<Vec<serde_json::Value>>")]
    pub values: Option<Vec<toml::Value>>,
    /// Values as a range.
    pub range: Option<RangeSpec>,
}

/// The sweep file.
#[derive(Clone, Debug, Deserialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Name (defaults to the file stem).
    pub name: Option<String>,
    /// The base scene, relative to the sweep file.
    pub base: String,
    /// Summary metrics to keep, as dotted paths.
    pub metrics: Vec<String>,
    /// Whether each run's trajectory is written too.
    #[serde(default)]
    pub trajectories: bool,
    /// Fixed overrides of the base scene.
    #[serde(default)]
    #[schemars(with = "BTreeMap<String, serde_json::Value>")]
    pub set: BTreeMap<String, toml::Value>,
    /// Grid axes.
    #[serde(default)]
    pub axis: Vec<AxisSpec>,
}

/// A compiled sweep: the base scene, the fixed overrides and the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// Name.
    pub name: String,
    /// Sweep file.
    pub path: PathBuf,
    /// Base scene file.
    pub base: PathBuf,
    /// Fixed `path=value` overrides.
    pub set: Vec<String>,
    /// Axis fields.
    pub fields: Vec<String>,
    /// Axis values, as `--set` values.
    pub values: Vec<Vec<String>>,
    /// Metric paths.
    pub metrics: Vec<String>,
    /// Write trajectories.
    pub trajectories: bool,
    /// The base scene as a source (text and overrides) when the sweep was built in code
    /// around a scene that need not be a file; `base` then only names it.
    pub base_source: Option<crate::spec::source::Source>,
}
pub(crate) fn field_err(path: &Path, field: &str, message: String) -> InputError {
    InputError::Field {
        location: path.display().to_string(),
        field: field.to_owned(),
        message,
    }
}

fn num(path: &Path, field: &str, n: &Num) -> Result<f64, InputError> {
    let v = match n {
        Num::Float(v) => *v,
        Num::Text(t) => crate::spec::angle::parse_angle(t).map_err(|m| field_err(path, field, m))?,
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(field_err(path, field, format!("{v}: allowed a finite number")))
    }
}

/// Renders a TOML value as a `--set` value.
pub fn set_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => {
            // Quoted, so that e.g. "true" stays a string; pi multiples are strings too.
            toml::Value::String(s.clone()).to_string()
        }
        other => other.to_string(),
    }
}

/// A range value rounded to 12 decimals, so that `-0.9 + 6 * 0.1` is written `-0.3`.
fn tidy(v: f64) -> String {
    let r = (v * 1e12).round() / 1e12;
    if r == 0.0 { "0".into() } else { r.to_string() }
}

/// An axis value as shown in the CSV: strings without their TOML quotes.
pub fn display_value(set_value: &str) -> String {
    match toml::from_str::<toml::Table>(&format!("v = {set_value}")) {
        Ok(t) => match t.get("v") {
            Some(toml::Value::String(s)) => s.clone(),
            _ => set_value.to_owned(),
        },
        Err(_) => set_value.to_owned(),
    }
}

/// The largest grid `ameoba sweep` accepts.
pub const MAX_RUNS: usize = 1_000_000;

impl Sweep {
    /// Parses sweep text that claims to come from `path` and builds its grid (the
    /// metric paths are checked by [`crate::batch::sweep`], which runs the base scene).
    pub fn parse(path: &Path, text: &str) -> Result<Sweep, InputError> {
        let spec: SweepSpec = toml::from_str(text).map_err(|e| {
            let (line, col) = e
                .span()
                .map(|s| {
                    let before = &text[..s.start.min(text.len())];
                    let line = before.matches('\n').count() + 1;
                    let col = before.rfind('\n').map_or(before.len(), |p| before.len() - p - 1) + 1;
                    (line, col)
                })
                .unwrap_or((0, 0));
            InputError::Syntax {
                path: path.to_owned(),
                line,
                col,
                message: e.message().to_owned(),
            }
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let base = dir.join(&spec.base);
        if !base.is_file() {
            return Err(field_err(
                path,
                "base",
                format!("`{}` is not a scene file (looked for {})", spec.base, base.display()),
            ));
        }
        if spec.metrics.is_empty() {
            return Err(field_err(
                path,
                "metrics",
                "empty: name at least one summary field".into(),
            ));
        }
        let mut fields = Vec::new();
        let mut values = Vec::new();
        for (k, a) in spec.axis.iter().enumerate() {
            let f = format!("axis[{k}]");
            if a.field.trim().is_empty() {
                return Err(field_err(
                    path,
                    &format!("{f}.field"),
                    "empty: allowed a dotted scene field".into(),
                ));
            }
            if fields.contains(&a.field) || spec.set.contains_key(&a.field) {
                return Err(field_err(
                    path,
                    &format!("{f}.field"),
                    format!("`{}` is set twice (another axis or [set])", a.field),
                ));
            }
            let vals: Vec<String> = match (&a.values, &a.range) {
                (Some(v), None) if !v.is_empty() => v.iter().map(set_value).collect(),
                (Some(_), None) => {
                    return Err(field_err(
                        path,
                        &format!("{f}.values"),
                        "empty: allowed one or more values".into(),
                    ));
                }
                (None, Some(r)) => {
                    let from = num(path, &format!("{f}.range.from"), &r.from)?;
                    let to = num(path, &format!("{f}.range.to"), &r.to)?;
                    match (&r.step, r.count) {
                        (Some(s), None) => {
                            let step = num(path, &format!("{f}.range.step"), s)?;
                            // `step > 0` is false for NaN too (rejected before, kept explicit).
                            if step.is_nan() || step <= 0.0 || to < from {
                                return Err(field_err(
                                    path,
                                    &format!("{f}.range.step"),
                                    format!("{step}: allowed > 0, with to >= from ({from} .. {to})"),
                                ));
                            }
                            // Counted in f64: a huge span must not wrap a usize (found by fuzzing).
                            let count = ((to - from) / step + 1e-9).floor() + 1.0;
                            if !(count <= MAX_RUNS as f64) {
                                return Err(field_err(
                                    path,
                                    &format!("{f}.range"),
                                    format!("{count:e} values: allowed at most {MAX_RUNS}"),
                                ));
                            }
                            let n = count as usize;
                            (0..n).map(|i| tidy(from + i as f64 * step)).collect()
                        }
                        (None, Some(n)) => {
                            if !(2..=MAX_RUNS).contains(&n) {
                                return Err(field_err(
                                    path,
                                    &format!("{f}.range.count"),
                                    format!("{n}: allowed 2 ..= {MAX_RUNS}"),
                                ));
                            }
                            (0..n)
                                .map(|i| tidy(from + (to - from) * i as f64 / (n - 1) as f64))
                                .collect()
                        }
                        _ => {
                            return Err(field_err(
                                path,
                                &format!("{f}.range"),
                                "give exactly one of `step` and `count`".into(),
                            ));
                        }
                    }
                }
                _ => {
                    return Err(field_err(
                        path,
                        &f,
                        "give exactly one of `values` (a list) and `range` ({ from, to, step })".into(),
                    ));
                }
            };
            fields.push(a.field.clone());
            values.push(vals);
        }
        let runs = values.iter().try_fold(1usize, |acc, v| acc.checked_mul(v.len()));
        if runs.is_none_or(|n| n > MAX_RUNS) {
            return Err(field_err(
                path,
                "axis",
                format!("the grid has more than {MAX_RUNS} runs"),
            ));
        }
        let set = spec.set.iter().map(|(k, v)| format!("{k}={}", set_value(v))).collect();
        let name = spec.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or("sweep".into(), |s| s.to_string_lossy().into_owned())
        });
        let sweep = Sweep {
            name,
            path: path.to_owned(),
            base,
            set,
            fields,
            values,
            metrics: spec.metrics.clone(),
            trajectories: spec.trajectories,
            base_source: None,
        };
        Ok(sweep)
    }

    /// A sweep built in code around the scene `base` (its text and overrides): `axes` are
    /// (field, values as `--set` values), the first axis slowest as in a sweep file. The
    /// rows are those of a sweep file with the same base, axes and metrics.
    pub fn in_code(
        name: &str,
        base: crate::spec::source::Source,
        axes: Vec<(String, Vec<String>)>,
        metrics: Vec<String>,
    ) -> Result<Sweep, InputError> {
        let path = PathBuf::from(format!("sweep of {}", base.path.display()));
        if metrics.is_empty() {
            return Err(field_err(
                &path,
                "metrics",
                "empty: name at least one summary field".into(),
            ));
        }
        let mut fields: Vec<String> = Vec::new();
        let mut values = Vec::new();
        for (k, (field, vals)) in axes.into_iter().enumerate() {
            if field.trim().is_empty() || fields.contains(&field) {
                return Err(field_err(
                    &path,
                    &format!("axis[{k}].field"),
                    format!("`{field}`: allowed a dotted scene field, once"),
                ));
            }
            if vals.is_empty() {
                return Err(field_err(
                    &path,
                    &format!("axis[{k}].values"),
                    "empty: allowed one or more values".into(),
                ));
            }
            fields.push(field);
            values.push(vals);
        }
        let count: f64 = values.iter().map(|v: &Vec<String>| v.len() as f64).product();
        if count > MAX_RUNS as f64 {
            return Err(field_err(
                &path,
                "axis",
                format!("the grid has more than {MAX_RUNS} runs"),
            ));
        }
        Ok(Sweep {
            name: name.to_owned(),
            path,
            base: base.path.clone(),
            set: Vec::new(),
            fields,
            values,
            metrics,
            trajectories: false,
            base_source: Some(base),
        })
    }

    /// Number of runs in the grid.
    pub fn len(&self) -> usize {
        self.values.iter().map(Vec::len).product()
    }

    /// Whether the grid is empty (never, once loaded).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Axis values of run `i` (first axis slowest).
    pub fn point(&self, i: usize) -> Vec<String> {
        let mut rest = i;
        let mut out = vec![String::new(); self.values.len()];
        for (k, vals) in self.values.iter().enumerate().rev() {
            out[k] = vals[rest % vals.len()].clone();
            rest /= vals.len();
        }
        out
    }

    /// All overrides of run `i`: the fixed set, then the axis values.
    pub fn overrides(&self, i: usize) -> Vec<String> {
        let mut o = self.set.clone();
        o.extend(self.fields.iter().zip(self.point(i)).map(|(f, v)| format!("{f}={v}")));
        o
    }
}
