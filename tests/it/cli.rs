//! `ameoba run`: outputs, JSON fields, exit codes.

use std::process::Command;

use crate::common::{ameoba, temp_dir};

#[test]
fn json_summary_has_the_documented_fields() {
    let out = ameoba(&[
        "run",
        "scenes/prototype-turn-half-pi.toml",
        "--json",
        "--set",
        "sim.duration_s=6",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object on stdout");
    for path in [
        "/turn/radius_m",
        "/turn/center_m",
        "/turn/omega_rad_s",
        "/turn/fit_residual_m",
        "/energy/track_work_j",
        "/energy/joint_work_j",
        "/energy/dissipated_j",
        "/energy/kinetic_delta_j",
        "/energy/identity_residual",
        "/sim/steps",
        "/sim/duration_s",
    ] {
        assert!(v.pointer(path).is_some_and(|x| !x.is_null()), "missing {path} in {v}");
    }
    // 6 s at the implicit integrator's default 5 ms.
    assert_eq!(v.pointer("/sim/steps").unwrap().as_u64(), Some(1200));
    assert_eq!(v.pointer("/sim/integrator").and_then(|x| x.as_str()), Some("implicit"));
    assert_eq!(
        v.pointer("/turn/center_m").unwrap().as_array().map(|a| a.len()),
        Some(2)
    );
}

#[test]
fn out_dir_gets_complete_files_and_no_temporaries() {
    let dir = temp_dir("out");
    let d = dir.join("run1");
    let out = ameoba(&["run", "scenes/prototype-straight.toml", "--out", d.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let mut names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["summary.json", "trajectory.csv"]);
    let csv = std::fs::read_to_string(d.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time_s");
    assert!(header.contains(&"link_x_m") && header.contains(&"module2_omega_rad_s") && header.contains(&"v1t_m_s"));
    // 5 s at the default 5 ms, a sample every 10 steps, plus the initial state.
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 101);
    assert!(rows.iter().all(|r| r.split(',').count() == header.len()));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary.pointer("/sim/partial").unwrap().as_bool(), Some(false));
}

#[test]
fn failed_expectation_exits_1() {
    let out = ameoba(&[
        "run",
        "scenes/prototype-turn-half-pi.toml",
        "--set",
        "expect.radius_m.value=2.0",
        "--set",
        "sim.duration_s=6",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("FAILED"));
}

#[test]
fn unwritable_out_dir_is_an_error_naming_the_path() {
    let dir = temp_dir("unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let target = file.join("sub");
    let out = ameoba(&[
        "run",
        "scenes/prototype-straight.toml",
        "--out",
        target.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains(target.to_str().unwrap()));
}

#[test]
fn every_bundled_scene_runs_and_meets_its_expectations() {
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let out = ameoba(&["run", path.to_str().unwrap()]);
            assert_eq!(
                out.status.code(),
                Some(0),
                "{}:\n{}{}",
                path.display(),
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
}

#[test]
fn steady_prints_the_solver_beside_the_simulation_and_refuses_unsteady_scenes() {
    // The bundled beta = pi/2 turn: the simulation's radius within 1e-3 of the solver's
    // (the radius test holds every figure point to that), and the text names both rows.
    let out = ameoba(&["steady", "scenes/prototype-turn-half-pi.toml", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rel = v["radius_rel"].as_f64().unwrap();
    let (r_solver, r_sim) = (
        v["solver"]["radius_m"].as_f64().unwrap(),
        v["sim_radius_m"].as_f64().unwrap(),
    );
    assert!((r_sim / r_solver - 1.0 - rel).abs() < 1e-12 && rel.abs() < 1e-3, "{v}");
    let text = ameoba(&["steady", "scenes/prototype-turn-half-pi.toml"]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("solver") && text.contains("simulation") && text.contains("sim/solver-1"),
        "{text}"
    );
    // docs/CLI.md quotes the first five lines of this output.
    let doc = std::fs::read_to_string("docs/CLI.md").unwrap();
    let quoted: String = text.lines().take(5).map(|l| format!("{l}\n")).collect();
    assert!(
        doc.contains(&quoted),
        "docs/CLI.md does not quote `ameoba steady`'s output:\n{quoted}"
    );
    // A schedule that folds inside the fit window has no steady state: exit 2, named.
    let out = ameoba(&[
        "steady",
        "scenes/prototype-fold-turn-unfold.toml",
        "--set",
        "measure.fit_from_s=0",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("prototype-fold-turn-unfold.toml") && err.contains("not constant over the fit window"),
        "{err}"
    );
}

#[test]
fn version_names_the_commit_it_was_built_from() {
    let out = ameoba(&["--version"]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        text.starts_with(&format!("ameoba {} (", env!("CARGO_PKG_VERSION"))),
        "{text}"
    );
    match Command::new("git").args(["rev-parse", "--short=12", "HEAD"]).output() {
        Ok(o) if o.status.success() => {
            let head = String::from_utf8_lossy(&o.stdout).trim().to_string();
            assert!(
                text.contains(&format!("commit {head}")),
                "`{text}` does not name HEAD {head}"
            );
            // Released or not, counted from the version's tag as git counts it.
            let tag = format!("v{}", env!("CARGO_PKG_VERSION"));
            let count = Command::new("git")
                .args(["rev-list", "--count", &format!("{tag}..HEAD")])
                .output()
                .unwrap();
            let n = String::from_utf8_lossy(&count.stdout).trim().to_string();
            let want = match (count.status.success(), n.as_str()) {
                (true, "0") => "released".to_string(),
                (true, n) => format!("unreleased: {n} commits after {tag}"),
                (false, _) => format!("release unknown: no tag {tag}"),
            };
            assert!(text.contains(&want), "`{text}` does not say `{want}`");
        }
        _ => assert!(text.contains("unknown commit"), "{text}"),
    }
}

#[test]
fn a_run_that_does_not_turn_prints_no_centre_drift() {
    // A straight run: a circle fitted to a near-line has its centre kilometres away, so
    // the drift between the window's halves means nothing and is not reported.
    let out = ameoba(&["run", "scenes/prototype-straight.toml"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("centre drift -)"), "{text}");
    let out = ameoba(&["run", "scenes/prototype-straight.toml", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["turn"]["center_drift_m"].is_null(), "{}", v["turn"]);
    // A steady turn still has it, and it is small.
    let out = ameoba(&["run", "scenes/prototype-turn-half-pi.toml", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["turn"]["center_drift_m"].as_f64().unwrap() < 1e-3, "{}", v["turn"]);
}

/// Output into a pipe whose reader has gone (`ameoba schema --out DIR | true`, whose
/// `wrote ...` lines are printed) ends the process by SIGPIPE, as Unix tools end, not by
/// a panic in the printing.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    use std::os::fd::FromRawFd;
    use std::os::unix::process::ExitStatusExt;
    let mut fds = [0; 2];
    // SAFETY: a fresh pipe; its read end closed at once, its write end handed to the child.
    let stdout = unsafe {
        assert_eq!(libc::pipe(fds.as_mut_ptr()), 0);
        libc::close(fds[0]);
        std::process::Stdio::from_raw_fd(fds[1])
    };
    let dir = std::env::temp_dir().join(format!("ameoba-pipe-{}", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_ameoba"))
        .args(["schema", "--out", dir.to_str().unwrap()])
        .stdout(stdout)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{:?}: {err}", out.status);
    let _ = std::fs::remove_dir_all(&dir);
}
