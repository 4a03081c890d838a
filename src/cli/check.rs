//! `ameoba check`: run scenes in parallel, judge their `[expect]` tables, report for CI.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::batch::check::{CheckOptions, Status, check, junit_xml, record_case, text};
use crate::error::{Error, InputError};
use crate::output::files::write_atomic;

/// `ameoba check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Scene files or directories (every `*.toml` below them; sweep files are skipped
    /// with a note).
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Worker threads [default: all cores; at most 256].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Only the scenes whose name or path contains PATTERN.
    #[arg(long, value_name = "PATTERN")]
    pub filter: Option<String>,
    /// Write a JUnit XML report (the Jenkins JUnit format) to FILE.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Write the report as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Rerun each scene that failed (or faulted) with a recorder: DIR/<scene>.rrd, each
    /// expectation an event at the time it was decided.
    #[arg(long, value_name = "DIR")]
    pub rrd_dir: Option<PathBuf>,
    /// With --rrd-dir: record every scene, not only the failing ones.
    #[arg(long, requires = "rrd_dir")]
    pub rrd_all: bool,
    /// Stop a scene at the next step boundary after S seconds of wall time; it counts as
    /// an error.
    #[arg(long, value_name = "S")]
    pub timeout_s: Option<f64>,
    /// Finding no scene, or no scene with expectations, is not an error.
    #[arg(long)]
    pub allow_empty: bool,
    /// Set every `[expect]` entry of the scenes run to what was measured (6 significant
    /// digits, tolerances kept; `collision` and `first_contact` to what happened), in
    /// place, keeping the files' formatting and comments; print the diff; then run the
    /// blessed scenes again, whose result is the exit code. Design values (`fixed =
    /// true`) are never rewritten. Refused where the `CI` variable is set, unless --force.
    #[arg(long, conflicts_with = "bless_failing")]
    pub bless: bool,
    /// As --bless, but only the entries that failed.
    #[arg(long)]
    pub bless_failing: bool,
    /// Bless even where the `CI` variable is set.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Whether the environment says this is a CI job: `CI` set to anything but empty, `0` or
/// `false` (GitHub Actions, GitLab CI and most others set `CI=true`).
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && !v.eq_ignore_ascii_case("false"))
}

fn options(args: &CheckArgs) -> CheckOptions {
    CheckOptions {
        threads: args.threads,
        filter: args.filter.clone(),
        allow_empty: args.allow_empty,
        timeout_s: args.timeout_s,
        quiet: args.quiet,
    }
}

/// The report `check --json FILE` writes: every case judged (and, with `--rrd-dir`, the
/// failures recorded), its flags checked as the command checks them.
pub fn check_report(args: &CheckArgs) -> Result<crate::batch::check::Report, Error> {
    if (args.bless || args.bless_failing) && !args.force && in_ci() {
        return Err(InputError::Cli {
            flag: if args.bless { "--bless" } else { "--bless-failing" }.into(),
            message: "refused: the CI variable is set, and blessing in CI would rewrite the expectations \
                      to what this run measured, turning a failing check green. Bless on a workstation \
                      and commit the diff, or pass --force"
                .into(),
        }
        .into());
    }
    if let Some(t) = args.timeout_s {
        if !(t.is_finite() && t > 0.0) {
            return Err(InputError::Cli {
                flag: "--timeout-s".into(),
                message: format!("{t}: allowed a positive number of seconds"),
            }
            .into());
        }
    }
    let mut report = check(&args.paths, &options(args))?;
    if let Some(dir) = &args.rrd_dir {
        let pool = crate::batch::par::thread_pool(args.threads)?;
        let wanted: Vec<usize> = (0..report.cases.len())
            .filter(|&k| {
                let s = report.cases[k].status;
                s != Status::BadInput && s != Status::Skipped && (args.rrd_all || s != Status::Passed)
            })
            .collect();
        let recorded: Vec<Result<crate::batch::check::Case, InputError>> = pool.install(|| {
            use rayon::prelude::*;
            wanted
                .par_iter()
                .map(|&k| record_case(std::path::Path::new(&report.cases[k].path), dir, args.timeout_s))
                .collect()
        });
        for (k, r) in wanted.into_iter().zip(recorded) {
            // The recorded rerun is the same run; keep the first pass's verdicts and
            // times, and add where its recording is.
            report.cases[k].recording = r?.recording;
        }
    }
    Ok(report)
}

pub(crate) fn cmd_check(args: &CheckArgs) -> Result<ExitCode, Error> {
    let report = check_report(args)?;
    crate::interrupt::check("the check's reports")?;
    if let Some(p) = &args.junit {
        write_atomic(p, |w| w.write_all(junit_xml(&report).as_bytes()))?;
    }
    if let Some(p) = &args.json {
        write_atomic(p, |w| {
            serde_json::to_writer_pretty(&mut *w, &report)?;
            writeln!(w)
        })?;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = write!(out, "{}", text(&report)) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("ameoba: cannot write to stdout: {e}");
        }
    }
    for c in report.cases.iter().filter(|c| c.recording.is_some()) {
        let _ = writeln!(out, "recorded {}: {}", c.path, c.recording.as_deref().unwrap_or(""));
    }
    if args.bless || args.bless_failing {
        let mut blessed = Vec::new();
        let mut held = 0;
        for c in &report.cases {
            if let Some(b) = crate::batch::bless::bless(std::path::Path::new(&c.path), c, args.bless_failing)? {
                if !b.changes.is_empty() {
                    blessed.push(PathBuf::from(&b.path));
                    let _ = writeln!(out, "blessed {}:", b.path);
                    for ch in &b.changes {
                        let _ = writeln!(out, "    {ch}");
                    }
                    let _ = writeln!(out, "--- {0}\n+++ {0}\n{1}", b.path, b.diff);
                }
                for h in &b.held {
                    held += 1;
                    let _ = writeln!(out, "held  {}: {h}", b.path);
                }
            }
        }
        let _ = writeln!(
            out,
            "blessed {} scene files{}",
            blessed.len(),
            if held > 0 {
                format!("; {held} failing design values held")
            } else {
                String::new()
            }
        );
        if blessed.is_empty() {
            return Ok(ExitCode::from(report.exit_code()));
        }
        // The blessed scenes run again: the exit code is what the files now say, not what
        // blessing meant them to say (a held design value still fails).
        let again = check(
            &blessed,
            &CheckOptions {
                quiet: true,
                ..options(args)
            },
        )?;
        let _ = writeln!(out, "re-run of the blessed scenes:");
        let _ = write!(out, "{}", text(&again));
        let mut merged = report;
        for case in again.cases {
            if let Some(k) = merged.cases.iter().position(|c| c.path == case.path) {
                merged.cases[k] = case;
            }
        }
        return Ok(ExitCode::from(merged.exit_code()));
    }
    Ok(ExitCode::from(report.exit_code()))
}
