//! Rerun recordings: decoded back and checked for paths, timelines and row counts.

use std::collections::BTreeMap;
use std::path::Path;

use ameoba::output::record::{RecordOptions, Recorder};

use crate::common::{ameoba, temp_dir};

/// Rows per temporal entity path, the timelines seen, and the static entity paths.
pub struct Decoded {
    pub rows: BTreeMap<String, usize>,
    pub statics: Vec<String>,
    pub timelines: Vec<String>,
}

pub fn decode(path: &Path) -> Decoded {
    let mut rows = BTreeMap::new();
    let mut statics = Vec::new();
    let mut timelines = std::collections::BTreeSet::new();
    for chunk in crate::common::recording_chunks(path) {
        let path = chunk.entity_path().to_string();
        if chunk.is_static() {
            statics.push(path);
        } else {
            *rows.entry(path).or_insert(0) += chunk.num_rows();
            for t in chunk.timelines().keys() {
                timelines.insert(t.to_string());
            }
        }
    }
    statics.sort();
    statics.dedup();
    Decoded {
        rows,
        statics,
        timelines: timelines.into_iter().collect(),
    }
}

#[test]
fn recording_has_the_documented_entities_and_rates() {
    let dir = temp_dir("rrd");
    let rrd = dir.join("fold.rrd");
    let out = ameoba(&[
        "run",
        "scenes/prototype-fold-turn-unfold.toml",
        "--rrd",
        rrd.to_str().unwrap(),
        "--set",
        "sim.duration_s=4",
        "--set",
        "measure.fit_to_s=4",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "no temporary file left beside the recording: {names:?}");
    let d = decode(&rrd);
    for (p, n) in &d.rows {
        eprintln!("{p}: {n}");
    }
    assert!(
        d.timelines.contains(&"sim_time".to_string()) && d.timelines.contains(&"step".to_string()),
        "{:?}",
        d.timelines
    );
    // 4 s at 50 Hz: 200 frames plus the initial state.
    for p in [
        "/world/robot/module1",
        "/world/robot/module2",
        "/world/robot/link",
        "/world/robot/joints",
        "/world/paths/heads",
        "/world/turn/centers",
        "/world/turn/radii",
        "/world/forces/ground",
        "/plots/beta",
        "/plots/tracks",
        "/plots/speed/link",
        "/plots/energy",
    ] {
        assert_eq!(d.rows.get(p).copied(), Some(201), "{p}: rows {:?}", d.rows.get(p));
    }
    // The path's nested levels: a row of runs every 10 frames, of pieces every 100, and
    // no finished 1000-frame stretch in 201 frames.
    assert_eq!(d.rows.get("/world/paths/runs").copied(), Some(20));
    assert_eq!(d.rows.get("/world/paths/pieces").copied(), Some(2));
    assert!(!d.rows.contains_key("/world/paths/0000"));
    // Phase events: straight, fold, turn (the run ends in the turn).
    assert!(d.rows.get("/events").copied().unwrap_or(0) >= 3);
    for p in [
        "/meta",
        "/meta/status",
        "/world",
        "/world/robot/module1/body",
        "/world/robot/link/body",
    ] {
        assert!(d.statics.iter().any(|s| s == p), "static {p} missing: {:?}", d.statics);
    }
}

#[test]
fn logging_rate_is_configurable() {
    let dir = temp_dir("rrd-rate");
    let rrd = dir.join("r.rrd");
    let out = ameoba(&[
        "run",
        "scenes/prototype-straight.toml",
        "--rrd",
        rrd.to_str().unwrap(),
        "--log-hz",
        "10",
        "--set",
        "sim.duration_s=3",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let d = decode(&rrd);
    assert_eq!(d.rows.get("/plots/speed/link").copied(), Some(31));
}

/// A run that diverges mid-way: the recording holds what happened up to the fault,
/// decodes, and says it is partial.
#[test]
fn aborted_run_leaves_a_complete_partial_recording() {
    // A turn at beta = pi/2 for 1 s, then an unfold to a straight line. The joint
    // damping gain is set far beyond the explicit limit behind the compile step's back,
    // with no torque limit: harmless while folded (the modules' mass adds to the link's
    // inertia), explosive near beta = pi where the light link swings alone, so the guard
    // stops the run soon after 1 s.
    let text = r#"
[robot]
preset = "prototype"
[control]
type = "schedule"
[[control.phase]]
name = "turn"
duration_s = 1.0
beta = "pi/2"
v_t_m_s = 1.0
[[control.phase]]
name = "unfold"
duration_s = 2.0
beta = "pi"
[sim]
duration_s = 3.0
integrator = "explicit"
"#;
    let mut m = ameoba::model::from_str("abort.toml", text, &[]).unwrap();
    m.robot.joint.kd_nm_s_rad = 11.0;
    m.robot.joint.max_torque_nm = 1e9;
    let dir = temp_dir("rrd-abort");
    let rrd = dir.join("abort.rrd");
    let mut rec = Recorder::start(&m, &RecordOptions::file(&rrd)).unwrap();
    let o = ameoba::run::run_model_with(m, &mut rec);
    let fault = o.fault.as_ref().expect("the guard must stop the run");
    eprintln!("{fault}");
    assert!(
        fault.time_s > 1.0 && fault.time_s < 2.5,
        "stopped at {} s",
        fault.time_s
    );
    let written = rec.finish(o.fault.as_ref()).unwrap();
    assert_eq!(written.as_deref(), Some(rrd.as_path()));
    let d = decode(&rrd);
    let rows = d.rows["/plots/speed/link"];
    let expect = (fault.time_s * 50.0) as usize + 1;
    assert!(
        rows.abs_diff(expect) <= 1,
        "rows {rows} for a fault at {} s",
        fault.time_s
    );
    assert!(d.statics.iter().any(|s| s == "/meta/status"));
    assert!(
        d.rows.get("/events").copied().unwrap_or(0) >= 3,
        "phase events and the error event"
    );
}

#[test]
fn bad_input_writes_no_recording() {
    let dir = temp_dir("rrd-bad");
    let rrd = dir.join("bad.rrd");
    let out = ameoba(&[
        "run",
        "scenes/prototype-straight.toml",
        "--rrd",
        rrd.to_str().unwrap(),
        "--set",
        "control.beta=7",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "no file, not even a temporary one"
    );
}

#[test]
fn connect_without_a_viewer_is_a_clear_error() {
    // Port 9 (discard) is not a Rerun viewer on this machine.
    let out = ameoba(&[
        "run",
        "scenes/prototype-straight.toml",
        "--connect",
        "rerun+http://127.0.0.1:9/proxy",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--connect") && err.contains("no Rerun viewer"), "{err}");
}

/// The latest strips of a path entity in the recording (all rows of one entity, last wins).
fn last_strips(path: &Path, entity: &str) -> Vec<Vec<[f32; 2]>> {
    let component = ameoba::output::rr::LineStrips2D::descriptor_strips().component;
    let mut rows: Vec<(i64, Vec<Vec<[f32; 2]>>)> = Vec::new();
    for chunk in crate::common::recording_chunks(path) {
        if chunk.entity_path().to_string() != entity {
            continue;
        }
        let steps: Vec<i64> = chunk.iter_indices(&"step".into()).map(|(t, _)| t.as_i64()).collect();
        for (step, batch) in steps
            .into_iter()
            .zip(chunk.iter_component::<ameoba::output::rr::components::LineStrip2D>(component))
        {
            let strips = batch
                .iter()
                .map(|s| s.0.iter().map(|p| [p.x(), p.y()]).collect())
                .collect();
            rows.push((step, strips));
        }
    }
    rows.sort_by_key(|r| r.0);
    rows.pop().map(|r| r.1).unwrap_or_default()
}

#[test]
fn the_recorded_path_is_the_simulated_trajectory() {
    // 25 s at 50 Hz: 1250 frames, so one finished 1000-frame stretch, two pieces, four
    // runs and a head. Joined end to end the four levels must give every body's position
    // at every frame, as the simulation's own samples (taken at the same steps) have it.
    let mut m = ameoba::model::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/prototype-turn-half-pi.toml"),
        // 50 Hz samples at the default 5 ms step.
        &["sim.duration_s=25".into(), "sim.record_every=4".into()],
    )
    .unwrap();
    m.sim.stop_when_done = false;
    let dir = temp_dir("rrd-path");
    let rrd = dir.join("path.rrd");
    let mut rec = Recorder::start(&m, &RecordOptions::file(&rrd)).unwrap();
    let o = ameoba::run::run_model_with(m, &mut rec);
    assert!(o.fault.is_none());
    rec.finish(None).unwrap();
    let levels: Vec<Vec<Vec<[f32; 2]>>> = [
        "/world/paths/0000",
        "/world/paths/pieces",
        "/world/paths/runs",
        "/world/paths/heads",
    ]
    .iter()
    .map(|e| last_strips(&rrd, e))
    .collect();
    assert!(last_strips(&rrd, "/world/paths/0001").is_empty());
    assert_eq!(o.run.samples.len(), 1251);
    for body in 0..3 {
        let mut joined: Vec<[f32; 2]> = Vec::new();
        for level in &levels {
            assert_eq!(level.len(), 3, "one strip per body");
            let strip = &level[body];
            // Each level starts where the one before it ends.
            if let Some(last) = joined.last() {
                assert_eq!(last, &strip[0], "body {body}: levels must join");
                joined.extend_from_slice(&strip[1..]);
            } else {
                joined.extend_from_slice(strip);
            }
        }
        let expected: Vec<[f32; 2]> = o
            .run
            .samples
            .iter()
            .map(|s| [s.bodies[body].pos.x as f32, s.bodies[body].pos.y as f32])
            .collect();
        assert_eq!(joined, expected, "body {body}");
    }
}

/// The text of the recording's static `meta/status` (`complete`, or `partial: ...`).
pub fn status_text(path: &Path) -> String {
    // Static data: the last write wins, as in the viewer.
    let component = ameoba::output::rr::TextDocument::descriptor_text().component;
    let mut last = String::new();
    for chunk in crate::common::recording_chunks(path) {
        if chunk.entity_path().to_string() == "/meta/status" {
            if let Some(batch) = chunk
                .iter_component::<ameoba::output::rr::components::Text>(component)
                .last()
            {
                last = batch.iter().map(|t| t.0.as_str().to_owned()).collect();
            }
        }
    }
    last
}

/// `--compress` changes only the encoding: the same entities, rows and timelines, in a
/// file that is at least a third smaller (the scalars and paths compress about 2:1).
#[test]
fn compressed_recordings_hold_the_same_data_in_less_space() {
    let dir = temp_dir("rrd-lz4");
    let plain = dir.join("plain.rrd");
    let lz4 = dir.join("lz4.rrd");
    for (path, extra) in [(&plain, None), (&lz4, Some("--compress"))] {
        let mut args = vec![
            "run",
            "scenes/prototype-fold-turn-unfold.toml",
            "--rrd",
            path.to_str().unwrap(),
        ];
        args.extend(extra);
        let out = ameoba(&args);
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let (a, b) = (decode(&plain), decode(&lz4));
    assert_eq!(a.rows, b.rows);
    assert_eq!(a.statics, b.statics);
    assert_eq!(a.timelines, b.timelines);
    assert!(a.rows.values().sum::<usize>() > 1000, "{:?}", a.rows);
    let size = |p: &Path| std::fs::metadata(p).unwrap().len() as f64;
    assert!(
        size(&lz4) < 0.67 * size(&plain),
        "{} vs {} bytes",
        size(&lz4),
        size(&plain)
    );
    assert_eq!(status_text(&plain), "complete");
    assert_eq!(status_text(&lz4), "complete");
}
