//! Energy of manoeuvres and the energy-optimal turn.

use std::f64::consts::PI;

use ameoba::analysis::optimize::{Corner, Search, optimize};
use ameoba::data::plan::FoldMode;

use crate::common::run;

/// A corner of width `b_m` (both segments) and turn `alpha_rad` for the prototype on
/// model A at 1 m/s.
fn prototype_corner(b_m: f64, alpha_rad: f64) -> Corner {
    Corner {
        robot: ameoba::spec::scene::RobotSpec::preset("prototype"),
        ground: ameoba::spec::scene::GroundKind::Patch,
        b1_m: b_m,
        b2_m: b_m,
        alpha_rad,
        v_t_m_s: 1.0,
        tuning: None,
        sim: None,
    }
}

#[test]
fn phase_energies_partition_the_run() {
    let text = std::fs::read_to_string("scenes/regression/wide-right-turn-clean.toml").unwrap();
    let o = ameoba::run::run_model(ameoba::model::from_str("w.toml", &text, &[]).unwrap());
    let e = &o.summary.energy;
    let names: Vec<&str> = e.phases.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["approach", "fold", "turn", "unfold", "depart", "done"]);
    let track: f64 = e.phases.iter().map(|p| p.track_work_j).sum();
    let joint: f64 = e.phases.iter().map(|p| p.joint_work_j).sum();
    let elec: f64 = e.phases.iter().map(|p| p.electrical_j).sum();
    assert!((track - e.track_work_j).abs() < 1e-9 && (joint - e.joint_work_j).abs() < 1e-9);
    assert!((elec - e.electrical_j).abs() < 1e-9);
    let m = e.manoeuvre.as_ref().unwrap();
    assert!(m.turn_j > 0.0 && (m.total_j - m.transform_j - m.turn_j).abs() < 1e-12);
    // With the tracks stopped, the fold's energy is joint work.
    let fold_phase = e.phases.iter().find(|p| p.name == "fold").unwrap();
    assert!(
        fold_phase.joint_work_j > 0.9 * fold_phase.electrical_j,
        "{fold_phase:?}"
    );
    // The objective runs from the start of the fold to the exit gate (docs/MODEL.md
    // section 8.3). The same scene cut off at the first step past the gate has drawn the
    // approach's energy plus the objective plus at most that one step's energy.
    let fold = e.phases.iter().find(|p| p.name == "fold").unwrap();
    let approach = e.phases.iter().find(|p| p.name == "approach").unwrap();
    assert!((approach.start_s + approach.duration_s - fold.start_s).abs() < 1e-12);
    let gate_s = fold.start_s + m.time_s;
    let dt = o.model.sim.dt_s;
    let cut_s = (gate_s / dt).ceil() * dt;
    let cut =
        ameoba::run::run_model(ameoba::model::from_str("w.toml", &text, &[format!("sim.duration_s={cut_s}")]).unwrap());
    let drawn = cut.summary.energy.electrical_j - approach.electrical_j;
    let step_j = 60.0 * dt; // well above the motors' power in one step
    assert!(
        drawn >= m.total_j - 1e-9 && drawn <= m.total_j + step_j,
        "to the first step past the gate ({cut_s} s, gate {gate_s} s): {drawn} J against the objective {} J",
        m.total_j
    );
    // Where the cut run ended: the link centre just past the gate, 1 m beyond the turn end.
    let plan = match &o.model.control {
        ameoba::data::plan::ControlProgram::Turn { plan, .. } => plan.clone(),
        _ => unreachable!(),
    };
    let (seg, gate_m) = plan.exit_gate();
    assert!((gate_m - seg.along_m(plan.turn_end) - 1.0).abs() < 1e-12);
    let f = &cut.summary.final_pose;
    let past_m = seg.along_m(nalgebra::Vector2::new(f.x_m, f.y_m)) - gate_m;
    assert!((0.0..=1.5 * dt).contains(&past_m), "{past_m} m past the gate");
}

#[test]
fn internal_losses_and_efficiency_follow_eqs_25_and_28() {
    // tau_ci = 0.1 N m, sprocket 0.04 m, both belts at 1 m/s for 5 s:
    // 2 x 0.1 x (1 / 0.04) x 5 = 25 J.
    let o = run(&[
        "control.beta=pi",
        "sim.duration_s=5",
        "robot.drive.internal_loss_torque_nm=0.1",
        "robot.drive.sprocket_radius_m=0.04",
        "robot.drive.efficiency=0.8",
    ]);
    let e = &o.summary.energy;
    assert!((e.internal_loss_j - 25.0).abs() < 1e-6, "{}", e.internal_loss_j);
    // Driving straight, every motor's work is positive: drawn = (work + losses) / eta.
    assert!(
        (e.electrical_j - (e.track_work_j + e.joint_work_j.max(0.0) + 25.0) / 0.8).abs() < 1e-3,
        "{e:?}"
    );
}

#[test]
fn folding_while_driving_costs_less_joint_work() {
    // docs/MODEL.md section 8: with the belts running a slow swing meets a nearly viscous
    // force instead of full Coulomb friction.
    let text = std::fs::read_to_string("scenes/regression/wide-right-turn-clean.toml").unwrap();
    let stopped = ameoba::run::run_model(ameoba::model::from_str("w.toml", &text, &[]).unwrap());
    let driving =
        ameoba::run::run_model(ameoba::model::from_str("w.toml", &text, &["control.fold=driving".into()]).unwrap());
    let (s, d) = (
        stopped.summary.energy.manoeuvre.unwrap(),
        driving.summary.energy.manoeuvre.unwrap(),
    );
    eprintln!(
        "transform joint work: stopped {:.3} J, driving {:.3} J",
        s.transform_joint_work_j, d.transform_joint_work_j
    );
    assert!(d.transform_joint_work_j < 0.7 * s.transform_joint_work_j);
    assert!(driving.summary.collisions.is_empty());
    assert!(
        d.time_s < s.time_s,
        "driving folds are quicker: {} vs {} s",
        d.time_s,
        s.time_s
    );
}

#[test]
fn optimizer_winner_replays_without_contact_and_impossible_corner_says_why() {
    let corner = prototype_corner(0.65, PI / 3.0);
    let search = Search {
        betas_rad: vec![0.5 * PI, 0.6 * PI, 0.7 * PI],
        offset_fracs: vec![0.5],
        refine_steps: 2,
        fold_modes: vec![FoldMode::Stopped, FoldMode::Driving],
    };
    let o = optimize(&corner, &search).unwrap();
    let best = o.best.clone().expect("a 0.65 m corner has a safe turn");
    // The grid simulated here, apart from the optimiser's bookkeeping: each candidate's
    // scene run directly and judged by this test (no wall contact, the manoeuvre done).
    // The optimiser's winner costs no more than the cheapest of them (its refinement can
    // only find less).
    let robot = ameoba::analysis::scenes::robot_of(&ameoba::spec::scene::RobotSpec::preset("prototype"), &[]).unwrap();
    let mut cheapest = f64::INFINITY;
    for &fold in &search.fold_modes {
        for &beta in &search.betas_rad {
            let case =
                ameoba::analysis::optimize::turn_case(&robot, &corner, beta, 0.5 * corner.b1_m, 0.5 * corner.b2_m);
            let scene = ameoba::analysis::optimize::manoeuvre_scene(&corner, &case, fold, None);
            let run = ameoba::run::run_model(ameoba::model::compile_generated("grid.toml", &scene, &[]).unwrap());
            let done = run.summary.phases.last().is_some_and(|p| p.1 == "done");
            let deepest = run
                .run
                .samples
                .iter()
                .map(|s| (PI - s.beta_rad).abs())
                .fold(0.0, f64::max);
            if run.summary.collisions.is_empty() && done && deepest >= (PI - beta) - 0.05 {
                cheapest = cheapest.min(run.summary.energy.manoeuvre.unwrap().total_j);
            }
        }
    }
    assert!(cheapest.is_finite(), "no safe grid point found by the test");
    assert!(
        best.total_j <= cheapest + 1e-9,
        "optimiser {} J, cheapest grid point {cheapest} J",
        best.total_j
    );
    // Replay the winner as its own scene.
    let case = ameoba::analysis::optimize::turn_case(&robot, &corner, best.beta_rad, best.d1_m, best.d2_m);
    let text = ameoba::spec::source::to_toml(&ameoba::analysis::optimize::manoeuvre_scene(
        &corner, &case, best.fold, None,
    ))
    .unwrap();
    let replay = ameoba::run::run_model(ameoba::model::from_str("replay.toml", &text, &[]).unwrap());
    assert!(replay.summary.collisions.is_empty(), "{:?}", replay.summary.collisions);
    let m = replay.summary.energy.manoeuvre.unwrap();
    assert!(
        (m.total_j - best.total_j).abs() < 1e-9,
        "deterministic replay: {} vs {}",
        m.total_j,
        best.total_j
    );

    let narrow = Corner {
        b1_m: 0.25,
        b2_m: 0.25,
        ..corner
    };
    let o = optimize(
        &narrow,
        &Search {
            refine_steps: 0,
            ..search
        },
    )
    .unwrap();
    assert!(o.best.is_none());
    let why = o.why_none.unwrap();
    assert!(why.contains("touches") || why.contains("fit"), "{why}");
}

#[test]
fn strategy_comparison_runs_every_strategy() {
    let corner = prototype_corner(0.75, PI / 2.0);
    let search = Search {
        betas_rad: vec![0.6 * PI, 0.7 * PI],
        offset_fracs: vec![0.5],
        refine_steps: 0,
        fold_modes: vec![FoldMode::Stopped],
    };
    let rows = ameoba::analysis::optimize::compare::compare(&corner, 2.0 * PI / 3.0, 0.5, &search).unwrap();
    assert_eq!(rows.len(), 5);
    assert!(rows[0].result.safe, "{:?}", rows[0]);
    let (equal, differential) = (&rows[1].result, &rows[4].result);
    assert_eq!(equal.beta_rad, differential.beta_rad);
    // Track 2 at half speed: the turn phase takes longer and costs differently.
    assert!(differential.safe && equal.safe);
    assert!(
        differential.time_s > equal.time_s + 0.2,
        "{} vs {}",
        differential.time_s,
        equal.time_s
    );
    assert!((differential.turn_j - equal.turn_j).abs() > 0.5);
    // Side by side at 0.75 m: the fold to beta = 0 swings the tracks about 0.5 m towards
    // the inner wall and the unfold about 0.57 m along the corridor; no offset passes.
    let sbs = &rows[3].result;
    assert_eq!(sbs.beta_rad, 0.0);
    assert!(!sbs.safe);
    assert!(sbs.reason.as_deref().unwrap().contains("swings the tracks"), "{sbs:?}");
}

#[test]
fn side_by_side_turns_faster_but_costs_more_where_the_corridor_allows_it() {
    // The paper's conclusion (c) measured on a 1 m corner, which has room for the fold to
    // side by side: the skid turn's turn phase is quicker than the line-configuration turn
    // at a fixed beta, the whole manoeuvre costs more than the energy-optimal one.
    let corner = prototype_corner(1.0, PI / 2.0);
    let search = Search {
        betas_rad: vec![0.6 * PI, 0.65 * PI],
        offset_fracs: vec![0.5],
        refine_steps: 0,
        fold_modes: vec![FoldMode::Stopped, FoldMode::Driving],
    };
    let rows = ameoba::analysis::optimize::compare::compare(&corner, 2.0 * PI / 3.0, 0.5, &search).unwrap();
    let (optimal, fixed, sbs) = (&rows[0].result, &rows[1].result, &rows[3].result);
    assert!(optimal.safe && fixed.safe && sbs.safe, "{rows:?}");
    assert!(sbs.min_clearance_m > 0.0);
    assert!(
        sbs.turn_time_s < 0.7 * fixed.turn_time_s,
        "{} vs {}",
        sbs.turn_time_s,
        fixed.turn_time_s
    );
    assert!(
        sbs.total_j > 1.3 * optimal.total_j,
        "{} vs {}",
        sbs.total_j,
        optimal.total_j
    );
}

#[test]
fn drive_stops_before_an_impossible_corner_and_says_why() {
    let out = crate::common::ameoba(&["drive", "scenes/drive-impossible-corner.toml", "--quick"]);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert_eq!(out.status.code(), Some(1), "{stdout}{stderr}");
    assert!(
        stderr.contains("stopped before corner 1") && stderr.contains("no safe manoeuvre"),
        "{stderr}"
    );
    // The first corner was driven, without contact, and the robot stopped short of the second.
    assert!(stdout.contains("drive   1 of 2 corners, 0 wall contacts"), "{stdout}");
    assert!(stdout.contains("stop_before_corner = 1"), "{stdout}");
}

#[test]
fn a_sample_of_the_table2_winners_replays_without_contact() {
    // docs/table2/table2.csv is the committed output of `ameoba optimize --table --out
    // docs/table2`. Every fourth winner (12 of 48 cells' rows, feasible ones) is replayed as
    // its own scene: no wall contact, the fold reaches the winner's beta, the manoeuvre
    // finishes. Its energy must equal the table's to 1e-6 relative: that part is a
    // snapshot and fails when the physics changes; rerun the command above then.
    let text = std::fs::read_to_string("docs/table2/table2.csv").unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(str::to_owned).collect()).collect();
    assert_eq!(rows.len(), 48);
    let winners: Vec<&Vec<String>> = rows.iter().filter(|r| !r[col("beta_pi")].is_empty()).collect();
    assert!(winners.len() >= 20, "{} feasible cells", winners.len());
    let robot = ameoba::analysis::scenes::robot_of(&ameoba::spec::scene::RobotSpec::preset("prototype"), &[]).unwrap();
    let sample: Vec<&&Vec<String>> = winners.iter().step_by(4).collect();
    let jobs: Vec<String> = sample
        .iter()
        .map(|r| {
            let f = |name: &str| r[col(name)].parse::<f64>().unwrap();
            let corner = prototype_corner(f("B_m"), f("alpha_rad"));
            let fold = match r[col("fold")].as_str() {
                "driving" => FoldMode::Driving,
                _ => FoldMode::Stopped,
            };
            let case = ameoba::analysis::optimize::turn_case(&robot, &corner, f("beta_pi") * PI, f("d1_m"), f("d2_m"));
            ameoba::spec::source::to_toml(&ameoba::analysis::optimize::manoeuvre_scene(&corner, &case, fold, None))
                .unwrap()
        })
        .collect();
    let outcomes: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = jobs
            .iter()
            .map(|t| s.spawn(move || ameoba::run::run_model(ameoba::model::from_str("t2.toml", t, &[]).unwrap())))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (r, o) in sample.iter().zip(&outcomes) {
        let cell = format!("B = {} m, alpha = {} rad", r[col("B_m")], r[col("alpha_rad")]);
        assert!(o.summary.collisions.is_empty(), "{cell}: {:?}", o.summary.collisions);
        assert_eq!(o.summary.phases.last().unwrap().1, "done", "{cell}");
        let beta = r[col("beta_pi")].parse::<f64>().unwrap() * PI;
        let deepest = o.run.samples.iter().map(|s| s.beta_rad).fold(PI, f64::min);
        // Reached as the optimiser counts it: not cut short by more than 0.05 rad. A fold
        // while driving overshoots under load (B = 0.55 m, alpha = pi/2: 0.051 rad in the
        // explicit 0.25 ms reference too), by at most 0.1 rad.
        assert!(
            deepest <= beta + 0.05 && deepest >= beta - 0.1,
            "{cell}: fold reached {deepest}, planned {beta}"
        );
        let total = o.summary.energy.manoeuvre.as_ref().unwrap().total_j;
        let want = r[col("total_j")].parse::<f64>().unwrap();
        assert!(
            (total - want).abs() <= 1e-6 * want,
            "{cell}: replay {total} J, table {want} J (snapshot: regenerate docs/table2 if the physics changed)"
        );
    }
}

#[test]
fn a_free_belt_speed_is_searched_and_the_winner_replays_at_its_speed() {
    let corner = prototype_corner(0.75, PI / 2.0);
    let search = Search {
        betas_rad: vec![0.55 * PI, 0.65 * PI],
        offset_fracs: vec![0.5],
        refine_steps: 0,
        fold_modes: vec![FoldMode::Stopped],
    };
    let speeds = [0.5, 1.0];
    let o = ameoba::analysis::optimize::optimize_speeds(&corner, &search, &speeds).unwrap();
    let best = o.best.clone().unwrap();
    // Every speed was searched, and the winner is the least energy over all of them.
    let mut per_speed = Vec::new();
    for v in speeds {
        let own = optimize(
            &Corner {
                v_t_m_s: v,
                ..corner.clone()
            },
            &search,
        )
        .unwrap();
        assert!(o.evaluated.iter().filter(|e| e.v_t_m_s == v).count() == own.evaluated.len());
        per_speed.push(own.best.unwrap().total_j);
    }
    // The winner is the cheapest of the per-speed optima, no lower: equal to their minimum.
    let least = per_speed.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(best.total_j, least, "{per_speed:?}");
    assert_eq!(o.corner.v_t_m_s, best.v_t_m_s);
    // The winner replays at its own speed: same energy.
    let robot = ameoba::analysis::scenes::robot_of(&ameoba::spec::scene::RobotSpec::preset("prototype"), &[]).unwrap();
    let case = ameoba::analysis::optimize::turn_case(&robot, &o.corner, best.beta_rad, best.d1_m, best.d2_m);
    let text = ameoba::spec::source::to_toml(&ameoba::analysis::optimize::manoeuvre_scene(
        &o.corner, &case, best.fold, None,
    ))
    .unwrap();
    let replay = ameoba::run::run_model(ameoba::model::from_str("v.toml", &text, &[]).unwrap());
    let m = replay.summary.energy.manoeuvre.unwrap();
    assert!(
        (m.total_j - best.total_j).abs() < 1e-9,
        "{} vs {}",
        m.total_j,
        best.total_j
    );
}
