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
}

pub(crate) fn cmd_bench(args: &BenchArgs) -> Result<ExitCode, Error> {
    let model = crate::model::load(&args.scene, &args.set)?;
    let b = crate::analysis::bench::bench(&model, args.passes as usize, args.record)?;
    let mut out = std::io::stdout().lock();
    if let Err(e) = write!(out, "{}", crate::analysis::bench::text(&b)) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("ameoba: cannot write to stdout: {e}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
