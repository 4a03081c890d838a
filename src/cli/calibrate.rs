//! `ameoba calibrate`: steady-turn radii over a beta grid, written as a calibration file;
//! or, with `--measured`, ground parameters fitted to measured turning radii.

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
    /// Measured steady turns (CSV: `beta`, `radius_m`, optionally `v_t_m_s` or `v1t_m_s`,
    /// `v2t_m_s`): fit the ground parameters `--fit` names to them instead, and write the
    /// fitted `[ground]` table to `--out`.
    #[arg(long, value_name = "CSV", conflicts_with = "betas")]
    pub measured: Option<PathBuf>,
    /// With --measured: the ground fields to fit (of mu_x, mu_y, mu_d, k, mu_r, link_mu_y).
    #[arg(long, value_name = "LIST", default_value = "mu_d,k", requires = "measured")]
    pub fit: String,
    /// With --measured: the other ground fields, as a scene's `--set ground.FIELD=VALUE`
    /// (repeatable).
    #[arg(long = "ground-set", value_name = "ground.FIELD=VALUE", requires = "measured")]
    pub ground_set: Vec<String>,
    /// Output file (TOML): the calibration, or with --measured the fitted `[ground]` table.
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
    if let Some(measured) = &args.measured {
        return fit_measured(args, measured, robot_table, ground);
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

/// `calibrate --measured`: the fit, printed and written as a `[ground]` table.
fn fit_measured(
    args: &CalibrateArgs,
    measured: &std::path::Path,
    robot: crate::spec::scene::RobotSpec,
    ground: crate::spec::scene::GroundKind,
) -> Result<ExitCode, Error> {
    use std::f64::consts::PI;
    let text = crate::spec::source::read_input(measured).map_err(|e| InputError::Io {
        path: measured.to_owned(),
        message: format!("cannot read: {e}"),
    })?;
    let turns = crate::spec::measured::parse(measured, &text)?;
    // The ground's other fields, checked as a scene's `--set` is.
    let mut spec = crate::analysis::scenes::calibration_scene(&robot, ground, args.v_t, turns[0].beta_rad);
    let source = crate::spec::source::Source::generated("--ground-set", &args.ground_set)?;
    spec = crate::spec::source::apply_overrides(&spec, &source)?;
    let req = crate::analysis::fit::Request {
        robot,
        ground: crate::spec::scene::GroundSpec {
            model: Some(ground),
            ..spec.ground
        },
        params: args
            .fit
            .split(',')
            .map(|s| s.trim().to_owned())
            .filter(|s| !s.is_empty())
            .collect(),
        measured: turns,
        v_t_m_s: args.v_t,
    };
    let f = crate::analysis::fit::fit(&req)?;
    crate::interrupt::check(&args.out.display().to_string())?;
    println!(
        "fit     {} of {} from {} measured turns ({}, ground {}): {} iterations, {} simulations",
        f.names.join(", "),
        args.robot.robot,
        f.rows.len(),
        measured.display(),
        ground.as_str(),
        f.iterations,
        f.simulations
    );
    for (k, name) in f.names.iter().enumerate() {
        let se = f.std_err[k].map_or("-".to_owned(), |s| format!("{s:.4}"));
        println!(
            "        {name:<10} {:.4} -> {:.4} (standard error {se})",
            f.start[k], f.values[k]
        );
    }
    if f.names.len() > 1 {
        for i in 0..f.names.len() {
            for j in i + 1..f.names.len() {
                println!(
                    "        correlation {} / {}: {:+.3}",
                    f.names[i], f.names[j], f.correlation[i][j]
                );
            }
        }
    }
    println!("beta       v1t   v2t   measured   start     fitted    solver (m)");
    for r in &f.rows {
        let solver = r.solver_m.map_or("-".to_owned(), |s| format!("{s:.4}"));
        println!(
            "{:.4}pi  {:.2}  {:.2}  {:.4}     {:.4}    {:.4}    {solver}",
            r.beta_rad / PI,
            r.v1t_m_s,
            r.v2t_m_s,
            r.measured_m,
            r.start_m,
            r.fitted_m
        );
    }
    println!(
        "radius  rms relative error {:.2}% at the start, {:.2}% fitted",
        100.0 * f.rms_start,
        100.0 * f.rms_fit
    );
    let mut table = toml::Table::new();
    let g = toml::Value::try_from(&f.ground).map_err(|e| InputError::Io {
        path: args.out.clone(),
        message: e.to_string(),
    })?;
    table.insert("ground".into(), g);
    let body = toml::to_string(&table).map_err(|e| InputError::Io {
        path: args.out.clone(),
        message: e.to_string(),
    })?;
    let text = format!(
        "# Ground parameters fitted by `ameoba calibrate --measured {}` ({} fitted from {} turns,\n# rms relative radius error {:.2}%): paste into a scene.\n{body}",
        measured.display(),
        f.names.join(", "),
        f.rows.len(),
        100.0 * f.rms_fit
    );
    write_atomic(&args.out, |w| w.write_all(text.as_bytes()))?;
    println!("wrote   {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}
