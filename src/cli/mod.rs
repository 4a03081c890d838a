//! The command line: flag parsing and the thin layer from flags to library calls.
//!
//! The top layer of docs/ARCHITECTURE.md, which nothing else imports: one file per command,
//! its `clap::Args` and `cmd_*`; the work itself belongs in a library layer.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::{Error, InputError};

mod accuracy;
mod bench;
mod calibrate;
mod check;
mod compare;
mod design;
mod drive;
mod init;
mod optimize;
mod plot;
mod reach;
mod reproduce;
mod route;
pub mod run;
mod safety;
mod schema;
mod steady;
mod sweep;
mod timing;
mod validate;

/// `ameoba --version`: the package version and the commit it was built from (build.rs).
const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), " (", env!("AMEOBA_COMMIT"), ")");

/// Ameoba-II steering simulator.
#[derive(Debug, Parser)]
#[command(name = "ameoba", version = VERSION, about, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scene headless and print its summary.
    Run(run::RunArgs),
    /// Run scenes and check their `[expect]` tables (exit 1 on any failure).
    Check(check::CheckArgs),
    /// Safe-turn analysis of a corner: the paper's eqs. 20-23 and the exact footprint.
    Safety(safety::SafetyArgs),
    /// Compare the analytic safe-turn verdicts with simulated manoeuvres over a grid.
    Validate(validate::ValidateArgs),
    /// Measure steady-turn radii over a beta grid and write a calibration file.
    Calibrate(calibrate::CalibrateArgs),
    /// Energy-optimal turn through a corner (eq. 30), or the whole Table 2 with --table.
    Optimize(optimize::OptimizeArgs),
    /// Compare turning strategies on one corner: optimal, fixed beta, skid, differential.
    Compare(compare::CompareArgs),
    /// Drive a multi-corner corridor end to end, each corner planned by the optimiser.
    Drive(drive::DriveArgs),
    /// Plan a route through an occupancy map, choose each corner's turn and drive it.
    Route(route::RouteArgs),
    /// The cells of a map the robot reaches from a start: a fixed footprint against folding to turn.
    Reach(reach::ReachArgs),
    /// A design study: the Pareto front of robot geometries over the corridors they must pass.
    Design(design::DesignArgs),
    /// Run a parameter sweep (a base scene and a grid) to one CSV row per run.
    Sweep(sweep::SweepArgs),
    /// Join the shard CSVs of a sweep into the file an unsharded run writes.
    Merge(sweep::MergeArgs),
    /// Plot sweep CSV columns against each other (PNG or SVG).
    Plot(plot::PlotArgs),
    /// Run the bundled sweeps and write the plots and REPORT.md beside the paper's numbers.
    Reproduce(reproduce::ReproduceArgs),
    /// Steady-radius error against a 0.25 ms reference for time steps and solver settings.
    Accuracy(accuracy::AccuracyArgs),
    /// The independent steady-state solution of the rigid V beside the simulated steady turn.
    Steady(steady::SteadyArgs),
    /// Steps per second, real-time factor and where a step's time goes, for a scene.
    Bench(bench::BenchArgs),
    /// Write the JSON Schema of the scene, robot, sweep or design study file format (for editors).
    Schema(schema::SchemaArgs),
    /// The wall time of an ameoba command, kept with the machine and the date in a figures file the documents quote.
    Timing(timing::TimingArgs),
    /// Write a folder of regression checks for your own repository, with CI files for GitHub Actions and GitLab CI.
    Init(init::InitArgs),
}

/// The ground model named by `--ground`.
pub(crate) fn ground_kind(name: &str) -> Result<crate::spec::scene::GroundKind, InputError> {
    crate::spec::scene::GroundKind::from_name(name)
        .ok_or_else(|| bad("--ground", format!("`{name}`: allowed patch, lumped")))
}

/// A bad value of a command-line flag.
pub(crate) fn bad(flag: &str, message: String) -> InputError {
    InputError::Cli {
        flag: flag.into(),
        message,
    }
}

/// The robot a command simulates: a preset or a robot file, and fields changed one by one.
#[derive(clap::Args, Clone, Debug)]
pub struct RobotArgs {
    /// Robot: a preset (`prototype`, `paper-sim`) or a robot file (TOML with the fields
    /// of a scene's `[robot]`, docs/SCENES.md).
    #[arg(long, default_value = "prototype", value_name = "PRESET|FILE")]
    pub robot: String,
    /// Change a robot field, checked as in a scene, e.g. `--set robot.track_length_m=0.5`
    /// (repeatable).
    #[arg(long = "set", value_name = "robot.FIELD=VALUE")]
    pub set: Vec<String>,
}

impl RobotArgs {
    /// The robot table every generated scene carries, and the robot
    /// (`analysis::scenes::robot_choice`).
    pub fn resolve(&self) -> Result<(crate::spec::scene::RobotSpec, crate::data::robot::Robot), InputError> {
        crate::analysis::scenes::robot_choice(&self.robot, &self.set)
    }

    /// How the command's output names the robot: the preset or the file, with the
    /// fields changed.
    pub fn label(&self) -> String {
        if self.set.is_empty() {
            self.robot.clone()
        } else {
            format!("{} ({})", self.robot, self.set.join(", "))
        }
    }
}

/// Parses `lo:hi:step` (inclusive) or `a,b,c`; items are numbers or pi multiples.
pub fn parse_values(flag: &str, text: &str) -> Result<Vec<f64>, InputError> {
    let bad = |m: String| InputError::Cli {
        flag: flag.into(),
        message: m,
    };
    let one = |t: &str| crate::spec::angle::parse_angle(t.trim()).map_err(|m| bad(m));
    let parts: Vec<&str> = text.split(':').collect();
    let out = match parts.as_slice() {
        [lo, hi, step] => {
            let (lo, hi, step) = (one(lo)?, one(hi)?, one(step)?);
            if !(step > 0.0) || hi < lo {
                return Err(bad(format!("`{text}`: need lo <= hi and step > 0")));
            }
            let n = ((hi - lo) / step + 1e-9).floor() as usize;
            if n > 100_000 {
                return Err(bad(format!("`{text}` has more than 100000 values")));
            }
            (0..=n).map(|k| lo + k as f64 * step).collect()
        }
        [_] => text.split(',').map(one).collect::<Result<Vec<_>, _>>()?,
        _ => return Err(bad(format!("`{text}` is neither `lo:hi:step` nor a list `a,b,c`"))),
    };
    if out.is_empty() {
        return Err(bad("no values".into()));
    }
    Ok(out)
}

/// [`parse_values`], then checks every value lies in `range`: closed `[lo, hi]` or open
/// `(lo, hi)`.
pub fn parse_in(flag: &str, text: &str, range: (f64, f64), closed: bool) -> Result<Vec<f64>, InputError> {
    let values = parse_values(flag, text)?;
    let (lo, hi) = range;
    let inside = |v: f64| if closed { v >= lo && v <= hi } else { v > lo && v < hi };
    match values.iter().find(|v| !inside(**v)) {
        None => Ok(values),
        Some(v) => Err(InputError::Cli {
            flag: flag.into(),
            message: if closed {
                format!("{v:.4}: allowed [{lo:.4}, {hi:.4}]")
            } else {
                format!("{v:.4}: allowed ({lo:.4}, {hi:.4})")
            },
        }),
    }
}

/// The JSON a command prints with `--json` (`optimize`, `steady`, `route`, `reach`) or
/// writes with `--json FILE` (`check`), or what a `design` run wrote, computed in this process without printing or writing anything: for
/// the Python bindings, so that their results are the command line's. `args` are the
/// command line after `ameoba`; errors are the command line's, and a command without a
/// JSON result is refused.
pub fn json_of(args: &[String]) -> Result<serde_json::Value, Error> {
    let argv = std::iter::once("ameoba".to_owned()).chain(args.iter().cloned());
    let cli = Cli::try_parse_from(argv).map_err(|e| InputError::Cli {
        flag: args.first().cloned().unwrap_or_default(),
        message: e.to_string().trim_end().trim_start_matches("error: ").to_owned(),
    })?;
    let to = |v: Result<serde_json::Value, serde_json::Error>| {
        v.map_err(|e| {
            Error::Input(InputError::Cli {
                flag: "--json".into(),
                message: e.to_string(),
            })
        })
    };
    match &cli.command {
        Command::Optimize(a) if !a.table => to(serde_json::to_value(optimize::optimize_corner(a)?.4)),
        Command::Steady(a) => steady::steady_json(a),
        Command::Check(a) if !a.bless && !a.bless_failing => to(serde_json::to_value(check::check_report(a)?)),
        Command::Route(a) => route::route_json(a),
        Command::Reach(a) => reach::reach_json(a),
        Command::Design(a) if a.merge.is_none() => design::design_json(a),
        _ => Err(InputError::Cli {
            flag: args.first().cloned().unwrap_or_default(),
            message: "no JSON result in process: allowed optimize (without --table), steady, check (without --bless), route, reach, design (without merge)"
                .into(),
        }
        .into()),
    }
}

/// Runs the command line: parses `args`, dispatches, prints any error once, returns the
/// exit code (0 ok, 1 failed expectation, 2 bad input, 3 simulation fault).
pub fn main_with(args: impl IntoIterator<Item = std::ffi::OsString>) -> ExitCode {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    crate::interrupt::install();
    let result = match &cli.command {
        Command::Run(a) => run::cmd_run(a),
        Command::Check(a) => check::cmd_check(a),
        Command::Safety(a) => safety::cmd_safety(a),
        Command::Validate(a) => validate::cmd_validate(a),
        Command::Calibrate(a) => calibrate::cmd_calibrate(a),
        Command::Optimize(a) => optimize::cmd_optimize(a),
        Command::Compare(a) => compare::cmd_compare(a),
        Command::Design(a) => design::cmd_design(a),
        Command::Drive(a) => drive::cmd_drive(a),
        Command::Route(a) => route::cmd_route(a),
        Command::Reach(a) => reach::cmd_reach(a),
        Command::Sweep(a) => sweep::cmd_sweep(a),
        Command::Merge(a) => sweep::cmd_merge(a),
        Command::Plot(a) => plot::cmd_plot(a),
        Command::Reproduce(a) => reproduce::cmd_reproduce(a),
        Command::Accuracy(a) => accuracy::cmd_accuracy(a),
        Command::Steady(a) => steady::cmd_steady(a),
        Command::Bench(a) => bench::cmd_bench(a),
        Command::Schema(a) => schema::cmd_schema(a),
        Command::Init(a) => init::cmd_init(a),
        Command::Timing(a) => timing::cmd_timing(a),
    };
    // A command that computed through an interruption printed what it had; say so.
    let result = result.and_then(|code| crate::interrupt::check("complete results").map(|_| code));
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("ameoba: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// Prints a map's warnings (its YAML's ignored keys) on standard error.
pub(crate) fn warn_map(map: &crate::data::map::MapCorridor) {
    for w in &map.grid.meta.ignored {
        eprintln!("ameoba: warning: {}: {w}", map.path.display());
    }
}
