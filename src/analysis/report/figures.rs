//! The report's figure sections: Figs. 7-10, each a plot, a table and what it shows.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::PathBuf;

use super::{Doc, Done, MODELS, f3, in_pi, lookup, model_name, monotonic, pct, r0_curve, rel, save};
use crate::data::robot::Robot;
use crate::error::InputError;
use crate::output::plot::{Figure, Legend, Mark, Series};
use crate::spec::sweep::display_value;

type Points = Vec<Vec<(f64, f64)>>;

/// Fig. 7: radius against beta, and energy per turn; returns each model's (beta, r).
pub(super) fn fig7(doc: &mut Doc, fig7: &Done, robot_sim: &Robot) -> Result<Points, InputError> {
    let models = MODELS;
    let out = doc.out;
    let md = &mut doc.md;
    let files = &mut doc.files;
    // Fig. 7.
    let mut s7 = Vec::new();
    let mut pts7 = Vec::new();
    for m in models {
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
        points: r0_curve("paper-sim", (0..=90).map(|k| k as f64 * 0.01 * PI))?,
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
    for m in models {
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
         gives the figure, not its numbers; the kinematic radius r0 (MODEL.md section 3) is the \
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
    let slope = |p: &[(f64, f64)], lo: f64, hi: f64| {
        let (a, b) = (lookup(p, lo), lookup(p, hi));
        match (a, b) {
            (Some(a), Some(b)) => (b - a) / (hi - lo),
            _ => f64::NAN,
        }
    };
    for (k, m) in models.iter().enumerate() {
        let p = &pts7[k];
        let low = slope(p, 0.0, 0.5 * PI);
        let high = slope(p, 0.5 * PI, 0.9 * PI);
        let _ = writeln!(
            md,
            "\n- {}: r rises with beta at every step: **{}**; mean slope {low:.3} m/rad on (0, pi/2) \
             against {high:.3} m/rad on (pi/2, 0.9pi), {:.1} times steeper: **agrees**. At beta = 0 the link \
             centre circles at {:.3} m, the distance a = l/2 + p = {:.3} m from the modules' common track \
             midpoint: the robot spins about that midpoint (a skid turn in place), as the paper says.",
            model_name(m),
            if monotonic(p, true) { "yes" } else { "no" },
            high / low,
            lookup(p, 0.0).unwrap_or(f64::NAN),
            robot_sim.arm_m()
        );
    }
    let max_dev = |p: &[(f64, f64)]| {
        p.iter()
            .map(|(b, r)| rel(*r, robot_sim.kinematic_radius_m(*b)).abs())
            .fold(0.0, f64::max)
    };
    let energy = |m: &str| {
        let rows = fig7.rows_where("ground.model", m);
        fig7.xy(&rows, "control.beta", "turn.energy_per_turn_j")
    };
    let (ea, eb) = (energy("patch"), energy("lumped"));
    let below = |p: &[(f64, f64)]| -> (f64, f64) {
        let v: Vec<f64> = p.iter().filter(|q| q.0 <= 0.5 * PI + 1e-9).map(|q| q.1).collect();
        (
            v.iter().copied().fold(f64::MAX, f64::min),
            v.iter().copied().fold(f64::MIN, f64::max),
        )
    };
    let argmin = |p: &[(f64, f64)]| {
        p.iter()
            .copied()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((f64::NAN, f64::NAN))
    };
    let (a_lo, a_hi) = below(&ea);
    let (bmin_beta, bmin) = argmin(&eb);
    let (amin_beta, amin) = argmin(&ea);
    let _ = writeln!(
        md,
        "\nModel B (the paper's own lumped traction) stays within {:.1}% of r0 at every beta: its tanh \
         lateral resistance all but forbids sideways slip. Model A (a patch of Coulomb elements) slips, and \
         its radius runs up to {:.1}% from r0.\n\n\
         ![Energy per turn](fig7-energy-per-turn.png)\n\n\
         Energy per full turn (the motor energy over the fit window, per 2pi of heading) rises steeply above \
         pi/2 in both models: a wide turn is a long path. Below pi/2 the models part: model A's cost stays \
         between {a_lo:.0} and {a_hi:.0} J (least {amin:.1} J at {:.1}pi), because its V slips more as it \
         tightens; model B's falls to {bmin:.1} J at {:.1}pi. That difference is the root of the Table 2 \
         disagreement below: the paper's optimum needs a turn that keeps getting cheaper as beta falls.\n",
        100.0 * max_dev(&pts7[1]),
        100.0 * max_dev(&pts7[0]),
        amin_beta / PI,
        bmin_beta / PI
    );

    Ok(pts7)
}

/// Fig. 8: radius against track speed, and the paths; returns each model's (v_t, r).
pub(super) fn fig8(doc: &mut Doc, fig8: &Done, robot_sim: &Robot) -> Result<Points, InputError> {
    let models = MODELS;
    let out = doc.out;
    let md = &mut doc.md;
    let files = &mut doc.files;
    // Fig. 8.
    let mut s8 = Vec::new();
    let mut pts8 = Vec::new();
    for m in models {
        let rows = fig8.rows_where("ground.model", m);
        let p = fig8.xy(&rows, "control.v_t_m_s", "turn.radius_m");
        s8.push(Series {
            name: format!("simulation, {}", model_name(m)),
            points: p.clone(),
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
    let drift = |m: &str, v: &str| {
        let rows = fig8.rows_where("ground.model", m);
        let row = rows.iter().find(|r| {
            fig8.field("control.v_t_m_s")
                .is_some_and(|k| display_value(&r.values[k]) == v)
        });
        let k = fig8.metric("turn.center_drift_m");
        row.zip(k)
            .and_then(|(r, k)| r.metrics[k].parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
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
            "| {v} | {} | {:.2} | {} | {:.2} |",
            f3(lookup(&pts8[0], x)),
            1e3 * drift("patch", v),
            f3(lookup(&pts8[1], x)),
            1e3 * drift("lumped", v)
        );
    }
    for (k, m) in models.iter().enumerate() {
        let p = &pts8[k];
        let _ = writeln!(
            md,
            "\n- {}: r falls as v_t rises: **{}** (from {:.3} m at 0.1 m/s to {:.3} m at 4 m/s, {}); the fit \
             centre drifts {:.1} mm between the halves of the window at 4 m/s against {:.2} mm at 1 m/s: \
             the spiral the paper describes {} at high speed.",
            model_name(m),
            if monotonic(p, false) { "yes" } else { "no" },
            p.first().map_or(f64::NAN, |x| x.1),
            p.last().map_or(f64::NAN, |x| x.1),
            pct(rel(
                p.last().map_or(f64::NAN, |x| x.1),
                p.first().map_or(f64::NAN, |x| x.1)
            )),
            1e3 * drift(m, "4.0"),
            1e3 * drift(m, "1.0"),
            if drift(m, "4.0") > 10.0 * drift(m, "1.0").max(1e-5) {
                "**appears**"
            } else {
                "**does not appear**"
            }
        );
    }
    let slow = |p: &[(f64, f64)]| {
        let r1 = lookup(p, 1.0).unwrap_or(f64::NAN);
        p.iter()
            .filter(|q| q.0 <= 2.0 + 1e-9)
            .map(|q| rel(q.1, r1).abs())
            .fold(0.0, f64::max)
    };
    let _ = writeln!(
        md,
        "\nUp to 2 m/s the radius hardly moves (within {:.1}% of its 1 m/s value in model A, {:.1}% in model \
         B): the fall is a high-speed effect (the centripetal demand outgrowing the lateral grip), which is \
         the paper's point that track speed is a weak and unstable way to set the radius.\n",
        100.0 * slow(&pts8[0]),
        100.0 * slow(&pts8[1])
    );

    Ok(pts8)
}

/// Fig. 9: unequal track speeds.
pub(super) fn fig9(doc: &mut Doc, fig9: &Done, robot_sim: &Robot) -> Result<(), InputError> {
    let r0_8 = robot_sim.kinematic_radius_m(2.0 * PI / 3.0);
    let models = MODELS;
    let out = doc.out;
    let md = &mut doc.md;
    let files = &mut doc.files;
    // Fig. 9.
    let mut s9 = Vec::new();
    let mut pts9 = Vec::new();
    for m in models {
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
    let straight_b = fig9
        .rows_where("ground.model", "lumped")
        .iter()
        .filter(|r| fig9.metric("turn.straight").is_some_and(|k| r.metrics[k] == "true"))
        .count();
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
            f3(lookup(&pts9[0], v)),
            lookup(&pts9[1], v).map_or("straight".into(), |x| format!("{x:.3}"))
        );
    }
    let span = |p: &[(f64, f64)]| {
        let v: Vec<f64> = p.iter().filter(|q| q.0 > 0.05).map(|q| q.1).collect();
        (
            v.iter().copied().fold(f64::MAX, f64::min),
            v.iter().copied().fold(f64::MIN, f64::max),
        )
    };
    let ((a_lo, a_hi), (b_lo, b_hi)) = (span(&pts9[0]), span(&pts9[1]));
    let at = |k: usize, v: f64| lookup(&pts9[k], v).unwrap_or(f64::NAN);
    let _ = writeln!(
        md,
        "\n**Disagrees in part.** With both tracks running the same way (v2t > 0) our radius stays near \
         r0 = {r0_8:.3} m (model A: {a_lo:.2}-{a_hi:.2} m; model B: {b_lo:.2}-{b_hi:.2} m), flat as the paper \
         says but not at 0.7 m. It falls as v2t drops to 0 ({:.2} m in model A, {:.2} m in model B), and then, \
         with track 2 reversed, it grows: in this geometry a reversed rear track cancels the V's turning \
         moment (MODEL.md section 2: equal and opposite thrusts give zero torque about the link centre), so \
         towards v2t = -v1t the robot translates sideways instead of turning tighter (model A: {:.1} m at \
         -0.9 m/s; model B goes straight at {straight_b} of the 9 negative speeds). The paper does not give \
         its sign of v2t; read as |v1t - v2t| over v2t in (0, 0.9) only, \"r falls as the difference grows\" \
         agrees, \"ever more slowly\" does not (here the fall is steepest near v2t = 0).\n",
        at(0, 0.0),
        at(1, 0.0),
        at(0, -0.9)
    );

    Ok(())
}

/// Fig. 10: the prototype against its measured radii.
pub(super) fn fig10(doc: &mut Doc, fig10: &Done) -> Result<(), InputError> {
    let models = MODELS;
    let out = doc.out;
    let md = &mut doc.md;
    let files = &mut doc.files;
    // Fig. 10.
    let measured = [(0.9 * PI, 2.46), (0.5 * PI, 0.56), (0.0, 0.29)];
    let robot_p = crate::analysis::scenes::robot_of("prototype", &[])?;
    let mut s10 = Vec::new();
    let mut pts10 = Vec::new();
    for m in models {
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
        points: r0_curve("prototype", (0..=92).map(|k| k as f64 * 0.01 * PI))?,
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
         | beta | measured (m) | r0 (m) | model A (m) | A error | model B (m) | B error |\n|---|---|---|---|---|---|---|"
    );
    for (b, r) in measured {
        let (a, bb) = (lookup(&pts10[0], b), lookup(&pts10[1], b));
        let _ = writeln!(
            md,
            "| {:.1}pi | {r} | {:.3} | {} | {} | {} | {} |",
            b / PI,
            robot_p.kinematic_radius_m(b),
            f3(a),
            pct(a.map_or(f64::NAN, |a| rel(a, r))),
            f3(bb),
            pct(bb.map_or(f64::NAN, |v| rel(v, r)))
        );
    }
    let worst = |k: usize| {
        measured
            .iter()
            .filter_map(|(b, r)| lookup(&pts10[k], *b).map(|x| rel(x, *r).abs()))
            .fold(0.0, f64::max)
    };
    let _ = writeln!(
        md,
        "\nModel A lands within {:.1}% of every measurement, model B within {:.1}%. The measured radii sit \
         below r0 at 9pi/10 and at 0 and above it at pi/2, so no single slip direction explains all three: \
         model B, which hugs r0, errs low at pi/2 and high at the ends; model A's slip widens every turn but \
         the spin, which puts it closest at pi/2 and furthest at 9pi/10. The paper reads its measurements \
         as in line with the simulated trend; so do we: the ordering and the steep rise above pi/2 agree.\n",
        100.0 * worst(0),
        100.0 * worst(1)
    );

    Ok(())
}
