//! Running a sweep to its CSV: finished rows journalled to `OUT.partial` as they finish,
//! so that an interrupted sweep resumes (`--resume`) to the CSV an uninterrupted run
//! writes; trajectories beside it; a progress bar on a terminal.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use crate::batch::csv::csv_text;
use crate::batch::sweep::Row;
use crate::error::{Error, InputError};
use crate::output::files::write_atomic;
use crate::spec::sweep::Sweep;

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
        n => Ok(crate::batch::par::thread_pool(n)?.install(f)),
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
    let text = match crate::spec::source::read_input(path) {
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
