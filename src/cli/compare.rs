//! `ameoba compare`: turning strategies on one corner.

use std::process::ExitCode;

use crate::error::{Error, InputError};

/// `ameoba compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub robot: crate::cli::RobotArgs,
    /// Width before the corner (m).
    #[arg(long)]
    pub b1: f64,
    /// Width after (m) [default: B1].
    #[arg(long)]
    pub b2: Option<f64>,
    /// Turn angle (rad or pi multiple).
    #[arg(long)]
    pub alpha: String,
    /// The fixed configuration angle of the non-optimised strategies.
    #[arg(long, default_value = "2pi/3")]
    pub beta: String,
    /// v2t / v1t during the turn of the differential strategy, in [-1, 1].
    #[arg(long, default_value_t = 0.5)]
    pub v2_ratio: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

pub(crate) fn cmd_compare(args: &CompareArgs) -> Result<ExitCode, Error> {
    use std::f64::consts::PI;
    let bad = |flag: &str, m: String| InputError::Cli {
        flag: flag.into(),
        message: m,
    };
    let (robot_table, robot) = args.robot.resolve()?;
    let b2 = args.b2.unwrap_or(args.b1);
    let min_w = robot.track_width_m.max(robot.link_width_m);
    for (flag, w) in [("--b1", args.b1), ("--b2", b2)] {
        if !(w.is_finite() && w >= min_w && w <= 100.0) {
            return Err(bad(flag, format!("{w} m: allowed [{min_w}, 100] m")).into());
        }
    }
    let alpha = crate::spec::angle::parse_angle(&args.alpha).map_err(|m| bad("--alpha", m))?;
    if !(alpha > 0.0 && alpha < PI) {
        return Err(bad("--alpha", format!("{alpha:.4} rad: allowed (0, pi)")).into());
    }
    let beta = crate::spec::angle::parse_angle(&args.beta).map_err(|m| bad("--beta", m))?;
    if !(beta > 0.0 && beta < PI) {
        return Err(bad("--beta", format!("{beta:.4} rad: allowed (0, pi)")).into());
    }
    if !(args.v2_ratio >= -1.0 && args.v2_ratio <= 1.0) {
        return Err(bad("--v2-ratio", format!("{}: allowed [-1, 1]", args.v2_ratio)).into());
    }
    let corner = crate::analysis::optimize::Corner {
        robot: robot_table.clone(),
        ground: crate::spec::scene::GroundKind::Patch,
        b1_m: args.b1,
        b2_m: b2,
        alpha_rad: alpha,
        v_t_m_s: 1.0,
        tuning: None,
        sim: None,
    };
    let rows = crate::analysis::optimize::compare::compare(
        &corner,
        beta,
        args.v2_ratio,
        &crate::analysis::optimize::Search::default(),
    )?;
    if args.json {
        println!("{}", serde_json::to_string(&rows).unwrap_or_default());
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "corner B1 {} m, B2 {b2} m, alpha {:.4}pi, v_t 1 m/s",
        args.b1,
        alpha / PI
    );
    print!("{}", crate::analysis::optimize::compare::strategy_table(&rows));
    Ok(ExitCode::SUCCESS)
}
