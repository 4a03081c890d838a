//! `ameoba check` as a CI tool: reports CI systems read (JUnit against the vendored
//! Jenkins schema, JSON), exit codes, recordings of failures, no silent green, limits.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{ameoba, temp_dir};

/// A directory with a failing collision regression (the bundled narrow-corridor case with
/// its expectation flipped), a passing scene, and optionally a scene with bad input.
fn suite(tag: &str, bad: bool) -> PathBuf {
    let d = temp_dir(tag);
    let text = std::fs::read_to_string("scenes/regression/narrow-corridor-collides.toml")
        .unwrap()
        .replace("collision = true", "collision = false");
    std::fs::write(d.join("collides.toml"), text).unwrap();
    std::fs::copy("scenes/prototype-straight.toml", d.join("straight.toml")).unwrap();
    if bad {
        std::fs::write(
            d.join("bad.toml"),
            "name = \"bad\"\n[robot]\npreset = \"nope\"\n[control]\ntype = \"constant\"\nbeta = \"pi\"\nv_t_m_s = 1.0\n[expect]\nmax_identity_residual = 0.1\n",
        )
        .unwrap();
    }
    d
}

fn xmllint_validates(xml: &Path) -> Result<(), String> {
    let out = Command::new("xmllint")
        .args(["--noout", "--schema", "tests/data/junit/jenkins-junit.xsd"])
        .arg(xml)
        .output()
        .map_err(|e| format!("xmllint not found ({e}): install Debian's libxml2-utils (.ci/run does)"))
        .unwrap();
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).into_owned())
    }
}

#[test]
fn junit_report_of_a_failing_collision_regression_says_what_failed() {
    junit_of_a_failing_collision_regression(false);
}

/// The JUnit report of a suite with a failing collision regression, a passing scene and a
/// bad one; with `xsd`, validated against the Jenkins schema with xmllint, and a doctored
/// report shown to fail it.
fn junit_of_a_failing_collision_regression(xsd: bool) {
    let d = suite("junit", true);
    let (xml, json) = (d.join("report.xml"), d.join("report.json"));
    let out = ameoba(&[
        "check",
        d.to_str().unwrap(),
        "--junit",
        xml.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--quiet",
    ]);
    // Bad input outranks a failed expectation.
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stdout));
    // The terminal says it in the scene's terms: a boolean expected, a boolean got.
    let terminal = String::from_utf8_lossy(&out.stdout);
    assert!(
        terminal.contains(
            "expect.collision: expected false, got true: 3 contacts, the first at t = 2.405 s, link on left wall (decided at t = 2.405 s)"
        ),
        "{terminal}"
    );
    let report = std::fs::read_to_string(&xml).unwrap();
    eprintln!("{report}");
    if xsd {
        xmllint_validates(&xml).unwrap();
    }
    // One testcase per scene; the flipped collision is a failure with what was measured,
    // what was expected and when; the bad scene an error naming its field.
    assert_eq!(report.matches("<testcase ").count(), 3);
    assert!(report.contains("<testsuite name=\"ameoba check\" tests=\"3\" failures=\"1\" errors=\"1\""));
    assert!(
        report
            .contains("<failure type=\"expectation\" message=\"expect.collision: expected false, got true: 3 contacts, the first at t = 2.405 s, link on left wall\"")
    );
    assert!(
        report.contains("decided at: t = 2.4050 s"),
        "decided at the first contact"
    );
    assert!(report.contains("<error type=\"bad input\"") && report.contains("robot.preset"));
    if xsd {
        // The schema test can fail: a document breaking the Jenkins element order is refused.
        let broken = report.replacen("<failure", "<system-out>x</system-out><failure", 1);
        let b = d.join("broken.xml");
        std::fs::write(&b, broken).unwrap();
        assert!(
            xmllint_validates(&b).is_err(),
            "xmllint accepted a failure after system-out"
        );
    }
    // JSON: the same verdicts, machine-readable.
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let statuses: Vec<&str> = v["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["status"].as_str().unwrap())
        .collect();
    assert_eq!(statuses, ["bad_input", "failed", "passed"]);
    let e = &v["cases"][1]["expectations"][0];
    assert_eq!(
        (e["field"].as_str(), e["ok"].as_bool()),
        (Some("collision"), Some(false)),
        "{e}"
    );
}

#[test]
fn exit_codes_rank_bad_input_then_faults_then_failures() {
    let d = suite("exit", false);
    let code = |extra: &[&str]| {
        let mut args = vec!["check", d.to_str().unwrap(), "--quiet"];
        args.extend_from_slice(extra);
        ameoba(&args).status.code()
    };
    // A failure alone: 1.
    assert_eq!(code(&[]), Some(1));
    // A run stopped by a fault (here the wall-time limit; the compile step keeps scene
    // files clear of guard faults) outranks it: 3.
    std::fs::write(
        d.join("long.toml"),
        std::fs::read_to_string("scenes/prototype-turn-half-pi.toml")
            .unwrap()
            .replace("duration_s = 10.0", "duration_s = 100000.0"),
    )
    .unwrap();
    assert_eq!(code(&["--timeout-s", "0.3"]), Some(3));
    // Bad input outranks both: 2.
    std::fs::write(
        d.join("bad.toml"),
        "[robot]
preset = 3
",
    )
    .unwrap();
    assert_eq!(code(&["--timeout-s", "0.3"]), Some(2));
    // Passing scenes only: 0.
    let ok = temp_dir("exit-ok");
    std::fs::copy("scenes/prototype-straight.toml", ok.join("straight.toml")).unwrap();
    assert_eq!(
        ameoba(&["check", ok.to_str().unwrap(), "--quiet"]).status.code(),
        Some(0)
    );
}

#[test]
fn a_failing_scene_is_rerun_with_a_recording_that_logs_the_failed_expectation() {
    let d = suite("rrd", false);
    let rrd = d.join("rrd");
    let out = ameoba(&[
        "check",
        d.to_str().unwrap(),
        "--rrd-dir",
        rrd.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("recorded"), "{text}");
    // Only the failing scene is recorded, named after its file.
    let files: Vec<String> = std::fs::read_dir(&rrd)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(files, ["collides.rrd"]);
    let events = events(&rrd.join("collides.rrd"));
    eprintln!("{events:#?}");
    let failed = events
        .iter()
        .find(|(_, t)| {
            t.starts_with("FAILED: expect.collision: expected false, got true: 3 contacts, the first at t = 2.405 s")
        })
        .unwrap_or_else(|| panic!("the failed verdict is an event in the recording: {events:?}"));
    assert!(
        (failed.0 - 2.405).abs() < 1e-9,
        "logged at the first contact, t = {} s",
        failed.0
    );
    assert!(
        events.iter().any(|(_, t)| t.starts_with("met: expect.min_clearance_m")),
        "{events:?}"
    );
    // --rrd-all records the passing scene too.
    let all = d.join("all");
    let out = ameoba(&[
        "check",
        d.to_str().unwrap(),
        "--rrd-dir",
        all.to_str().unwrap(),
        "--rrd-all",
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read_dir(&all).unwrap().count(), 2);
}

/// The `events` text log of a recording: (sim_time in s, text) per row.
fn events(path: &Path) -> Vec<(f64, String)> {
    let component = ameoba::output::rr::TextLog::descriptor_text().component;
    let mut out = Vec::new();
    for chunk in crate::common::recording_chunks(path) {
        if chunk.entity_path().to_string() != "/events" {
            continue;
        }
        let times: Vec<i64> = chunk
            .timelines()
            .iter()
            .find(|(name, _)| name.as_str() == "sim_time")
            .map(|(_, col)| col.times_raw().to_vec())
            .unwrap_or_default();
        for (k, batch) in chunk
            .iter_component::<ameoba::output::rr::components::Text>(component)
            .enumerate()
        {
            for t in batch.iter() {
                out.push((
                    times.get(k).map_or(f64::NAN, |ns| *ns as f64 * 1e-9),
                    t.0.as_str().to_owned(),
                ));
            }
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// The JSON report with its wall times and thread count taken out.
fn masked(json: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("wall_s");
    v.as_object_mut().unwrap().remove("threads");
    for c in v["cases"].as_array_mut().unwrap() {
        c.as_object_mut().unwrap().remove("wall_s");
    }
    v
}

#[test]
fn the_bundled_scenes_give_the_same_report_on_one_and_two_threads() {
    let d = temp_dir("threads");
    let mut reports = Vec::new();
    for t in ["1", "2"] {
        let json = d.join(format!("t{t}.json"));
        let out = ameoba(&[
            "check",
            "scenes",
            "--threads",
            t,
            "--json",
            json.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stdout));
        reports.push(masked(&json));
    }
    assert_eq!(reports[0], reports[1]);
    let cases = reports[0]["cases"].as_array().unwrap();
    assert!(cases.len() >= 12, "{}", cases.len());
    // Sweep files, design studies and maps for `ameoba route` are recognised and skipped
    // with a note, not failed as bad scenes.
    let notes = reports[0]["not_scenes"].as_array().unwrap();
    assert_eq!(notes.len(), 17, "{notes:?}");
    assert!(
        notes
            .iter()
            .filter(|n| n[1].as_str().unwrap().contains("ameoba route"))
            .count()
            == 12,
        "{notes:?}"
    );
    assert!(
        notes.iter().any(|n| n[1].as_str().unwrap().contains("a design study")),
        "{notes:?}"
    );
}

#[test]
fn nothing_to_test_is_an_error_unless_allowed() {
    let empty = temp_dir("empty");
    let t0 = Instant::now();
    let out = ameoba(&["check", empty.to_str().unwrap()]);
    eprintln!("empty directory: exit {:?} in {:?}", out.status.code(), t0.elapsed());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("no scene found") && err.contains(empty.to_str().unwrap()),
        "{err}"
    );
    assert_eq!(
        ameoba(&["check", empty.to_str().unwrap(), "--allow-empty"])
            .status
            .code(),
        Some(0)
    );
    // Scenes, but none with an [expect] table.
    let out = ameoba(&["check", "scenes/sweeps"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("no scene in scenes/sweeps has an [expect] table"), "{err}");
    // A filter that matches nothing.
    let out = ameoba(&["check", "scenes", "--filter", "no-such-scene"]);
    assert_eq!(out.status.code(), Some(2));
    // A filter that matches one scene runs only it.
    let out = ameoba(&["check", "scenes", "--filter", "prototype-spin", "--quiet"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("1 passed, 0 failed, 0 skipped") && text.contains("(1 scenes"),
        "{text}"
    );
}

#[test]
fn a_scene_past_its_wall_time_limit_is_an_error_and_stops_promptly() {
    let d = temp_dir("timeout");
    std::fs::write(
        d.join("long.toml"),
        std::fs::read_to_string("scenes/prototype-turn-half-pi.toml")
            .unwrap()
            .replace("duration_s = 10.0", "duration_s = 100000.0"),
    )
    .unwrap();
    let xml = d.join("r.xml");
    let t0 = Instant::now();
    let out = ameoba(&[
        "check",
        d.to_str().unwrap(),
        "--timeout-s",
        "0.5",
        "--junit",
        xml.to_str().unwrap(),
        "--quiet",
    ]);
    let took = t0.elapsed();
    eprintln!("timeout 0.5 s: exit {:?} in {took:?}", out.status.code());
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stdout));
    assert!(took < Duration::from_secs(10), "{took:?}");
    let report = std::fs::read_to_string(&xml).unwrap();
    assert!(
        report.contains("<error type=\"timeout\"") && report.contains("0.5 s limit"),
        "{report}"
    );
}

#[test]
fn limits_fifo_dev_zero_threads_and_a_signal_during_set_up() {
    let d = temp_dir("limits");
    // A FIFO as a scene: refused at once, not waited on.
    let fifo = d.join("fifo.toml");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let t0 = Instant::now();
    let out = ameoba(&["run", fifo.to_str().unwrap()]);
    eprintln!("FIFO scene: exit {:?} in {:?}", out.status.code(), t0.elapsed());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("not a regular file"), "{err}");
    let out = ameoba(&["check", fifo.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    // /dev/zero as a robot file: refused, not read without end.
    let scene = d.join("zero.toml");
    std::fs::write(
        &scene,
        "[robot]\nfile = \"/dev/zero\"\n[control]\ntype = \"constant\"\nbeta = \"pi\"\nv_t_m_s = 1.0\n",
    )
    .unwrap();
    let t0 = Instant::now();
    let out = ameoba(&["run", scene.to_str().unwrap()]);
    eprintln!("/dev/zero robot: exit {:?} in {:?}", out.status.code(), t0.elapsed());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("robot.file") && err.contains("/dev/zero") && err.contains("not a regular file"),
        "{err}"
    );
    // An input file over the size limit.
    let big = d.join("big.toml");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len((64 << 20) + 1).unwrap();
    let out = ameoba(&["run", big.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("64 MiB"), "{err}");
    // --threads beyond the stated maximum.
    for cmd in [
        vec!["sweep", "scenes/sweeps/fig7.toml", "--out"],
        vec!["check", "scenes"],
    ] {
        let mut args = cmd.clone();
        let out_csv = d.join("x.csv");
        if cmd[0] == "sweep" {
            args.push(out_csv.to_str().unwrap());
        }
        args.extend(["--threads", "100000"]);
        let t0 = Instant::now();
        let out = ameoba(&args);
        eprintln!(
            "{} --threads 100000: exit {:?} in {:?}",
            cmd[0],
            out.status.code(),
            t0.elapsed()
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("--threads") && err.contains("allowed 1 to 256"), "{err}");
    }
    // SIGTERM during the set-up of a large sweep (a million grid points): the program ends
    // at once with 130, before any run.
    let sweep = d.join("big.toml");
    std::fs::write(
        &sweep,
        format!(
            "name = \"big\"\nbase = \"{}\"\nmetrics = [\"turn.radius_m\"]\n[[axis]]\nfield = \"control.v_t_m_s\"\nrange = {{ from = 0.1, to = 1.0, count = 1000 }}\n[[axis]]\nfield = \"control.beta\"\nrange = {{ from = 0.1, to = 3.0, count = 1000 }}\n",
            std::fs::canonicalize("scenes/sweeps/base-steady-turn.toml").unwrap().display()
        ),
    )
    .unwrap();
    let out_csv = d.join("big.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ameoba"))
        .args([
            "sweep",
            sweep.to_str().unwrap(),
            "--out",
            out_csv.to_str().unwrap(),
            "--quiet",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // 300 ms: the handler is installed, and the sweep is still setting up (compiling a
    // million grid points to order them by cost takes seconds).
    std::thread::sleep(Duration::from_millis(300));
    let t0 = Instant::now();
    assert!(
        Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "SIGTERM did not end the sweep");
        std::thread::sleep(Duration::from_millis(5));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    eprintln!(
        "SIGTERM during a 10^6-point sweep's set-up: exit {:?} after {:?}: {err}",
        status.code(),
        t0.elapsed()
    );
    assert_eq!(status.code(), Some(130));
    assert!(err.contains("before any simulation step"), "{err}");
    assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
    assert!(!out_csv.exists(), "no CSV passed off as complete");
}

#[test]
fn docs_ci_commands_run_as_written() {
    docs_ci_commands(false);
}

fn docs_ci_commands(xsd: bool) {
    // The `ameoba check` line of docs/CI.md's job, run here from an empty directory on
    // this repository's scenes/regression (the CI files' line, the same but for
    // `--threads`, runs in tests/it/init.rs).
    let doc = std::fs::read_to_string("docs/CI.md").unwrap();
    let regression = std::fs::canonicalize("scenes/regression").unwrap();
    let mut ran = 0;
    for line in doc.lines().filter(|l| l.contains("ameoba check scenes/regression")) {
        let cmd = &line[line.find("ameoba check").unwrap() + "ameoba ".len()..];
        let args: Vec<String> = cmd
            .split_whitespace()
            .map(|a| {
                if a == "scenes/regression" {
                    regression.display().to_string()
                } else {
                    a.to_owned()
                }
            })
            .collect();
        let d = temp_dir("ci-doc");
        let out = Command::new(env!("CARGO_BIN_EXE_ameoba"))
            .args(&args)
            .current_dir(&d)
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{line}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(d.join("report.xml").is_file(), "{line}");
        if xsd {
            xmllint_validates(&d.join("report.xml")).unwrap();
        }
        assert!(d.join("report.json").is_file(), "{line}");
        ran += 1;
    }
    assert_eq!(ran, 1, "the job's line");
}

#[test]
fn bless_sets_the_measured_values_in_place_and_prints_the_diff() {
    let d = temp_dir("bless");
    // Two stale expectations (the radius 3% off, the collision flipped), with comments
    // and formatting that must survive.
    // (The bundled radius is a design value, `fixed = true`; here it is a snapshot.)
    let turn = std::fs::read_to_string("scenes/prototype-turn-half-pi.toml")
        .unwrap()
        .replace(
            "value = 0.565341, rel_tol = 0.001, fixed = true",
            "value = 0.55, rel_tol = 0.001",
        );
    let collide = std::fs::read_to_string("scenes/regression/narrow-corridor-collides.toml")
        .unwrap()
        .replace("collision = true", "collision = false   # stale");
    std::fs::write(d.join("turn.toml"), &turn).unwrap();
    std::fs::write(d.join("collide.toml"), &collide).unwrap();
    // Without --bless nothing is written.
    let out = ameoba(&["check", d.to_str().unwrap(), "--quiet"]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read_to_string(d.join("turn.toml")).unwrap(), turn);
    // --bless: the stale radius gets the measured value, and only that line changes.
    let out = ameoba(&["check", d.to_str().unwrap(), "--bless", "--quiet"]);
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}");
    assert_eq!(out.status.code(), Some(0), "{text}");
    let after = std::fs::read_to_string(d.join("turn.toml")).unwrap();
    let changed: Vec<(&str, &str)> = turn.lines().zip(after.lines()).filter(|(a, b)| a != b).collect();
    assert_eq!(turn.lines().count(), after.lines().count());
    assert_eq!(changed.len(), 1, "{changed:?}");
    assert_eq!(changed[0].1, "radius_m = { value = 0.565361, rel_tol = 0.001 }");
    assert!(
        text.contains(
            "-radius_m = { value = 0.55, rel_tol = 0.001 }\n+radius_m = { value = 0.565361, rel_tol = 0.001 }"
        ),
        "{text}"
    );
    let collide_after = std::fs::read_to_string(d.join("collide.toml")).unwrap();
    assert!(
        collide_after.contains("collision = true   # stale"),
        "the comment is kept: {collide_after}"
    );
    assert!(
        collide_after.contains("# Regression: a 0.25 m corridor"),
        "the header comment is kept"
    );
    // Blessed scenes pass.
    assert_eq!(
        ameoba(&["check", d.to_str().unwrap(), "--quiet"]).status.code(),
        Some(0)
    );
}

#[test]
fn bless_failing_touches_only_the_failing_entries() {
    let d = temp_dir("bless-failing");
    // The radius passes (kept at the solver's 0.565341 although the run measures
    // 0.565361); the speed fails.
    let scene = std::fs::read_to_string("scenes/prototype-turn-half-pi.toml")
        .unwrap()
        .replace(", fixed = true", "")
        .replace(
            "max_identity_residual = 0.01",
            "max_identity_residual = 0.01\nspeed_m_s = { value = 0.5, abs_tol = 0.01 }",
        );
    std::fs::write(d.join("turn.toml"), &scene).unwrap();
    let out = ameoba(&["check", d.to_str().unwrap(), "--bless-failing", "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stdout));
    let after = std::fs::read_to_string(d.join("turn.toml")).unwrap();
    assert!(
        after.contains("radius_m = { value = 0.565341, rel_tol = 0.001 }"),
        "{after}"
    );
    assert!(
        after.contains("speed_m_s = { value = 0.934978, abs_tol = 0.01 }"),
        "{after}"
    );
}

/// A scene pinned to a golden trajectory written by `ameoba run --out` from the bundled
/// right turn; `edit` may change the golden's rows (`(time, link_y)` -> new link_y).
fn golden_scene(tag: &str, edit: impl Fn(f64, f64) -> f64) -> (PathBuf, PathBuf) {
    let d = temp_dir(tag);
    let scene = d.join("turn.toml");
    let mut text = std::fs::read_to_string("scenes/regression/wide-right-turn-clean.toml").unwrap();
    let out = ameoba(&[
        "run",
        "scenes/regression/wide-right-turn-clean.toml",
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let csv = std::fs::read_to_string(d.join("out/trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    let y = header.split(',').position(|h| h == "link_y_m").unwrap();
    let mut golden = format!("{header}\n");
    for l in lines {
        let mut cells: Vec<String> = l.split(',').map(str::to_owned).collect();
        let t: f64 = cells[0].parse().unwrap();
        cells[y] = edit(t, cells[y].parse().unwrap()).to_string();
        golden.push_str(&cells.join(","));
        golden.push('\n');
    }
    std::fs::create_dir_all(d.join("golden")).unwrap();
    let gpath = d.join("golden/turn.csv");
    std::fs::write(&gpath, golden).unwrap();
    text.push_str("trajectory = { file = \"golden/turn.csv\", tol_m = 0.005, tol_rad = 0.01 }\n");
    std::fs::write(&scene, text).unwrap();
    (scene, gpath)
}

#[test]
fn a_golden_trajectory_pins_the_whole_path_and_reports_the_largest_deviation() {
    golden_trajectory_check(false);
}

fn golden_trajectory_check(xsd: bool) {
    // The run's own trajectory: passes, to round-off.
    let (scene, _) = golden_scene("golden-ok", |_, y| y);
    let json = scene.with_extension("json");
    let out = ameoba(&[
        "check",
        scene.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stdout));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let e = v["cases"][0]["expectations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["field"] == "trajectory")
        .unwrap()
        .clone();
    assert!(e["measured_value"].as_f64().unwrap() < 1e-9, "{e}");
    // The golden moved 8 mm sideways between 3 and 4 s: fails, at the right time and
    // size, and the failure says so.
    let (scene, _) = golden_scene(
        "golden-bad",
        |t, y| if (3.0..=4.0).contains(&t) { y + 0.008 } else { y },
    );
    let xml = scene.with_extension("xml");
    let out = ameoba(&[
        "check",
        scene.to_str().unwrap(),
        "--junit",
        xml.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let report = std::fs::read_to_string(&xml).unwrap();
    eprintln!("{report}");
    assert!(
        report.contains("expect.trajectory: expected within 0.005 m and 0.01 rad of"),
        "{report}"
    );
    assert!(report.contains("got max 0.00800 m at t = 3.000 s (link)"), "{report}");
    assert!(report.contains("decided at: t = 3.0000 s"), "{report}");
    if xsd {
        xmllint_validates(&xml).unwrap();
    }
}

#[test]
#[ignore = "needs xmllint (Debian: libxml2-utils), which a fresh machine lacks; CI runs it \
            (cargo test --release -- --ignored)"]
fn junit_reports_validate_against_the_jenkins_schema_with_xmllint() {
    // No pure-Rust validator reads this XSD on the toolchain the project supports, so the
    // reports of the three tests above are made again and held to the schema by xmllint.
    junit_of_a_failing_collision_regression(true);
    docs_ci_commands(true);
    golden_trajectory_check(true);
}

#[test]
fn a_golden_is_compared_at_its_own_times_interpolating_the_run() {
    // One golden row between two of the run's samples (every 10 ms): the midpoint of the
    // neighbouring samples, which linear interpolation of the run reproduces.
    let d = temp_dir("golden-interp");
    let out = ameoba(&[
        "run",
        "scenes/regression/wide-right-turn-clean.toml",
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let csv = std::fs::read_to_string(d.join("out/trajectory.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').take(19).map(|c| c.parse().unwrap()).collect())
        .collect();
    let k = rows.iter().position(|r| r[0] >= 2.0).unwrap();
    let (a, b) = (&rows[k], &rows[k + 1]);
    let mid: Vec<f64> = a.iter().zip(b).map(|(x, y)| 0.5 * (x + y)).collect();
    // Link pose columns: 13, 14, 15.
    std::fs::write(
        d.join("golden.csv"),
        format!(
            "time_s,link_x_m,link_y_m,link_theta_rad\n{},{},{},{}\n",
            mid[0], mid[13], mid[14], mid[15]
        ),
    )
    .unwrap();
    let scene = d.join("turn.toml");
    let mut text = std::fs::read_to_string("scenes/regression/wide-right-turn-clean.toml").unwrap();
    text.push_str("trajectory = { file = \"golden.csv\", tol_m = 1e-9, tol_rad = 1e-9 }\n");
    std::fs::write(&scene, text).unwrap();
    let out = ameoba(&["check", scene.to_str().unwrap(), "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stdout));
    // A golden time past the run's end fails, saying so.
    std::fs::write(
        d.join("golden.csv"),
        "time_s,link_x_m,link_y_m,link_theta_rad\n1000,0,0,0\n",
    )
    .unwrap();
    let out = ameoba(&["check", scene.to_str().unwrap(), "--quiet"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("the run ended before the golden's t = 1000 s"), "{text}");
    // A malformed golden is bad input naming the file, the field and the row.
    std::fs::write(
        d.join("golden.csv"),
        "time_s,link_x_m,link_y_m,link_theta_rad\n1,0,0,0\n0.5,0,0,0\n",
    )
    .unwrap();
    let out = ameoba(&["check", scene.to_str().unwrap(), "--quiet"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(
        text.contains("expect.trajectory.file") && text.contains("golden.csv") && text.contains("data row 2"),
        "{text}"
    );
}

#[test]
fn bless_rewrites_a_stale_golden_from_the_run() {
    let (scene, golden) = golden_scene("golden-bless", |t, y| if t > 5.0 { y - 0.02 } else { y });
    assert_eq!(
        ameoba(&["check", scene.to_str().unwrap(), "--quiet"]).status.code(),
        Some(1)
    );
    let out = ameoba(&["check", scene.to_str().unwrap(), "--bless-failing", "--quiet"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(
        text.contains("expect.trajectory: the golden file rewritten from this run"),
        "{text}"
    );
    let rewritten = std::fs::read_to_string(&golden).unwrap();
    let header = rewritten.lines().next().unwrap();
    assert_eq!(
        header,
        "time_s,module1_x_m,module1_y_m,module1_theta_rad,module2_x_m,module2_y_m,module2_theta_rad,link_x_m,link_y_m,link_theta_rad",
        "every body the file had"
    );
    assert_eq!(
        ameoba(&["check", scene.to_str().unwrap(), "--quiet"]).status.code(),
        Some(0)
    );
}

#[test]
fn bless_never_rewrites_a_design_value_and_the_rerun_still_fails_on_it() {
    let d = temp_dir("bless-fixed");
    // The solver's radius marked fixed, doctored 3% off; a snapshot speed that fails too.
    let scene = std::fs::read_to_string("scenes/prototype-turn-half-pi.toml")
        .unwrap()
        .replace(
            "value = 0.565341, rel_tol = 0.001, fixed = true",
            "value = 0.55, rel_tol = 0.001, fixed = true",
        )
        .replace(
            "max_identity_residual = 0.01",
            "max_identity_residual = 0.01\nspeed_m_s = { value = 0.5, abs_tol = 0.01 }",
        );
    std::fs::write(d.join("turn.toml"), &scene).unwrap();
    for flag in ["--bless", "--bless-failing"] {
        let out = ameoba(&["check", d.to_str().unwrap(), flag, "--quiet"]);
        let text = String::from_utf8_lossy(&out.stdout);
        eprintln!("{text}");
        // Blessed, then run again: the held design value still fails, so exit 1.
        assert_eq!(out.status.code(), Some(1), "{flag}: {text}");
        let after = std::fs::read_to_string(d.join("turn.toml")).unwrap();
        assert!(
            after.contains("radius_m = { value = 0.55, rel_tol = 0.001, fixed = true }"),
            "{after}"
        );
        assert!(
            after.contains("speed_m_s = { value = 0.934978, abs_tol = 0.01 }"),
            "{after}"
        );
        assert!(
            text.contains(
                "radius_m: expected 0.55 +- 0.0006, got 0.565361 (a design value, fixed = true: not rewritten)"
            ),
            "{text}"
        );
        assert!(text.contains("re-run of the blessed scenes:"), "{text}");
        std::fs::write(d.join("turn.toml"), &scene).unwrap();
    }
    // Nothing else to bless: the exit code is the check's own.
    let only_fixed = scene.replace("\nspeed_m_s = { value = 0.5, abs_tol = 0.01 }", "");
    std::fs::write(d.join("turn.toml"), &only_fixed).unwrap();
    let out = ameoba(&["check", d.to_str().unwrap(), "--bless", "--quiet"]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read_to_string(d.join("turn.toml")).unwrap(), only_fixed);
}

#[test]
fn bless_is_refused_in_ci_unless_forced() {
    let d = temp_dir("bless-ci");
    let scene = std::fs::read_to_string("scenes/prototype-turn-half-pi.toml")
        .unwrap()
        .replace(
            "value = 0.565341, rel_tol = 0.001, fixed = true",
            "value = 0.55, rel_tol = 0.001",
        );
    std::fs::write(d.join("turn.toml"), &scene).unwrap();
    let run = |ci: &str, extra: &[&str]| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_ameoba"));
        c.args(["check", d.to_str().unwrap(), "--quiet"])
            .args(extra)
            .env("CI", ci);
        c.output().unwrap()
    };
    for flag in ["--bless", "--bless-failing"] {
        let out = run("true", &[flag]);
        let err = String::from_utf8_lossy(&out.stderr);
        eprintln!("{err}");
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains(flag) && err.contains("CI variable is set") && err.contains("--force"),
            "{err}"
        );
        assert_eq!(
            std::fs::read_to_string(d.join("turn.toml")).unwrap(),
            scene,
            "nothing written"
        );
    }
    // CI=false is no CI; --force blesses anyway (and the re-run passes).
    assert_eq!(run("false", &["--bless"]).status.code(), Some(0));
    std::fs::write(d.join("turn.toml"), &scene).unwrap();
    let out = run("1", &["--bless", "--force"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stdout));
    assert!(
        std::fs::read_to_string(d.join("turn.toml"))
            .unwrap()
            .contains("value = 0.565361")
    );
}
