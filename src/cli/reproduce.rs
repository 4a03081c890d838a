//! `ameoba reproduce`: the bundled sweeps, plots and REPORT.md.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::error::Error;

/// `ameoba reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Output directory for the CSVs, plots and REPORT.md.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Directory of the bundled sweeps.
    #[arg(long, value_name = "DIR", default_value = "scenes/sweeps")]
    pub sweeps: PathBuf,
    /// Leave out Table 2 (the optimiser over 48 cells; about 5 s on 2 cores).
    #[arg(long)]
    pub skip_table2: bool,
}

pub(crate) fn cmd_reproduce(args: &ReproduceArgs) -> Result<ExitCode, Error> {
    let t0 = std::time::Instant::now();
    let report = crate::analysis::report::reproduce(&args.sweeps, &args.out, !args.skip_table2)?;
    println!("{}", report.summary);
    println!(
        "wrote   {} ({:.1} s)",
        args.out.join("REPORT.md").display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}
