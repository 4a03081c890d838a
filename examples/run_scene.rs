//! Run a scene file from Rust and read its summary.
//!
//! ```sh
//! cargo run --release --example run_scene -- scenes/prototype-turn-half-pi.toml
//! ```
//!
//! The same run as `ameoba run SCENE`: the scene is loaded and compiled (every field
//! checked, errors naming the file and field), simulated, and summarised. The summary is
//! a typed value; `--json` of the command line is its serialisation.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let path = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "scenes/prototype-turn-half-pi.toml".into()),
    );
    // Overrides work as `--set` does: any field by its dotted path.
    let overrides = vec!["sim.duration_s=8".to_string()];
    let outcome = match ameoba::run::run_scene(&path, &overrides) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(fault) = &outcome.fault {
        eprintln!("the simulation stopped early: {fault}");
        return ExitCode::from(3);
    }
    let s = &outcome.summary;
    println!("scene {} (robot {}), {} steps", s.scene, s.robot, s.sim.steps);
    match s.turn.as_ref().and_then(|t| t.metrics.radius_m.map(|r| (r, t))) {
        Some((r, t)) => println!(
            "steady radius {r:.4} m (kinematic r0 {:.4} m), yaw rate {:.4} rad/s",
            t.kinematic_r0_m.unwrap_or(f64::NAN),
            t.metrics.omega_rad_s
        ),
        None => println!("no steady turn"),
    }
    println!(
        "motor energy {:.2} J; energy identity residual {:.1e}",
        s.energy.electrical_j, s.energy.identity_residual
    );
    ExitCode::SUCCESS
}
