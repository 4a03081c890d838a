//! Names the commit the binary is built from, for `ameoba --version`: the environment
//! variable `AMEOBA_COMMIT` (the short hash and date, and whether that is the release of
//! this version, its tag `vX.Y.Z`, or how many commits after it; `unknown commit` outside
//! a git checkout or without git), and `AMEOBA_COMMIT_HASH`, the full hash (empty without one), which
//! `ameoba init` pins CI files to. Runs again only when HEAD moves, so builds stay
//! incremental.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let commit = match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(hash) => {
            // HEAD, the branch it points to and packed refs decide which commit it is.
            if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
                println!("cargo:rerun-if-changed={dir}/HEAD");
                println!("cargo:rerun-if-changed={dir}/packed-refs");
                if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
                    println!("cargo:rerun-if-changed={dir}/{r}");
                }
            }
            let date = git(&["show", "-s", "--format=%cs", "HEAD"]).unwrap_or_default();
            let at = if date.is_empty() {
                format!("commit {hash}")
            } else {
                format!("commit {hash}, {date}")
            };
            // Released or not: HEAD against the tag of this version (`v0.1.0`).
            let version = std::env::var("CARGO_PKG_VERSION").unwrap_or_default();
            let tag = format!("v{version}");
            let status = match git(&["rev-list", "--count", &format!("{tag}..HEAD")]) {
                Some(n) if n == "0" => "released".to_string(),
                Some(n) => format!("unreleased: {n} commits after {tag}"),
                None => format!("release unknown: no tag {tag} in this checkout"),
            };
            if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
                println!("cargo:rerun-if-changed={dir}/refs/tags");
            }
            format!("{at}; {status}")
        }
        None => "unknown commit".to_string(),
    };
    println!("cargo:rustc-env=AMEOBA_COMMIT={commit}");
    let full = git(&["rev-parse", "HEAD"]).unwrap_or_default();
    println!("cargo:rustc-env=AMEOBA_COMMIT_HASH={full}");
}
