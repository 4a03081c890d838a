//! `ameoba run`: one scene, its summary, its trajectory and its recording; the recording flags every simulating command shares.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::error::{Error, InputError};
use crate::model::Model;
use crate::output::files::{write_atomic, write_trajectory_csv};
use crate::run::{Outcome, run_model, run_model_with};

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
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = crate::output::record::DEFAULT_CONNECT)]
    pub connect: Option<String>,
    /// Recording frames per simulated second.
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub log_hz: f64,
    /// Also record every patch element's force.
    #[arg(long)]
    pub patch_forces: bool,
    /// LZ4-compress the `.rrd` file's chunks (about half the size; the recording then
    /// costs about 25% more).
    #[arg(long, requires = "rrd")]
    pub compress: bool,
}

impl RecordArgs {
    /// The recording options, if any sink was asked for.
    pub fn options(&self) -> Option<crate::output::record::RecordOptions> {
        use crate::output::record::{RecordOptions, Sink};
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
            compress: self.compress,
        })
    }
}

/// Runs a compiled model, recording it when `record` asks for a sink; the recording is
/// flushed (complete, or marked partial) before the caller reports anything.
pub fn run_with_record(model: Model, record: &RecordArgs) -> Result<Outcome, InputError> {
    match record.options() {
        None => Ok(run_model(model)),
        Some(opts) => {
            let mut rec = crate::output::record::Recorder::start(&model, &opts)?;
            let o = run_model_with(model, &mut rec);
            rec.finish(o.fault.as_ref())?;
            Ok(o)
        }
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

pub(crate) fn cmd_run(args: &RunArgs) -> Result<ExitCode, Error> {
    let model = crate::model::load(&args.scene, &args.set)?;
    if let Some(map) = model.corridor.as_ref().and_then(|c| c.map.as_ref()) {
        crate::cli::warn_map(map);
    }
    let o = run_with_record(model, &args.record)?;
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
