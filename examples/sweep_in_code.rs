//! Build a scene in code and sweep one field: the steady radius of the prototype against
//! its configuration angle beta, beside the kinematic radius r0 (docs/MODEL.md section 3).
//!
//! ```sh
//! cargo run --release --example sweep_in_code
//! ```
//!
//! A scene built in code is a typed value (`SceneSpec`), never TOML text; overrides are
//! the same `path=value` strings as `--set`. Runs are independent, so they go in
//! parallel; the results come back in grid order.

use std::f64::consts::PI;

use ameoba::model::compile_generated;
use ameoba::run::run_model;
use ameoba::spec::angle::Angle;
use ameoba::spec::scene::{ControlKind, ControlSpec, MeasureSpec, RobotSpec, SceneSpec, SimSpec};
use rayon::prelude::*;

fn main() -> Result<(), ameoba::error::InputError> {
    let base = SceneSpec {
        name: Some("beta-sweep".into()),
        sim: SimSpec {
            duration_s: Some(12.0),
            ..SimSpec::default()
        },
        measure: MeasureSpec {
            fit_from_s: Some(6.0),
            fit_to_s: None,
        },
        ..SceneSpec::new(
            RobotSpec::preset("prototype"),
            ControlSpec {
                beta: Some(Angle::from_rad(PI / 2.0)),
                v_t_m_s: Some(1.0),
                ..ControlSpec::empty(ControlKind::Constant)
            },
        )
    };
    let betas: Vec<f64> = (1..=9).map(|k| k as f64 * 0.1 * PI).collect();
    // Compile every point first: bad input is reported before anything runs.
    let models = betas
        .iter()
        .map(|b| compile_generated("beta-sweep.toml", &base, &[format!("control.beta={b}")]))
        .collect::<Result<Vec<_>, _>>()?;
    let rows: Vec<_> = models
        .into_par_iter()
        .zip(betas.par_iter())
        .map(|(m, &beta)| {
            let r0 = m.robot.kinematic_radius_m(beta);
            let o = run_model(m);
            let r = o.summary.turn.as_ref().and_then(|t| t.metrics.radius_m);
            (r0, r, o.fault.map(|f| f.to_string()))
        })
        .collect();
    println!("{:>8} {:>10} {:>10} {:>8}", "beta/pi", "r0 (m)", "r (m)", "r/r0-1");
    for (b, (r0, r, fault)) in betas.iter().zip(rows) {
        match (r, fault) {
            (_, Some(f)) => println!("{:>8.1} {r0:>10.4} fault: {f}", b / PI),
            (Some(r), None) => println!("{:>8.1} {r0:>10.4} {r:>10.4} {:>+8.2}%", b / PI, 100.0 * (r / r0 - 1.0)),
            (None, None) => println!("{:>8.1} {r0:>10.4} {:>10}", b / PI, "-"),
        }
    }
    Ok(())
}
