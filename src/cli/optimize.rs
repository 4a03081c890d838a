//! `ameoba optimize`: the energy-optimal turn through one corner, or Table 2.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::parse_in;
use crate::error::{Error, InputError};
use crate::output::files::write_atomic;

/// `ameoba optimize`.
#[derive(Debug, clap::Args)]
pub struct OptimizeArgs {
    #[command(flatten)]
    pub robot: crate::cli::RobotArgs,
    /// Ground model of the simulations.
    #[arg(long, default_value = "patch")]
    pub ground: String,
    /// Width before the corner, B1 (m) (not with --table).
    #[arg(long, required_unless_present = "table")]
    pub b1: Option<f64>,
    /// Width after the corner, B2 (m) [default: B1].
    #[arg(long)]
    pub b2: Option<f64>,
    /// Turn angle alpha (rad or pi multiple) (not with --table).
    #[arg(long, required_unless_present = "table")]
    pub alpha: Option<String>,
    /// Belt speed (m/s): one value, fixed as in the paper, or a list or range
    /// (`0.5:1.5:0.25`) to leave it free within those values (single corner).
    #[arg(long, default_value = "1")]
    pub v_t: String,
    /// Beta grid: range or list, pi multiples allowed [default: 0.05pi to 0.95pi by 0.1pi,
    /// the search a design study's widths and turns are judged by].
    #[arg(long)]
    pub betas: Option<String>,
    /// Offsets d1 = d2 as fractions of the width: range or list.
    #[arg(long, default_value = "0.5,0.65")]
    pub offsets: String,
    /// Golden-section refinement steps of beta after the grid.
    #[arg(long, default_value_t = 6)]
    pub refine: usize,
    /// Fold modes to consider: `stopped`, `driving` or both.
    #[arg(long, default_value = "stopped,driving")]
    pub fold: String,
    /// Set a constant of the turn controller in every candidate, as `[control.tuning]`
    /// would (e.g. `--tuning crawl_fraction=1`: no slow-down near stops).
    #[arg(long, value_name = "NAME=VALUE")]
    pub tuning: Vec<String>,
    /// Reproduce Table 2: B = 0.20..0.75 m by 0.05, alpha in {pi/6, pi/3, pi/2, 2pi/3}.
    #[arg(long)]
    pub table: bool,
    /// Directory for table2.csv, table2.md and table2-candidates.csv (with --table).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print JSON (single corner).
    #[arg(long)]
    pub json: bool,
    /// Save the winner as a scene file that replays it (single corner).
    #[arg(long, value_name = "FILE", conflicts_with = "table")]
    pub write_scene: Option<PathBuf>,
}

fn describe_best(o: &crate::analysis::optimize::Optimum) -> String {
    match (&o.best, &o.why_none) {
        (Some(b), _) => format!(
            "fold {}, beta {:.4}pi, v_t {} m/s, d1 {:.3} m, d2 {:.3} m: transform {:.3} J + turn {:.3} J = {:.3} J, {:.2} s, clearance {:.3} m (exact analysis: {}, paper: {})",
            b.fold,
            b.beta_rad / std::f64::consts::PI,
            b.v_t_m_s,
            b.d1_m,
            b.d2_m,
            b.transform_j,
            b.turn_j,
            b.total_j,
            b.time_s,
            b.min_clearance_m,
            if b.exact_safe { "safe" } else { "unsafe" },
            if b.paper_safe { "safe" } else { "unsafe" }
        ),
        (None, Some(w)) => format!("no safe manoeuvre: {w}"),
        (None, None) => "no safe manoeuvre".into(),
    }
}

/// What `optimize` reads from its flags, checked.
struct Setup {
    robot_table: crate::spec::scene::RobotSpec,
    robot: crate::data::robot::Robot,
    ground: crate::spec::scene::GroundKind,
    tuning: Option<crate::spec::scene::TuningSpec>,
    speeds: Vec<f64>,
    search: crate::analysis::optimize::Search,
}

fn setup(args: &OptimizeArgs) -> Result<Setup, Error> {
    use std::f64::consts::PI;
    let bad = |flag: &str, m: String| InputError::Cli {
        flag: flag.into(),
        message: m,
    };
    let (robot_table, robot) = args.robot.resolve()?;
    let ground = crate::cli::ground_kind(&args.ground)?;
    let tuning = crate::analysis::scenes::tuning_of(&args.tuning)?;
    let speeds = crate::cli::parse_in("--v-t", &args.v_t, (0.0, 10.0), false)?;
    if args.table && speeds.len() != 1 {
        return Err(bad("--v-t", "Table 2 takes one belt speed".into()).into());
    }
    let search = crate::analysis::optimize::Search {
        betas_rad: match &args.betas {
            Some(text) => parse_in("--betas", text, (0.0, PI), false)?,
            None => crate::analysis::optimize::Search::default().betas_rad,
        },
        offset_fracs: parse_in("--offsets", &args.offsets, (0.0, 1.0), false)?,
        refine_steps: args.refine,
        fold_modes: args
            .fold
            .split(',')
            .map(|m| match m.trim() {
                "stopped" => Ok(crate::data::plan::FoldMode::Stopped),
                "driving" => Ok(crate::data::plan::FoldMode::Driving),
                other => Err(bad(
                    "--fold",
                    format!("`{other}`: allowed stopped, driving (comma-separated)"),
                )),
            })
            .collect::<Result<_, _>>()?,
    };
    Ok(Setup {
        robot_table,
        robot,
        ground,
        tuning,
        speeds,
        search,
    })
}

/// `optimize` of one corner (without `--table`), its flags checked as the command checks
/// them: (b1, b2, alpha, the robot, the optimum `--json` prints).
pub fn optimize_corner(
    args: &OptimizeArgs,
) -> Result<
    (
        f64,
        f64,
        f64,
        crate::data::robot::Robot,
        crate::analysis::optimize::Optimum,
    ),
    Error,
> {
    use std::f64::consts::PI;
    let bad = |flag: &str, m: String| InputError::Cli {
        flag: flag.into(),
        message: m,
    };
    let Setup {
        robot_table,
        robot,
        ground,
        tuning,
        speeds,
        search,
    } = setup(args)?;
    let min_w = robot.track_width_m.max(robot.link_width_m);
    let b1 = args.b1.unwrap_or(0.0);
    let b2 = args.b2.unwrap_or(b1);
    for (flag, w) in [("--b1", b1), ("--b2", b2)] {
        if !(w.is_finite() && w >= min_w && w <= 100.0) {
            return Err(bad(
                flag,
                format!("{w} m: allowed [{min_w}, 100] m (the robot is {min_w} m wide)"),
            )
            .into());
        }
    }
    let alpha = crate::spec::angle::parse_angle(args.alpha.as_deref().unwrap_or("")).map_err(|m| bad("--alpha", m))?;
    if !(alpha > 0.0 && alpha < PI) {
        return Err(bad("--alpha", format!("{alpha:.4} rad: allowed (0, pi)")).into());
    }
    let corner = crate::analysis::optimize::Corner {
        robot: robot_table,
        ground,
        b1_m: b1,
        b2_m: b2,
        alpha_rad: alpha,
        v_t_m_s: speeds[0],
        tuning,
        sim: None,
    };
    let o = crate::analysis::optimize::optimize_speeds(&corner, &search, &speeds)?;
    Ok((b1, b2, alpha, robot, o))
}

pub(crate) fn cmd_optimize(args: &OptimizeArgs) -> Result<ExitCode, Error> {
    use std::f64::consts::PI;
    if !args.table {
        let t0 = std::time::Instant::now();
        let (b1, b2, alpha, robot, o) = optimize_corner(args)?;
        if args.json {
            println!("{}", serde_json::to_string(&o).unwrap_or_default());
        } else {
            println!(
                "corner  B1 {b1} m, B2 {b2} m, alpha {:.4}pi, v_t {} m/s: {} candidates simulated in {:.1} s",
                alpha / PI,
                args.v_t,
                o.evaluated.len(),
                t0.elapsed().as_secs_f64()
            );
            println!("optimum {}", describe_best(&o));
        }
        if let (Some(path), Some(b)) = (&args.write_scene, &o.best) {
            let c = &o.corner;
            let case = crate::analysis::optimize::turn_case(&robot, c, b.beta_rad, b.d1_m, b.d2_m);
            let scene = crate::analysis::optimize::manoeuvre_scene(c, &case, b.fold, None);
            let text = format!(
                "# The winner of `ameoba optimize --b1 {b1} --b2 {b2} --alpha {:.6}` ({:.3} J); `ameoba run` replays it.\n{}",
                alpha,
                b.total_j,
                crate::spec::source::to_toml(&scene).map_err(|m| InputError::Io {
                    path: path.clone(),
                    message: m,
                })?
            );
            crate::interrupt::check(&path.display().to_string())?;
            write_atomic(path, |w| w.write_all(text.as_bytes()))?;
            if !args.json {
                println!("wrote {}", path.display());
            }
        } else if let Some(path) = &args.write_scene {
            eprintln!("no safe manoeuvre: {} not written", path.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    // Table 2.
    let Setup {
        robot_table,
        ground,
        tuning,
        speeds,
        search,
        ..
    } = setup(args)?;
    let v_t = speeds[0];
    let t0 = std::time::Instant::now();
    let cells = crate::analysis::optimize::table2::table2(&robot_table, ground, v_t, tuning.as_ref(), &search)?;
    crate::interrupt::check("Table 2")?;
    let total_s = t0.elapsed().as_secs_f64();
    let a = crate::analysis::optimize::table2::agreement(&cells, crate::analysis::optimize::table2::Objective::Eq30);
    let mut md = crate::analysis::optimize::table2::table2_md(&cells);
    let summary = format!(
        "{} of {} cells match the paper's feasibility; {} of the {} cells feasible in both have an optimal beta within 0.05pi of the paper's. Whole table {total_s:.1} s, {:.2} s per cell on average ({} threads).",
        a.feasibility_match,
        cells.len(),
        a.within_005pi,
        a.both_feasible,
        total_s / cells.len() as f64,
        rayon::current_num_threads()
    );
    md.push_str(&format!("\n{summary}\n"));
    print!("{md}");
    let csv = crate::analysis::optimize::table2::table2_csv(&cells);
    let candidates = crate::analysis::optimize::table2::table2_candidates_csv(&cells);
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|e| InputError::Io {
            path: dir.clone(),
            message: format!("cannot create: {e}"),
        })?;
        write_atomic(&dir.join("table2.csv"), |w| w.write_all(csv.as_bytes()))?;
        // The file names the machine and the date its time was measured on.
        let md = format!(
            "{md}\nMeasured on {}, {}.\n",
            crate::output::figures::machine(),
            crate::output::figures::today()
        );
        write_atomic(&dir.join("table2.md"), |w| w.write_all(md.as_bytes()))?;
        write_atomic(&dir.join("table2-candidates.csv"), |w| {
            w.write_all(candidates.as_bytes())
        })?;
        println!(
            "wrote {}, {} and {}",
            dir.join("table2.csv").display(),
            dir.join("table2.md").display(),
            dir.join("table2-candidates.csv").display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
