//! The report's figure sections: Figs. 7-10, each a plot, a table and what it shows.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::PathBuf;

use super::{Doc, Done, MODELS, center_drift_m, f3, in_pi, lookup, model_name, pct, r0_curve, rel, save, verdict};
use crate::data::robot::Robot;
use crate::error::InputError;
use crate::output::plot::{Figure, Legend, Mark, Series};
use crate::spec::sweep::display_value;

type Points = Vec<verdict::Grid>;

/// `within X%`, the largest of `err` over a complete grid (from its first point), or
/// `not judged (k of N points missing: ...)`.
fn within(g: &verdict::Grid, err: impl Fn(&(f64, f64)) -> f64) -> String {
    match (g.gap(), g.max_of(err)) {
        (None, Some(w)) if w.is_finite() => format!("within {:.1}%", 100.0 * w),
        (Some(why), _) => format!("not judged ({why})"),
        _ => "not judged (no finite error)".into(),
    }
}

/// Fig. 7: radius against beta, and energy per turn; returns each model's (beta, r).
pub(super) fn fig7(doc: &mut Doc, fig7: &Done, robot_sim: &Robot) -> Result<Points, InputError> {
    let out = doc.out;
    let md = &mut doc.md;
    let files = &mut doc.files;
    // Fig. 7.
    let mut s7 = Vec::new();
    let mut pts7 = Vec::new();
    for m in MODELS {
        let rows = fig7.rows_where("ground.model", m);
        let p = fig7.xy(&rows, "control.beta", "turn.radius_m");
        s7.push(Series {
            name: format!("simulation, {}", model_name(m)),
            points: in_pi(&p),
            mark: Mark::LinePoints,
            color: None,
        });
        pts7.push(p);
    }
    s7.push(Series {
        name: "kinematic r0 (no slip)".into(),
        points: r0_curve(
            &crate::spec::scene::RobotSpec::preset("paper-sim"),
            (0..=90).map(|k| k as f64 * 0.01 * PI),
        )?,
        mark: Mark::Dashed,
        color: None,
    });
    save(
        &Figure {
            title: "Fig. 7: steady turning radius vs configuration angle (paper-sim, v_t = 1 m/s)".into(),
            x_label: "configuration angle beta (units of pi)".into(),
            y_label: "turning radius of the link centre r (m)".into(),
            series: s7,
            equal_aspect: false,
            y_range: None,
            legend: Legend::UpperLeft,
        },
        out,
        "fig7-radius-vs-beta",
        files,
    )?;
    let mut e7 = Vec::new();
    for m in MODELS {
        let rows = fig7.rows_where("ground.model", m);
        e7.push(Series {
            name: format!("simulation, {}", model_name(m)),
            points: in_pi(&fig7.xy(&rows, "control.beta", "turn.energy_per_turn_j")),
            mark: Mark::LinePoints,
            color: None,
        });
    }
    save(
        &Figure {
            title: "Motor energy per full turn vs configuration angle (paper-sim, v_t = 1 m/s)".into(),
            x_label: "configuration angle beta (units of pi)".into(),
            y_label: "motor energy per 2 pi of heading (J)".into(),
            series: e7,
            equal_aspect: false,
            y_range: None,
            legend: Legend::UpperLeft,
        },
        out,
        "fig7-energy-per-turn",
        files,
    )?;
    let _ = writeln!(
        md,
        "## Fig. 7: radius vs configuration angle\n\n\
         Paper: \"r rises with beta; on (0, pi/2) beta changes r little, on (pi/2, pi) it regulates r \
         strongly; at beta = 0 the robot skid-turns in place.\" (paper-sim robot, v_t = 1 m/s.) The paper \
         gives the figure, not its numbers; the kinematic radius r0 (docs/MODEL.md section 3) is the \
         paper's constraint r = r0 made explicit and is the reference here.\n\n\
         ![Fig. 7](fig7-radius-vs-beta.png)\n\n\
         | beta | r0 (m) | model A r (m) | A vs r0 | model B r (m) | B vs r0 |\n|---|---|---|---|---|---|"
    );
    for k in 0..10 {
        let b = k as f64 * 0.1 * PI;
        let r0 = robot_sim.kinematic_radius_m(b);
        let (a, bb) = (lookup(&pts7[0], b), lookup(&pts7[1], b));
        let _ = writeln!(
            md,
            "| {:.1}pi | {r0:.3} | {} | {} | {} | {} |",
            k as f64 * 0.1,
            f3(a),
            pct(a.map_or(f64::NAN, |a| rel(a, r0))),
            f3(bb),
            pct(bb.map_or(f64::NAN, |v| rel(v, r0)))
        );
    }
    for (k, m) in MODELS.iter().enumerate() {
        let p = &pts7[k];
        let r_spin = lookup(p, 0.0).unwrap_or(f64::NAN);
        let _ = writeln!(
            md,
            "\n- {}: \"r rises with beta\": {}. \"On (pi/2, pi) beta regulates r strongly\": {}. At beta = 0 \
             the link centre circles at {r_spin:.3} m, {} from a = l/2 + p = {:.3} m, the distance from the \
             link centre to the midpoint of the two track centres about which a side-by-side robot spins.",
            model_name(m),
            verdict::rises_with_beta(p).md(),
            verdict::regulates_above_half_pi(p).md(),
            pct(rel(r_spin, robot_sim.arm_m())),
            robot_sim.arm_m()
        );
    }
    let max_dev = |p: &verdict::Grid| within(p, |(b, r)| rel(*r, robot_sim.kinematic_radius_m(*b)).abs());
    let energy = |m: &str| {
        let rows = fig7.rows_where("ground.model", m);
        fig7.xy(&rows, "control.beta", "turn.energy_per_turn_j")
    };
    let (ea, eb) = (energy("patch"), energy("lumped"));
    let trend = |p: &[(f64, f64)], from: f64, to: f64| {
        let (a, b) = (lookup(p, from).unwrap_or(f64::NAN), lookup(p, to).unwrap_or(f64::NAN));
        let word = if b < a {
            "falls"
        } else if b > a {
            "rises"
        } else {
            "stays"
        };
        format!(
            "{word} from {a:.1} J at {:.1}pi to {b:.1} J at {:.1}pi",
            from / PI,
            to / PI
        )
    };
    let _ = writeln!(
        md,
        "\nModel B (the paper's own lumped traction) stays {} of r0 at every beta, model A (a \
         patch of Coulomb elements) {}.\n\n\
         ![Energy per turn](fig7-energy-per-turn.png)\n\n\
         Motor energy per turn of heading (over the fit window, per 2pi): above pi/2 it {} in model A and {} \
         in model B; below pi/2, as the V tightens, it {} in model A and {} in model B.\n",
        max_dev(&pts7[1]),
        max_dev(&pts7[0]),
        trend(&ea, 0.5 * PI, 0.9 * PI),
        trend(&eb, 0.5 * PI, 0.9 * PI),
        trend(&ea, 0.5 * PI, 0.1 * PI),
        trend(&eb, 0.5 * PI, 0.1 * PI),
    );

    Ok(pts7)
}

/// Fig. 8: radius against track speed, and the paths; returns each model's (v_t, r).
pub(super) fn fig8(doc: &mut Doc, fig8: &Done, robot_sim: &Robot) -> Result<Points, InputError> {
    let out = doc.out;
    let md = &mut doc.md;
    let files = &mut doc.files;
    // Fig. 8.
    let mut s8 = Vec::new();
    let mut pts8 = Vec::new();
    for m in MODELS {
        let rows = fig8.rows_where("ground.model", m);
        let p = fig8.xy(&rows, "control.v_t_m_s", "turn.radius_m");
        s8.push(Series {
            name: format!("simulation, {}", model_name(m)),
            points: p.pts.clone(),
            mark: Mark::LinePoints,
            color: None,
        });
        pts8.push(p);
    }
    let r0_8 = robot_sim.kinematic_radius_m(2.0 * PI / 3.0);
    s8.push(Series {
        name: "kinematic r0".into(),
        points: vec![(0.1, r0_8), (4.0, r0_8)],
        mark: Mark::Dashed,
        color: None,
    });
    save(
        &Figure {
            title: "Fig. 8: steady turning radius vs track speed (paper-sim, beta = 2pi/3)".into(),
            x_label: "track speed v_t (m/s)".into(),
            y_label: "turning radius r (m)".into(),
            series: s8,
            equal_aspect: false,
            y_range: None,
            legend: Legend::UpperRight,
        },
        out,
        "fig8-radius-vs-speed",
        files,
    )?;
    // Trajectories (model A), from the sweep's trajectory files.
    let traj_dir = crate::batch::journal::trajectory_dir(&out.join("fig8.csv"));
    let mut st = Vec::new();
    for r in fig8.rows_where("ground.model", "patch") {
        let path = traj_dir.join(format!("run-{:05}.csv", r.index));
        let t = crate::batch::csv::Table::read(&path)?;
        let (cx, cy) = (t.col("trajectory", "link_x_m")?, t.col("trajectory", "link_y_m")?);
        let pts = t
            .rows
            .iter()
            .filter_map(|row| Some((row.get(cx)?.parse().ok()?, row.get(cy)?.parse().ok()?)))
            .collect();
        let v = fig8
            .field("control.v_t_m_s")
            .map_or(String::new(), |k| display_value(&r.values[k]));
        st.push(Series {
            name: format!("v_t = {v} m/s"),
            points: pts,
            mark: Mark::Line,
            color: None,
        });
    }
    save(
        &Figure {
            title: "Fig. 8: link-centre paths, 16 s from rest (paper-sim, beta = 2pi/3, model A)".into(),
            x_label: "x (m)".into(),
            y_label: "y (m)".into(),
            series: st,
            equal_aspect: true,
            y_range: None,
            legend: Legend::UpperLeft,
        },
        out,
        "fig8-trajectories",
        files,
    )?;
    files.push(PathBuf::from("fig8-trajectories"));
    let drift = |m: &str, v: &str| center_drift_m(fig8, m, v);
    let _ = writeln!(
        md,
        "## Fig. 8: radius vs track speed\n\n\
         Paper: \"r falls as v_t rises; at high track speed the path does not close, its centre drifts, \
         like a spiral, so the radius is hard to control.\" (beta = 2pi/3.)\n\n\
         ![Fig. 8](fig8-radius-vs-speed.png)\n\n![Fig. 8 paths](fig8-trajectories.png)\n\n\
         | v_t (m/s) | model A r (m) | A centre drift (mm) | model B r (m) | B centre drift (mm) |\n|---|---|---|---|---|"
    );
    for v in ["0.1", "1.0", "2.0", "3.0", "4.0"] {
        let x: f64 = v.parse().unwrap_or(f64::NAN);
        let _ = writeln!(
            md,
            "| {v} | {} | {} | {} | {} |",
            f3(lookup(&pts8[0], x)),
            drift("patch", v).map_or("-".into(), |d| format!("{:.2}", 1e3 * d)),
            f3(lookup(&pts8[1], x)),
            drift("lumped", v).map_or("-".into(), |d| format!("{:.2}", 1e3 * d))
        );
    }
    for (k, m) in MODELS.iter().enumerate() {
        let p = &pts8[k];
        let _ = writeln!(
            md,
            "\n- {}: \"r falls as v_t rises\": {}. \"At high speed the path spirals\": {}.",
            model_name(m),
            verdict::falls_with_speed(p).md(),
            verdict::spirals_at_speed(drift(m, "4.0"), drift(m, "1.0")).md(),
        );
    }
    let change = |p: &verdict::Grid, lo: f64, hi: f64| {
        let part = p.restrict(|v| v >= lo - 1e-9 && v <= hi + 1e-9);
        match lookup(p, 1.0) {
            Some(r1) => within(&part, |q| rel(q.1, r1).abs()),
            None => "not judged (no radius at 1 m/s)".into(),
        }
    };
    let _ = writeln!(
        md,
        "\nUp to 2 m/s the radius stays {} of its 1 m/s value in model A and {} in model B; \
         between 2 and 4 m/s it moves {} and {} from it.\n",
        change(&pts8[0], 0.0, 2.0),
        change(&pts8[1], 0.0, 2.0),
        change(&pts8[0], 2.0, 4.0).replacen("within", "up to", 1),
        change(&pts8[1], 2.0, 4.0).replacen("within", "up to", 1),
    );

    Ok(pts8)
}

/// Fig. 9: unequal track speeds.
pub(super) fn fig9(doc: &mut Doc, fig9: &Done, robot_sim: &Robot) -> Result<(), InputError> {
    let r0_8 = robot_sim.kinematic_radius_m(2.0 * PI / 3.0);
    let out = doc.out;
    let md = &mut doc.md;
    let files = &mut doc.files;
    // Fig. 9.
    let mut s9 = Vec::new();
    let mut pts9 = Vec::new();
    for m in MODELS {
        let rows = fig9.rows_where("ground.model", m);
        let p = fig9.xy(&rows, "control.v2t_m_s", "turn.radius_m");
        s9.push(Series {
            name: format!("simulation, {} (r <= 4 m shown)", model_name(m)),
            points: p.iter().copied().filter(|q| q.1 <= 4.0).collect(),
            mark: Mark::LinePoints,
            color: None,
        });
        pts9.push(p);
    }
    save(
        &Figure {
            title: "Fig. 9: steady turning radius vs track 2 speed (paper-sim, beta = 2pi/3, v1t = 1 m/s)".into(),
            x_label: "track 2 speed v2t (m/s)".into(),
            y_label: "turning radius r (m)".into(),
            series: s9,
            equal_aspect: false,
            y_range: Some((0.0, 4.0)),
            legend: Legend::UpperRight,
        },
        out,
        "fig9-radius-vs-v2t",
        files,
    )?;
    // Runs without a steady turn (the heading turned less than pi/4 in the fit window)
    // have no radius: count them among model B's negative speeds.
    let (unsteady_b, negative_b) = {
        let rows = fig9.rows_where("ground.model", "lumped");
        let with_radius = fig9.xy(&rows, "control.v2t_m_s", "turn.radius_m");
        let all = fig9.xy(&rows, "control.v2t_m_s", "turn.omega_rad_s");
        let negative = |p: &&(f64, f64)| p.0 < 0.0;
        let n = all.iter().filter(negative).count();
        (n - with_radius.iter().filter(negative).count(), n)
    };
    let _ = writeln!(
        md,
        "## Fig. 9: unequal track speeds\n\n\
         Paper: \"r falls as the track speed difference grows, ever more slowly; when the two modules' \
         tracks run the same way r stays near 0.7 m.\" (beta = 2pi/3, v1t = 1 m/s, v2t in (-0.9, 0.9) m/s.)\n\n\
         ![Fig. 9](fig9-radius-vs-v2t.png)\n\n\
         | v2t (m/s) | model A r (m) | model B r (m) |\n|---|---|---|"
    );
    for k in 0..19 {
        let v = -0.9 + 0.1 * k as f64;
        let v = (v * 10.0).round() / 10.0;
        let _ = writeln!(
            md,
            "| {v:.1} | {} | {} |",
            lookup(&pts9[0], v).map_or("-".into(), |x| format!("{x:.3}")),
            lookup(&pts9[1], v).map_or("-".into(), |x| format!("{x:.3}"))
        );
    }
    let at = |k: usize, v: f64| lookup(&pts9[k], v).unwrap_or(f64::NAN);
    let _ = writeln!(
        md,
        "\n\\- : no steady turn: the heading turned less than pi/4 in the fit window (`turn.heading_change_rad` \
         in fig9.csv), so no radius is reported."
    );
    for (k, m) in MODELS.iter().enumerate() {
        let _ = writeln!(
            md,
            "\n- {}: \"r stays near 0.7 m when both tracks run the same way\": {}. \"r falls as the speed \
             difference grows\": {}.",
            model_name(m),
            verdict::near_07_when_same_way(&pts9[k]).md(),
            verdict::falls_as_difference_grows(&pts9[k]).md(),
        );
    }
    // "Ever more slowly": the fall over the first tenth of the speed difference against the last.
    let fall = |k: usize, from: f64, to: f64| at(k, from) - at(k, to);
    let (first_a, last_a) = (fall(0, 0.9, 0.8), fall(0, 0.1, 0.0));
    let _ = writeln!(
        md,
        "\nThe kinematic radius at this beta is r0 = {r0_8:.3} m. As v2t goes from 0.9 to 0.8 m/s model A's \
         radius falls by {:.3} m, from 0.1 to 0 m/s by {:.3} m: the fall is {} as the difference grows \
         (the paper: \"ever more slowly\").",
        first_a,
        last_a,
        if last_a < first_a { "slower" } else { "faster" }
    );
    let (r_zero, r_rev) = (at(0, 0.0), at(0, -0.9));
    if r_rev > r_zero {
        let _ = writeln!(
            md,
            "With track 2 reversed the radius grows again: model A's is {r_zero:.2} m at v2t = 0 and {r_rev:.1} m \
             at -0.9 m/s, and model B turns less than pi/4 in the fit window at {unsteady_b} of the {negative_b} negative speeds. Equal and opposite \
             track thrusts give no torque about the link centre (docs/MODEL.md section 2), so towards v2t = -v1t \
             the V translates sideways instead of turning tighter. The paper does not give its sign of v2t.\n"
        );
    } else {
        let _ = writeln!(
            md,
            "With track 2 reversed model A's radius goes from {r_zero:.2} m at v2t = 0 to {r_rev:.2} m at \
             -0.9 m/s; model B turns less than pi/4 in the fit window at {unsteady_b} of the {negative_b} negative speeds.\n"
        );
    }

    Ok(())
}

/// Fig. 10: the prototype against its measured radii.
pub(super) fn fig10(doc: &mut Doc, fig10: &Done) -> Result<(), InputError> {
    let out = doc.out;
    let md = &mut doc.md;
    let files = &mut doc.files;
    // Fig. 10.
    let measured = [(0.9 * PI, 2.46), (0.5 * PI, 0.56), (0.0, 0.29)];
    let robot_p = crate::analysis::scenes::robot_of(&crate::spec::scene::RobotSpec::preset("prototype"), &[])?;
    let mut s10 = Vec::new();
    let mut pts10 = Vec::new();
    for m in MODELS {
        let rows = fig10.rows_where("ground.model", m);
        let p = fig10.xy(&rows, "control.beta", "turn.radius_m");
        s10.push(Series {
            name: format!("simulation, {}", model_name(m)),
            points: in_pi(&p),
            mark: Mark::Points,
            color: None,
        });
        pts10.push(p);
    }
    s10.push(Series {
        name: "kinematic r0 (prototype)".into(),
        points: r0_curve(
            &crate::spec::scene::RobotSpec::preset("prototype"),
            (0..=92).map(|k| k as f64 * 0.01 * PI),
        )?,
        mark: Mark::Dashed,
        color: None,
    });
    s10.push(Series {
        name: "measured on the prototype (Fig. 10)".into(),
        points: measured.iter().map(|(b, r)| (b / PI, *r)).collect(),
        mark: Mark::Crosses,
        color: None,
    });
    save(
        &Figure {
            title: "Fig. 10: prototype radii, simulated and measured (v_t = 1 m/s)".into(),
            x_label: "configuration angle beta (units of pi)".into(),
            y_label: "turning radius r (m)".into(),
            series: s10,
            equal_aspect: false,
            y_range: None,
            legend: Legend::UpperLeft,
        },
        out,
        "fig10-prototype",
        files,
    )?;
    let _ = writeln!(
        md,
        "## Fig. 10: the prototype, measured\n\n\
         Paper: measured radii 2.46 m at beta = 9pi/10, 0.56 m at pi/2, 0.29 m side by side (beta = 0), \
         \"basically in line with the simulated trend, given slip\".\n\n\
         ![Fig. 10](fig10-prototype.png)\n\n\
         Criterion of each verdict: the simulated radius within 15% of the measured one.\n\n\
         | beta | measured (m) | r0 (m) | model A (m) | A error | A | model B (m) | B error | B |\n|---|---|---|---|---|---|---|---|---|"
    );
    let judge = |x: Option<f64>, r: f64| x.map_or("not judged", |x| verdict::near_measured(x, r).word());
    for (b, r) in measured {
        let (a, bb) = (lookup(&pts10[0], b), lookup(&pts10[1], b));
        let _ = writeln!(
            md,
            "| {:.1}pi | {r} | {:.3} | {} | {} | {} | {} | {} | {} |",
            b / PI,
            robot_p.kinematic_radius_m(b),
            f3(a),
            pct(a.map_or(f64::NAN, |a| rel(a, r))),
            judge(a, r),
            f3(bb),
            pct(bb.map_or(f64::NAN, |v| rel(v, r))),
            judge(bb, r)
        );
    }
    // Over the three measured angles: each must have run.
    let worst = |k: usize| {
        let at: Vec<f64> = measured.iter().map(|m| m.0).collect();
        let part = pts10[k].restrict(|b| at.iter().any(|a| (a - b).abs() < 1e-6));
        within(&part, |(b, x)| {
            let r = measured
                .iter()
                .find(|m| (m.0 - b).abs() < 1e-6)
                .map_or(f64::NAN, |m| m.1);
            rel(*x, r).abs()
        })
    };
    let side = |x: f64, of: f64| if x < of { "below" } else { "above" };
    let sides: Vec<String> = measured
        .iter()
        .map(|(b, r)| format!("{} r0 at {:.1}pi", side(*r, robot_p.kinematic_radius_m(*b)), b / PI))
        .collect();
    let errs = |k: usize| -> Vec<String> {
        measured
            .iter()
            .map(|(b, r)| {
                lookup(&pts10[k], *b).map_or("-".into(), |x| {
                    format!("{} at {:.1}pi", if x < *r { "low" } else { "high" }, b / PI)
                })
            })
            .collect()
    };
    // The measured ordering of the three radii, and whether each model's simulated radii
    // come in the same order.
    let order = |v: &[f64]| {
        let mut i: Vec<usize> = (0..v.len()).collect();
        i.sort_by(|a, b| v[*a].total_cmp(&v[*b]));
        i
    };
    let meas: Vec<f64> = measured.iter().map(|m| m.1).collect();
    let same_order = |k: usize| {
        let sim: Vec<f64> = measured
            .iter()
            .map(|(b, _)| lookup(&pts10[k], *b).unwrap_or(f64::NAN))
            .collect();
        order(&sim) == order(&meas)
    };
    let _ = writeln!(
        md,
        "\nModel A lands {} of every measurement, model B {}. The measurements sit {}. \
         Model A errs {}; model B errs {}. The simulated radii come in the measured order in model A: {}; in \
         model B: {}.\n",
        worst(0),
        worst(1),
        sides.join(", "),
        errs(0).join(", "),
        errs(1).join(", "),
        if same_order(0) { "yes" } else { "no" },
        if same_order(1) { "yes" } else { "no" },
    );

    Ok(())
}
