//! Frames and signs of docs/MODEL.md section 2, in the rapier simulation.

use std::f64::consts::PI;

use crate::common::run;

#[test]
fn line_configuration_drives_straight_along_link_x() {
    let o = run(&["control.beta=pi", "sim.duration_s=4"]);
    let last = o.run.samples.last().unwrap();
    let link = last.bodies[2];
    // About 0.85 m/s after the start-up (slip 0.146 against the rolling resistance).
    assert!(link.pos.x > 2.5, "x = {}", link.pos.x);
    assert!(link.pos.y.abs() < 1e-4, "y = {}", link.pos.y);
    assert!(link.angle_rad.abs() < 1e-5, "heading = {}", link.angle_rad);
    // Module 1 behind the link, module 2 ahead, both on the x axis.
    assert!(last.bodies[0].pos.x < link.pos.x && link.pos.x < last.bodies[1].pos.x);
    assert!(o.summary.turn.as_ref().unwrap().metrics.straight);
}

#[test]
fn negative_belt_speed_drives_backwards() {
    let o = run(&["control.beta=pi", "control.v_t_m_s=-1", "sim.duration_s=3"]);
    let link = o.run.samples.last().unwrap().bodies[2];
    assert!(link.pos.x < -1.8 && link.pos.y.abs() < 1e-4, "{:?}", link.pos);
}

#[test]
fn side_by_side_spins_in_place() {
    // beta = 0: the robot spins about the midpoint of the track centres, (0, -a) in the
    // initial link frame; the link centre circles it at radius a.
    let o = run(&["control.beta=0", "sim.duration_s=8", "measure.fit_from_s=2"]);
    let t = &o.summary.turn.as_ref().unwrap().metrics;
    let a = 0.352 / 2.0 + 0.141;
    let c = t.center_m.unwrap();
    assert!(t.omega_rad_s < -2.0, "spins clockwise fast: {}", t.omega_rad_s);
    assert!(t.heading_change_rad < -10.0);
    assert!(c[0].abs() < 0.05 && (c[1] + a).abs() < 0.05, "spin centre {c:?}");
    assert!(t.center_drift_m.unwrap() < 0.01, "the spin centre stays put");
    // The robot's mass centre (modules 3.5 kg at (0, -a), link 3 kg at the centre)
    // circles within a few centimetres of the spin centre.
    for s in o.run.samples.iter().filter(|s| s.time_s > 2.0) {
        let com = (3.5 * (s.bodies[0].pos + s.bodies[1].pos) + 3.0 * s.bodies[2].pos) / 10.0;
        let d = (com - nalgebra::Vector2::new(c[0], c[1])).norm();
        assert!(d < 0.12, "mass centre {d} m from the spin centre at t = {}", s.time_s);
    }
}

#[test]
fn v_shape_turns_clockwise_with_modules_inside() {
    let o = run(&["control.beta=0.6pi"]);
    let t = &o.summary.turn.as_ref().unwrap().metrics;
    assert!(t.omega_rad_s < 0.0, "clockwise: omega = {}", t.omega_rad_s);
    // The turn centre is on the modules' side: below the link axis at the start
    // (modules at y = -a cos(beta/2) < 0), on the symmetry axis x = 0.
    let c = t.center_m.unwrap();
    assert!(c[1] < -0.5 && c[0].abs() < 0.1, "centre {c:?}");
    // During the turn, both module centres are closer to the centre than the link.
    let cv = nalgebra::Vector2::new(c[0], c[1]);
    for s in o.run.samples.iter().filter(|s| s.time_s > 5.0) {
        let r3 = (s.bodies[2].pos - cv).norm();
        assert!((s.bodies[0].pos - cv).norm() < r3 && (s.bodies[1].pos - cv).norm() < r3);
    }
}

#[test]
fn mirror_beta_gives_mirror_path() {
    for beta in [0.3, 0.6, 0.9] {
        let a = run(&[&format!("control.beta={}pi", beta), "sim.duration_s=6"]);
        let b = run(&[&format!("control.beta={}pi", 2.0 - beta), "sim.duration_s=6"]);
        assert_eq!(a.run.samples.len(), b.run.samples.len());
        let mut worst: f64 = 0.0;
        for (sa, sb) in a.run.samples.iter().zip(&b.run.samples) {
            for (pa, pb) in sa.bodies.iter().zip(&sb.bodies) {
                worst = worst.max((pa.pos.x - pb.pos.x).abs()).max((pa.pos.y + pb.pos.y).abs());
                let sum = (pa.angle_rad + pb.angle_rad + PI).rem_euclid(2.0 * PI) - PI;
                worst = worst.max(sum.abs());
            }
        }
        assert!(worst < 1e-3, "beta {beta}pi: mirror paths differ by {worst}");
        let (ta, tb) = (
            &a.summary.turn.as_ref().unwrap().metrics,
            &b.summary.turn.as_ref().unwrap().metrics,
        );
        assert!(ta.omega_rad_s < 0.0 && tb.omega_rad_s > 0.0);
        assert!((ta.radius_m.unwrap() - tb.radius_m.unwrap()).abs() < 1e-3);
    }
}
