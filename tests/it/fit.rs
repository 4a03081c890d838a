//! `ameoba calibrate --measured`: ground coefficients fitted to steady radii. The radii
//! are simulated with known coefficients, so the fit must recover them; a measured radius
//! that no coefficient reaches leaves its residual.

use ameoba::analysis::fit::{Request, fit};
use ameoba::spec::measured::MeasuredTurn;
use ameoba::spec::scene::{GroundSpec, RobotSpec};

/// The steady radius of the prototype at `beta` with the ground's `mu_d` and `k`,
/// simulated as `ameoba run` runs a 16 s constant turn fitted over 6-16 s.
fn radius(beta: &str, mu_d: f64, k: f64) -> f64 {
    let o = crate::common::run(&[
        &format!("control.beta={beta}"),
        &format!("ground.mu_d={mu_d}"),
        &format!("ground.k={k}"),
        "sim.dt_s=0.005",
        "sim.duration_s=16",
        "measure.fit_from_s=6",
    ]);
    o.summary.turn.unwrap().metrics.radius_m.unwrap()
}

fn turn(beta_pi: f64, radius_m: f64) -> MeasuredTurn {
    MeasuredTurn {
        beta_rad: beta_pi * std::f64::consts::PI,
        v1t_m_s: None,
        v2t_m_s: None,
        radius_m,
        line: 0,
    }
}

#[test]
fn the_fit_recovers_the_coefficients_the_radii_were_simulated_with() {
    let (mu_d, k) = (0.65, 5.0);
    let betas = [0.3, 0.5, 0.7, 0.85];
    let measured: Vec<MeasuredTurn> = betas
        .iter()
        .map(|b| turn(*b, radius(&format!("{b}pi"), mu_d, k)))
        .collect();
    let req = Request {
        robot: RobotSpec::preset("prototype"),
        ground: GroundSpec::default(),
        params: vec!["mu_d".into(), "k".into()],
        measured,
        v_t_m_s: 1.0,
    };
    let f = fit(&req).unwrap();
    assert_eq!(f.start, [0.5, 3.5], "the fit starts from the defaults");
    assert!(
        (f.values[0] / mu_d - 1.0).abs() < 0.01,
        "mu_d {} (truth {mu_d})",
        f.values[0]
    );
    assert!((f.values[1] / k - 1.0).abs() < 0.01, "k {} (truth {k})", f.values[1]);
    assert!(
        f.rms_start > 0.005 && f.rms_fit < 1e-4,
        "{} -> {}",
        f.rms_start,
        f.rms_fit
    );
    // The steady-state solver, independent of the simulation, agrees at the fit.
    for r in &f.rows {
        let s = r.solver_m.unwrap();
        assert!(
            (s / r.fitted_m - 1.0).abs() < 1e-3,
            "solver {s} against simulation {}",
            r.fitted_m
        );
    }
}

#[test]
fn a_radius_below_every_reachable_one_keeps_its_residual() {
    // The prototype's measured 2.46 m at 0.9pi lies below the no-slip radius (2.541 m):
    // the fit may move the coefficients, but the residual there stays above 5%.
    let req = Request {
        robot: RobotSpec::preset("prototype"),
        ground: GroundSpec::default(),
        params: vec!["mu_d".into()],
        measured: vec![turn(0.5, 0.56), turn(0.9, 2.46)],
        v_t_m_s: 1.0,
    };
    let f = fit(&req).unwrap();
    let wide = f.rows.iter().find(|r| r.beta_rad > 2.5).unwrap();
    assert!(wide.fitted_m / wide.measured_m - 1.0 > 0.05, "{wide:?}");
    assert!(
        f.rms_fit <= f.rms_start,
        "the fit made it worse: {} -> {}",
        f.rms_start,
        f.rms_fit
    );
    // Too few turns for the parameters is refused, naming the flag.
    let e = fit(&Request {
        measured: vec![turn(0.5, 0.56)],
        params: vec!["mu_d".into(), "k".into()],
        ..req.clone()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("--fit") && e.contains("2 parameters from 1"), "{e}");
    let e = fit(&Request {
        params: vec!["mu_z".into()],
        ..req
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("`mu_z`: allowed mu_x"), "{e}");
}
