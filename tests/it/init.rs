//! `ameoba init`: the scaffold's check passes when run exactly as its CI files run it, the
//! CI files pin ameoba to this build's commit, their caches are keyed by that pin (a
//! moved pin misses, an unchanged one hits), and they publish the report the check writes
//! and keep the recordings it writes.

use std::path::Path;
use std::process::Command;

use yaml_rust2::{Yaml, YamlLoader};

use crate::common::{ameoba, temp_dir};

fn yaml(path: &Path) -> Yaml {
    let text = std::fs::read_to_string(path).unwrap();
    YamlLoader::load_from_str(&text)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .remove(0)
}

/// A CI key template with its variables filled in as the CI system does: GitHub's
/// `${{ env.X }}` and `${{ runner.os }}`, GitLab's `$X`.
fn evaluate(key: &str, vars: &[(&str, &str)]) -> String {
    let mut out = key.replace("${{ runner.os }}", "Linux");
    for (k, v) in vars {
        out = out
            .replace(&format!("${{{{ env.{k} }}}}"), v)
            .replace(&format!("${k}"), v);
    }
    assert!(!out.contains('$'), "a variable of `{key}` is not filled: {out}");
    out
}

/// Runs one CI step's shell line in the scaffold, with `.ameoba/bin/ameoba` this build.
fn run_step(dir: &Path, line: &str) -> std::process::Output {
    std::fs::create_dir_all(dir.join(".ameoba/bin")).unwrap();
    let bin = dir.join(".ameoba/bin/ameoba");
    if !bin.exists() {
        std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_ameoba"), &bin).unwrap();
    }
    Command::new("sh")
        .args(["-c", line])
        .current_dir(dir)
        .env_remove("CI")
        .output()
        .unwrap()
}

#[test]
fn the_scaffold_passes_its_check_as_its_ci_files_run_it() {
    let root = temp_dir("init");
    let dir = root.join("my-checks");
    let out = ameoba(&["init", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let rev = env!("AMEOBA_COMMIT_HASH");

    // GitHub Actions.
    let gh = yaml(&dir.join(".github/workflows/ameoba-check.yml"));
    assert_eq!(
        gh["env"]["AMEOBA_REV"].as_str(),
        Some(rev),
        "not pinned to this build's commit"
    );
    assert_eq!(
        gh["env"]["RUST_TOOLCHAIN"].as_str(),
        Some(env!("CARGO_PKG_RUST_VERSION"))
    );
    let steps = gh["jobs"]["check"]["steps"].as_vec().unwrap();
    let step = |name: &str| {
        steps
            .iter()
            .find(|s| s["name"].as_str() == Some(name))
            .unwrap_or_else(|| panic!("no step `{name}`"))
    };
    let cache = step("Cache the ameoba binary");
    let key = cache["with"]["key"].as_str().unwrap();
    let with = |rev: &str| evaluate(key, &[("RUST_TOOLCHAIN", "1.95"), ("AMEOBA_REV", rev)]);
    assert_eq!(with(rev), with(rev), "the same pin must hit the cache");
    assert_ne!(
        with(rev),
        with("0000000000000000000000000000000000000000"),
        "a moved pin must miss it: {key}"
    );
    assert_ne!(
        with(rev),
        evaluate(key, &[("RUST_TOOLCHAIN", "1.96"), ("AMEOBA_REV", rev)]),
        "a new toolchain must miss it"
    );
    assert_eq!(cache["with"]["path"].as_str(), Some(".ameoba"));
    let install = step("Install ameoba");
    assert_eq!(install["if"].as_str(), Some("steps.cache.outputs.cache-hit != 'true'"));
    assert_eq!(cache["id"].as_str(), Some("cache"));
    assert!(
        install["run"]
            .as_str()
            .unwrap()
            .contains("--rev \"$AMEOBA_REV\" --root .ameoba")
    );
    let gh_check = step("Check")["run"].as_str().unwrap().to_owned();
    assert_eq!(
        step("Publish the JUnit report")["with"]["report_paths"].as_str(),
        Some("report.xml")
    );
    assert_eq!(step("Publish the JUnit report")["if"].as_str(), Some("always()"));
    let kept = step("Keep the report and the failing scenes' recordings")["with"]["path"]
        .as_str()
        .unwrap()
        .to_owned();

    // GitLab CI.
    let gl = yaml(&dir.join(".gitlab-ci.yml"));
    let job = &gl["ameoba-check"];
    assert_eq!(job["variables"]["AMEOBA_REV"].as_str(), Some(rev));
    let gl_key = job["cache"]["key"].as_str().unwrap();
    assert_ne!(
        evaluate(gl_key, &[("AMEOBA_REV", rev)]),
        evaluate(gl_key, &[("AMEOBA_REV", "v0.2.0")]),
        "{gl_key}"
    );
    let script: Vec<&str> = job["script"]
        .as_vec()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert!(
        script[0].starts_with("test -x .ameoba/bin/ameoba || cargo install --locked"),
        "{script:?}"
    );
    assert_eq!(script[1], gh_check, "the two CI files run different checks");
    assert_eq!(job["artifacts"]["reports"]["junit"].as_str(), Some("report.xml"));
    assert_eq!(job["artifacts"]["when"].as_str(), Some("always"));
    let gl_paths: Vec<&str> = job["artifacts"]["paths"]
        .as_vec()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();

    // docs/CI.md's job line is the same check (but for the thread count it shows).
    let doc = std::fs::read_to_string("docs/CI.md").unwrap();
    let job = doc
        .lines()
        .find_map(|l| l.strip_prefix("$ ameoba check scenes/regression"))
        .expect("CI.md's job line");
    assert_eq!(
        format!(
            ".ameoba/bin/ameoba check scenes/regression{}",
            job.replace(" --threads 2", "")
        ),
        gh_check,
        "docs/CI.md's job and the CI files run different checks"
    );

    // The check, run as CI runs it: it passes and writes what the files publish.
    let o = run_step(&dir, &gh_check);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}{}", String::from_utf8_lossy(&o.stderr));
    assert!(text.contains("1 passed, 0 failed"), "{text}");
    for written in ["report.xml", "report.json"] {
        assert!(dir.join(written).is_file(), "{written} not written");
        assert!(
            kept.contains(written) && gl_paths.contains(&written),
            "{written} is not kept"
        );
    }
    assert!(kept.contains("recordings/") && gl_paths.contains(&"recordings/"));
    assert!(gh_check.contains("--rrd-dir recordings"), "{gh_check}");

    // A failing scene added: the same line fails, and records it where CI keeps it.
    let failing = std::fs::read_to_string("docs/guides/failing/narrow-corridor-expected-clear.toml").unwrap();
    std::fs::write(
        dir.join("scenes/regression/narrow.toml"),
        failing.replace("../../../assets/", "../../schemas/"),
    )
    .unwrap();
    let o = run_step(&dir, &gh_check);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stdout));
    assert!(
        dir.join("recordings/narrow.rrd").is_file(),
        "the failure's recording is not where CI keeps it"
    );

    // Nothing is overwritten.
    let again = ameoba(&["init", dir.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(2), "{err}");
    assert!(err.contains("my-checks") && err.contains("not empty"), "{err}");
    let _ = std::fs::remove_dir_all(&root);
}
