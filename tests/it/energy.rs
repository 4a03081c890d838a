//! The energy identity of docs/MODEL.md section 8:
//! `track work + joint work + constraint and contact work = delta KE + ground dissipation`,
//! the constraint and contact terms read back from rapier's solver (sim::constraint).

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
        // With rapier's constraint impulses booked, the run closes to f32 round-off.
        assert!(
            e.identity_residual < 1e-5,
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
    assert!(e.identity_residual < 1e-5, "relative residual {}", e.identity_residual);
}

/// An independent integration of one free drive module under the patch model (no rapier,
/// no joints): symplectic Euler in f64, the same trapezoid bookkeeping. The identity
/// must close to round-off (the bookkeeping), and the law's dissipation measured element
/// by element at each step's evaluation velocity must equal the remainder there (the
/// law's forces oppose their slips, and its torque and `F_long` are its elements').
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
    let (mut track, mut diss, mut measured, mut remainder) = (0.0, 0.0, 0.0, 0.0);
    for step in 0..5000 {
        let v_t = 0.8 + 0.4 * (step as f64 * 2e-3).sin();
        let w = model.track(&s, v_t);
        let next = BodyState {
            vel: s.vel + w.force_n() / m * dt,
            omega_rad_s: s.omega_rad_s + w.torque_nm() / i * dt,
            ..s
        };
        let (slip_pre, res_pre) = w.dissipation_at(s.vel, s.omega_rad_s);
        let (slip_post, res_post) = w.dissipation_at(next.vel, next.omega_rad_s);
        track += w.track_power_w() * dt;
        diss += 0.5 * (slip_pre + slip_post + res_pre + res_post) * dt;
        measured += w.law.total_w() * dt;
        remainder += (slip_pre + res_pre) * dt;
        assert!(w.law.min_power_w >= 0.0, "step {step}: {:?}", w.law);
        s = BodyState {
            pos: s.pos + next.vel * dt,
            angle_rad: s.angle_rad + next.omega_rad_s * dt,
            ..next
        };
    }
    let residual = (track - (ke(&s) - ke0) - diss).abs() / track.abs();
    let gap = (measured - remainder).abs() / remainder;
    eprintln!(
        "exact integration: track {track:.6} J, residual {residual:.3e}; measured {measured:.6} J against \
         the remainder {remainder:.6} J, {gap:.1e} apart; the ledger's trapezoid {diss:.6} J"
    );
    assert!(track > 10.0);
    assert!(residual < 1e-12, "residual {residual}");
    assert!(gap < 1e-12, "gap {gap}");
}

/// A model that bypasses the compile step's stability checks (an absurd joint gain)
/// diverges; the guard stops it with an error naming the step, time, body and value,
/// and the summary of what ran is marked partial.
#[test]
fn divergence_is_caught_by_the_guard() {
    // The explicit integrator: an absurd gain is what makes it diverge.
    let mut m = crate::common::model(&[
        "control.beta=0.6pi",
        "initial.beta=pi",
        "sim.duration_s=2",
        "sim.integrator=explicit",
    ]);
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

/// Every bundled scene (`scenes/` and `scenes/regression/`), in name order.
fn bundled_scenes() -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for dir in ["scenes", "scenes/regression"] {
        for entry in std::fs::read_dir(dir).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().is_some_and(|e| e == "toml") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Runs every bundled scene with the overrides `set`, prints its ledger row and holds the
/// identity and the booked impulses to 1e-5; returns each scene's energy summary.
pub(crate) fn bundled_ledgers(set: &[&str]) -> Vec<(std::path::PathBuf, ameoba::measure::summary::EnergyFacts)> {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let scenes = bundled_scenes();
    assert!(scenes.len() >= 12, "{scenes:?}");
    eprintln!(
        "{:<34} {:>11} {:>11} {:>11} {:>10} {:>10} {:>10}",
        "scene", "joint c (J)", "normal (J)", "friction(J)", "residual", "mismatch", "unbooked"
    );
    let mut out = Vec::new();
    for path in scenes {
        let model = ameoba::model::load(&path, &set).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // How far from the world's origin the robot goes: its start, and the ends of its
        // corridor's segments (a route over a map runs along them).
        let far_m = model
            .corridor
            .iter()
            .flat_map(|c| c.segments.iter().flat_map(|s| [s.start.norm(), s.end.norm()]))
            .fold(model.initial.x_m.hypot(model.initial.y_m), f64::max);
        let arm_m = model.robot.arm_m();
        let o = ameoba::run::run_model(model);
        assert!(o.fault.is_none(), "{}: {:?}", path.display(), o.fault);
        let e = o.summary.energy;
        eprintln!(
            "{:<34} {:>11.3e} {:>11.3e} {:>11.3e} {:>10.2e} {:>10.2e} {:>10.2e}",
            path.file_stem().unwrap().to_string_lossy(),
            e.joint_constraint_work_j,
            e.contact_normal_work_j,
            e.contact_friction_work_j,
            e.identity_residual,
            e.max_impulse_mismatch_n_s,
            e.identity_residual_unbooked
        );
        assert!(
            e.identity_residual <= 1e-5,
            "{}: residual {:.3e}",
            path.display(),
            e.identity_residual
        );
        // rapier's f32 rounds an impulse to about 1e-6 of itself: hard wall contacts
        // (several N s in a step, a route over a map under model B) are held to that
        // share of their size. It also rounds positions to an ulp of their distance from
        // the world's origin (f32::EPSILON of it, within a factor of two), so the lever
        // arms its solver takes from the anchors' and centres' positions are off by up
        // to a few ulps there: on a map tens of metres across, the angular impulses by
        // that share of the largest impulse, over the arm length (at 88 m, 1.6e-5 N s
        // of 0.2; the same route with the map's origin moved 44 m nearer, 5.2e-6). A
        // contact impulse left unbooked would miss by all of itself.
        let lever = 4.0 * f64::from(f32::EPSILON) * far_m / arm_m;
        let allowed = 1e-5 * (1.0 + e.max_constraint_impulse_n_s) + lever * e.max_constraint_impulse_n_s;
        assert!(
            e.max_impulse_mismatch_n_s <= allowed,
            "{}: booked impulses differ from the momentum change by {:.3e} N s (allowed {allowed:.3e})",
            path.display(),
            e.max_impulse_mismatch_n_s
        );
        // The ground law's dissipation measured where it acts: every patch element's and
        // every resistance term's power >= 0, and their total the remainder of the law's
        // wrench to 1e-6 (src/measure/summary.rs shows both failing on doctored laws). Model
        // B's turning moment is a sum of moments that cancel: its power may be -1e-33 W.
        let g = &e.law;
        eprintln!(
            "{:<34} measured {:>10.4} J, remainder {:>10.4} J, gap {:.1e}, smallest power {:.2e} W, \
             ledger's slip {:.4} J against measured {:.4} J, discretisation {:.2e}",
            "",
            g.measured_j,
            g.remainder_j,
            g.relative_gap,
            g.min_power_w.unwrap(),
            e.slip_dissipated_j,
            g.slip_j,
            g.discretisation_j / e.dissipated_j
        );
        assert!(
            g.min_power_w.unwrap() >= ameoba::measure::summary::MIN_LAW_POWER_W,
            "{}: {}",
            path.display(),
            g.verdict
        );
        assert!(g.relative_gap <= 1e-6, "{}: {}", path.display(), g.verdict);
        assert!(g.dissipative, "{}: {}", path.display(), g.verdict);
        out.push((path, e));
    }
    out
}

#[test]
fn identity_closes_to_1e5_in_every_bundled_scene_with_the_constraint_terms_booked() {
    // The ledger books rapier's joint constraint impulses and the wall contacts' normal
    // and friction impulses; with them the identity closes to f32 round-off (about 1e-7).
    // Without them it did not: the last column is the residual the ledger had before.
    // The booked impulses are also held to what each body's momentum change implies.
    // The explicit integrator at 1 ms, as issue 15 measured it (tests/it/implicit.rs runs
    // the same with the implicit default).
    let mut with_contacts = 0;
    for (path, e) in bundled_ledgers(&["sim.integrator=explicit", "sim.dt_s=0.001"]) {
        if e.contact_normal_work_j != 0.0 {
            with_contacts += 1;
            // Where walls were hit, the contact and constraint terms are what closes it.
            assert!(e.identity_residual_unbooked > 1e-3, "{}", path.display());
        }
    }
    assert!(
        with_contacts >= 3,
        "the bundled collisions book contact work: {with_contacts}"
    );
}

#[test]
fn identity_closes_for_a_robot_driven_into_a_corridor_narrower_than_itself() {
    // A funnel from 0.5 m to 0.1 m (the prototype is 0.146 m wide): the robot wedges in,
    // the walls push back on both sides, and the ledger still closes.
    let text = r#"
name = "funnel"
[robot]
preset = "prototype"
[control]
type = "constant"
beta = "pi"
v_t_m_s = 1.0
[sim]
duration_s = 5.0
[[corridor.wall]]
name = "north"
points = [[-1.0, 0.25], [1.5, 0.25], [3.5, 0.05], [6.0, 0.05]]
[[corridor.wall]]
name = "south"
points = [[-1.0, -0.25], [1.5, -0.25], [3.5, -0.05], [6.0, -0.05]]
"#;
    let o = ameoba::run::run_model(ameoba::model::from_str("funnel.toml", text, &[]).unwrap());
    assert!(o.fault.is_none(), "{:?}", o.fault);
    let e = &o.summary.energy;
    eprintln!(
        "funnel: contacts {} , normal {:.3e} J, friction {:.3e} J, joint c {:.3e} J, residual {:.2e} (unbooked {:.2e})",
        o.summary.collisions.len(),
        e.contact_normal_work_j,
        e.contact_friction_work_j,
        e.joint_constraint_work_j,
        e.identity_residual,
        e.identity_residual_unbooked
    );
    assert!(
        !o.summary.collisions.is_empty() && e.contact_friction_work_j < 0.0,
        "it wedged: {e:?}"
    );
    assert!(e.identity_residual <= 1e-5, "residual {:.3e}", e.identity_residual);
    assert!(
        e.identity_residual_unbooked > 1e-3,
        "unbooked {:.3e}",
        e.identity_residual_unbooked
    );
}

#[test]
fn joint_constraint_work_is_the_position_correction_and_falls_with_the_step() {
    // Ideal joints do no work: what rapier's joint impulses do is its position correction,
    // first order in the step (prototype spin: -0.046 J at 1 ms, -0.023 J at 0.5 ms).
    let work = |dt: &str| {
        let o = run(&[
            "control.beta=0",
            &format!("sim.dt_s={dt}"),
            "sim.duration_s=6",
            "sim.integrator=explicit",
        ]);
        o.summary.energy.joint_constraint_work_j
    };
    let (w1, w2, w4) = (work("0.001"), work("0.0005"), work("0.00025"));
    eprintln!("joint constraint work: {w1:.4e} J at 1 ms, {w2:.4e} at 0.5 ms, {w4:.4e} at 0.25 ms");
    assert!(w1 < 0.0, "it dissipates: {w1}");
    for (a, b) in [(w1, w2), (w2, w4)] {
        assert!((1.8..=2.2).contains(&(a / b)), "not first order: {a} -> {b}");
    }
}

#[test]
fn with_substeps_the_booked_joint_impulse_is_the_last_substeps_and_the_check_says_so() {
    // rapier writes back each joint row's impulse of the last substep only: with 4
    // substeps about three quarters of the step's constraint impulse is not booked. The
    // momentum check measures it, so the ledger cannot silently claim to be complete.
    let o = run(&["control.beta=0", "sim.solver_iterations=4", "sim.duration_s=6"]);
    let e = &o.summary.energy;
    let missing = e.max_impulse_mismatch_n_s / e.max_constraint_impulse_n_s;
    eprintln!(
        "4 substeps: mismatch {:.3e} of {:.3e} N s ({:.0}%), residual {:.2e}, unbooked {:.2e}",
        e.max_impulse_mismatch_n_s,
        e.max_constraint_impulse_n_s,
        100.0 * missing,
        e.identity_residual,
        e.identity_residual_unbooked
    );
    assert!((0.6..=0.9).contains(&missing), "{missing}");
}

#[test]
fn model_b_dissipates_term_by_term_in_every_bundled_scene_under_both_integrators() {
    // The bundled scenes run model A; here every one runs model B (traction, R_x, R_y and
    // the turning moment M_g each measured against its own velocity), explicit at 1 ms and
    // implicit at its 5 ms default. `bundled_ledgers` holds each to the same checks.
    for integrator in [
        &["sim.integrator=explicit", "sim.dt_s=0.001"][..],
        &["sim.integrator=implicit"][..],
    ] {
        let set: Vec<&str> = integrator.iter().copied().chain(["ground.model=lumped"]).collect();
        let rows = bundled_ledgers(&set);
        // Model B's resistance terms all did something somewhere.
        let sum = |f: fn(&ameoba::measure::summary::LawFacts) -> f64| rows.iter().map(|(_, e)| f(&e.law)).sum::<f64>();
        assert!(sum(|g| g.lateral_j) > 1.0 && sum(|g| g.turning_j) > 1.0 && sum(|g| g.rolling_j) > 1.0);
    }
}
