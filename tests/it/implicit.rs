//! The implicit integrator (src/sim/implicit.rs) against independent answers: the steady
//! state solver at steps the explicit integrator cannot take, the energy ledger, and the
//! explicit integrator's quarter-millisecond reference as the step shrinks.

use crate::common::model;
use crate::radius::steady_points;

fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    std::thread::scope(|s| {
        let f = &f;
        let chunks: Vec<_> = items.chunks(items.len().div_ceil(2).max(1)).collect();
        let h: Vec<_> = chunks
            .into_iter()
            .map(|chunk| s.spawn(move || chunk.iter().map(f).collect::<Vec<_>>()))
            .collect();
        h.into_iter().flat_map(|h| h.join().unwrap()).collect()
    })
}

#[test]
fn at_a_5_ms_step_implicit_steady_turns_agree_with_the_solver_where_explicit_cannot_run() {
    // The 52 steady points of issue 15 (both ground models) at five times the explicit
    // step. The compile step rejects the explicit integrator there (its stiffness
    // limits); the implicit one must hold radius and yaw rate to the independent
    // solver at 1e-3, the bound the explicit integrator meets at 1 ms.
    use ameoba::analysis::steady::compare;
    let points = steady_points();
    let explicit = ameoba::model::from_str(
        "test.toml",
        crate::common::BASE,
        &["sim.dt_s=0.005".to_owned(), "sim.integrator=explicit".to_owned()],
    );
    let err = explicit.expect_err("the explicit integrator at 5 ms").to_string();
    assert!(err.contains("sim.dt_s") && err.contains("explicit stability"), "{err}");
    let results = par_map(&points, |p| {
        // The points pin the explicit integrator at 1 ms; later overrides win.
        let mut set: Vec<&str> = p.set.iter().map(String::as_str).collect();
        set.extend(["sim.integrator=implicit", "sim.dt_s=0.005"]);
        compare(&model(&set)).unwrap_or_else(|e| panic!("{}: {e}", p.label))
    });
    // Besides 1e-3 relative, a floor for the slowest turns: at Fig. 9's v2t = 0 a 5 ms
    // step moves a module 35 um and turns it 6e-5 rad, a few hundred ulps of rapier's f32
    // position and rotation, whose rounding is then 1e-3 of the step; 5e-5 rad/s is 0.4%
    // of that point's yaw rate.
    let floor_rad_s = 5e-5;
    let mut worst = (0.0f64, String::new());
    eprintln!(
        "{:<26} {:>10} {:>10} {:>10}",
        "point (implicit, 5 ms)", "r solver", "rel", "w rel"
    );
    for (p, c) in points.iter().zip(&results) {
        let dr = c.radius_rel.unwrap_or_else(|| panic!("{}: no radius", p.label));
        eprintln!(
            "{:<26} {:>10.6} {:>+10.2e} {:>+10.2e}",
            p.label,
            c.solver.radius_m.unwrap(),
            dr,
            c.omega_rel
        );
        let omega_err = (c.omega_rel * c.solver.omega_rad_s).abs();
        let omega_rel = if omega_err <= floor_rad_s { 0.0 } else { c.omega_rel };
        for (what, e) in [("radius", dr), ("yaw rate", omega_rel)] {
            if e.abs() > worst.0 {
                worst = (e.abs(), format!("{} {what}", p.label));
            }
        }
    }
    eprintln!(
        "{} points, worst {:.2e} ({}; yaw rates within {floor_rad_s} rad/s not counted)",
        points.len(),
        worst.0,
        worst.1
    );
    assert!(worst.0 <= 1e-3, "worst {:.3e} at {}", worst.0, worst.1);
}

#[test]
fn the_ledger_closes_under_the_implicit_integrator_in_every_bundled_scene_at_5_ms() {
    // The ledger books the wrench the implicit solve hands rapier (not the one at the
    // step's start), its slip and resistance parts from that wrench's own work; rapier
    // keeps the velocity that moved the bodies, so the trapezoid is exact again and the
    // identity closes to round-off, walls included.
    crate::energy::bundled_ledgers(&["sim.integrator=implicit", "sim.dt_s=0.005"]);
}

#[test]
fn the_implicit_step_converges_to_the_explicit_reference_at_first_order() {
    // The fold-turn-unfold schedule's final pose against the explicit integrator at
    // 0.25 ms with 4 substeps: the error falls about linearly with the step (backward
    // Euler in the transients), and at 10 ms it is within 5 mm.
    let scene = std::path::Path::new("scenes/prototype-fold-turn-unfold.toml");
    let pose = |set: &[&str]| {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let o = ameoba::run::run_model(ameoba::model::load(scene, &set).unwrap());
        assert!(o.fault.is_none());
        let f = &o.summary.final_pose;
        nalgebra::Vector2::new(f.x_m, f.y_m)
    };
    let reference = pose(&["sim.dt_s=0.00025", "sim.solver_iterations=4"]);
    let errors: Vec<f64> = ["0.01", "0.005", "0.0025"]
        .iter()
        .map(|dt| (pose(&["sim.integrator=implicit", &format!("sim.dt_s={dt}")]) - reference).norm())
        .collect();
    eprintln!("final position error at 10, 5, 2.5 ms: {errors:?} m");
    assert!(errors[0] <= 5e-3, "{errors:?}");
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    assert!(errors[0] / errors[2] >= 2.0, "not converging: {errors:?}");
}

#[test]
fn profiling_a_run_changes_none_of_its_numbers_and_accounts_for_its_time() {
    // `ameoba bench` profiles a pass; the profile must only watch. A corridor scene with
    // wall contacts, both integrators: the profiled run's ledger and final state are
    // bit-identical to the bare run's, and the stages' sum is within the pass's wall time.
    use ameoba::sim::{NoObserver, Simulation};
    for integrator in ["explicit", "implicit"] {
        let set = [format!("sim.integrator={integrator}")];
        let model = ameoba::model::load(
            std::path::Path::new("scenes/regression/narrow-corridor-collides.toml"),
            &set,
        )
        .unwrap();
        let run = |profile: bool| {
            let t = std::time::Instant::now();
            let mut sim = Simulation::new(&model);
            if profile {
                sim.enable_profile();
            }
            for _ in 0..model.sim.steps {
                sim.step(&mut NoObserver).unwrap();
            }
            (*sim.ledger(), sim.states(), sim.profile().cloned(), t.elapsed())
        };
        let (bare_ledger, bare_states, bare_profile, _) = run(false);
        let (ledger, states, profile, wall) = run(true);
        assert!(bare_profile.is_none());
        assert_eq!(
            format!("{bare_ledger:?}{bare_states:?}"),
            format!("{ledger:?}{states:?}"),
            "{integrator}"
        );
        let p = profile.unwrap();
        assert_eq!(p.steps, model.sim.steps);
        assert!(
            p.total() <= wall,
            "{integrator}: stages {:?} > wall {wall:?}",
            p.total()
        );
        let inside = p.rapier_collision + p.rapier_islands + p.rapier_solver + p.rapier_ccd + p.rapier_update;
        assert!(
            inside <= p.rapier,
            "{integrator}: rapier's stages {inside:?} > its step {:?}",
            p.rapier
        );
        assert!(p.solver_contacts > 0, "{integrator}: the scene hits a wall");
    }
}

#[test]
fn the_widened_tables_verdicts_and_the_default_step_follow_from_its_numbers() {
    // docs/PERFORMANCE.md holds `ameoba accuracy --widened`'s table. Each row's verdict is
    // recomputed from the row's own numbers with the bounds of analysis::widened, and the
    // default step from the verdicts: the largest implicit step within, with every smaller
    // one, then the largest at or below it dividing 0.1 s. That must be the step a scene
    // gets (`Integrator::default_dt_s`) and the row marked `default`. (The rows themselves
    // come from a 70 s command; the default step's row is re-measured by the next test.)
    use ameoba::analysis::widened::{
        CONTACT_PLACE_M, CONTACT_TIME_S, ENERGY_REL, HEADING_RAD, POSE_M, RADIUS_REL, divides_a_tenth,
    };
    use ameoba::spec::scene::Integrator;
    let doc = std::fs::read_to_string("docs/PERFORMANCE.md").unwrap();
    let num = |cell: &str, unit: &str| -> f64 {
        cell.trim()
            .trim_end_matches(unit)
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("`{cell}`"))
    };
    let mut implicit: Vec<(f64, bool)> = Vec::new();
    let mut marked = Vec::new();
    let mut rows = 0;
    for line in doc
        .lines()
        .filter(|l| l.starts_with("| implicit |") || l.starts_with("| explicit |"))
    {
        let c: Vec<&str> = line.split('|').map(str::trim).collect();
        // ["", integrator, dt, substeps, pgs, radius, position, heading, fold energy,
        //  contact, cell energy, feasibility, eq. 30 energy, verdict, mark, ""]
        assert_eq!(c.len(), 16, "{line}");
        rows += 1;
        let dt_s = num(c[2], "") * 1e-3;
        let (t_ms, place_mm) = c[9].split_once('/').unwrap();
        let (same, cells) = c[11].split_once('/').unwrap();
        let mut beyond = Vec::new();
        for (ok, name) in [
            (num(c[5], "%") / 100.0 <= RADIUS_REL, "radius"),
            (num(c[6], "mm") / 1e3 <= POSE_M, "final position"),
            (num(c[7], "mrad") / 1e3 <= HEADING_RAD, "final heading"),
            (num(c[8], "%") / 100.0 <= ENERGY_REL, "fold energy"),
            (num(t_ms, "ms") / 1e3 <= CONTACT_TIME_S, "contact time"),
            (num(place_mm, "mm") / 1e3 <= CONTACT_PLACE_M, "contact place"),
            (same == cells, "cell feasibility"),
            (num(c[10], "%") / 100.0 <= ENERGY_REL, "cell energy"),
            (num(c[12], "%") / 100.0 <= ENERGY_REL, "eq. 30 energy"),
        ] {
            if !ok {
                beyond.push(name);
            }
        }
        let verdict = if beyond.is_empty() {
            "within".to_owned()
        } else {
            format!("beyond: {}", beyond.join(", "))
        };
        assert_eq!(c[13], verdict, "{line}");
        if c[1] == "implicit" {
            implicit.push((dt_s, beyond.is_empty()));
        }
        if c[14] == "default" {
            marked.push((c[1].to_owned(), dt_s));
        }
    }
    assert!(rows >= 20, "the widened table has {rows} rows");
    implicit.sort_by(|a, b| a.0.total_cmp(&b.0));
    let top = implicit
        .iter()
        .take_while(|(_, within)| *within)
        .last()
        .map(|(dt, _)| *dt)
        .unwrap();
    let mut k = (top / 0.0005 + 1e-9).floor() as i64;
    while !divides_a_tenth(k as f64 * 0.0005) {
        k -= 1;
    }
    let default = k as f64 * 0.0005;
    eprintln!("largest within {top} s, default {default} s");
    assert!((default - Integrator::Implicit.default_dt_s()).abs() < 1e-12);
    assert_eq!(marked.len(), 1, "{marked:?}");
    assert_eq!(marked[0].0, "implicit");
    assert!((marked[0].1 - default).abs() < 1e-12);
}

#[test]
fn the_default_steps_widened_row_re_measured_is_the_one_in_performance_md() {
    // docs/PERFORMANCE.md's widened table is the output of `ameoba accuracy --widened`;
    // this re-measures its default-step row (the implicit integrator at 5 ms) against a
    // fresh reference (explicit, 0.25 ms, 4 substeps) and compares it with the table at the
    // printed precision. A reduced set: every column but the three Table 2 cell columns,
    // whose reference winners take the optimiser about 80 s to find (`ameoba accuracy
    // --widened --steps-ms 5 --integrators implicit` measures those).
    use ameoba::analysis::widened::{REFERENCE, Setup, compare, markdown, measure};
    use ameoba::spec::scene::Integrator;
    let reference = measure(&REFERENCE, &[]).unwrap();
    let setup = Setup {
        integrator: Integrator::Implicit,
        dt_s: 0.005,
        substeps: 1,
        pgs: None,
    };
    let row = compare(setup, &reference, &measure(&setup, &[]).unwrap());
    let table = markdown(&[row], None);
    let fresh: Vec<String> = table
        .lines()
        .nth(2)
        .unwrap()
        .split('|')
        .map(|c| c.trim().to_owned())
        .collect();
    let doc = std::fs::read_to_string("docs/PERFORMANCE.md").unwrap();
    let line = doc
        .lines()
        .find(|l| l.starts_with("| implicit | 5 | 1 | default |"))
        .expect("PERFORMANCE.md's widened table has the default step's row");
    let committed: Vec<String> = line.split('|').map(|c| c.trim().to_owned()).collect();
    // Columns 1-9: integrator, dt, substeps, PGS, radius, final position, final heading,
    // fold energy, first contact time / place.
    eprintln!("fresh:     {}\ncommitted: {line}", table.lines().nth(2).unwrap());
    assert_eq!(
        fresh[1..=9],
        committed[1..=9],
        "docs/PERFORMANCE.md's default-step row differs from a fresh measurement"
    );
}
