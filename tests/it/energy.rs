//! The energy identity of MODEL.md section 8:
//! `track work + joint work = delta KE + ground dissipation`.

use ameoba::data::ground::GroundParams;
use ameoba::data::state::BodyState;
use ameoba::sim::ground::{GroundModel, PatchModel};
use nalgebra::Vector2;

use crate::common::run;

#[test]
fn identity_closes_on_a_10_s_rapier_turn() {
    for ground in ["patch", "lumped"] {
        let o = run(&["control.beta=0.6pi", &format!("ground.model={ground}")]);
        let e = &o.summary.energy;
        eprintln!(
            "{ground}: track {:.4} J, joint {:.4} J, dKE {:.4} J, dissipated {:.4} J, residual {:.3e}",
            e.track_work_j, e.joint_work_j, e.kinetic_delta_j, e.dissipated_j, e.identity_residual
        );
        assert!(e.track_work_j > 50.0, "the tracks did work");
        // The issue asks for 1%; the rapier run reaches about 1e-5.
        assert!(
            e.identity_residual < 1e-3,
            "{ground}: relative residual {}",
            e.identity_residual
        );
    }
}

#[test]
fn identity_closes_through_a_fold_with_joint_work() {
    // Folding from pi to 0.4pi with the tracks stopped: the joints do the work.
    let o = run(&[
        "control.beta=0.4pi",
        "control.v_t_m_s=0",
        "initial.beta=pi",
        "sim.duration_s=3",
    ]);
    let e = &o.summary.energy;
    eprintln!(
        "fold: joint work {:.4} J, dissipated {:.4} J, residual {:.3e}",
        e.joint_work_j, e.dissipated_j, e.identity_residual
    );
    assert!(
        e.joint_work_j > 1.0,
        "folding against friction costs joint work: {}",
        e.joint_work_j
    );
    assert!(e.track_work_j.abs() < 1e-9);
    assert!(e.identity_residual < 1e-2, "relative residual {}", e.identity_residual);
}

/// An independent integration of one free drive module under the patch model (no rapier,
/// no joints): symplectic Euler in f64, the same trapezoid bookkeeping. The identity
/// must close to round-off, which checks that the ground model's traction, slip power and
/// resistance power are consistent with the forces it returns.
#[test]
fn identity_closes_to_roundoff_for_an_exact_integration() {
    let params = GroundParams::default();
    let (m, l, b) = (3.5, 0.352, 0.146);
    let i = m * l * l / 12.0;
    let model = PatchModel::new(params, l, b, m * 9.81, 3.0 * 9.81);
    let mut s = BodyState {
        pos: Vector2::zeros(),
        angle_rad: 0.3,
        vel: Vector2::new(0.2, -0.1),
        omega_rad_s: 1.5,
    };
    let ke = |s: &BodyState| 0.5 * m * s.vel.norm_squared() + 0.5 * i * s.omega_rad_s.powi(2);
    let (ke0, dt) = (ke(&s), 1e-3);
    let (mut track, mut diss) = (0.0, 0.0);
    for step in 0..5000 {
        let v_t = 0.8 + 0.4 * (step as f64 * 2e-3).sin();
        let w = model.track(&s, v_t);
        let next = BodyState {
            vel: s.vel + w.force_n() / m * dt,
            omega_rad_s: s.omega_rad_s + w.torque_nm() / i * dt,
            ..s
        };
        let (slip_post, res_post) = w.dissipation_at(next.vel, next.omega_rad_s);
        track += w.track_power_w() * dt;
        diss += 0.5 * (w.slip_power_w + slip_post + w.resistance_power_w + res_post) * dt;
        s = BodyState {
            pos: s.pos + next.vel * dt,
            angle_rad: s.angle_rad + next.omega_rad_s * dt,
            ..next
        };
    }
    let residual = (track - (ke(&s) - ke0) - diss).abs() / track.abs();
    eprintln!("exact integration: track {track:.6} J, residual {residual:.3e}");
    assert!(track > 10.0);
    assert!(residual < 1e-12, "residual {residual}");
}

/// A model that bypasses the compile step's stability checks (an absurd joint gain)
/// diverges; the guard stops it with an error naming the step, time, body and value,
/// and the summary of what ran is marked partial.
#[test]
fn divergence_is_caught_by_the_guard() {
    let mut m = crate::common::model(&["control.beta=0.6pi", "initial.beta=pi", "sim.duration_s=2"]);
    m.robot.joint.kp_nm_rad = 1e8;
    m.robot.joint.max_torque_nm = 1e6;
    let o = ameoba::run::run_model(m);
    let f = o.fault.expect("the run must diverge");
    let msg = f.to_string();
    eprintln!("{msg}");
    assert!(f.step > 0 && f.step < 2000, "caught early, at step {}", f.step);
    assert!(["module1", "module2", "link"].contains(&f.body));
    assert!(msg.contains("step") && msg.contains(f.body) && msg.contains("dt"));
    assert!(o.summary.sim.partial);
    assert_eq!(o.summary.sim.steps, f.step);
    assert!(o.summary.sim.error.as_deref() == Some(msg.as_str()));
}
