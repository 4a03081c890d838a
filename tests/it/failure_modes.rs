//! The known failure modes of tracked-robot simulators, each a test: tracks that slide
//! instead of driving, a robot that drives backwards wrongly, small steering commands
//! that do nothing, heading drift in the closed-loop turn.

use std::f64::consts::PI;

use crate::common::run;

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

#[test]
fn tracks_drive_rather_than_slide() {
    // beta = pi, 1 m/s for 1 s from rest. In a straight line every patch element slips
    // at v_t - v, so the longitudinal dynamics are one ODE:
    //   M dv/dt = 2 mu_d G (1 - exp(-k (v_t - v) / v_t)) - 2 mu_x G tanh(v / v_eps),
    // integrated here independently (RK4, 0.1 ms). The rapier run must travel what it
    // gives, and that is most of the commanded metre (the steady slip is 15%).
    let o = run(&[
        "control.beta=pi",
        "initial.beta=pi",
        "control.v_t_m_s=1",
        "sim.duration_s=1",
    ]);
    let m = &o.model;
    let (g, r, gr) = (m.ground.g_m_s2, &m.robot, &m.ground);
    let big_g = r.drive_mass_kg * g;
    let mass = 2.0 * r.drive_mass_kg + r.link_mass_kg;
    let v_t = 1.0;
    let accel = |v: f64| {
        let trac = gr.mu_d * big_g * (1.0 - (-gr.k * (v_t - v) / v_t.max(gr.v_floor_m_s)).exp());
        let roll = gr.mu_x * big_g * (v / gr.v_eps_m_s).tanh();
        2.0 * (trac - roll) / mass
    };
    let (mut v, mut x, h) = (0.0f64, 0.0f64, 1e-4);
    for _ in 0..10_000 {
        let k1 = accel(v);
        let k2 = accel(v + 0.5 * h * k1);
        let k3 = accel(v + 0.5 * h * k2);
        let k4 = accel(v + h * k3);
        x += h * (v + h * (k1 + 2.0 * k2 + 2.0 * k3) / 6.0 * 0.5);
        v += h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
    }
    let last = o.run.samples.last().unwrap().bodies[2];
    let d = last.pos.x;
    eprintln!(
        "distance {d:.4} m (ODE {x:.4} m), speed {:.4} m/s (ODE {v:.4})",
        last.vel.x
    );
    assert!((d - x).abs() < 0.01 * x, "rapier {d} m against the ODE's {x} m");
    assert!((last.vel.x - v).abs() < 0.01 * v);
    assert!(d > 0.6, "the tracks drive: {d} m of the commanded 1 m");
    assert!(last.pos.y.abs() < 1e-4 && last.angle_rad.abs() < 1e-5);
}

#[test]
fn driving_backwards_retraces_the_turn_for_both_folds() {
    // Both folds (beta < pi turns clockwise, beta > pi anticlockwise) and both belt
    // directions: reversing the belts reverses the yaw rate and keeps the radius.
    for beta in [0.6, 1.4] {
        let get = |v: f64| {
            let o = run(&[
                &format!("control.beta={beta}pi"),
                &format!("initial.beta={beta}pi"),
                &format!("control.v_t_m_s={v}"),
                "sim.duration_s=8",
                "measure.fit_from_s=3",
            ]);
            let t = o.summary.turn.unwrap().metrics;
            (t.omega_rad_s, t.radius_m.unwrap())
        };
        let (wf, rf) = get(1.0);
        let (wb, rb) = get(-1.0);
        let expected_sign = if beta < 1.0 { -1.0 } else { 1.0 };
        assert!(wf * expected_sign > 0.5, "beta {beta}pi forwards: omega {wf}");
        assert!(wb * expected_sign < -0.5, "beta {beta}pi backwards: omega {wb}");
        assert!(
            (wf + wb).abs() < 0.01 * wf.abs(),
            "beta {beta}pi: omega {wf} forwards, {wb} backwards"
        );
        assert!(
            (rf - rb).abs() < 0.01 * rf,
            "beta {beta}pi: radius {rf} forwards, {rb} backwards"
        );
    }
}

#[test]
fn small_steering_commands_give_proportionate_curvature() {
    // beta = pi - eps: the kinematic curvature 1/r0 grows linearly in eps near pi. The
    // simulation must turn (no dead zone from friction) and in proportion.
    let curvature = |eps: f64| {
        let beta = PI - eps;
        let o = run(&[
            &format!("control.beta={beta}"),
            &format!("initial.beta={beta}"),
            "sim.duration_s=8",
            "measure.fit_from_s=3",
        ]);
        let t = o.summary.turn.unwrap().metrics;
        let r0 = o.model.robot.kinematic_radius_m(beta);
        (t.omega_rad_s.abs() / t.speed_m_s, 1.0 / r0)
    };
    let (k1, k01) = curvature(0.02 * PI);
    let (k2, k02) = curvature(0.04 * PI);
    let (k4, k04) = curvature(0.08 * PI);
    eprintln!("curvature {k1:.4} {k2:.4} {k4:.4} 1/m; kinematic {k01:.4} {k02:.4} {k04:.4}");
    for (k, k0) in [(k1, k01), (k2, k02), (k4, k04)] {
        assert!((k - k0).abs() < 0.15 * k0, "curvature {k} against kinematic {k0}");
    }
    assert!(
        (k2 / k1 - 2.0).abs() < 0.2 && (k4 / k2 - 2.0).abs() < 0.2,
        "{k1} {k2} {k4}"
    );
}

#[test]
fn the_closed_loop_turn_ends_at_alpha() {
    // The turn controller through corners of pi/3, pi/2 and 2pi/3, right and left, with
    // the fold stopped and driving: the heading change ends within a stated tolerance
    // of alpha.
    for (alpha, side) in [
        (PI / 3.0, -1.0),
        (PI / 2.0, -1.0),
        (2.0 * PI / 3.0, -1.0),
        (PI / 2.0, 1.0),
    ] {
        for fold in ["stopped", "driving"] {
            let text = format!(
                "name = \"corner\"\n[robot]\npreset = \"prototype\"\n[control]\ntype = \"turn\"\nbeta = \"0.7pi\"\nv_t_m_s = 1.0\nfold = \"{fold}\"\n\
                 [sim]\nduration_s = 16.0\n[corridor]\nends = \"closed_start\"\n[[corridor.segment]]\nlength_m = 3.5\nwidth_m = 1.0\n\
                 [[corridor.segment]]\nturn = {}\nlength_m = 3.0\nwidth_m = 1.0\n",
                side * alpha
            );
            let m = ameoba::model::from_str("corner.toml", &text, &[]).unwrap();
            let o = ameoba::run::run_model(m);
            assert!(o.fault.is_none(), "{:?}", o.fault);
            let change = o.summary.final_pose.heading_rad - o.summary.initial_heading_rad;
            // The turn itself ends (unfolded, entering the depart) within 0.005 rad of
            // alpha with a stopped fold. A driving unfold is started early by the heading
            // it will still turn, estimated without the joints' lag behind the commanded
            // ramp: it overshoots by about 0.11 rad (a known limitation, bounded here at
            // 0.15 rad). The depart's path-holding law then trades heading for lateral
            // offset; the run ends within 0.05 rad of alpha either way.
            let depart_t = o.run.phases.iter().find(|p| p.1 == "depart").map_or(f64::NAN, |p| p.0);
            let at_depart = o
                .run
                .samples
                .iter()
                .find(|s| s.time_s >= depart_t)
                .map_or(f64::NAN, |s| s.bodies[2].angle_rad);
            let turn_err = wrap(at_depart - side * alpha);
            let end_err = change - side * alpha;
            eprintln!(
                "alpha {alpha:.3} side {side} {fold}: error at the turn's end {turn_err:+.4}, at the run's end {end_err:+.4} rad"
            );
            let tol = if fold == "stopped" { 0.005 } else { 0.15 };
            assert!(
                turn_err.abs() < tol,
                "alpha {alpha:.3}, side {side}, fold {fold}: turn ends {turn_err:+.4} rad off"
            );
            assert!(
                end_err.abs() < 0.05,
                "alpha {alpha:.3}, side {side}, fold {fold}: run ends {end_err:+.4} rad off"
            );
        }
    }
}
