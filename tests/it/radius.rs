//! Steady turning radii against the prototype's measurements (Fig. 10) and the
//! kinematic radius r0 (MODEL.md section 3).

use std::f64::consts::PI;

use crate::common::{rel, run};

#[test]
fn prototype_radii_within_15_percent_of_measured() {
    // Fig. 10: beta = 0 -> 0.29 m, pi/2 -> 0.56 m, 9pi/10 -> 2.46 m (v_t = 1 m/s).
    for (beta, measured) in [("0", 0.29), ("0.5pi", 0.56), ("0.9pi", 2.46)] {
        let o = run(&[
            &format!("control.beta={beta}"),
            "sim.duration_s=16",
            "measure.fit_from_s=6",
        ]);
        let t = &o.summary.turn.as_ref().unwrap().metrics;
        let r = t.radius_m.unwrap();
        eprintln!(
            "prototype beta {beta}: r = {r:.4} m, measured {measured} m ({:+.1}%)",
            100.0 * (r / measured - 1.0)
        );
        assert!(
            rel(r, measured) < 0.15,
            "beta {beta}: r = {r} m vs measured {measured} m"
        );
        assert!(
            t.fit_residual_m.unwrap() < 0.01 * r,
            "steady: fit residual {:?}",
            t.fit_residual_m
        );
    }
}

#[test]
fn paper_sim_radius_rises_with_beta_and_stays_near_r0() {
    let mut last = 0.0;
    for k in 0..10 {
        let beta = k as f64 * 0.1;
        let o = run(&[
            "robot.preset=paper-sim",
            &format!("control.beta={beta}pi"),
            "sim.duration_s=16",
            "measure.fit_from_s=6",
        ]);
        let t = &o.summary.turn.as_ref().unwrap().metrics;
        let r = t.radius_m.unwrap();
        let r0 = o.model.robot.kinematic_radius_m(beta * PI);
        eprintln!(
            "paper-sim beta {beta:.1}pi: r = {r:.4} m, r0 = {r0:.4} m ({:+.1}%)",
            100.0 * (r / r0 - 1.0)
        );
        assert!(r > last, "radius must rise with beta: {r} after {last}");
        assert!(rel(r, r0) < 0.15, "beta {beta}pi: r = {r} vs r0 = {r0}");
        last = r;
    }
}

#[test]
fn lumped_model_also_tracks_r0() {
    // Model B, the paper's lumped equations: same trend, same 15% band.
    for beta in [0.2, 0.5, 0.8] {
        let o = run(&[
            "robot.preset=paper-sim",
            "ground.model=lumped",
            &format!("control.beta={beta}pi"),
            "sim.duration_s=16",
            "measure.fit_from_s=6",
        ]);
        let r = o.summary.turn.as_ref().unwrap().metrics.radius_m.unwrap();
        let r0 = o.model.robot.kinematic_radius_m(beta * PI);
        assert!(rel(r, r0) < 0.15, "lumped beta {beta}pi: r = {r} vs r0 = {r0}");
    }
}

#[test]
fn default_solver_settings_stay_within_half_a_percent_of_a_quarter_millisecond_run() {
    // docs/PERFORMANCE.md: the defaults (1 ms, 1 substep) are chosen from the accuracy
    // table; at every Fig. 7 point their steady radius must stay within 0.5% of a run with
    // a 0.25 ms step and 4 substeps.
    use ameoba::analysis::accuracy::{REFERENCE, defaults, fig7_betas, radius_m};
    let d = defaults();
    assert_eq!(
        (d.dt_s, d.substeps, d.pgs),
        (0.001, 1, 1),
        "defaults changed: rerun `ameoba accuracy`"
    );
    let betas = fig7_betas();
    let pairs: Vec<(f64, f64)> = std::thread::scope(|s| {
        let h: Vec<_> = betas
            .iter()
            .map(|b| {
                s.spawn(move || {
                    (
                        radius_m(&d, *b, "patch").unwrap(),
                        radius_m(&REFERENCE, *b, "patch").unwrap(),
                    )
                })
            })
            .collect();
        h.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut worst = (0.0f64, 0usize);
    for (k, (b, (r, r_ref))) in betas.iter().zip(pairs).enumerate() {
        let e = (r - r_ref) / r_ref;
        eprintln!(
            "beta {:.1}pi: default {r:.5} m, reference {r_ref:.5} m ({:+.4}%)",
            b / PI,
            100.0 * e
        );
        assert!(e.abs() < 0.005, "beta {b}: {r} vs {r_ref}");
        if e.abs() > worst.0 {
            worst = (e.abs(), k);
        }
    }
    // docs/PERFORMANCE.md's accuracy table (printed by `ameoba accuracy`) holds this row:
    // its error and worst beta are these, not typed by hand. So is its 4 ms rejection.
    let doc = std::fs::read_to_string("docs/PERFORMANCE.md").unwrap();
    let row = format!(
        "| 1 | 1 | 1 | {:.3}% | {:.1}pi |",
        100.0 * worst.0,
        worst.1 as f64 * 0.1
    );
    assert!(
        doc.contains(&row),
        "docs/PERFORMANCE.md has no row `{row}`: rerun `ameoba accuracy`"
    );
    let s = ameoba::analysis::accuracy::Settings {
        dt_s: 0.004,
        substeps: 1,
        pgs: 1,
    };
    let why = radius_m(&s, 0.0, "patch").unwrap_err().to_string();
    let why = why.split(": field").last().unwrap();
    assert!(doc.contains(&format!("| 4 | 1 | 1 | rejected | | | {why} |")), "{why}");
}
