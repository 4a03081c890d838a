//! Running a sweep: one scene per grid point, in parallel and the most expensive first,
//! one CSV row per run in grid order (so the CSV does not depend on the thread count);
//! shards and their merge. The sweep file itself is [`crate::spec::sweep`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::batch::csv::{csv_field, csv_records, split_csv_line};
use crate::error::InputError;
use crate::spec::sweep::{Sweep, field_err};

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

impl Sweep {
    /// Reads and checks a sweep file.
    pub fn load(path: &Path) -> Result<Sweep, InputError> {
        let text = crate::spec::source::read_input(path).map_err(|e| InputError::Io {
            path: path.to_owned(),
            message: format!("cannot read sweep file: {e}"),
        })?;
        Self::from_str(path, &text)
    }

    /// Parses and checks sweep text that claims to come from `path`: the grid, then every
    /// metric path against a short run of the base scene.
    pub fn from_str(path: &Path, text: &str) -> Result<Sweep, InputError> {
        let sweep = Sweep::parse(path, text)?;
        // The probe run is set-up: a signal during it still ends the program at once.
        crate::interrupt::setup(|| sweep.check_metrics())?;
        Ok(sweep)
    }

    /// Checks every metric path against the summary of the base scene (compiled with the
    /// first grid point, run for 10 ms): a path must name a summary field; a path
    /// through a field that is empty for this run (`turn` of a straight run) passes.
    pub fn check_metrics(&self) -> Result<(), InputError> {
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
        let model = match self.compile_with(&overrides) {
            Ok(m) => m,
            // The grid point's own error shows in its row; check against the bare base.
            Err(_) => self.compile_with(&short)?,
        };
        let o = crate::run::run_model(model);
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

    /// The base scene compiled with `overrides` (`path=value`) after its own: read from
    /// its file, or from the source it was built with in code.
    pub fn compile_with(&self, overrides: &[String]) -> Result<crate::model::Model, InputError> {
        match &self.base_source {
            None => crate::model::load(&self.base, overrides),
            Some(src) => {
                let mut source = src.clone();
                source
                    .overrides
                    .extend(crate::spec::source::parse_overrides(overrides)?);
                let spec = crate::spec::source::parse(&source)?;
                crate::model::compile(&spec, &source)
            }
        }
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
        let model = match self.compile_with(&self.overrides(i)) {
            Ok(m) => m,
            Err(e) => {
                row.error = e.to_string();
                return row;
            }
        };
        let o = crate::run::run_model(model);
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
            if crate::output::files::write_trajectory_csv(&mut buf, &o.run).is_ok() {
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

    /// Runs the given rows in parallel, the most expensive first (see [`crate::batch::par`]),
    /// calling `done` with each as it finishes (in completion order, from worker
    /// threads); returns them in the order of `idx`.
    pub fn run_indices(&self, idx: &[usize], done: &(dyn Fn(&Row) + Sync)) -> Vec<Row> {
        let cost = |&i: &usize| {
            self.compile_with(&self.overrides(i))
                .map_or(0.0, |m| crate::batch::par::cost_estimate(&m))
        };
        crate::batch::par::longest_first(idx, cost, |&i| {
            let r = self.run_one(i);
            done(&r);
            r
        })
    }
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
