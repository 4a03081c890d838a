//! Guards in the step: three provoked faults (a runaway spin, a joint pulled apart, a
//! wall driven through), each stopped with an error naming the step, the time, the body
//! and the value, the summary marked partial and the recording finished as partial. The
//! faults are provoked in the explicit integrator, whose instabilities they are; the
//! implicit one stops the same tug of war and wall push on the speed bound instead.

use std::path::Path;

use ameoba::error::{FaultKind, SimError};
use ameoba::model::Model;
use ameoba::output::record::{RecordOptions, Recorder};

use crate::common::temp_dir;
use crate::record::decode;

/// Runs `m` with a recording; returns the fault, the summary's error and partial flag,
/// and the recorded `meta/status` entity's presence.
fn provoke(tag: &str, m: Model) -> (SimError, ameoba::run::Outcome) {
    let dir = temp_dir(tag);
    let rrd = dir.join(format!("{tag}.rrd"));
    let mut rec = Recorder::start(&m, &RecordOptions::file(&rrd)).unwrap();
    let dt = m.sim.dt_s;
    let o = ameoba::run::run_model_with(m, &mut rec);
    let f = o
        .fault
        .clone()
        .unwrap_or_else(|| panic!("{tag}: the guard must stop the run"));
    let msg = f.to_string();
    eprintln!("{tag}: {msg}");
    assert_eq!(f.kind, FaultKind::Guard);
    assert!(
        f.value > f.bound || !f.value.is_finite(),
        "{tag}: value {} bound {}",
        f.value,
        f.bound
    );
    assert!(
        (f.time_s - f.step as f64 * dt).abs() < 1e-9,
        "{tag}: time is the step's"
    );
    for part in [
        format!("step {}", f.step),
        format!("t = {:.4} s", f.time_s),
        f.body.to_owned(),
        f.quantity.to_owned(),
    ] {
        assert!(msg.contains(&part), "{tag}: message lacks `{part}`: {msg}");
    }
    // The summary holds what ran, marked partial, with the same message.
    assert!(o.summary.sim.partial);
    assert_eq!(o.summary.sim.steps, f.step);
    assert_eq!(o.summary.sim.error.as_deref(), Some(msg.as_str()));
    // The recording is complete as a file and says it is partial.
    let written = rec.finish(Some(&f)).unwrap();
    assert_eq!(written.as_deref(), Some(rrd.as_path()));
    let d = decode(&rrd);
    assert_eq!(crate::record::status_text(&rrd), format!("partial: {msg}"));
    let frames = d.rows["/plots/speed/link"];
    assert!(
        frames >= 1 && frames as u64 <= f.step / 20 + 2,
        "{tag}: {frames} frames for {} steps",
        f.step
    );
    (f, o)
}

#[test]
fn a_runaway_spin_is_stopped_at_its_physical_bound() {
    // A joint damping gain far beyond what a 1 ms step integrates (the compile step would
    // refuse it): the light link spins up within a few steps.
    let mut m = crate::common::model(&[
        "control.beta=0.6pi",
        "initial.beta=pi",
        "sim.duration_s=3",
        "sim.integrator=explicit",
    ]);
    m.robot.joint.kd_nm_s_rad = 50.0;
    m.robot.joint.max_torque_nm = 1e9;
    let (f, _) = provoke("runaway", m);
    assert_eq!((f.body, f.quantity), ("link", "yaw_rate_rad_s"));
    assert!(f.step < 50);
}

#[test]
fn a_joint_pulled_apart_is_stopped() {
    // Line configuration with the tracks pulling in opposite directions on ground with
    // a friction coefficient of 2000: the joint constraint cannot hold the tug of war.
    let mut m = crate::common::model(&[
        "control.beta=pi",
        "initial.beta=pi",
        "control.v1t_m_s=1",
        "control.v2t_m_s=-1",
        "sim.duration_s=3",
        "sim.integrator=explicit",
    ]);
    m.ground.mu_d = 2000.0;
    let (f, _) = provoke("tug", m);
    assert_eq!(f.quantity, "separation_m");
    assert!(f.body == "joint1" || f.body == "joint2");
    assert_eq!(f.bound, ameoba::sim::MAX_JOINT_SEPARATION_M);
}

#[test]
fn a_wall_driven_through_is_stopped() {
    // 3 m/s into the corridor's end cap with a ground friction coefficient of 500: the
    // tracks push the robot into the wall harder than the contact solver can resist.
    let mut m = ameoba::model::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/corridor-file-straight.toml"),
        &[
            "sim.duration_s=8".into(),
            "control.v_t_m_s=3".into(),
            "sim.integrator=explicit".into(),
        ],
    )
    .unwrap();
    m.ground.mu_d = 500.0;
    let (f, o) = provoke("wall", m);
    assert_eq!(f.quantity, "wall_penetration_m");
    assert_eq!(f.bound, ameoba::sim::MAX_PENETRATION_M);
    assert!(!o.summary.collisions.is_empty(), "the contact is in the summary");
}

#[test]
fn ordinary_runs_stay_far_inside_the_guards() {
    // The bundled scenes' largest joint separation (about 1 mm when a robot is wedged
    // against a wall) is a tenth of the bound: the guard catches faults, not physics.
    for s in [
        "scenes/prototype-fold-turn-unfold.toml",
        "scenes/regression/narrow-corridor-collides.toml",
    ] {
        let m = ameoba::model::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(s), &[]).unwrap();
        let o = ameoba::run::run_model(m);
        assert!(o.fault.is_none(), "{s}: {:?}", o.fault);
        assert!(
            o.summary.sim.max_joint_separation_m < 0.1 * ameoba::sim::MAX_JOINT_SEPARATION_M,
            "{s}: {}",
            o.summary.sim.max_joint_separation_m
        );
    }
}
