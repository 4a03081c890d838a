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
//! the thread count. `--shard I/N` runs the rows with `i % N == I`; [`merge`] joins the
//! shards into the file an unsharded run writes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::InputError;

/// A number in a sweep file: a plain number or a string with a pi multiple.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Num {
    /// A number.
    Float(f64),
    /// A string such as `"9pi/10"` or `"0.25"`.
    Text(String),
}

/// An inclusive range `from, from + step, ..., to` (or `count` evenly spaced values).
#[derive(Clone, Debug, Deserialize, PartialEq)]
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
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Dotted scene field, e.g. `control.beta`.
    pub field: String,
    /// Values as a list (numbers, strings, booleans).
    pub values: Option<Vec<toml::Value>>,
    /// Values as a range.
    pub range: Option<RangeSpec>,
}

/// The sweep file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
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
}

/// Status of one run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Ran, no wall contact.
    Ok,
    /// Ran, touched a wall.
    Collided,
    /// Did not compile, or the simulation faulted.
    Error,
}

impl Status {
    /// As written in the CSV.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Collided => "collided",
            Status::Error => "error",
        }
    }
}

/// One finished run.
#[derive(Clone, Debug, PartialEq, serde::Serialize, Deserialize)]
pub struct Row {
    /// Run index in the grid.
    pub index: usize,
    /// Axis values.
    pub values: Vec<String>,
    /// Status.
    pub status: Status,
    /// The error, for status `error`.
    pub error: String,
    /// Metric values as written (empty where the summary has none).
    pub metrics: Vec<String>,
    /// The trajectory CSV, when the sweep asks for it.
    #[serde(skip)]
    pub trajectory: Option<Vec<u8>>,
    /// The run was interrupted (SIGINT/SIGTERM): the row is incomplete and not written.
    #[serde(skip)]
    pub interrupted: bool,
}

fn field_err(path: &Path, field: &str, message: String) -> InputError {
    InputError::Field {
        location: path.display().to_string(),
        field: field.to_owned(),
        message,
    }
}

fn num(path: &Path, field: &str, n: &Num) -> Result<f64, InputError> {
    let v = match n {
        Num::Float(v) => *v,
        Num::Text(t) => crate::angle::parse_angle(t).map_err(|m| field_err(path, field, m))?,
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(field_err(path, field, format!("{v}: allowed a finite number")))
    }
}

/// Renders a TOML value as a `--set` value.
fn set_value(v: &toml::Value) -> String {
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
    /// Reads and checks a sweep file.
    pub fn load(path: &Path) -> Result<Sweep, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::Io {
            path: path.to_owned(),
            message: format!("cannot read sweep file: {e}"),
        })?;
        Self::from_str(path, &text)
    }

    /// Parses and checks sweep text that claims to come from `path`.
    pub fn from_str(path: &Path, text: &str) -> Result<Sweep, InputError> {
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
        };
        sweep.check_metrics()?;
        Ok(sweep)
    }

    /// Checks every metric path against the summary of the base scene (compiled with the
    /// first grid point, run for 10 ms): a path must name a summary field; a path
    /// through a field that is empty for this run (`turn` of a straight run) passes.
    fn check_metrics(&self) -> Result<(), InputError> {
        let short: Vec<String> = [
            "sim.duration_s=0.01",
            "sim.record_every=1",
            "measure.fit_from_s=0",
            "measure.fit_to_s=0.01",
        ]
        .map(String::from)
        .to_vec();
        let mut overrides = self.overrides(0);
        overrides.extend(short.iter().cloned());
        let model = match crate::model::load(&self.base, &overrides) {
            Ok(m) => m,
            // The grid point's own error shows in its row; check against the bare base.
            Err(_) => crate::model::load(&self.base, &short)?,
        };
        let o = crate::cli::run_model(model);
        let v = serde_json::to_value(&o.summary).unwrap_or_default();
        for (k, m) in self.metrics.iter().enumerate() {
            let mut cur = &v;
            for part in m.split('.') {
                match cur {
                    serde_json::Value::Object(map) => match map.get(part) {
                        Some(next) => cur = next,
                        None => {
                            let keys: Vec<&str> = map.keys().map(String::as_str).collect();
                            return Err(field_err(
                                &self.path,
                                &format!("metrics[{k}]"),
                                format!("`{m}`: no `{part}` in the summary here; allowed: {}", keys.join(", ")),
                            ));
                        }
                    },
                    serde_json::Value::Null => break,
                    _ => {
                        return Err(field_err(
                            &self.path,
                            &format!("metrics[{k}]"),
                            format!("`{m}`: `{part}` is below a value, not a table"),
                        ));
                    }
                }
            }
            if cur.is_object() {
                return Err(field_err(
                    &self.path,
                    &format!("metrics[{k}]"),
                    format!("`{m}` is a table: name one of its fields"),
                ));
            }
        }
        Ok(())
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

    /// The CSV header.
    pub fn header(&self) -> String {
        let mut h = vec!["run".to_owned()];
        h.extend(self.fields.iter().cloned());
        h.extend(["status".to_owned(), "error".to_owned()]);
        h.extend(self.metrics.iter().cloned());
        h.iter().map(|c| csv_field(c)).collect::<Vec<_>>().join(",")
    }

    /// Runs one grid point.
    pub fn run_one(&self, i: usize) -> Row {
        let values = self.point(i);
        let mut row = Row {
            index: i,
            values,
            status: Status::Error,
            error: String::new(),
            metrics: vec![String::new(); self.metrics.len()],
            trajectory: None,
            interrupted: false,
        };
        let model = match crate::model::load(&self.base, &self.overrides(i)) {
            Ok(m) => m,
            Err(e) => {
                row.error = e.to_string();
                return row;
            }
        };
        let o = crate::cli::run_model(model);
        let v = serde_json::to_value(&o.summary).unwrap_or_default();
        for (k, m) in self.metrics.iter().enumerate() {
            let mut cur = Some(&v);
            for part in m.split('.') {
                cur = cur.and_then(|c| c.get(part));
            }
            row.metrics[k] = match cur {
                Some(serde_json::Value::Number(n)) => n.to_string(),
                Some(serde_json::Value::Bool(b)) => b.to_string(),
                Some(serde_json::Value::String(s)) => s.clone(),
                Some(serde_json::Value::Array(a)) => a.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" "),
                _ => String::new(),
            };
        }
        row.status = match &o.fault {
            Some(f) => {
                row.interrupted = f.kind == crate::error::FaultKind::Interrupted;
                row.error = f.to_string();
                Status::Error
            }
            None if !o.summary.collisions.is_empty() => Status::Collided,
            None => Status::Ok,
        };
        if self.trajectories {
            let mut buf = Vec::new();
            if crate::output::write_trajectory_csv(&mut buf, &o.run).is_ok() {
                row.trajectory = Some(buf);
            }
        }
        row
    }

    /// Runs the rows of one shard (`shard = (I, N)`: rows with `i % N == I`), in
    /// parallel, calling `progress` after each; rows in grid order.
    pub fn run(&self, shard: (usize, usize), progress: &(dyn Fn() + Sync)) -> Vec<Row> {
        let idx: Vec<usize> = (0..self.len()).filter(|i| i % shard.1 == shard.0).collect();
        self.run_indices(&idx, &|_| progress())
    }

    /// Runs the given rows in parallel, the most expensive first (see [`crate::par`]),
    /// calling `done` with each as it finishes (in completion order, from worker
    /// threads); returns them in the order of `idx`.
    pub fn run_indices(&self, idx: &[usize], done: &(dyn Fn(&Row) + Sync)) -> Vec<Row> {
        let cost = |&i: &usize| {
            crate::model::load(&self.base, &self.overrides(i)).map_or(0.0, |m| crate::par::cost_estimate(&m))
        };
        crate::par::longest_first(idx, cost, |&i| {
            let r = self.run_one(i);
            done(&r);
            r
        })
    }
}

/// A CSV field, quoted when it holds a comma, quote or newline.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// One row as a CSV line (with its newline).
pub fn row_line(r: &Row) -> String {
    let mut f = vec![r.index.to_string()];
    f.extend(r.values.iter().map(|v| display_value(v)));
    f.push(r.status.as_str().into());
    f.push(r.error.clone());
    f.extend(r.metrics.iter().cloned());
    let mut s = f.iter().map(|c| csv_field(c)).collect::<Vec<_>>().join(",");
    s.push('\n');
    s
}

/// Splits one CSV line into fields (quotes as [`csv_field`] writes them).
pub fn split_csv_line(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', true) => quoted = false,
            ('"', false) if cur.is_empty() => quoted = true,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Splits CSV text into records (a quoted field may hold a newline).
pub fn csv_records(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quotes = 0usize;
    for line in text.split_inclusive('\n') {
        cur.push_str(line);
        quotes += line.matches('"').count();
        if quotes % 2 == 0 {
            let rec = cur.trim_end_matches(['\n', '\r']).to_owned();
            if !rec.is_empty() {
                out.push(rec);
            }
            cur.clear();
            quotes = 0;
        }
    }
    if !cur.trim().is_empty() {
        out.push(cur.trim_end_matches(['\n', '\r']).to_owned());
    }
    out
}

/// The whole CSV of a set of rows.
pub fn csv_text(sweep: &Sweep, rows: &[Row]) -> String {
    let mut s = sweep.header();
    s.push('\n');
    for r in rows {
        s.push_str(&row_line(r));
    }
    s
}

/// Parses `I/N` (0 <= I < N).
pub fn parse_shard(text: &str) -> Result<(usize, usize), InputError> {
    let bad = |m: String| InputError::Cli {
        flag: "--shard".into(),
        message: m,
    };
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| bad(format!("`{text}`: allowed I/N with 0 <= I < N, e.g. 0/4")))?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .map_err(|_| bad(format!("`{text}`: I is not a whole number")))?,
        n.trim()
            .parse()
            .map_err(|_| bad(format!("`{text}`: N is not a whole number")))?,
    );
    if n == 0 || i >= n {
        return Err(bad(format!(
            "`{text}`: allowed 0 <= I < N (shards are numbered from 0)"
        )));
    }
    Ok((i, n))
}

/// Joins shard CSVs of `sweep` into the unsharded CSV: every shard must have the sweep's
/// header, every run must appear exactly once.
pub fn merge(sweep: &Sweep, shards: &[(PathBuf, String)]) -> Result<String, InputError> {
    let header = sweep.header();
    let mut rows: BTreeMap<usize, String> = BTreeMap::new();
    for (path, text) in shards {
        let recs = csv_records(text);
        let bad = |m: String| InputError::Io {
            path: path.clone(),
            message: m,
        };
        match recs.first() {
            Some(h) if *h == header => {}
            Some(h) => {
                return Err(bad(format!(
                    "header `{h}` is not this sweep's `{header}` (a shard of another sweep?)"
                )));
            }
            None => return Err(bad("empty: not a shard CSV".into())),
        }
        for rec in &recs[1..] {
            let first = split_csv_line(rec).into_iter().next().unwrap_or_default();
            let i: usize = first
                .parse()
                .map_err(|_| bad(format!("row `{rec}`: the run index `{first}` is not a whole number")))?;
            if i >= sweep.len() {
                return Err(bad(format!("run {i} is outside the grid (0..{})", sweep.len())));
            }
            if rows.insert(i, format!("{rec}\n")).is_some() {
                return Err(bad(format!("run {i} appears twice (overlapping shards?)")));
            }
        }
    }
    let missing: Vec<String> = (0..sweep.len())
        .filter(|i| !rows.contains_key(i))
        .take(10)
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(InputError::Cli {
            flag: "merge".into(),
            message: format!(
                "runs missing from the shards: {}{} (of {})",
                missing.join(", "),
                if missing.len() == 10 { ", ..." } else { "" },
                sweep.len()
            ),
        });
    }
    let mut s = header;
    s.push('\n');
    for r in rows.values() {
        s.push_str(r);
    }
    Ok(s)
}
