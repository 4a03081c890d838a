//! The schedule controller: fold, turn, unfold.

use std::f64::consts::PI;

use ameoba::run::run_scene;

#[test]
fn fold_turn_unfold_follows_its_phases() {
    let o = run_scene(
        std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenes/prototype-fold-turn-unfold.toml"
        )),
        &[],
    )
    .unwrap();
    assert!(o.fault.is_none());
    let names: Vec<&str> = o.run.phases.iter().map(|p| p.1.as_str()).collect();
    assert_eq!(names, ["straight", "fold", "turn", "unfold", "straight"]);
    let starts: Vec<f64> = o.run.phases.iter().map(|p| p.0).collect();
    for (got, want) in starts.iter().zip([0.0, 1.5, 2.5, 4.5, 5.5]) {
        assert!((got - want).abs() < 1.5e-3, "phase start {got} vs {want}");
    }
    let at = |t: f64| {
        o.run
            .samples
            .iter()
            .min_by(|a, b| (a.time_s - t).abs().total_cmp(&(b.time_s - t).abs()))
            .unwrap()
    };
    // Straight before the fold, folded to 0.6 pi during the turn, straight at the end.
    assert!((at(1.4).beta_rad - PI).abs() < 0.01);
    assert!(
        (at(4.0).beta_rad - 0.6 * PI).abs() < 0.01,
        "beta {}",
        at(4.0).beta_rad / PI
    );
    assert!((at(7.0).beta_rad - PI).abs() < 0.01);
    // Heading: unchanged before the fold, turning clockwise during the turn, constant
    // again on the final straight.
    let h = |t: f64| at(t).bodies[2].angle_rad;
    assert!(h(1.4).abs() < 1e-4);
    assert!(h(3.0) > h(3.5) && h(3.5) > h(4.0));
    let rate_end = (h(7.0) - h(6.5)) / 0.5;
    assert!(rate_end.abs() < 0.02, "still turning at the end: {rate_end} rad/s");
    // The turn reaches the radius of a steady turn at 0.6 pi: the expectation is a
    // separate run, constant inputs from the start and fitted over 4-10 s, not this
    // scene's own output. The kinematic r0 (0.651 m) is 7% off and would fail.
    let r = o.summary.turn.as_ref().unwrap().metrics.radius_m.unwrap();
    let steady = run_scene(
        std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenes/prototype-turn-half-pi.toml"
        )),
        &["control.beta=0.6pi".into()],
    )
    .unwrap();
    let r_steady = steady.summary.turn.as_ref().unwrap().metrics.radius_m.unwrap();
    assert!(
        (r / r_steady - 1.0).abs() < 0.01,
        "turn radius {r} vs steady {r_steady}"
    );
    let r0 = o.summary.turn.as_ref().unwrap().kinematic_r0_m.unwrap();
    assert!(
        (r0 / r_steady - 1.0).abs() > 0.01,
        "r0 {r0} would pass too: the bound does not discriminate"
    );
    assert!(o.summary.energy.joint_work_j > 0.0);
}
