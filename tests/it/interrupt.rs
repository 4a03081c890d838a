//! Interruption: SIGINT/SIGTERM stop a run at a step boundary, keep what is complete and
//! say so; an interrupted sweep finishes with `--resume` into the same CSV as an
//! uninterrupted run.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{ameoba, temp_dir};

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_ameoba"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot start the ameoba binary")
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "cannot send {sig}");
}

/// Waits until `cond` holds (polling), at most 60 s.
fn wait_for(what: &str, cond: impl Fn() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(t0.elapsed() < Duration::from_secs(60), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn an_interrupted_run_keeps_a_partial_summary_and_recording() {
    let d = temp_dir("int-run");
    let (out, rrd) = (d.join("out"), d.join("run.rrd"));
    // 2000 simulated seconds: far longer than the test waits.
    let child = spawn(&[
        "run",
        "scenes/prototype-turn-half-pi.toml",
        "--set",
        "sim.duration_s=2000",
        "--out",
        out.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
        "--json",
    ]);
    // The recording's temporary file appears once the run has started.
    wait_for("the run to start", || {
        std::fs::read_dir(&d).is_ok_and(|r| r.count() > 0)
    });
    std::thread::sleep(Duration::from_millis(300));
    signal(&child, "-INT");
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted by a signal at step"), "{err}");
    // The summary on stdout and in the output directory says partial and why.
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(printed, written);
    assert_eq!(written.pointer("/sim/partial").and_then(|v| v.as_bool()), Some(true));
    let steps = written.pointer("/sim/steps").and_then(|v| v.as_u64()).unwrap();
    assert!(steps > 0 && steps < 2_000_000, "stopped mid-run at step {steps}");
    assert!(
        written
            .pointer("/sim/error")
            .and_then(|v| v.as_str())
            .unwrap()
            .contains("interrupted")
    );
    // The trajectory ends at the step it stopped at.
    let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let last_t: f64 = traj.lines().last().unwrap().split(',').next().unwrap().parse().unwrap();
    assert!(
        (last_t - steps as f64 * 5e-3).abs() < 1e-6,
        "last sample {last_t} s, {steps} steps"
    );
    // The recording is there under its name, decodes, and is marked partial; no
    // temporary files are left.
    let status = crate::record::status_text(&rrd);
    assert!(status.starts_with("partial: interrupted by a signal"), "{status}");
    assert!(crate::record::decode(&rrd).rows["/plots/speed/link"] > 10);
    let names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains("tmp")), "{names:?}");
}

fn sweep_file(dir: &Path) -> std::path::PathBuf {
    let base = std::fs::canonicalize("scenes/sweeps/base-steady-turn.toml").unwrap();
    let text = format!(
        "name = \"resume\"\nbase = \"{}\"\nmetrics = [\"turn.radius_m\", \"energy.electrical_j\"]\ntrajectories = true\n\
         [set]\n\"sim.duration_s\" = 4.0\n\"measure.fit_from_s\" = 2.0\n\"robot.preset\" = \"prototype\"\n\
         [[axis]]\nfield = \"ground.model\"\nvalues = [\"patch\", \"lumped\"]\n\
         [[axis]]\nfield = \"control.beta\"\nrange = {{ from = \"0.1pi\", to = \"0.9pi\", count = 12 }}\n",
        base.display()
    );
    let p = dir.join("resume.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn an_interrupted_sweep_resumes_to_the_same_csv() {
    let d = temp_dir("int-sweep");
    let s = sweep_file(&d);
    let s = s.to_str().unwrap();
    let (full, part) = (d.join("full.csv"), d.join("part.csv"));
    let journal = d.join("part.csv.partial");
    let o = ameoba(&["sweep", s, "--quiet", "--out", full.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));

    let child = spawn(&["sweep", s, "--quiet", "--out", part.to_str().unwrap()]);
    // Header plus at least four rows in the journal, then SIGTERM.
    wait_for("four finished rows", || {
        std::fs::read_to_string(&journal).is_ok_and(|t| t.lines().count() >= 5)
    });
    signal(&child, "-TERM");
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("--resume") && err.contains("rows complete"), "{err}");
    assert!(!part.exists(), "no CSV under the final name after an interruption");
    let kept = std::fs::read_to_string(&journal).unwrap().lines().count() - 1;
    assert!(kept >= 4 && kept < 24, "{kept} rows kept");

    let o = ameoba(&["sweep", s, "--quiet", "--out", part.to_str().unwrap(), "--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains(&format!("resume  {kept} of 24 rows")), "{err}");
    assert_eq!(
        std::fs::read(&full).unwrap(),
        std::fs::read(&part).unwrap(),
        "resumed CSV differs"
    );
    assert!(!journal.exists(), "the journal is removed once the CSV is complete");
    // Every trajectory is there, the same as the uninterrupted run's.
    for i in 0..24 {
        let name = format!("run-{i:05}.csv");
        let a = std::fs::read(d.join("full-trajectories").join(&name)).unwrap();
        let b = std::fs::read(d.join("part-trajectories").join(&name)).unwrap();
        assert_eq!(a, b, "{name}");
    }
}

#[test]
fn a_journal_of_another_sweep_is_refused() {
    let d = temp_dir("int-foreign");
    let s = sweep_file(&d);
    let part = d.join("part.csv");
    std::fs::write(d.join("part.csv.partial"), "run,something,else\n").unwrap();
    let o = ameoba(&[
        "sweep",
        s.to_str().unwrap(),
        "--quiet",
        "--out",
        part.to_str().unwrap(),
        "--resume",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("part.csv.partial") && err.contains("header differs"),
        "{err}"
    );
    assert!(!part.exists());
}
