//! `ameoba init`'s scaffold: a folder of regression checks for a user's own repository,
//! with CI files for GitHub Actions and GitLab CI that install a pinned ameoba (cached by
//! the pin), run `ameoba check`, publish the JUnit report and keep the failing scenes'
//! recordings. The templates are `assets/init/`; the first check is the corridor-turn
//! guide's (docs/guides/corridor-turn/corner-check.toml).

use std::path::{Path, PathBuf};

use crate::error::InputError;

/// The command both CI files run, from the scaffold's root.
pub const CHECK: &str = ".ameoba/bin/ameoba check scenes/regression --junit report.xml --json report.json --rrd-dir recordings --timeout-s 600";

/// Where ameoba is installed from in CI, and at which commit.
#[derive(Clone, Debug)]
pub struct Pin {
    /// A git URL `cargo install --git` accepts.
    pub git: String,
    /// The commit (or tag) `--rev` names.
    pub rev: String,
    /// The Rust toolchain CI installs: the crate's minimum supported version.
    pub rust: String,
}

/// The files of the scaffold, as (path relative to its root, contents).
pub fn files(pin: &Pin) -> Vec<(PathBuf, String)> {
    let fill = |t: &str| {
        t.replace("@AMEOBA_GIT@", &pin.git)
            .replace("@AMEOBA_REV@", &pin.rev)
            .replace("@RUST_VERSION@", &pin.rust)
            .replace("@CHECK@", CHECK)
    };
    let check = include_str!("../../docs/guides/corridor-turn/corner-check.toml");
    // The guide's file names the repository's schema; the scaffold carries its own.
    let check = match check.split_once('\n') {
        Some((first, rest)) if first.starts_with("#:schema") => {
            format!("#:schema ../../schemas/scene.schema.json\n{rest}")
        }
        _ => check.to_owned(),
    };
    vec![
        (PathBuf::from("scenes/regression/corner-turn.toml"), check),
        (
            PathBuf::from("schemas/scene.schema.json"),
            crate::spec::schema::schema_text("scene").unwrap_or_default(),
        ),
        (
            PathBuf::from(".github/workflows/ameoba-check.yml"),
            fill(include_str!("../../assets/init/github-actions.yml")),
        ),
        (
            PathBuf::from(".gitlab-ci.yml"),
            fill(include_str!("../../assets/init/gitlab-ci.yml")),
        ),
        (
            PathBuf::from("README.md"),
            include_str!("../../assets/init/README.md").to_owned(),
        ),
    ]
}

/// Writes the scaffold into `dir`, which must be empty or not exist yet (nothing is
/// overwritten). Returns the paths written.
pub fn write(dir: &Path, pin: &Pin) -> Result<Vec<PathBuf>, InputError> {
    let io = |path: &Path, message: String| InputError::Io {
        path: path.to_owned(),
        message,
    };
    match std::fs::read_dir(dir) {
        Ok(mut entries) => {
            if entries.next().is_some() {
                return Err(io(
                    dir,
                    "is not empty: `ameoba init` writes only into an empty or new folder".into(),
                ));
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotADirectory => {
            return Err(io(dir, "is a file, not a folder".into()));
        }
        Err(e) => return Err(io(dir, format!("cannot read: {e}"))),
    }
    let mut written = Vec::new();
    for (rel, text) in files(pin) {
        let path = dir.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|e| io(parent, format!("cannot create: {e}")))?;
        }
        crate::output::files::write_atomic(&path, |w| w.write_all(text.as_bytes()))?;
        written.push(path);
    }
    Ok(written)
}
