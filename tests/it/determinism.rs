//! The same scene gives bit-identical numbers, run after run and whatever the thread count.

use crate::common::ameoba;

#[test]
fn two_runs_give_identical_json_summaries() {
    let args = ["run", "scenes/prototype-fold-turn-unfold.toml", "--json"];
    let a = ameoba(&args);
    let b = ameoba(&args);
    assert_eq!(a.status.code(), Some(0), "{}", String::from_utf8_lossy(&a.stderr));
    assert!(!a.stdout.is_empty());
    assert_eq!(a.stdout, b.stdout, "summaries differ between runs");
}

#[test]
fn two_runs_in_one_process_give_identical_trajectories() {
    let a = crate::common::run(&["control.beta=0.7pi", "sim.duration_s=3"]);
    let b = crate::common::run(&["control.beta=0.7pi", "sim.duration_s=3"]);
    assert_eq!(a.run.samples, b.run.samples);
    assert_eq!(a.summary, b.summary);
}

#[test]
fn the_optimiser_gives_the_same_candidates_on_one_and_two_threads() {
    use ameoba::analysis::optimize::{Corner, Search, optimize};
    use ameoba::data::plan::FoldMode;
    use std::f64::consts::PI;
    let corner = Corner {
        robot: ameoba::spec::scene::RobotSpec::preset("prototype"),
        ground: ameoba::spec::scene::GroundKind::Patch,
        b1_m: 0.6,
        b2_m: 0.6,
        alpha_rad: PI / 3.0,
        v_t_m_s: 1.0,
        tuning: None,
        sim: None,
    };
    let search = Search {
        betas_rad: vec![0.55 * PI, 0.65 * PI, 0.75 * PI],
        offset_fracs: vec![0.5],
        refine_steps: 2,
        fold_modes: vec![FoldMode::Stopped, FoldMode::Driving],
    };
    let on = |n: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
        pool.install(|| optimize(&corner, &search).unwrap())
    };
    let (one, two) = (on(1), on(2));
    assert!(one.best.is_some());
    // Every candidate, in order: serialised, every finite number is written exactly.
    let bits = |o: &ameoba::analysis::optimize::Optimum| serde_json::to_string(o).unwrap();
    assert_eq!(bits(&one), bits(&two));
}

#[test]
fn every_bundled_scene_gives_a_bit_identical_summary_twice() {
    // In one process and in parallel (two scenes at a time on rayon's pool): the summary
    // serialised (every f64 written exactly) is the same for both runs of each scene.
    use rayon::prelude::*;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut scenes: Vec<std::path::PathBuf> = ["", "regression"]
        .iter()
        .flat_map(|sub| std::fs::read_dir(dir.join(sub)).unwrap().map(|e| e.unwrap().path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 10);
    let once = |p: &std::path::PathBuf| {
        let m = ameoba::model::load(p, &[]).unwrap();
        serde_json::to_string(&ameoba::run::run_model(m).summary).unwrap()
    };
    let a: Vec<String> = scenes.par_iter().map(once).collect();
    let b: Vec<String> = scenes
        .iter()
        .rev()
        .map(once)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    for ((p, x), y) in scenes.iter().zip(&a).zip(&b) {
        assert_eq!(x, y, "{}", p.display());
    }
}
