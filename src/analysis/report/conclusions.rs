//! The report's closing sections: the paper's conclusions (a)-(c) on a strategy
//! comparison, and Table 2.

use std::f64::consts::PI;
use std::fmt::Write as _;

use super::{Doc, Done, MODELS, center_drift_m, f3, lookup, model_name, pct, rel, save, verdict};
use crate::analysis::optimize::Evaluation;
use crate::analysis::optimize::table2::{Objective, Table2Cell};
use crate::error::Error;
use crate::output::files::write_atomic;
use crate::output::plot::{Figure, Legend, Mark, Series};
use crate::spec::scene::GroundKind;

/// The conclusions (a)-(c); returns the strategy comparison's wall time (s).
pub(super) fn conclusions(
    doc: &mut Doc,
    fig7: &Done,
    fig8: &Done,
    fig10: &Done,
    pts7: &[verdict::Grid],
    pts8: &[verdict::Grid],
) -> Result<f64, Error> {
    let md = &mut doc.md;
    // Conclusions (a)-(c).
    let r_beta = &pts7[0];
    // From the first datum (NaN for none, printed as such).
    let span = |g: &verdict::Grid| {
        (
            g.iter().map(|p| p.1).reduce(f64::min).unwrap_or(f64::NAN),
            g.iter().map(|p| p.1).reduce(f64::max).unwrap_or(f64::NAN),
        )
    };
    let (rb_lo, rb_hi) = span(r_beta);
    let r_v = &pts8[0];
    let (rv_lo, rv_hi) = span(r_v);
    let corner = crate::analysis::optimize::Corner {
        robot: crate::spec::scene::RobotSpec::preset("prototype"),
        ground: GroundKind::Patch,
        b1_m: 1.0,
        b2_m: 1.0,
        alpha_rad: 0.5 * PI,
        v_t_m_s: 1.0,
        tuning: None,
        sim: None,
    };
    let tc = std::time::Instant::now();
    let strategies = crate::analysis::optimize::compare::compare(
        &corner,
        2.0 * PI / 3.0,
        0.5,
        &crate::analysis::optimize::Search::default(),
    )?;
    let compare_s = tc.elapsed().as_secs_f64();
    let drift_beta = {
        let rows = fig7.rows_where("ground.model", "patch");
        fig7.xy(&rows, "control.beta", "turn.center_drift_m")
    };
    let spiral = verdict::spirals_at_speed(
        center_drift_m(fig8, "patch", "4.0"),
        center_drift_m(fig8, "patch", "1.0"),
    );
    let _ = writeln!(
        md,
        "## The paper's conclusions\n\n\
         (a) \"beta regulates r more strongly and more stably than the track speed\": over beta = 0..0.9pi \
         model A's radius spans {rb_lo:.2}-{rb_hi:.2} m, over v_t = 0.1..4 m/s {rv_lo:.2}-{rv_hi:.2} m. Verdict: {}.\n\n\
         (b) \"line-configuration turning slips less, so costs less energy, than side-by-side skid turning, \
         which turns faster\", measured on one 1 m wide right-angle corner with `ameoba compare --b1 1.0 \
         --alpha pi/2` (prototype, model A; {compare_s:.1} s):\n\n\
         {}",
        verdict::beta_beats_speed(r_beta, &drift_beta, r_v, &spiral).md(),
        crate::analysis::optimize::compare::strategy_table(&strategies)
    );
    let opt = &strategies[0].result;
    let fixed = &strategies[1].result;
    let sbs = strategies.iter().find(|s| s.result.beta_rad == 0.0).map(|s| &s.result);
    if let Some(sbs) = sbs {
        let (d_transform, d_turn) = (sbs.transform_j - opt.transform_j, sbs.turn_j - opt.turn_j);
        let _ = writeln!(
            md,
            "\nOn the corner the skid turn's turn phase takes {:.2} s against {:.2} s for the line-configuration \
             turn at 2pi/3 with the same stopped folds, and the whole manoeuvre costs {} motor energy \
             against the energy-optimal one ({:.1} vs {:.1} J): {d_transform:+.1} J in the transformation, \
             {d_turn:+.1} J in the turn.\n",
            sbs.turn_time_s,
            fixed.turn_time_s,
            pct(rel(sbs.total_j, opt.total_j)),
            sbs.total_j,
            opt.total_j
        );
    }
    let _ = writeln!(
        md,
        "In steady turning (the Fig. 10 sweep, prototype, v_t = 1 m/s):\n\n\
         | beta | model | yaw rate (rad/s) | motor energy per turn (J) | slip per turn (J) |\n|---|---|---|---|---|"
    );
    let mut sbs_faster = true;
    let mut line_less_slip = true;
    let (mut line_cheaper, mut sbs_cheaper): (Vec<&str>, Vec<&str>) = (Vec::new(), Vec::new());
    let (mut missing_fast, mut missing_slip, mut missing_energy) = (Vec::new(), Vec::new(), Vec::new());
    for m in MODELS {
        let rows = fig10.rows_where("ground.model", m);
        let w = fig10.xy(&rows, "control.beta", "turn.omega_rad_s");
        let e = fig10.xy(&rows, "control.beta", "turn.energy_per_turn_j");
        let s = fig10.xy(&rows, "control.beta", "turn.slip_per_turn_j");
        for b in [0.0, 0.5 * PI, 0.9 * PI] {
            let _ = writeln!(
                md,
                "| {:.1}pi | {} | {} | {} | {} |",
                b / PI,
                model_name(m),
                f3(lookup(&w, b).map(f64::abs)),
                f3(lookup(&e, b)),
                f3(lookup(&s, b))
            );
        }
        // Each comparison needs both of its points: a missing one is named, not compared.
        let both = |p: &verdict::Grid, what: &str, missing: &mut Vec<String>| {
            let part = p.restrict(|b| b.abs() < 1e-6 || (b - 0.5 * PI).abs() < 1e-6);
            match part.gap() {
                None if part.len() == 2 => Some((part.pts[0].1, part.pts[1].1)),
                Some(why) => {
                    missing.push(format!("{} {what}: {why}", model_name(m)));
                    None
                }
                None => {
                    missing.push(format!("{} {what}: beta = 0 or pi/2 not in the sweep", model_name(m)));
                    None
                }
            }
        };
        if let Some((w0, w1)) = both(&w, "yaw rate", &mut missing_fast) {
            sbs_faster &= w0.abs() > w1.abs();
        }
        if let Some((s0, s1)) = both(&s, "slip per turn", &mut missing_slip) {
            line_less_slip &= s1 < s0;
        }
        match both(&e, "energy per turn", &mut missing_energy) {
            Some((e0, e1)) if e1 < e0 => line_cheaper.push(model_name(m)),
            Some(_) => sbs_cheaper.push(model_name(m)),
            None => {}
        }
    }
    let word = |holds: bool, missing: &[String]| {
        if missing.is_empty() {
            format!("**{}**", if holds { "agrees" } else { "disagrees" })
        } else {
            format!("**not judged** ({})", missing.join("; "))
        }
    };
    let list = |v: &[&str]| {
        if v.is_empty() {
            "neither".to_string()
        } else {
            v.join(" and ")
        }
    };
    let _ = writeln!(
        md,
        "\nSide by side turns faster: {} (criterion: a higher yaw rate at beta = 0 than at pi/2 in both \
         models). Line configuration slips less: {} (criterion: less slip dissipation per turn at pi/2 than \
         at beta = 0 in both models). Per turn of heading the motor \
         energy is lower in line configuration (pi/2) in {}, lower side by side in {}{}.\n",
        word(sbs_faster, &missing_fast),
        word(line_less_slip, &missing_slip),
        list(&line_cheaper),
        list(&sbs_cheaper),
        if missing_energy.is_empty() {
            String::new()
        } else {
            format!(" (not compared: {})", missing_energy.join("; "))
        }
    );

    Ok(compare_s)
}

/// Table 2 (when `table2`): the optimiser over 48 cells; returns its wall time (s).
pub(super) fn table2(doc: &mut Doc, table2: bool) -> Result<Option<f64>, Error> {
    if !table2 {
        return Ok(None);
    }
    let t = std::time::Instant::now();
    let cells = crate::analysis::optimize::table2::table2(
        &crate::spec::scene::RobotSpec::preset("prototype"),
        GroundKind::Patch,
        1.0,
        None,
        &crate::analysis::optimize::Search::default(),
    )?;
    crate::interrupt::check("Table 2 and REPORT.md")?;
    let table2_s = t.elapsed().as_secs_f64();
    table2_section(doc, &cells, table2_s)?;
    Ok(Some(table2_s))
}

/// The Table 2 section of `cells` (the optimiser's, or doctored ones in a test), its files
/// and plot.
pub(super) fn table2_section(doc: &mut Doc, cells: &[Table2Cell], table2_s: f64) -> Result<(), Error> {
    let out = doc.out;
    let md = &mut doc.md;
    let files = &mut doc.files;
    {
        let t2md = crate::analysis::optimize::table2::table2_md(cells);
        write_atomic(&out.join("table2.md"), |w| w.write_all(t2md.as_bytes()))?;
        write_atomic(&out.join("table2.csv"), |w| {
            w.write_all(crate::analysis::optimize::table2::table2_csv(cells).as_bytes())
        })?;
        files.push("table2.md".into());
        files.push("table2.csv".into());
        let mut s2 = Vec::new();
        let names = ["pi/6", "pi/3", "pi/2", "2pi/3"];
        for (k, n) in names.iter().enumerate() {
            let col: Vec<&Table2Cell> = cells.iter().skip(k).step_by(4).collect();
            s2.push(Series {
                name: format!("ours, alpha = {n}"),
                points: col
                    .iter()
                    .filter_map(|c| Some((c.b_m, c.optimum.best.as_ref()?.beta_rad / PI)))
                    .collect(),
                mark: Mark::LinePoints,
                color: Some(k),
            });
            s2.push(Series {
                name: format!("paper, alpha = {n}"),
                points: col.iter().filter_map(|c| Some((c.b_m, c.paper_beta_pi?))).collect(),
                mark: Mark::Dashed,
                color: Some(k),
            });
        }
        save(
            &Figure {
                title: "Table 2: energy-optimal configuration angle vs corridor width (prototype)".into(),
                x_label: "corridor width B (m)".into(),
                y_label: "optimal beta (units of pi)".into(),
                series: s2,
                equal_aspect: false,
                y_range: Some((0.0, 1.0)),
                legend: Legend::LowerRight,
            },
            out,
            "table2-beta-vs-width",
            files,
        )?;
        let _ = writeln!(
            md,
            "## Table 2: energy-optimal configuration angle\n\n\
             The optimiser over the 48 cells ({:.0} s; `table2.md`, `table2.csv` here, the discussion in \
             `docs/table2/README.md`).\n\n![Table 2](table2-beta-vs-width.png)\n\n\
             | objective | feasibility match | feasible in both | within 0.05pi | mean abs. difference |\n|---|---|---|---|---|",
            table2_s
        );
        for o in Objective::ALL {
            let a = crate::analysis::optimize::table2::agreement(cells, o);
            let _ = writeln!(
                md,
                "| {} | {} of 48 | {} | {} | {:.3}pi |",
                o.name(),
                a.feasibility_match,
                a.both_feasible,
                a.within_005pi,
                a.mean_abs_diff_pi
            );
        }
        let eq30 = crate::analysis::optimize::table2::agreement(cells, Objective::Eq30);
        let ours: Vec<f64> = cells
            .iter()
            .filter_map(|c| Some(c.optimum.best.as_ref()?.beta_rad / PI))
            .collect();
        let lo = ours.iter().copied().reduce(f64::min).unwrap_or(f64::NAN);
        let hi = ours.iter().copied().reduce(f64::max).unwrap_or(f64::NAN);
        // What a smaller beta would change, cell by cell: the optimum against the smallest
        // safe beta of the same cell (where they differ).
        let pairs: Vec<(&Evaluation, &Evaluation)> = cells
            .iter()
            .filter_map(|c| {
                let best = c.optimum.best.as_ref()?;
                let small = Objective::SmallestSafeBeta.pick(&c.optimum)?;
                (small.beta_rad < best.beta_rad).then_some((best, small))
            })
            .collect();
        let mean = |f: &dyn Fn(&(&Evaluation, &Evaluation)) -> f64| {
            pairs.iter().map(f).sum::<f64>() / pairs.len().max(1) as f64
        };
        let d_turn = mean(&|(b, s)| s.turn_j - b.turn_j);
        let d_transform = mean(&|(b, s)| s.transform_j - b.transform_j);
        let _ = writeln!(
            md,
            "\nEq. 30 against the paper: feasibility {}; optimal beta {}.\n\n\
             Our optimal beta ranges over {lo:.2}-{hi:.2}pi. In the {} cells where a smaller beta is also safe, \
             going from our optimum to the smallest safe beta changes the turn energy by {d_turn:+.1} J and the \
             transformation energy by {d_transform:+.1} J on average: the smaller beta {}.\n",
            verdict::table2_feasibility(eq30.feasibility_match, cells.len()).md(),
            verdict::table2_optimal_beta(eq30.within_005pi, eq30.both_feasible, cells.len()).md(),
            pairs.len(),
            if pairs.is_empty() {
                "does not occur"
            } else if !(d_turn.is_finite() && d_transform.is_finite()) {
                "is not judged: a safe candidate's energy is not finite"
            } else if d_turn + d_transform > 0.0 {
                if d_turn < 0.0 {
                    "saves turn energy but its deeper fold costs more than it saves"
                } else {
                    "costs more in both"
                }
            } else {
                "would cost less, yet was not chosen"
            }
        );
    }
    Ok(())
}
