//! The sweep, merge, plot and reproduce subcommands.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::error::{Error, InputError};
use crate::output::write_atomic;
use crate::plot::{Figure, Legend, Mark, Series};
use crate::sweep::{Row, Status, Sweep, csv_records, csv_text, parse_shard, split_csv_line};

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

/// `ameoba plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// A sweep CSV.
    pub csv: PathBuf,
    /// Column for the x axis.
    #[arg(long)]
    pub x: String,
    /// Column(s) for the y axis (repeat for several).
    #[arg(long, required = true)]
    pub y: Vec<String>,
    /// Column whose values split the rows into series.
    #[arg(long)]
    pub group: Option<String>,
    /// Divide x by pi (angles shown in units of pi).
    #[arg(long)]
    pub x_in_pi: bool,
    /// Axis labels [default: the column names].
    #[arg(long)]
    pub x_label: Option<String>,
    /// Y axis label.
    #[arg(long)]
    pub y_label: Option<String>,
    /// Title [default: the CSV's file name].
    #[arg(long)]
    pub title: Option<String>,
    /// Output file, `.png` or `.svg`.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `ameoba accuracy`.
#[derive(Debug, clap::Args)]
pub struct AccuracyArgs {
    /// Ground model.
    #[arg(long, default_value = "patch")]
    pub ground: String,
    /// Time steps to try (ms).
    #[arg(long, default_value = "0.5,1,2,4")]
    pub dts_ms: String,
    /// rapier substeps (sim.solver_iterations) to try.
    #[arg(long, default_value = "1,2,4")]
    pub substeps: String,
    /// PGS iterations per substep (sim.pgs_iterations) to try.
    #[arg(long, default_value = "1")]
    pub pgs: String,
}

/// `ameoba reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Output directory for the CSVs, plots and REPORT.md.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Directory of the bundled sweeps.
    #[arg(long, value_name = "DIR", default_value = "scenes/sweeps")]
    pub sweeps: PathBuf,
    /// Leave out Table 2 (the optimiser over 48 cells, minutes).
    #[arg(long)]
    pub skip_table2: bool,
}

fn bad(flag: &str, message: String) -> InputError {
    InputError::Cli {
        flag: flag.into(),
        message,
    }
}

/// A progress bar on stderr, hidden when stderr is not a terminal, `CI` is set, or
/// `quiet`.
pub fn progress_bar(len: usize, quiet: bool, what: &str) -> indicatif::ProgressBar {
    let visible = !quiet && std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
    if !visible {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(len as u64);
    let style = indicatif::ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} runs, {elapsed} (eta {eta})")
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> ");
    pb.set_style(style);
    pb.set_prefix(what.to_owned());
    pb
}

fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T, InputError> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(bad("--threads", "0: allowed 1 or more".into())),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| bad("--threads", format!("cannot start {n} threads: {e}")))?;
            Ok(pool.install(f))
        }
    }
}

/// The journal of a sweep written to `out`: `<out>.partial`. Its first line is the
/// sweep's CSV header; then one JSON object per finished row, appended as rows finish,
/// so that an interrupted sweep can be finished with `--resume`. It is removed once the
/// CSV is complete.
pub fn journal_path(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map_or("sweep.csv".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{name}.partial"))
}

/// Reads a journal: the rows it holds, keyed by run index. A last line cut short by a
/// hard kill is ignored; a journal of another sweep is an error.
fn read_journal(sweep: &Sweep, path: &Path) -> Result<BTreeMap<usize, Row>, InputError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(BTreeMap::new()),
        Err(e) => {
            return Err(InputError::Io {
                path: path.to_owned(),
                message: format!("cannot read the journal of the interrupted sweep: {e}"),
            });
        }
    };
    let mut lines = text.split_inclusive('\n');
    let header = lines.next().unwrap_or("").trim_end_matches('\n');
    if header != sweep.header() {
        return Err(InputError::Io {
            path: path.to_owned(),
            message: format!(
                "this journal is not of sweep `{}` as it is now (its header differs); delete it, or run without --resume",
                sweep.name
            ),
        });
    }
    let mut rows = BTreeMap::new();
    for line in lines.filter(|l| l.ends_with('\n')) {
        let Ok(row) = serde_json::from_str::<Row>(line.trim_end()) else {
            continue;
        };
        if row.index < sweep.len() && row.values == sweep.point(row.index) {
            rows.insert(row.index, row);
        }
    }
    Ok(rows)
}

fn io_err(path: &Path, what: &str) -> impl Fn(std::io::Error) -> InputError {
    let path = path.to_owned();
    let what = what.to_owned();
    move |e| InputError::Io {
        path: path.clone(),
        message: format!("cannot write {what}: {e}"),
    }
}

/// Runs a sweep (or a shard of it) and writes its CSV (and trajectories). Finished rows
/// go to the journal (`journal_path`) as they finish; on SIGINT/SIGTERM the runs in
/// flight stop at a step boundary and the result is `Err(Interrupted)` with the CSV
/// unwritten and the journal kept. With `resume`, the rows of an earlier journal are
/// kept and only the missing ones run; the CSV is then the same as an uninterrupted
/// run's.
pub fn run_sweep(
    sweep: &Sweep,
    shard: (usize, usize),
    out: &Path,
    threads: Option<usize>,
    quiet: bool,
    resume: bool,
) -> Result<Vec<Row>, Error> {
    use std::io::Write as _;
    if threads == Some(0) {
        return Err(bad("--threads", "0: allowed 1 or more".into()).into());
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| InputError::Io {
            path: dir.to_owned(),
            message: format!("cannot create output directory: {e}"),
        })?;
    }
    let journal = journal_path(out);
    let mut done = if resume {
        read_journal(sweep, &journal)?
    } else {
        BTreeMap::new()
    };
    let wanted: Vec<usize> = (0..sweep.len()).filter(|i| i % shard.1 == shard.0).collect();
    done.retain(|i, _| i % shard.1 == shard.0);
    let todo: Vec<usize> = wanted.iter().copied().filter(|i| !done.contains_key(i)).collect();
    if resume && !done.is_empty() {
        eprintln!(
            "resume  {} of {} rows from {}; running the other {}",
            done.len(),
            wanted.len(),
            journal.display(),
            todo.len()
        );
    }
    let traj_dir = trajectory_dir(out);
    if sweep.trajectories {
        std::fs::create_dir_all(&traj_dir).map_err(|e| InputError::Io {
            path: traj_dir.clone(),
            message: format!("cannot create trajectory directory: {e}"),
        })?;
    }
    // The journal starts with the header and the rows kept; new rows are appended.
    let mut text = sweep.header();
    text.push('\n');
    for r in done.values() {
        text.push_str(&serde_json::to_string(r).unwrap_or_default());
        text.push('\n');
    }
    write_atomic(&journal, |w| w.write_all(text.as_bytes()))?;
    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(&journal)
        .map_err(io_err(&journal, "the sweep journal"))?;
    let file = std::sync::Mutex::new(file);
    let failure: std::sync::Mutex<Option<InputError>> = std::sync::Mutex::new(None);
    let pb = progress_bar(wanted.len(), quiet, &sweep.name);
    pb.inc(done.len() as u64);
    let on_done = |r: &Row| {
        if r.interrupted {
            return;
        }
        let result = (|| {
            if let Some(t) = &r.trajectory {
                write_atomic(&traj_dir.join(format!("run-{:05}.csv", r.index)), |w| w.write_all(t))?;
            }
            let mut line = serde_json::to_string(r).unwrap_or_default();
            line.push('\n');
            let mut f = file.lock().unwrap_or_else(|p| p.into_inner());
            f.write_all(line.as_bytes())
                .and_then(|_| f.flush())
                .map_err(io_err(&journal, "the sweep journal"))
        })();
        if let Err(e) = result {
            failure.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert(e);
            crate::interrupt::request();
        }
        pb.inc(1);
    };
    let new_rows = with_threads(threads, || sweep.run_indices(&todo, &on_done))?;
    pb.finish_and_clear();
    drop(file);
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e.into());
    }
    let complete = new_rows.iter().filter(|r| !r.interrupted).count() + done.len();
    if crate::interrupt::requested() || complete < wanted.len() {
        return Err(Error::Interrupted(format!(
            "sweep `{}`: {complete} of {} rows complete, kept in {}; run the same command with --resume to finish it",
            sweep.name,
            wanted.len(),
            journal.display()
        )));
    }
    for r in new_rows {
        done.insert(r.index, r);
    }
    let rows: Vec<Row> = done.into_values().collect();
    write_atomic(out, |w| w.write_all(csv_text(sweep, &rows).as_bytes()))?;
    let _ = std::fs::remove_file(&journal);
    Ok(rows)
}

/// Where the trajectories of the sweep written to `out` go: `<out stem>-trajectories/`.
pub fn trajectory_dir(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}-trajectories"))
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
        let text = std::fs::read_to_string(p).map_err(|e| InputError::Io {
            path: p.clone(),
            message: format!("cannot read shard: {e}"),
        })?;
        shards.push((p.clone(), text));
    }
    let merged = crate::sweep::merge(&sweep, &shards)?;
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

/// A parsed CSV: header and records.
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
    /// Where it came from.
    pub path: PathBuf,
}

impl Table {
    /// Reads a CSV file.
    pub fn read(path: &Path) -> Result<Table, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::Io {
            path: path.to_owned(),
            message: format!("cannot read CSV: {e}"),
        })?;
        let recs = csv_records(&text);
        let header = recs.first().map(|h| split_csv_line(h)).ok_or_else(|| InputError::Io {
            path: path.to_owned(),
            message: "empty CSV".into(),
        })?;
        let rows = recs[1..].iter().map(|r| split_csv_line(r)).collect();
        Ok(Table {
            header,
            rows,
            path: path.to_owned(),
        })
    }

    /// Index of a column, or an error listing the columns.
    pub fn col(&self, flag: &str, name: &str) -> Result<usize, InputError> {
        self.header.iter().position(|h| h == name).ok_or_else(|| {
            bad(
                flag,
                format!(
                    "no column `{name}` in {}; columns: {}",
                    self.path.display(),
                    self.header.join(", ")
                ),
            )
        })
    }

    /// Rows whose `status` column is `ok` (all rows if there is none).
    pub fn ok_rows(&self) -> Vec<&Vec<String>> {
        match self.header.iter().position(|h| h == "status") {
            Some(s) => self
                .rows
                .iter()
                .filter(|r| r.get(s).is_some_and(|v| v == "ok"))
                .collect(),
            None => self.rows.iter().collect(),
        }
    }
}

fn num(s: Option<&String>) -> f64 {
    s.and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN)
}

/// A number, or a pi multiple such as `2pi/3` (axis values as written in sweep files).
fn angle_or_num(s: Option<&String>) -> f64 {
    s.and_then(|v| crate::angle::parse_angle(v).ok()).unwrap_or(f64::NAN)
}

pub(crate) fn cmd_plot(args: &PlotArgs) -> Result<ExitCode, Error> {
    let t = Table::read(&args.csv)?;
    let xc = t.col("--x", &args.x)?;
    let ycs: Vec<usize> = args.y.iter().map(|y| t.col("--y", y)).collect::<Result<_, _>>()?;
    let gc = args.group.as_ref().map(|g| t.col("--group", g)).transpose()?;
    let rows = t.ok_rows();
    let skipped = t.rows.len() - rows.len();
    let scale = if args.x_in_pi { std::f64::consts::PI } else { 1.0 };
    let mut series: Vec<Series> = Vec::new();
    for (k, yc) in ycs.iter().enumerate() {
        let mut groups: Vec<String> = Vec::new();
        for r in &rows {
            let g = gc.and_then(|c| r.get(c).cloned()).unwrap_or_default();
            if !groups.contains(&g) {
                groups.push(g);
            }
        }
        for g in groups {
            let mut pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| gc.is_none_or(|c| r.get(c).is_some_and(|v| *v == g)))
                .map(|r| (angle_or_num(r.get(xc)) / scale, num(r.get(*yc))))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let name = match (g.is_empty(), ycs.len() > 1) {
                (true, _) => args.y[k].clone(),
                (false, false) => g.trim_matches('"').to_owned(),
                (false, true) => format!("{} ({})", args.y[k], g.trim_matches('"')),
            };
            series.push(Series {
                name,
                points: pts,
                mark: Mark::LinePoints,
                color: None,
            });
        }
    }
    let fig = Figure {
        title: args.title.clone().unwrap_or_else(|| {
            args.csv
                .file_name()
                .map_or(String::new(), |f| f.to_string_lossy().into_owned())
        }),
        x_label: args
            .x_label
            .clone()
            .unwrap_or_else(|| format!("{}{}", args.x, if args.x_in_pi { " / pi" } else { "" })),
        y_label: args.y_label.clone().unwrap_or_else(|| args.y.join(", ")),
        series,
        equal_aspect: false,
        y_range: None,
        legend: Legend::UpperLeft,
    };
    crate::plot::render(&fig, &args.out)?;
    println!(
        "plot    {} rows ({} not ok, left out) -> {}",
        rows.len(),
        skipped,
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn cmd_accuracy(args: &AccuracyArgs) -> Result<ExitCode, Error> {
    use crate::accuracy::{Settings, defaults, markdown, measure, reference};
    if !["patch", "lumped"].contains(&args.ground.as_str()) {
        return Err(bad("--ground", format!("`{}`: allowed patch, lumped", args.ground)).into());
    }
    let counts = |flag: &str, text: &str| -> Result<Vec<usize>, InputError> {
        crate::cli::parse_in(flag, text, (1.0, 64.0), true).map(|v| v.iter().map(|x| x.round() as usize).collect())
    };
    let dts = crate::cli::parse_in("--dts-ms", &args.dts_ms, (0.01, 20.0), true)?;
    let (subs, pgs) = (counts("--substeps", &args.substeps)?, counts("--pgs", &args.pgs)?);
    let t0 = std::time::Instant::now();
    let r = reference(&args.ground)?;
    let ref_s = t0.elapsed().as_secs_f64();
    let mut rows = Vec::new();
    for dt in &dts {
        for s in &subs {
            for p in &pgs {
                rows.push(measure(
                    Settings {
                        dt_s: dt * 1e-3,
                        substeps: *s,
                        pgs: *p,
                    },
                    &r,
                    &args.ground,
                ));
            }
        }
    }
    println!(
        "Fig. 7 points (paper-sim, v_t = 1 m/s, beta = 0 .. 0.9pi, ground {}), steady radius against the \
         0.25 ms / 4 substeps reference ({ref_s:.1} s); cost on one thread, fastest of three passes:\n",
        args.ground
    );
    print!("{}", markdown(&rows, defaults()));
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn cmd_reproduce(args: &ReproduceArgs) -> Result<ExitCode, Error> {
    let t0 = std::time::Instant::now();
    let report = crate::report::reproduce(&args.sweeps, &args.out, !args.skip_table2)?;
    println!("{}", report.summary);
    println!(
        "wrote   {} ({:.1} s)",
        args.out.join("REPORT.md").display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}
