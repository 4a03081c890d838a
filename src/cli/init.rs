//! `ameoba init DIR`: a folder of regression checks, with CI files, for a user's own
//! repository (`output::scaffold`; docs/guides/regression-tests.md).

use std::path::PathBuf;
use std::process::ExitCode;

use crate::error::Error;
use crate::output::scaffold::{Pin, write};

/// `ameoba init`.
#[derive(Debug, clap::Args)]
pub struct InitArgs {
    /// The folder to write (created; it must be empty or not exist).
    pub dir: PathBuf,
    /// The git repository CI installs ameoba from.
    #[arg(long, value_name = "URL", default_value = env!("CARGO_PKG_REPOSITORY"))]
    pub git: String,
    /// The commit (or tag) of that repository CI installs [default: the commit this binary
    /// was built from].
    #[arg(long, value_name = "REV")]
    pub rev: Option<String>,
}

pub(crate) fn cmd_init(args: &InitArgs) -> Result<ExitCode, Error> {
    let built_from = env!("AMEOBA_COMMIT_HASH");
    let rev = match (&args.rev, built_from) {
        (Some(r), _) => r.clone(),
        (None, "") => {
            return Err(super::bad(
                "--rev",
                "this binary was built outside a git checkout, so it cannot pin CI to its own commit: name the commit or tag to install".into(),
            )
            .into());
        }
        (None, hash) => hash.to_owned(),
    };
    if rev.trim().is_empty() || rev.contains(char::is_whitespace) {
        return Err(super::bad("--rev", format!("`{rev}`: a commit hash or tag, without spaces")).into());
    }
    let pin = Pin {
        git: args.git.clone(),
        rev,
        rust: env!("CARGO_PKG_RUST_VERSION").to_owned(),
    };
    for path in write(&args.dir, &pin)? {
        println!("wrote   {}", path.display());
    }
    let pinned = if args.rev.is_some() {
        "the commit given by --rev"
    } else {
        "the commit this ameoba was built from"
    };
    println!(
        "pinned  both CI files install ameoba at {pinned} (AMEOBA_REV), with Rust {}",
        pin.rust
    );
    println!("next    ameoba check {}", args.dir.join("scenes/regression").display());
    Ok(ExitCode::SUCCESS)
}
