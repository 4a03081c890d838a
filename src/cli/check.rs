//! `ameoba check`: run scenes and judge their `[expect]` tables.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::error::{Error, InputError};
use crate::run::run_scene;

/// `ameoba check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Scene files or directories (every `*.toml` below them).
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
}

fn scene_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, InputError> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)?
            .map(|e| e.map(|e| e.path()))
            .collect::<Result<_, _>>()?;
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out)?;
            } else if p.extension().is_some_and(|e| e == "toml") {
                out.push(p);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            walk(p, &mut out).map_err(|e| InputError::Io {
                path: p.clone(),
                message: format!("cannot list: {e}"),
            })?;
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

pub(crate) fn cmd_check(args: &CheckArgs) -> Result<ExitCode, Error> {
    let files = scene_files(&args.paths)?;
    let (mut passed, mut failed, mut bad) = (0, 0, 0);
    for f in &files {
        match run_scene(f, &[]) {
            Err(e) => {
                bad += 1;
                println!("ERROR {}: {e}", f.display());
            }
            Ok(o) => {
                let fails: Vec<&crate::measure::summary::ExpectResult> =
                    o.summary.expectations.iter().filter(|e| !e.ok).collect();
                if let Some(fault) = &o.fault {
                    failed += 1;
                    println!("FAIL  {}: {fault}", f.display());
                } else if fails.is_empty() {
                    passed += 1;
                    println!("ok    {} ({} expectations)", f.display(), o.summary.expectations.len());
                } else {
                    failed += 1;
                    for e in fails {
                        println!(
                            "FAIL  {}: expect.{} = {}, expected {}",
                            f.display(),
                            e.field,
                            e.measured.as_deref().unwrap_or("n/a"),
                            e.expected
                        );
                    }
                }
            }
        }
    }
    println!(
        "{passed} passed, {failed} failed{}",
        if bad > 0 {
            format!(", {bad} with bad input")
        } else {
            String::new()
        }
    );
    Ok(ExitCode::from(if bad > 0 {
        2
    } else if failed > 0 {
        1
    } else {
        0
    }))
}
