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

/// What `steady --json` prints: the solver's steady state (with `--solve-only`) or its
/// comparison with the simulation's steady turn.
pub fn steady_json(args: &SteadyArgs) -> Result<serde_json::Value, Error> {
    use crate::analysis::steady;
    let model = crate::model::load(&args.scene, &args.set)?;
    let v = if args.solve_only {
        serde_json::to_value(solve_only(args, &model)?)
    } else {
        serde_json::to_value(steady::compare(&model)?)
    };
    v.map_err(|e| {
        Error::Input(crate::error::InputError::Cli {
            flag: "--json".into(),
            message: e.to_string(),
        })
    })
}

fn solve_only(args: &SteadyArgs, model: &crate::model::Model) -> Result<crate::analysis::steady::SteadyState, Error> {
    use crate::analysis::steady;
    let cmd = steady::steady_command(model)?;
    Ok(
        steady::solve(&model.robot, &model.ground, &cmd).map_err(|e| crate::error::InputError::Cli {
            flag: "SCENE".into(),
            message: format!("`{}`: no steady state: {e}", args.scene.display()),
        })?,
    )
}

pub(crate) fn cmd_steady(args: &SteadyArgs) -> Result<ExitCode, Error> {
    use crate::analysis::steady;
    let model = crate::model::load(&args.scene, &args.set)?;
    let mut out = std::io::stdout().lock();
    let printed = if args.solve_only {
        let s = solve_only(args, &model)?;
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
