//! `ameoba calibrate`: steady-turn radii over a beta grid, written as a calibration file.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::parse_in;
use crate::error::{Error, InputError};
use crate::output::files::write_atomic;

/// `ameoba calibrate`.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub robot: crate::cli::RobotArgs,
    /// Ground model.
    #[arg(long, default_value = "patch")]
    pub ground: String,
    /// Belt speed (m/s).
    #[arg(long, default_value_t = 1.0)]
    pub v_t: f64,
    /// Configuration angles: range or list, pi multiples allowed.
    #[arg(long, default_value = "0.05pi:0.95pi:0.05pi")]
    pub betas: String,
    /// Output calibration file (TOML).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

pub(crate) fn cmd_calibrate(args: &CalibrateArgs) -> Result<ExitCode, Error> {
    let (robot_table, _) = args.robot.resolve()?;
    let ground = crate::cli::ground_kind(&args.ground)?;
    if !(args.v_t.is_finite() && args.v_t > 0.0 && args.v_t <= 10.0) {
        return Err(InputError::Cli {
            flag: "--v-t".into(),
            message: format!("{} m/s: allowed (0, 10]", args.v_t),
        }
        .into());
    }
    let betas = parse_in("--betas", &args.betas, (0.0, std::f64::consts::PI), false)?;
    let cal = crate::analysis::validate::calibrate(&robot_table, ground, args.v_t, &betas)?;
    crate::interrupt::check(&args.out.display().to_string())?;
    let text = toml::to_string(&cal).map_err(|e| InputError::Io {
        path: args.out.clone(),
        message: e.to_string(),
    })?;
    write_atomic(&args.out, |w| w.write_all(text.as_bytes()))?;
    for (b, r) in cal.beta_rad.iter().zip(&cal.radius_m) {
        println!("beta {:.3}pi  r {:.4} m", b / std::f64::consts::PI, r);
    }
    println!("wrote {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}
