//! `ameoba sweep` and `ameoba merge`: a parameter sweep to its CSV, and shards joined.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::batch::journal::run_sweep;
use crate::batch::sweep::{Row, Status, parse_shard};
use crate::error::{Error, InputError};
use crate::output::files::write_atomic;
use crate::spec::sweep::Sweep;

/// `ameoba sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The sweep file (TOML: base scene, axes, metrics).
    pub sweep: PathBuf,
    /// Output CSV [default: NAME.csv, or NAME.shard-I-of-N.csv with --shard].
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Run only the rows with index % N == I (0 <= I < N), for a cluster job array.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar (it is off anyway when stderr is not a terminal or CI is set).
    #[arg(long)]
    pub quiet: bool,
    /// Finish an interrupted sweep: keep the rows in `OUT.partial` and run only the
    /// missing ones (the CSV is then the same as an uninterrupted run's).
    #[arg(long)]
    pub resume: bool,
}

/// `ameoba merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The sweep file the shards came from.
    pub sweep: PathBuf,
    /// Shard CSVs, in any order.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Merged CSV.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

fn status_counts(rows: &[Row]) -> String {
    let c = |s: Status| rows.iter().filter(|r| r.status == s).count();
    format!(
        "{} runs: {} ok, {} collided, {} error",
        rows.len(),
        c(Status::Ok),
        c(Status::Collided),
        c(Status::Error)
    )
}

pub(crate) fn cmd_sweep(args: &SweepArgs) -> Result<ExitCode, Error> {
    let sweep = Sweep::load(&args.sweep)?;
    let shard = match &args.shard {
        Some(s) => parse_shard(s)?,
        None => (0, 1),
    };
    let out = args.out.clone().unwrap_or_else(|| match &args.shard {
        Some(_) => PathBuf::from(format!("{}.shard-{}-of-{}.csv", sweep.name, shard.0, shard.1)),
        None => PathBuf::from(format!("{}.csv", sweep.name)),
    });
    let t0 = std::time::Instant::now();
    let rows = run_sweep(&sweep, shard, &out, args.threads, args.quiet, args.resume)?;
    println!(
        "sweep   {} ({} of {} grid points{}): {} in {:.1} s",
        sweep.name,
        rows.len(),
        sweep.len(),
        args.shard
            .as_ref()
            .map_or(String::new(), |_| format!(", shard {}/{}", shard.0, shard.1)),
        status_counts(&rows),
        t0.elapsed().as_secs_f64()
    );
    for r in rows.iter().filter(|r| r.status == Status::Error).take(5) {
        eprintln!("run {} ({}): {}", r.index, r.values.join(", "), r.error);
    }
    println!("wrote   {}", out.display());
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn cmd_merge(args: &MergeArgs) -> Result<ExitCode, Error> {
    let sweep = Sweep::load(&args.sweep)?;
    let mut shards = Vec::new();
    for p in &args.shards {
        let text = crate::spec::source::read_input(p).map_err(|e| InputError::Io {
            path: p.clone(),
            message: format!("cannot read shard: {e}"),
        })?;
        shards.push((p.clone(), text));
    }
    let merged = crate::batch::sweep::merge(&sweep, &shards)?;
    write_atomic(&args.out, |w| w.write_all(merged.as_bytes()))?;
    println!(
        "merge   {} shards, {} runs of {} -> {}",
        shards.len(),
        sweep.len(),
        sweep.name,
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
