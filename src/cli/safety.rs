//! `ameoba safety`: the safe-turn analysis of one corner (eqs. 20-23 and the exact footprint).

use std::process::ExitCode;

use crate::error::{Error, InputError};

/// `ameoba safety`.
#[derive(Debug, clap::Args)]
pub struct SafetyArgs {
    #[command(flatten)]
    pub robot: crate::cli::RobotArgs,
    /// Width of segment 1, B1 (m).
    #[arg(long)]
    pub b1: f64,
    /// Width of segment 2, B2 (m) [default: B1].
    #[arg(long)]
    pub b2: Option<f64>,
    /// Turn angle alpha (rad or pi multiple, e.g. `pi/2`).
    #[arg(long)]
    pub alpha: String,
    /// Configuration angle beta (rad or pi multiple, in (0, pi)).
    #[arg(long)]
    pub beta: String,
    /// Offset of the link centre from inner wall 1 (m) [default: B1/2].
    #[arg(long)]
    pub d1: Option<f64>,
    /// Offset from inner wall 2 (m) [default: B2/2].
    #[arg(long)]
    pub d2: Option<f64>,
    /// Turning radius of the link centre (m) [default: the kinematic r0(beta)].
    #[arg(long)]
    pub radius: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

pub(crate) fn cmd_safety(args: &SafetyArgs) -> Result<ExitCode, Error> {
    let (_, robot) = args.robot.resolve()?;
    let bad = |flag: &str, m: String| InputError::Cli {
        flag: flag.into(),
        message: m,
    };
    let angle = |flag: &str, t: &str| crate::spec::angle::parse_angle(t).map_err(|m| bad(flag, m));
    let alpha = angle("--alpha", &args.alpha)?;
    let beta = angle("--beta", &args.beta)?;
    if !(alpha > 0.0 && alpha < std::f64::consts::PI) {
        return Err(bad(
            "--alpha",
            format!("{alpha:.4} rad must be in (0, pi) (the analysis turns right; a left turn is its mirror)"),
        )
        .into());
    }
    if !(beta > 0.0 && beta < std::f64::consts::PI) {
        return Err(bad("--beta", format!("{beta:.4} rad must be in (0, pi)")).into());
    }
    let b2 = args.b2.unwrap_or(args.b1);
    let min_w = robot.track_width_m.max(robot.link_width_m);
    for (flag, w) in [("--b1", args.b1), ("--b2", b2)] {
        if !(w.is_finite() && w >= min_w && w <= 100.0) {
            return Err(bad(
                flag,
                format!("{w} m: allowed [{min_w}, 100] m (the robot is {min_w} m wide)"),
            )
            .into());
        }
    }
    let d1 = args.d1.unwrap_or(0.5 * args.b1);
    let d2 = args.d2.unwrap_or(0.5 * b2);
    for (flag, d, w) in [("--d1", d1, args.b1), ("--d2", d2, b2)] {
        if !(d > 0.0 && d < w) {
            return Err(bad(flag, format!("{d} m must be inside the corridor, (0, {w}) m")).into());
        }
    }
    let radius = args.radius.unwrap_or_else(|| robot.kinematic_radius_m(beta));
    if !(radius.is_finite() && radius > 0.0 && radius < 1e3) {
        return Err(bad("--radius", format!("{radius} m must be in (0, 1000) m")).into());
    }
    let case = crate::analysis::safety::TurnCase {
        b1_m: args.b1,
        b2_m: b2,
        alpha_rad: alpha,
        beta_rad: beta,
        d1_m: d1,
        d2_m: d2,
        radius_m: radius,
    };
    let a = crate::analysis::safety::analyse(&robot, &case).map_err(|m| bad("--b1", m))?;
    if args.json {
        println!("{}", serde_json::to_string(&a).unwrap_or_default());
    } else {
        print!("{}", a.human());
    }
    Ok(ExitCode::SUCCESS)
}
