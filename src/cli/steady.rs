//! `ameoba steady`: the independent steady-state solution beside the simulation's steady
//! turn for a scene that holds its commands over the fit window.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::error::Error;

/// `ameoba steady`.
#[derive(Debug, clap::Args)]
pub struct SteadyArgs {
    /// Scene file (TOML) with constant commands over its fit window.
    pub scene: PathBuf,
    /// Override a scene field by its dotted path, e.g. `--set control.beta=0.5pi`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Print the comparison as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Only solve; do not run the simulation.
    #[arg(long)]
    pub solve_only: bool,
}

pub(crate) fn cmd_steady(args: &SteadyArgs) -> Result<ExitCode, Error> {
    use crate::analysis::steady;
    let model = crate::model::load(&args.scene, &args.set)?;
    let mut out = std::io::stdout().lock();
    let printed = if args.solve_only {
        let cmd = steady::steady_command(&model)?;
        let s = steady::solve(&model.robot, &model.ground, &cmd).map_err(|e| crate::error::InputError::Cli {
            flag: "SCENE".into(),
            message: format!("`{}`: no steady state: {e}", args.scene.display()),
        })?;
        if args.json {
            writeln!(out, "{}", serde_json::to_string(&s).unwrap_or_default())
        } else {
            writeln!(
                out,
                "solver: radius {} m, yaw rate {:.6} rad/s, speed {:.6} m/s ({} iterations, residual {:.1e})",
                s.radius_m.map_or("-".into(), |r| format!("{r:.6}")),
                s.omega_rad_s,
                s.speed_m_s,
                s.iterations,
                s.residual
            )
        }
    } else {
        let c = steady::compare(&model)?;
        if args.json {
            writeln!(out, "{}", serde_json::to_string(&c).unwrap_or_default())
        } else {
            write!(out, "{}", steady::text(&c))
        }
    };
    if let Err(e) = printed {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("ameoba: cannot write to stdout: {e}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
