//! `ameoba timing --json FILE --name NAME -- ARGS...`: the wall time of an ameoba command,
//! the fastest of `--passes` runs, kept as an entry of a figures file with the command,
//! the machine and the date (`output::figures`), for the documents to quote.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::error::{Error, InputError};

/// `ameoba timing`.
#[derive(Debug, clap::Args)]
pub struct TimingArgs {
    /// The figures file (JSON) to keep the entry in; other entries are kept.
    #[arg(long, value_name = "FILE")]
    pub json: PathBuf,
    /// The entry's name.
    #[arg(long, value_name = "NAME")]
    pub name: String,
    /// Timed runs; the fastest counts.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub passes: u32,
    /// Also keep the size of this file, which the command writes, after the last run
    /// (`size_mb`, in 10^6 bytes), e.g. the recording of `run --rrd`.
    #[arg(long, value_name = "FILE")]
    pub size: Option<PathBuf>,
    /// Also keep the command's standard output, which must be one JSON object (a
    /// command's `--json` output), as `output`: the figures of what it computed, beside
    /// what it cost.
    #[arg(long)]
    pub output: bool,
    /// The ameoba command to time, after `--` (its output is discarded; it must succeed).
    #[arg(last = true, required = true, value_name = "ARGS")]
    pub args: Vec<String>,
}

pub(crate) fn cmd_timing(args: &TimingArgs) -> Result<ExitCode, Error> {
    let exe = std::env::current_exe().map_err(|e| InputError::Cli {
        flag: "timing".into(),
        message: format!("cannot find this executable: {e}"),
    })?;
    let command = format!("ameoba {}", args.args.join(" "));
    let mut walls = Vec::new();
    let mut stdout = Vec::new();
    for pass in 0..args.passes {
        crate::interrupt::check("the timing")?;
        let t = std::time::Instant::now();
        let out = std::process::Command::new(&exe)
            .args(&args.args)
            .output()
            .map_err(|e| InputError::Cli {
                flag: "ARGS".into(),
                message: format!("cannot run `{command}`: {e}"),
            })?;
        let wall = t.elapsed().as_secs_f64();
        if !out.status.success() {
            return Err(InputError::Cli {
                flag: "ARGS".into(),
                message: format!(
                    "`{command}` failed (pass {}, {}): {}",
                    pass + 1,
                    out.status,
                    String::from_utf8_lossy(&out.stderr).trim()
                ),
            }
            .into());
        }
        println!("pass {}  {wall:.2} s", pass + 1);
        walls.push(wall);
        stdout = out.stdout;
    }
    let fastest = walls.iter().copied().fold(f64::INFINITY, f64::min);
    let mut v = serde_json::Map::new();
    v.insert("wall_s".into(), fastest.into());
    v.insert("passes".into(), walls.into());
    if args.output {
        let parsed: serde_json::Value = serde_json::from_slice(&stdout)
            .ok()
            .filter(serde_json::Value::is_object)
            .ok_or_else(|| InputError::Cli {
                flag: "--output".into(),
                message: format!("`{command}` did not print one JSON object (give the command its `--json`)"),
            })?;
        v.insert("output".into(), parsed);
    }
    if let Some(file) = &args.size {
        let bytes = std::fs::metadata(file).map_err(|e| InputError::Cli {
            flag: "--size".into(),
            message: format!("`{command}` left no {}: {e}", file.display()),
        })?;
        v.insert("size_mb".into(), (bytes.len() as f64 / 1e6).into());
    }
    crate::output::figures::record(&args.json, &args.name, &command, v)?;
    println!(
        "timing  `{command}`: fastest of {} {fastest:.2} s -> {} `{}`",
        args.passes,
        args.json.display(),
        args.name
    );
    Ok(ExitCode::SUCCESS)
}
