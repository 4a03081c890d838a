//! `ameoba design`: a design study's Pareto front of robot geometries, every candidate
//! judged by simulation; `ameoba design merge`: the shards of a sampled study joined.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::analysis::design::evaluate::Cache;
use crate::analysis::design::outputs::{base_place, write};
use crate::analysis::design::run::{Plan, StudyResult, run, run_sample};
use crate::analysis::design::sample::Shard;
use crate::analysis::design::study::Study;
use crate::error::{Error, InputError};

/// `ameoba design`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct DesignArgs {
    /// Join the shards of a sampled study.
    #[command(subcommand)]
    pub merge: Option<DesignCommand>,
    /// Design study file (TOML, docs/DESIGN.md).
    #[arg(required = true)]
    pub study: Option<PathBuf>,
    /// Output directory: front.csv, evaluations.csv, hypervolume.csv, robots/, design.md,
    /// and the evaluation cache (cache.jsonl) a rerun or an interrupted run reuses.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
    /// Instead of the evolutionary search, evaluate the first N points of the study's
    /// Sobol sequence (seeded by its search seed) over the variables' box.
    #[arg(long, value_name = "N")]
    pub sample: Option<usize>,
    /// With --sample: evaluate only the points with index % N == I (0 <= I < N), for a
    /// cluster job array; `ameoba design merge` joins the shards' directories.
    #[arg(long, value_name = "I/N", requires = "sample")]
    pub shard: Option<String>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `ameoba design merge`.
#[derive(Debug, clap::Subcommand)]
pub enum DesignCommand {
    /// Join the output directories of a sampled study's shards into the outputs one
    /// unsharded `--sample` run writes (simulating nothing).
    Merge(MergeArgs),
}

/// `ameoba design merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The design study the shards ran.
    pub study: PathBuf,
    /// The shards' output directories, in any order.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output directory of the merged study.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// What a shard's directory records of the run that wrote it (`shard.json`).
#[derive(Debug, serde::Serialize, serde::Deserialize, PartialEq)]
struct ShardManifest {
    /// FNV-1a digest of the study file's text.
    study_digest: String,
    /// Points in the whole sample.
    sample: usize,
    /// This shard, from 0.
    shard: usize,
    /// Shards in all.
    shards: usize,
}

fn digest(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn study_text(path: &Path) -> Result<String, InputError> {
    crate::spec::source::read_input(path).map_err(|e| InputError::Io {
        path: path.to_owned(),
        message: format!("cannot read the design study: {e}"),
    })
}

fn create_dir(dir: &Path) -> Result<(), InputError> {
    std::fs::create_dir_all(dir).map_err(|e| InputError::Io {
        path: dir.to_owned(),
        message: format!("cannot create the output directory: {e}"),
    })
}

fn report(study: &Study, result: &StudyResult, cached: usize, files: Vec<PathBuf>) {
    let how = match result.plan {
        Plan::Search => String::new(),
        Plan::Sample { points, shard } if shard.count == 1 => format!(" (a sample of {points})"),
        Plan::Sample { points, shard } => format!(" (shard {shard} of a sample of {points}: a partial front)"),
    };
    println!(
        "design  {}{how}: {} designs evaluated in {:.1} s ({} answers simulated, {} were cached); front of {}",
        study.name,
        result.evaluated.len(),
        result.wall_s,
        result.simulated,
        cached,
        result.front.len()
    );
    println!("{}", base_place(study, result));
    for f in files {
        println!("wrote   {}", f.display());
    }
}

/// What a design run gives: the study, its result, how many answers were cached
/// before, and the files written.
pub struct DesignRun {
    /// The study.
    pub study: Study,
    /// Its result.
    pub result: StudyResult,
    /// Answers the cache held before the run.
    pub cached: usize,
    /// The files written.
    pub files: Vec<PathBuf>,
}

/// A study run and its outputs written to `--out` (not a merge), as the command does.
pub fn design_run(args: &DesignArgs) -> Result<DesignRun, Error> {
    let (Some(path), Some(out)) = (&args.study, &args.out) else {
        return Err(InputError::Cli {
            flag: "design".into(),
            message: "give a design study and --out DIR".into(),
        }
        .into());
    };
    let study = crate::analysis::design::study::load(path)?;
    let shard = match &args.shard {
        Some(s) => {
            let (index, count) = crate::batch::sweep::parse_shard(s)?;
            Shard { index, count }
        }
        None => Shard::WHOLE,
    };
    if args.sample == Some(0) {
        return Err(InputError::Cli {
            flag: "--sample".into(),
            message: "0: allowed a whole number of points >= 1".into(),
        }
        .into());
    }
    create_dir(out)?;
    let cache = Cache::journal(&out.join("cache.jsonl"))?;
    let cached = cache.len();
    let pool = crate::batch::par::thread_pool(args.threads)?;
    let result = pool.install(|| match args.sample {
        Some(points) => run_sample(&study, &cache, points, shard),
        None => run(&study, &cache),
    })?;
    crate::interrupt::check(&out.display().to_string())?;
    let mut files = write(&study, &result, out)?;
    if let Some(points) = args.sample {
        let manifest = ShardManifest {
            study_digest: digest(&study_text(path)?),
            sample: points,
            shard: shard.index,
            shards: shard.count,
        };
        let p = out.join("shard.json");
        let text = serde_json::to_string_pretty(&manifest).unwrap_or_default();
        crate::output::files::write_atomic(&p, |w| w.write_all(text.as_bytes()))?;
        files.push(p);
    }
    Ok(DesignRun {
        study,
        result,
        cached,
        files,
    })
}

/// What the Python bindings return for a design run: the counts, the base robot's place
/// and the files written (their contents are what the command line writes).
pub fn design_json(args: &DesignArgs) -> Result<serde_json::Value, Error> {
    let r = design_run(args)?;
    Ok(serde_json::json!({
        "study": r.study.name,
        "evaluated": r.result.evaluated.len(),
        "simulated": r.result.simulated,
        "cached_before": r.cached,
        "front": r.result.front.len(),
        "base": base_place(&r.study, &r.result),
        "files": r.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
    }))
}

pub(crate) fn cmd_design(args: &DesignArgs) -> Result<ExitCode, Error> {
    if let Some(DesignCommand::Merge(m)) = &args.merge {
        return cmd_merge(m);
    }
    let r = design_run(args)?;
    report(&r.study, &r.result, r.cached, r.files);
    Ok(ExitCode::SUCCESS)
}

fn cmd_merge(args: &MergeArgs) -> Result<ExitCode, Error> {
    let study = crate::analysis::design::study::load(&args.study)?;
    let want = digest(&study_text(&args.study)?);
    let mut manifests: Vec<(PathBuf, ShardManifest)> = Vec::new();
    for dir in &args.shards {
        let p = dir.join("shard.json");
        let text = crate::spec::source::read_input(&p).map_err(|e| InputError::Io {
            path: p.clone(),
            message: format!(
                "cannot read the shard's manifest ({e}): is this the --out of `ameoba design --sample N --shard I/N`?"
            ),
        })?;
        let m: ShardManifest = serde_json::from_str(&text).map_err(|e| InputError::Io {
            path: p.clone(),
            message: format!("not a shard manifest: {e}"),
        })?;
        if m.study_digest != want {
            return Err(InputError::Io {
                path: p,
                message: format!("this shard ran a different study file than {}", args.study.display()),
            }
            .into());
        }
        manifests.push((p, m));
    }
    let (sample, shards) = (manifests[0].1.sample, manifests[0].1.shards);
    for (p, m) in &manifests {
        if (m.sample, m.shards) != (sample, shards) {
            return Err(InputError::Io {
                path: p.clone(),
                message: format!(
                    "shard of a sample of {} in {} shards; the first shard's is {sample} in {shards}",
                    m.sample, m.shards
                ),
            }
            .into());
        }
    }
    let mut have: Vec<usize> = manifests.iter().map(|(_, m)| m.shard).collect();
    have.sort_unstable();
    let missing: Vec<String> = (0..shards)
        .filter(|i| !have.contains(i))
        .map(|i| format!("{i}/{shards}"))
        .collect();
    if let Some(w) = have.windows(2).find(|w| w[0] == w[1]) {
        return Err(InputError::Cli {
            flag: "merge".into(),
            message: format!("shard {}/{shards} is given twice", w[0]),
        }
        .into());
    }
    if !missing.is_empty() {
        return Err(InputError::Cli {
            flag: "merge".into(),
            message: format!("missing shards: {}", missing.join(", ")),
        }
        .into());
    }
    create_dir(&args.out)?;
    let mut cache = Cache::journal(&args.out.join("cache.jsonl"))?;
    for dir in &args.shards {
        cache.import(&dir.join("cache.jsonl"))?;
    }
    cache.frozen = true;
    let cached = cache.len();
    let result = run_sample(&study, &cache, sample, Shard::WHOLE)?;
    let files = write(&study, &result, &args.out)?;
    report(&study, &result, cached, files);
    Ok(ExitCode::SUCCESS)
}
