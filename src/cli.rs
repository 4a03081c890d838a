//! The command line: flag parsing and the thin layer from flags to library calls.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::{Error, InputError};
use crate::model::Model;
use crate::output::{write_atomic, write_trajectory_csv};
use crate::sim::{NoObserver, Run};
use crate::summary::Summary;

/// Ameoba-II steering simulator.
#[derive(Debug, Parser)]
#[command(name = "ameoba", version, about, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scene headless and print its summary.
    Run(RunArgs),
}

/// `ameoba run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Override a scene field by its dotted path, e.g. `--set control.beta=0.5pi`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write `trajectory.csv` and `summary.json` into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Recording options.
    #[command(flatten)]
    pub record: RecordArgs,
}

/// Rerun recording flags, shared by every simulating command.
#[derive(Debug, Clone, clap::Args)]
pub struct RecordArgs {
    /// Write a Rerun recording to FILE (`.rrd`; open it with `rerun FILE`).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["spawn", "connect"])]
    pub rrd: Option<PathBuf>,
    /// Stream the recording to a newly spawned Rerun viewer (`rerun` on PATH).
    #[arg(long, conflicts_with = "connect")]
    pub spawn: bool,
    /// Stream the recording to a running viewer [default: rerun+http://127.0.0.1:9876/proxy].
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = crate::record::DEFAULT_CONNECT)]
    pub connect: Option<String>,
    /// Recording frames per simulated second.
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub log_hz: f64,
    /// Also record every patch element's force.
    #[arg(long)]
    pub patch_forces: bool,
}

impl RecordArgs {
    /// The recording options, if any sink was asked for.
    pub fn options(&self) -> Option<crate::record::RecordOptions> {
        use crate::record::{RecordOptions, Sink};
        let sink = match (&self.rrd, self.spawn, &self.connect) {
            (Some(p), _, _) => Sink::File(p.clone()),
            (None, true, _) => Sink::Spawn,
            (None, false, Some(a)) => Sink::Connect(a.clone()),
            (None, false, None) => return None,
        };
        Some(RecordOptions {
            sink,
            rate_hz: self.log_hz,
            patch_forces: self.patch_forces,
        })
    }
}

/// Result of running a scene: the model, the (possibly partial) run and its summary.
pub struct Outcome {
    /// The compiled scene.
    pub model: Model,
    /// The run.
    pub run: Run,
    /// Its summary.
    pub summary: Summary,
    /// The simulation fault that ended it early, if any.
    pub fault: Option<crate::error::SimError>,
}

/// Loads, compiles and runs a scene file.
pub fn run_scene(path: &Path, overrides: &[String]) -> Result<Outcome, InputError> {
    let model = crate::model::load(path, overrides)?;
    Ok(run_model(model))
}

/// Runs a compiled model.
pub fn run_model(model: Model) -> Outcome {
    run_model_with(model, &mut NoObserver)
}

/// Runs a compiled model with an observer (e.g. a recorder) watching every step.
pub fn run_model_with(model: Model, observer: &mut dyn crate::sim::Observer) -> Outcome {
    let (run, fault) = match crate::sim::run(&model, observer) {
        Ok(run) => (run, None),
        Err((e, run)) => (run, Some(e)),
    };
    let summary = Summary::new(&model, &run, fault.as_ref());
    Outcome {
        model,
        run,
        summary,
        fault,
    }
}

fn write_outputs(dir: &Path, o: &Outcome) -> Result<(), InputError> {
    std::fs::create_dir_all(dir).map_err(|e| InputError::Io {
        path: dir.to_owned(),
        message: format!("cannot create output directory: {e}"),
    })?;
    write_atomic(&dir.join("trajectory.csv"), |w| write_trajectory_csv(w, &o.run))?;
    write_atomic(&dir.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &o.summary)?;
        writeln!(w)
    })
}

fn cmd_run(args: &RunArgs) -> Result<ExitCode, Error> {
    let model = crate::model::load(&args.scene, &args.set)?;
    let o = match args.record.options() {
        None => run_model(model),
        Some(opts) => {
            let mut rec = crate::record::Recorder::start(&model, &opts, &[])?;
            let o = run_model_with(model, &mut rec);
            // Flush the recording (complete, or marked partial) before reporting.
            rec.finish(o.fault.as_ref())?;
            o
        }
    };
    if let Some(dir) = &args.out {
        write_outputs(dir, &o)?;
    }
    let mut stdout = std::io::stdout().lock();
    let printed = if args.json {
        serde_json::to_string(&o.summary)
            .map(|s| writeln!(stdout, "{s}"))
            .unwrap_or(Ok(()))
    } else {
        write!(stdout, "{}", o.summary.human())
    };
    if let Err(e) = printed {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("ameoba: cannot write to stdout: {e}");
        }
    }
    if let Some(f) = o.fault {
        return Err(f.into());
    }
    Ok(if o.summary.expectations_ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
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
    let result = match &cli.command {
        Command::Run(a) => cmd_run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("ameoba: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
