//! `ameoba bench SCENE`: steps per second, real-time factor and the split of a step's
//! time between its stages, for any scene with its commands active.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::error::Error;

/// `ameoba bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Override a scene field by its dotted path, e.g. `--set sim.integrator=explicit`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Timed passes; the fastest counts (this machine's timings vary by a third).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub passes: u32,
    /// Also time a pass that records to a temporary `.rrd` file.
    #[arg(long)]
    pub record: bool,
    /// Also keep the speed as entry `--name` of this figures file (JSON, with the command,
    /// the machine and the date; docs/data/timings.json is the one the documents quote).
    #[arg(long, value_name = "FILE", requires = "name")]
    pub json: Option<PathBuf>,
    /// The entry's name in `--json`'s file.
    #[arg(long, value_name = "NAME", requires = "json")]
    pub name: Option<String>,
}

pub(crate) fn cmd_bench(args: &BenchArgs) -> Result<ExitCode, Error> {
    let model = crate::model::load(&args.scene, &args.set)?;
    let b = crate::analysis::bench::bench(&model, args.passes as usize, args.record)?;
    if let (Some(path), Some(name)) = (&args.json, &args.name) {
        let mut command = format!("ameoba bench {} --passes {}", args.scene.display(), args.passes);
        for s in &args.set {
            command.push_str(&format!(" --set {s}"));
        }
        if args.record {
            command.push_str(" --record");
        }
        crate::output::figures::record(path, name, &command, crate::analysis::bench::figures(&b))?;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = write!(out, "{}", crate::analysis::bench::text(&b)) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("ameoba: cannot write to stdout: {e}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
