//! Steady turning radii against the independent steady-state solver (analysis::steady),
//! the prototype's measurements (Fig. 10, a comparison only) and the 0.25 ms reference.

use crate::common::run;

/// One steady point: the scene's overrides and a label.
pub(crate) struct Point {
    pub(crate) label: String,
    pub(crate) set: Vec<String>,
}

fn point(label: String, set: &[String]) -> Point {
    // The explicit integrator at 1 ms, as issue 15 pinned it (tests/it/implicit.rs holds
    // the implicit one to the same solver at 5 ms).
    let mut all = vec![
        "sim.integrator=explicit".to_owned(),
        "sim.dt_s=0.001".to_owned(),
        "sim.solver_iterations=1".to_owned(),
        "sim.duration_s=16".to_owned(),
        "measure.fit_from_s=6".to_owned(),
    ];
    all.extend_from_slice(set);
    Point { label, set: all }
}

/// The points of issue 15: every Fig. 7 point, the three prototype points of Fig. 10,
/// Fig. 8 up to 2 m/s and Fig. 9 with v2t >= 0, each for both ground models.
pub(crate) fn steady_points() -> Vec<Point> {
    let mut out = Vec::new();
    for g in ["patch", "lumped"] {
        let ground = format!("ground.model={g}");
        for k in 0..10 {
            out.push(point(
                format!("fig7 {g} beta={k}pi/10"),
                &[
                    "robot.preset=paper-sim".into(),
                    format!("control.beta={k}pi/10"),
                    ground.clone(),
                ],
            ));
        }
        for b in ["0", "pi/2", "9pi/10"] {
            out.push(point(
                format!("fig10 {g} beta={b}"),
                &[
                    "robot.preset=prototype".into(),
                    format!("control.beta={b}"),
                    ground.clone(),
                ],
            ));
        }
        for v in [0.1, 1.0, 2.0] {
            out.push(point(
                format!("fig8 {g} v_t={v}"),
                &[
                    "robot.preset=paper-sim".into(),
                    "control.beta=2pi/3".into(),
                    format!("control.v_t_m_s={v}"),
                    ground.clone(),
                ],
            ));
        }
        for k in 0..10 {
            let v2 = k as f64 / 10.0;
            out.push(point(
                format!("fig9 {g} v2t={v2:.1}"),
                &[
                    "robot.preset=paper-sim".into(),
                    "control.beta=2pi/3".into(),
                    "control.v1t_m_s=1".into(),
                    format!("control.v2t_m_s={v2}"),
                    ground.clone(),
                ],
            ));
        }
    }
    out
}

#[test]
fn simulated_steady_turns_agree_with_the_independent_steady_state_solver() {
    // The solver (analysis::steady) balances the rigid V's forces and moments, centripetal
    // terms included, with the ground forces written again from docs/MODEL.md; the simulation
    // integrates three rapier bodies and two joints. At a 1 ms step their steady radius
    // and yaw rate agree to 1e-3 relative at every point; the kinematic r0 does not (it
    // is 3-15% off), so this test tells the dynamics from the formula.
    use ameoba::analysis::steady::compare;
    let points = steady_points();
    let results: Vec<_> = std::thread::scope(|s| {
        let chunks: Vec<_> = points.chunks(points.len().div_ceil(2)).collect();
        let h: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|p| {
                            let set: Vec<&str> = p.set.iter().map(String::as_str).collect();
                            compare(&crate::common::model(&set)).unwrap_or_else(|e| panic!("{}: {e}", p.label))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        h.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    eprintln!(
        "{:<26} {:>10} {:>10} {:>10} {:>10} {:>10} {:>9}",
        "point", "r solver", "r sim", "rel", "w solver", "rel", "r0 rel"
    );
    let mut worst = (0.0f64, String::new());
    let mut r0_far = 0;
    let mut failed: Vec<(&Point, &str, f64)> = Vec::new();
    for (p, c) in points.iter().zip(&results) {
        let r = c
            .solver
            .radius_m
            .unwrap_or_else(|| panic!("{}: the solver says straight", p.label));
        let dr = c
            .radius_rel
            .unwrap_or_else(|| panic!("{}: no simulated radius", p.label));
        let r0_rel = c.kinematic_r0_m / r - 1.0;
        eprintln!(
            "{:<26} {:>10.6} {:>10.6} {:>+10.2e} {:>10.6} {:>+10.2e} {:>+9.3}",
            p.label,
            r,
            c.sim_radius_m.unwrap(),
            dr,
            c.solver.omega_rad_s,
            c.omega_rel,
            r0_rel
        );
        for (what, e) in [("radius", dr), ("yaw rate", c.omega_rel)] {
            if e.abs() > 1e-3 {
                failed.push((p, what, e));
            }
            if e.abs() > worst.0 {
                worst = (e.abs(), format!("{} {what}", p.label));
            }
        }
        if r0_rel.abs() > 1e-2 {
            r0_far += 1;
        }
    }
    eprintln!("{} points, worst {:.2e} ({})", points.len(), worst.0, worst.1);
    // The difference is the explicit step's error, first order in omega dt: the tanh
    // lateral resistances (v_eps = 0.01 m/s) see the velocity of the step's start, which
    // the turn rotates by omega dt. Where a point is beyond 1e-3 at 1 ms (model B's spin
    // in place, omega = 3.4 rad/s), it must halve at 0.5 ms, to below 1e-3: converging
    // to the solver, not to something else. At most two such points.
    assert!(
        failed.len() <= 2,
        "beyond 1e-3 at 1 ms: {failed:?}",
        failed = failed.iter().map(|f| (&f.0.label, f.1, f.2)).collect::<Vec<_>>()
    );
    for (p, what, e) in failed {
        let mut set: Vec<&str> = p.set.iter().map(String::as_str).collect();
        set.push("sim.dt_s=0.0005");
        let c = compare(&crate::common::model(&set)).unwrap();
        let e2 = if what == "radius" {
            c.radius_rel.unwrap()
        } else {
            c.omega_rel
        };
        eprintln!(
            "{} {what}: {e:+.3e} at 1 ms, {e2:+.3e} at 0.5 ms (ratio {:.2})",
            p.label,
            e / e2
        );
        assert!(e2.abs() <= 1e-3, "{} {what}: {e2:+.3e} at 0.5 ms", p.label);
        assert!(
            (1.7..=2.3).contains(&(e / e2)),
            "{} {what}: not first order: {e:+.3e} -> {e2:+.3e}",
            p.label
        );
    }
    // README's table of the prototype's radii: the simulation and the solver, both models,
    // beside r0 and the measured radius (a comparison, not a tolerance), from these runs.
    let readme = std::fs::read_to_string("README.md").unwrap();
    let find = |label: &str| {
        let k = points.iter().position(|p| p.label == label).unwrap();
        &results[k]
    };
    for (b, measured) in [("0", "0.29"), ("pi/2", "0.56"), ("9pi/10", "2.46")] {
        let (a, l) = (
            find(&format!("fig10 patch beta={b}")),
            find(&format!("fig10 lumped beta={b}")),
        );
        let row = format!(
            "| prototype | {b} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {measured} |",
            a.sim_radius_m.unwrap(),
            a.solver.radius_m.unwrap(),
            l.sim_radius_m.unwrap(),
            l.solver.radius_m.unwrap(),
            a.kinematic_r0_m
        );
        assert!(readme.contains(&row), "README.md lacks the row `{row}`");
    }
    // The kinematic formula would fail this test almost everywhere.
    assert!(
        r0_far * 2 > points.len(),
        "r0 within 1% of the solver at most points: {r0_far}"
    );
}

#[test]
fn prototype_radii_beside_the_measured_ones() {
    // Fig. 10's measured radii are a comparison the report prints, not a tolerance the
    // dynamics must meet: this only guards the direction of the agreement the report
    // states (the simulated radius rises with beta through all three measured points).
    let mut last = 0.0;
    for (beta, measured) in [("0", 0.29), ("0.5pi", 0.56), ("0.9pi", 2.46)] {
        let o = run(&[
            &format!("control.beta={beta}"),
            "sim.duration_s=16",
            "measure.fit_from_s=6",
        ]);
        let r = o.summary.turn.as_ref().unwrap().metrics.radius_m.unwrap();
        eprintln!(
            "prototype beta {beta}: r = {r:.4} m, measured {measured} m ({:+.1}%)",
            100.0 * (r / measured - 1.0)
        );
        assert!(r > last, "beta {beta}: {r} m after {last} m");
        last = r;
    }
}

#[test]
fn default_solver_settings_stay_within_half_a_percent_of_a_quarter_millisecond_run() {
    // docs/PERFORMANCE.md: the explicit integrator's defaults (1 ms, 1 substep) come from its accuracy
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
    for (k, (b, (r, r_ref))) in betas.iter().zip(pairs.iter().copied()).enumerate() {
        let e = (r - r_ref) / r_ref;
        eprintln!(
            "beta {:.1}pi: default {r:.5} m, reference {r_ref:.5} m ({:+.4}%)",
            b / std::f64::consts::PI,
            100.0 * e
        );
        assert!(e.abs() < 0.005, "beta {b}: {r} vs {r_ref}");
        if e.abs() > worst.0 {
            worst = (e.abs(), k);
        }
    }
    // docs/PERFORMANCE.md's accuracy table is `ameoba accuracy`'s output: every row's
    // error, worst beta and rejection equal to a fresh run of the default grid (timings,
    // the cost column, excluded).
    use ameoba::analysis::accuracy::{Settings, markdown, measure_passes};
    let refs: Vec<f64> = pairs.iter().map(|p| p.1).collect();
    let grid: Vec<Settings> = [0.0005, 0.001, 0.002, 0.004]
        .into_iter()
        .flat_map(|dt_s| [1, 2, 4].map(|substeps| Settings { dt_s, substeps, pgs: 1 }))
        .collect();
    let rows: Vec<_> = std::thread::scope(|s| {
        let h: Vec<_> = grid
            .chunks(grid.len() / 2)
            .map(|chunk| {
                let refs = &refs;
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|st| measure_passes(*st, refs, "patch", 1))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        h.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    let without_cost = |line: &str| {
        let mut cells: Vec<&str> = line.split('|').collect();
        if cells.len() > 6 {
            cells.remove(6);
        }
        cells.join("|")
    };
    let doc = std::fs::read_to_string("docs/PERFORMANCE.md").unwrap();
    let fresh = markdown(&rows, d);
    for line in fresh.lines().skip(2) {
        let want = without_cost(line);
        assert!(
            doc.lines().any(|l| without_cost(l) == want),
            "docs/PERFORMANCE.md has no row `{want}` (cost excluded): rerun `ameoba accuracy`"
        );
    }
    // The worst default error is the row the defaults test above measured.
    let row = format!(
        "| 1 | 1 | 1 | {:.3}% | {:.1}pi |",
        100.0 * worst.0,
        worst.1 as f64 * 0.1
    );
    assert!(
        doc.contains(&row),
        "docs/PERFORMANCE.md has no row `{row}`: rerun `ameoba accuracy`"
    );
}

#[test]
fn a_radius_and_r0_only_for_a_steady_turn_and_the_summary_says_why() {
    let load = |p: &str, set: &[&str]| {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        ameoba::run::run_model(ameoba::model::load(std::path::Path::new(p), &set).unwrap())
    };
    // Straight: r0 is infinite and the heading does not turn.
    let o = load("scenes/prototype-straight.toml", &[]);
    let t = o.summary.turn.as_ref().unwrap();
    assert_eq!((t.metrics.radius_m, t.kinematic_r0_m), (None, None));
    assert!(
        t.not_steady.as_deref().unwrap().contains("less than pi/4"),
        "{:?}",
        t.not_steady
    );
    assert!(o.summary.human().contains("no steady turn"), "{}", o.summary.human());
    // A closed-loop drive through three corners: the commands change in the window, so the
    // 1.46 m "radius" with a 149 mm fit rms is not reported; the rms still is.
    let o = load("scenes/regression/drive-three-corners.toml", &[]);
    let t = o.summary.turn.as_ref().unwrap();
    assert_eq!(
        (t.metrics.radius_m, t.kinematic_r0_m, t.metrics.center_m),
        (None, None, None)
    );
    assert!(
        t.not_steady.as_deref().unwrap().contains("commands change"),
        "{:?}",
        t.not_steady
    );
    assert!(
        t.metrics.fit_residual_m.unwrap() > 0.05,
        "{:?}",
        t.metrics.fit_residual_m
    );
    // A steady turn that turns less than pi/4 in a short window: withheld.
    let o = load("scenes/prototype-turn-half-pi.toml", &["measure.fit_from_s=9.6"]);
    let t = o.summary.turn.as_ref().unwrap();
    assert!(t.metrics.heading_change_rad.abs() < std::f64::consts::FRAC_PI_4);
    assert_eq!(t.metrics.radius_m, None);
    // The same scene over its whole window: reported, beside r0.
    let o = load("scenes/prototype-turn-half-pi.toml", &[]);
    let t = o.summary.turn.as_ref().unwrap();
    assert!(t.not_steady.is_none() && t.metrics.radius_m.is_some() && t.kinematic_r0_m.is_some());
    // Fig. 8's spiral at 4 m/s: still a steady command, and its drift is reported.
    let o = load("scenes/sweeps/base-steady-turn.toml", &["control.v_t_m_s=4"]);
    let t = o.summary.turn.as_ref().unwrap();
    assert!(
        t.metrics.center_drift_m.unwrap() > 1e-3 && t.metrics.fit_residual_m.is_some(),
        "{t:?}"
    );
}
