//! A design study's objectives are the optimiser's answers: checked with `ameoba
//! optimize` itself, the command a user would run, on sampled designs of the bundled study.
//! - `min_width_m`: the optimiser finds a safe turn at the reported width and none at that
//!   width less the bisection's tolerance (5 mm or 1%, whichever is larger).
//! - Each corner's turn energy and time: what `ameoba optimize` prints for that robot and
//!   corner.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use ameoba::analysis::design::evaluate::{Cache, corner, min_width_m, width_tol_m};
use ameoba::analysis::design::sample::sobol;
use ameoba::analysis::design::study::{Study, load};

use crate::common::{ameoba, temp_dir};

const BUNDLED: &str = "scenes/design/prototype-corridors.toml";

/// The base robot and `n - 1` designs of the study's box, from its Sobol sequence.
fn designs(study: &Study, n: usize) -> Vec<Vec<f64>> {
    let bounds = study.bounds();
    let mut out = vec![study.base_x()];
    for u in sobol(n - 1, bounds.len(), 11) {
        out.push(u.iter().zip(&bounds).map(|(u, (lo, hi))| lo + u * (hi - lo)).collect());
    }
    out
}

/// The design's robot as a robot file `--robot` loads.
fn robot_file(study: &Study, x: &[f64], dir: &Path, k: usize) -> PathBuf {
    let (table, _) = study.robot(x).unwrap();
    let path = dir.join(format!("design-{k}.toml"));
    std::fs::write(&path, ameoba::spec::source::robot_to_toml(&table).unwrap()).unwrap();
    path
}

/// `ameoba optimize --json` for one corner: the best turn, or `Null`.
fn optimise(robot: &Path, b_m: f64, alpha: &str) -> serde_json::Value {
    let out = ameoba(&[
        "optimize",
        "--robot",
        robot.to_str().unwrap(),
        "--b1",
        &format!("{b_m}"),
        "--alpha",
        alpha,
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v["best"].clone()
}

#[test]
fn min_width_is_where_the_optimiser_passes_and_the_tolerance_less_it_does_not() {
    let study = load(Path::new(BUNDLED)).unwrap();
    let dir = temp_dir("design-exact");
    let cache = Cache::memory();
    let mut rows = Vec::new();
    for (k, x) in designs(&study, 10).iter().enumerate() {
        let (table, robot) = study.robot(x).unwrap();
        let w = min_width_m(&cache, &table, &robot, 0.5 * PI)
            .unwrap()
            .expect("a width up to 3 m");
        let tol = width_tol_m(w);
        let file = robot_file(&study, x, &dir, k);
        let at = optimise(&file, w, "pi/2");
        let below = optimise(&file, w - tol, "pi/2");
        eprintln!(
            "design {k}: min_width {w:.3} m, tolerance {tol:.4} m; optimize at it: {}; at {:.3} m: {}",
            if at.is_null() { "no safe turn" } else { "safe" },
            w - tol,
            if below.is_null() { "no safe turn" } else { "safe" }
        );
        rows.push((k, w, !at.is_null(), below.is_null()));
    }
    let wrong: Vec<_> = rows.iter().filter(|r| !(r.2 && r.3)).collect();
    assert!(
        wrong.is_empty(),
        "designs whose width is not the optimiser's: {wrong:?}"
    );
    // The check can fail: a width two tolerances too wide, doctored, passes the optimiser
    // at itself less the tolerance too, so it is caught as not the narrowest.
    let (_, w, _, _) = rows[0];
    let doctored = w + 2.0 * width_tol_m(w);
    assert!(
        !optimise(&dir.join("design-0.toml"), doctored - width_tol_m(doctored), "pi/2").is_null(),
        "a doctored width {doctored} m is not caught"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn each_corners_energy_and_time_are_what_optimize_prints() {
    let study = load(Path::new(BUNDLED)).unwrap();
    let dir = temp_dir("design-corners");
    let cache = Cache::memory();
    let mut checked = 0;
    for (k, x) in designs(&study, 4).iter().enumerate() {
        let (table, _) = study.robot(x).unwrap();
        let file = robot_file(&study, x, &dir, k);
        for c in &study.corners {
            let got = corner(&cache, &table, c).unwrap();
            let best = optimise(&file, c.b1_m, &format!("{}", c.alpha_rad));
            match (got.total_j, best.is_null()) {
                (None, true) => {}
                (Some(j), false) => {
                    assert_eq!(j, best["total_j"].as_f64().unwrap(), "design {k}, corner {c:?}");
                    assert_eq!(
                        got.time_s.unwrap(),
                        best["time_s"].as_f64().unwrap(),
                        "design {k}, corner {c:?}"
                    );
                    assert_eq!(
                        got.beta_rad.unwrap(),
                        best["beta_rad"].as_f64().unwrap(),
                        "design {k}, corner {c:?}"
                    );
                }
                (a, _) => panic!("design {k}, corner {c:?}: the study says {a:?}, optimize {best}"),
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 12);
    std::fs::remove_dir_all(&dir).unwrap();
}
