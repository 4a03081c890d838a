//! `ameoba design`: a design study's Pareto front of robot geometries, every candidate
//! judged by simulation.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::error::{Error, InputError};

/// `ameoba design`.
#[derive(Debug, clap::Args)]
pub struct DesignArgs {
    /// Design study file (TOML, docs/DESIGN.md).
    pub study: PathBuf,
    /// Output directory: front.csv, evaluations.csv, hypervolume.csv, robots/, design.md,
    /// and the evaluation cache (cache.jsonl) a rerun or an interrupted run reuses.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
}

pub(crate) fn cmd_design(args: &DesignArgs) -> Result<ExitCode, Error> {
    let study = crate::analysis::design::study::load(&args.study)?;
    std::fs::create_dir_all(&args.out).map_err(|e| InputError::Io {
        path: args.out.clone(),
        message: format!("cannot create the output directory: {e}"),
    })?;
    let cache = crate::analysis::design::evaluate::Cache::journal(&args.out.join("cache.jsonl"))?;
    let cached = cache.len();
    let pool = crate::batch::par::thread_pool(args.threads)?;
    let result = pool.install(|| crate::analysis::design::run::run(&study, &cache))?;
    crate::interrupt::check(&args.out.display().to_string())?;
    let files = crate::analysis::design::run::write(&study, &result, &args.out)?;
    println!(
        "design  {}: {} designs evaluated in {:.1} s ({} answers simulated, {} were cached); front of {}",
        study.name,
        result.evaluated.len(),
        result.wall_s,
        result.simulated,
        cached,
        result.front.len()
    );
    println!("{}", crate::analysis::design::run::base_place(&study, &result));
    for f in files {
        println!("wrote   {}", f.display());
    }
    Ok(ExitCode::SUCCESS)
}
