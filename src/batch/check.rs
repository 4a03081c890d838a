//! `ameoba check` as a library: find the scenes under some paths, run them in parallel,
//! judge their `[expect]` tables, and report in forms CI systems read (JUnit XML, JSON).
//!
//! Results come back in the order the scenes were found (paths in the order given,
//! directories walked in name order), whatever the thread count; only the wall times
//! differ between runs, and every report keeps them in fields of their own.
//!
//! Layer 10 (batch): imports `run`, `output`, `model`, `measure`, `spec` and the base.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::error::{FaultKind, InputError};
use crate::measure::summary::ExpectResult;
use crate::model::Quantity;

/// What `check` was asked to do.
#[derive(Clone, Debug, Default)]
pub struct CheckOptions {
    /// Worker threads (all cores when `None`; at most [`crate::batch::par::MAX_THREADS`]).
    pub threads: Option<usize>,
    /// Only scenes whose name or file stem contains this.
    pub filter: Option<String>,
    /// Zero scenes, or scenes without expectations, are not an error.
    pub allow_empty: bool,
    /// Wall-time limit per scene (s): a scene still running then stops at its next step
    /// boundary and is an error.
    pub timeout_s: Option<f64>,
    /// No progress bar.
    pub quiet: bool,
}

/// How one scene ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Every expectation met.
    Passed,
    /// At least one expectation not met.
    Failed,
    /// Nothing to check: the scene has no `[expect]` table.
    Skipped,
    /// The scene does not compile (or cannot be read).
    BadInput,
    /// A guard stopped the simulation.
    Fault,
    /// The wall-time limit stopped it.
    TimedOut,
    /// A signal stopped it.
    Interrupted,
}

/// One scene's result.
#[derive(Clone, Debug, Serialize)]
pub struct Case {
    /// The scene's name (its `name`, or the file stem).
    pub name: String,
    /// The scene file, as found.
    pub path: String,
    /// How it ended.
    pub status: Status,
    /// The error, fault or skip reason.
    pub message: Option<String>,
    /// Every expectation, met or not, with the simulated time at which it was decided.
    pub expectations: Vec<Judged>,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall time of the run (s): excluded wherever reports are compared.
    pub wall_s: f64,
    /// The recording written for this scene, if any.
    pub recording: Option<String>,
}

/// An expectation's verdict and when it was decided.
#[derive(Clone, Debug, Serialize)]
pub struct Judged {
    /// The verdict.
    #[serde(flatten)]
    pub result: ExpectResult,
    /// Simulated time at which the verdict was decided (s): the first wall contact for
    /// `collision` and `first_contact`, the end of the fit window for the steady-turn
    /// quantities, the end of the run otherwise.
    pub decided_at_s: f64,
}

/// The whole check.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// One case per scene, in the order found.
    pub cases: Vec<Case>,
    /// Files found but not run, with the reason (sweep files).
    pub not_scenes: Vec<(String, String)>,
    /// Threads used.
    pub threads: usize,
    /// Wall time of the whole check (s).
    pub wall_s: f64,
}

impl Report {
    /// Cases with `status`.
    pub fn count(&self, status: Status) -> usize {
        self.cases.iter().filter(|c| c.status == status).count()
    }

    /// The exit code: 2 if any bad input, else 3 if any guard fault or timeout, else 130
    /// if interrupted, else 1 if any expectation failed, else 0.
    pub fn exit_code(&self) -> u8 {
        if self.count(Status::BadInput) > 0 {
            2
        } else if self.count(Status::Fault) + self.count(Status::TimedOut) > 0 {
            3
        } else if self.count(Status::Interrupted) > 0 {
            130
        } else if self.count(Status::Failed) > 0 {
            1
        } else {
            0
        }
    }
}

/// Files found that are not scenes, with the reason.
pub type NotScenes = Vec<(PathBuf, String)>;

/// Scene files under `paths` (in order; directories walked in name order, `*.toml`),
/// and the sweep files among them, which are not scenes.
pub fn discover(paths: &[PathBuf]) -> Result<(Vec<PathBuf>, NotScenes), InputError> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)?
            .map(|e| e.map(|e| e.path()))
            .collect::<Result<_, _>>()?;
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out)?;
            } else if p.extension().is_some_and(|e| e == "toml") {
                out.push(p);
            }
        }
        Ok(())
    }
    let mut found = Vec::new();
    for p in paths {
        match std::fs::metadata(p) {
            Ok(m) if m.is_dir() => walk(p, &mut found).map_err(|e| InputError::Io {
                path: p.clone(),
                message: format!("cannot list: {e}"),
            })?,
            Ok(_) => found.push(p.clone()),
            Err(e) => {
                return Err(InputError::Io {
                    path: p.clone(),
                    message: format!("cannot read: {e}"),
                });
            }
        }
    }
    let mut scenes = Vec::new();
    let mut sweeps = Vec::new();
    for p in found {
        match sweep_file(&p) {
            Some(why) => sweeps.push((p, why)),
            None => scenes.push(p),
        }
    }
    Ok((scenes, sweeps))
}

/// Why `path` is a sweep file, a design study or a route's input rather than a scene,
/// if it is one: a table with `axis` entries or a `base` scene, as `ameoba sweep` reads
/// them, with `variable` entries, as `ameoba design` reads them, or a drive over a map
/// with no plans and no segments, as `ameoba route` reads it.
fn sweep_file(path: &Path) -> Option<String> {
    let text = crate::spec::source::read_input(path).ok()?;
    let table: toml::Table = toml::from_str(&text).ok()?;
    if table.contains_key("variable") {
        return Some("a design study (`ameoba design` runs it), not a scene".to_owned());
    }
    // A drive over a map with no route in it yet: what `ameoba route` takes.
    let control = table.get("control").and_then(|c| c.as_table());
    let corridor = table.get("corridor").and_then(|c| c.as_table());
    if let (Some(c), Some(k)) = (control, corridor)
        && c.get("type").and_then(|t| t.as_str()) == Some("drive")
        && !c.contains_key("plan")
        && k.contains_key("map")
        && !k.contains_key("segment")
    {
        return Some("a map for `ameoba route` (it plans the route and the turns), not yet a scene to run".to_owned());
    }
    (table.contains_key("axis") || table.contains_key("base"))
        .then(|| "a sweep file (`ameoba sweep` runs it), not a scene".to_owned())
}

/// The simulated time at which an expectation on `field` is decided.
fn decided_at(q: Quantity, summary: &crate::measure::summary::Summary, fit_to_s: f64) -> f64 {
    let end = summary.sim.duration_s;
    match q {
        Quantity::Collisions | Quantity::FirstContact => summary.contact_starts().next().map_or(end, |c| c.time_s),
        Quantity::RadiusM | Quantity::OmegaRadS | Quantity::SpeedMS => fit_to_s.min(end),
        _ => end,
    }
}

fn scene_name(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into_owned())
}

/// Runs one scene (with `observer` watching, e.g. a recorder) and judges it.
pub fn run_case(path: &Path, timeout_s: Option<f64>, observer: &mut dyn crate::sim::Observer) -> Case {
    let loaded = crate::model::load(path, &[]).map_err(|e| e.to_string());
    judge(path, loaded, timeout_s, observer).0
}

/// [`run_case`], with the fault that stopped the run, if one did.
fn judge(
    path: &Path,
    loaded: Result<crate::model::Model, String>,
    timeout_s: Option<f64>,
    observer: &mut dyn crate::sim::Observer,
) -> (Case, Option<crate::error::SimError>) {
    let t0 = Instant::now();
    let fail = |status: Status, message: String| Case {
        name: scene_name(path),
        path: path.display().to_string(),
        status,
        message: Some(message),
        expectations: Vec::new(),
        sim_time_s: 0.0,
        wall_s: t0.elapsed().as_secs_f64(),
        recording: None,
    };
    let model = match loaded {
        Ok(m) => m,
        Err(e) => return (fail(Status::BadInput, e), None),
    };
    let name = model.name.clone();
    let fit_to_s = model.fit_to_s;
    if model.expect.is_empty() {
        let case = Case {
            name,
            ..fail(
                Status::Skipped,
                "the scene has no [expect] table: nothing to check".into(),
            )
        };
        return (case, None);
    }
    let o = crate::run::run_model_until(model, observer, timeout_s);
    let expectations: Vec<Judged> = o
        .summary
        .expectations
        .iter()
        .map(|e| Judged {
            result: e.clone(),
            decided_at_s: e.at_s.unwrap_or_else(|| decided_at(e.quantity, &o.summary, fit_to_s)),
        })
        .collect();
    let (status, message) = match &o.fault {
        Some(f) => (
            match f.kind {
                FaultKind::Guard => Status::Fault,
                FaultKind::TimedOut => Status::TimedOut,
                FaultKind::Interrupted => Status::Interrupted,
            },
            Some(f.to_string()),
        ),
        None if expectations.iter().all(|e| e.result.ok) => (Status::Passed, None),
        None => (Status::Failed, None),
    };
    let case = Case {
        name,
        path: path.display().to_string(),
        status,
        message,
        expectations,
        sim_time_s: o.summary.sim.duration_s,
        wall_s: t0.elapsed().as_secs_f64(),
        recording: None,
    };
    (case, o.fault)
}

/// Runs one scene with a recorder writing `dir/<scene name>.rrd`, each expectation logged
/// as an event at the simulated time it was decided (failed ones as errors). Runs are
/// deterministic, so this is the same run as the unrecorded one.
pub fn record_case(path: &Path, dir: &Path, timeout_s: Option<f64>) -> Result<Case, InputError> {
    let model = crate::model::load(path, &[])?;
    std::fs::create_dir_all(dir).map_err(|e| InputError::Io {
        path: dir.to_owned(),
        message: format!("cannot create the recording directory: {e}"),
    })?;
    let file = dir.join(format!("{}.rrd", safe_file_name(&scene_name(path))));
    let opts = crate::output::record::RecordOptions::file(&file);
    let dt = model.sim.dt_s;
    let mut rec = crate::output::record::Recorder::start(&model, &opts)?;
    let (mut case, fault) = judge(path, Ok(model), timeout_s, &mut rec);
    for e in &case.expectations {
        let r = &e.result;
        let text = format!("{} expect.{}", if r.ok { "met:" } else { "FAILED:" }, r.describe());
        rec.verdict(e.decided_at_s, (e.decided_at_s / dt).round() as u64, r.ok, text);
    }
    let written = rec.finish(fault.as_ref())?;
    case.recording = written.map(|p| p.display().to_string());
    Ok(case)
}

/// A scene name made safe as a file name: path separators and other unusual characters
/// become `_`.
fn safe_file_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Finds and runs the scenes under `paths`, in parallel.
pub fn check(paths: &[PathBuf], opts: &CheckOptions) -> Result<Report, InputError> {
    let t0 = Instant::now();
    let pool = crate::batch::par::thread_pool(opts.threads)?;
    let (mut scenes, not_scenes) = discover(paths)?;
    if let Some(f) = &opts.filter {
        scenes.retain(|p| scene_name(p).contains(f.as_str()) || p.display().to_string().contains(f.as_str()));
    }
    let where_ = || {
        paths
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if scenes.is_empty() && !opts.allow_empty {
        return Err(InputError::Cli {
            flag: "PATHS".into(),
            message: format!(
                "no scene found in {}{}: nothing would be tested (--allow-empty to accept that)",
                where_(),
                opts.filter
                    .as_ref()
                    .map_or(String::new(), |f| format!(" matching `{f}`"))
            ),
        });
    }
    let pb = crate::batch::journal::progress_bar(scenes.len(), opts.quiet, "check");
    let cases: Vec<Case> = pool.install(|| {
        use rayon::prelude::*;
        // Each scene compiled once: for its cost estimate, then for its run.
        let loaded: Vec<(&PathBuf, Result<crate::model::Model, String>)> = scenes
            .par_iter()
            .map(|p| (p, crate::model::load(p, &[]).map_err(|e| e.to_string())))
            .collect();
        crate::batch::par::longest_first(
            &loaded,
            |(_, m)| m.as_ref().map_or(0.0, crate::batch::par::cost_estimate),
            |(p, m)| {
                let c = judge(p, m.clone(), opts.timeout_s, &mut crate::sim::NoObserver).0;
                pb.inc(1);
                c
            },
        )
    });
    pb.finish_and_clear();
    let report = Report {
        cases,
        not_scenes: not_scenes
            .into_iter()
            .map(|(p, why)| (p.display().to_string(), why))
            .collect(),
        threads: pool.current_num_threads(),
        wall_s: t0.elapsed().as_secs_f64(),
    };
    let checked = report
        .cases
        .iter()
        .filter(|c| c.status != Status::Skipped && c.status != Status::BadInput);
    if !opts.allow_empty && !report.cases.is_empty() && checked.count() == 0 && report.count(Status::BadInput) == 0 {
        return Err(InputError::Cli {
            flag: "PATHS".into(),
            message: format!(
                "no scene in {} has an [expect] table: nothing would be tested (--allow-empty to accept that)",
                where_()
            ),
        });
    }
    Ok(report)
}

/// The human report: one line per scene (and per failed expectation), then the totals.
pub fn text(report: &Report) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    for (p, why) in &report.not_scenes {
        let _ = writeln!(o, "note  {p}: skipped, {why}");
    }
    for c in &report.cases {
        let tag = match c.status {
            Status::Passed => "ok   ",
            Status::Failed => "FAIL ",
            Status::Skipped => "skip ",
            Status::BadInput => "ERROR",
            Status::Fault | Status::TimedOut | Status::Interrupted => "FAULT",
        };
        let n = c.expectations.len();
        match (&c.status, &c.message) {
            (Status::Passed, _) => {
                let _ = writeln!(o, "{tag} {} ({n} expectations, {:.2} s)", c.path, c.wall_s);
            }
            (_, Some(m)) => {
                let _ = writeln!(o, "{tag} {}: {m} ({:.2} s)", c.path, c.wall_s);
            }
            _ => {
                let _ = writeln!(o, "{tag} {} ({:.2} s)", c.path, c.wall_s);
            }
        }
        for e in c.expectations.iter().filter(|e| !e.result.ok) {
            let _ = writeln!(
                o,
                "        expect.{} (decided at t = {:.3} s)",
                e.result.describe(),
                e.decided_at_s
            );
        }
    }
    let _ = writeln!(
        o,
        "{} passed, {} failed, {} skipped, {} bad input, {} faults ({} scenes, {} threads, {:.1} s)",
        report.count(Status::Passed),
        report.count(Status::Failed),
        report.count(Status::Skipped),
        report.count(Status::BadInput),
        report.count(Status::Fault) + report.count(Status::TimedOut) + report.count(Status::Interrupted),
        report.cases.len(),
        report.threads,
        report.wall_s
    );
    o
}

fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            // XML 1.0 allows tab, newline and carriage return among the control characters.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => o.push('?'),
            c => o.push(c),
        }
    }
    o
}

/// The report as JUnit XML (the Jenkins JUnit format, `tests/data/junit/jenkins-junit.xsd`):
/// one `testcase` per scene, an unmet expectation a `<failure>` with its measured value,
/// expected value and tolerance, bad input or a guard fault an `<error>`, a scene
/// without expectations `<skipped>`.
pub fn junit_xml(report: &Report) -> String {
    use std::fmt::Write;
    let failures = report.count(Status::Failed);
    let errors = report.cases.len() - failures - report.count(Status::Passed) - report.count(Status::Skipped);
    let mut o = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        o,
        "<testsuites name=\"ameoba check\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{:.3}\">",
        report.cases.len(),
        report.wall_s
    );
    let _ = writeln!(
        o,
        "  <testsuite name=\"ameoba check\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\" skipped=\"{}\" time=\"{:.3}\">",
        report.cases.len(),
        report.count(Status::Skipped),
        report.wall_s
    );
    for c in &report.cases {
        let _ = write!(
            o,
            "    <testcase name=\"{}\" classname=\"{}\" time=\"{:.3}\"",
            xml_escape(&c.name),
            xml_escape(&c.path),
            c.wall_s
        );
        let mut body = String::new();
        match c.status {
            Status::Passed => {}
            Status::Skipped => {
                let _ = writeln!(
                    body,
                    "      <skipped>{}</skipped>",
                    xml_escape(c.message.as_deref().unwrap_or(""))
                );
            }
            Status::BadInput | Status::Fault | Status::TimedOut | Status::Interrupted => {
                let kind = match c.status {
                    Status::BadInput => "bad input",
                    Status::TimedOut => "timeout",
                    Status::Interrupted => "interrupted",
                    _ => "simulation fault",
                };
                let m = xml_escape(c.message.as_deref().unwrap_or(""));
                let _ = writeln!(body, "      <error type=\"{kind}\" message=\"{m}\">{m}</error>");
            }
            Status::Failed => {
                for e in c.expectations.iter().filter(|e| !e.result.ok) {
                    let measured = e.result.measured.as_deref().unwrap_or("nothing measurable");
                    let message = format!("expect.{}", e.result.describe());
                    let detail = format!(
                        "expected: {}\ngot: {measured}\ndecided at: t = {:.4} s (simulated)\n",
                        e.result.expected, e.decided_at_s
                    );
                    let _ = writeln!(
                        body,
                        "      <failure type=\"expectation\" message=\"{}\">{}</failure>",
                        xml_escape(&message),
                        xml_escape(&detail)
                    );
                }
            }
        }
        if let Some(r) = &c.recording {
            let _ = writeln!(body, "      <system-out>recording: {}</system-out>", xml_escape(r));
        }
        if body.is_empty() {
            o.push_str("/>\n");
        } else {
            o.push_str(">\n");
            o.push_str(&body);
            o.push_str("    </testcase>\n");
        }
    }
    o.push_str("  </testsuite>\n</testsuites>\n");
    o
}
