//! The command line: flag parsing and the thin layer from flags to library calls.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::{Error, InputError};
use crate::model::Model;
use crate::output::{write_atomic, write_trajectory_csv};
use crate::sim::{NoObserver, Run};
use crate::summary::Summary;

/// Ameoba-II steering simulator.
#[derive(Debug, Parser)]
#[command(name = "ameoba", version, about, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scene headless and print its summary.
    Run(RunArgs),
    /// Run scenes and check their [expect] tables (exit 1 on any failure).
    Check(CheckArgs),
    /// Safe-turn analysis of a corner: the paper's eqs. 20-23 and the exact footprint.
    Safety(SafetyArgs),
    /// Compare the analytic safe-turn verdicts with simulated manoeuvres over a grid.
    Validate(ValidateArgs),
    /// Measure steady-turn radii over a beta grid and write a calibration file.
    Calibrate(CalibrateArgs),
    /// Energy-optimal turn through a corner (eq. 30), or the whole Table 2 with --table.
    Optimize(OptimizeArgs),
    /// Compare turning strategies on one corner: optimal, fixed beta, skid, differential.
    Compare(CompareArgs),
    /// Drive a multi-corner corridor end to end, each corner planned by the optimiser.
    Drive(DriveArgs),
    /// Run a parameter sweep (a base scene and a grid) to one CSV row per run.
    Sweep(crate::cli_sweep::SweepArgs),
    /// Join the shard CSVs of a sweep into the file an unsharded run writes.
    Merge(crate::cli_sweep::MergeArgs),
    /// Plot sweep CSV columns against each other (PNG or SVG).
    Plot(crate::cli_sweep::PlotArgs),
    /// Run the bundled sweeps and write the plots and REPORT.md beside the paper's numbers.
    Reproduce(crate::cli_sweep::ReproduceArgs),
    /// Steady-radius error against a 0.25 ms reference for time steps and solver settings.
    Accuracy(crate::cli_sweep::AccuracyArgs),
}

/// `ameoba drive`.
#[derive(Debug, clap::Args)]
pub struct DriveArgs {
    /// Scene with a segment-chain corridor (its [control] is replaced).
    pub scene: PathBuf,
    /// Override a scene field by its dotted path.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// A coarser, quicker search (beta by 0.1pi, centred, no refinement).
    #[arg(long)]
    pub quick: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Recording options.
    #[command(flatten)]
    pub record: RecordArgs,
}

/// `ameoba compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Robot preset.
    #[arg(long, default_value = "prototype")]
    pub robot: String,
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

/// `ameoba optimize`.
#[derive(Debug, clap::Args)]
pub struct OptimizeArgs {
    /// Robot preset.
    #[arg(long, default_value = "prototype")]
    pub robot: String,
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
    /// Beta grid: range or list, pi multiples allowed.
    #[arg(long, default_value = "0.05pi:0.95pi:0.1pi")]
    pub betas: String,
    /// Offsets d1 = d2 as fractions of the width: range or list.
    #[arg(long, default_value = "0.5,0.65")]
    pub offsets: String,
    /// Golden-section refinement steps of beta after the grid.
    #[arg(long, default_value_t = 6)]
    pub refine: usize,
    /// Fold modes to consider: `stopped`, `driving` or both.
    #[arg(long, default_value = "stopped,driving")]
    pub fold: String,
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

/// `ameoba check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Scene files or directories (every `*.toml` below them).
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
}

/// `ameoba safety`.
#[derive(Debug, clap::Args)]
pub struct SafetyArgs {
    /// Robot preset.
    #[arg(long, default_value = "prototype")]
    pub robot: String,
    /// Override a robot field, e.g. `--set robot.track_width_m=0.15`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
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

/// `ameoba validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Robot preset.
    #[arg(long, default_value = "prototype")]
    pub robot: String,
    /// Ground model of the simulations.
    #[arg(long, default_value = "patch")]
    pub ground: String,
    /// Corridor widths B1 = B2 (m): `lo:hi:step` or a list `a,b,c`.
    #[arg(long, default_value = "0.20:0.75:0.05")]
    pub widths: String,
    /// Turn angles: range or list, pi multiples allowed.
    #[arg(long, default_value = "pi/6,pi/3,pi/2,2pi/3")]
    pub alphas: String,
    /// Configuration angles: range or list, pi multiples allowed.
    #[arg(long, default_value = "0.05pi:0.95pi:0.05pi")]
    pub betas: String,
    /// Offsets d1 = d2 as fractions of the width: range or list.
    #[arg(long, default_value = "0.5")]
    pub d1_fracs: String,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write every grid point to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// How many disagreements to list.
    #[arg(long, default_value_t = 20)]
    pub show: usize,
}

/// `ameoba calibrate`.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Robot preset.
    #[arg(long, default_value = "prototype")]
    pub robot: String,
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

/// Parses `lo:hi:step` (inclusive) or `a,b,c`; items are numbers or pi multiples.
pub fn parse_values(flag: &str, text: &str) -> Result<Vec<f64>, InputError> {
    let bad = |m: String| InputError::Cli {
        flag: flag.into(),
        message: m,
    };
    let one = |t: &str| crate::angle::parse_angle(t.trim()).map_err(|m| bad(m));
    let parts: Vec<&str> = text.split(':').collect();
    let out = match parts.as_slice() {
        [lo, hi, step] => {
            let (lo, hi, step) = (one(lo)?, one(hi)?, one(step)?);
            if !(step > 0.0) || hi < lo {
                return Err(bad(format!("`{text}`: need lo <= hi and step > 0")));
            }
            let n = ((hi - lo) / step + 1e-9).floor() as usize;
            if n > 100_000 {
                return Err(bad(format!("`{text}` has more than 100000 values")));
            }
            (0..=n).map(|k| lo + k as f64 * step).collect()
        }
        [_] => text.split(',').map(one).collect::<Result<Vec<_>, _>>()?,
        _ => return Err(bad(format!("`{text}` is neither `lo:hi:step` nor a list `a,b,c`"))),
    };
    if out.is_empty() {
        return Err(bad("no values".into()));
    }
    Ok(out)
}

/// [`parse_values`], then checks every value lies in `range`: closed `[lo, hi]` or open
/// `(lo, hi)`.
pub fn parse_in(flag: &str, text: &str, range: (f64, f64), closed: bool) -> Result<Vec<f64>, InputError> {
    let values = parse_values(flag, text)?;
    let (lo, hi) = range;
    let inside = |v: f64| if closed { v >= lo && v <= hi } else { v > lo && v < hi };
    match values.iter().find(|v| !inside(**v)) {
        None => Ok(values),
        Some(v) => Err(InputError::Cli {
            flag: flag.into(),
            message: if closed {
                format!("{v:.4}: allowed [{lo:.4}, {hi:.4}]")
            } else {
                format!("{v:.4}: allowed ({lo:.4}, {hi:.4})")
            },
        }),
    }
}

fn scene_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, InputError> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)?
            .map(|e| e.map(|e| e.path()))
            .collect::<Result<_, _>>()?;
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out)?;
            } else if p.extension().is_some_and(|e| e == "toml") {
                out.push(p);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            walk(p, &mut out).map_err(|e| InputError::Io {
                path: p.clone(),
                message: format!("cannot list: {e}"),
            })?;
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

fn cmd_check(args: &CheckArgs) -> Result<ExitCode, Error> {
    let files = scene_files(&args.paths)?;
    let (mut passed, mut failed, mut bad) = (0, 0, 0);
    for f in &files {
        match run_scene(f, &[]) {
            Err(e) => {
                bad += 1;
                println!("ERROR {}: {e}", f.display());
            }
            Ok(o) => {
                let fails: Vec<&crate::summary::ExpectResult> =
                    o.summary.expectations.iter().filter(|e| !e.ok).collect();
                if let Some(fault) = &o.fault {
                    failed += 1;
                    println!("FAIL  {}: {fault}", f.display());
                } else if fails.is_empty() {
                    passed += 1;
                    println!("ok    {} ({} expectations)", f.display(), o.summary.expectations.len());
                } else {
                    failed += 1;
                    for e in fails {
                        println!(
                            "FAIL  {}: expect.{} = {}, expected {}",
                            f.display(),
                            e.field,
                            e.measured.as_deref().unwrap_or("n/a"),
                            e.expected
                        );
                    }
                }
            }
        }
    }
    println!(
        "{passed} passed, {failed} failed{}",
        if bad > 0 {
            format!(", {bad} with bad input")
        } else {
            String::new()
        }
    );
    Ok(ExitCode::from(if bad > 0 {
        2
    } else if failed > 0 {
        1
    } else {
        0
    }))
}

fn cmd_safety(args: &SafetyArgs) -> Result<ExitCode, Error> {
    let robot = crate::validate::robot_of(&args.robot, &args.set)?;
    let bad = |flag: &str, m: String| InputError::Cli {
        flag: flag.into(),
        message: m,
    };
    let angle = |flag: &str, t: &str| crate::angle::parse_angle(t).map_err(|m| bad(flag, m));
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
    let case = crate::safety::TurnCase {
        b1_m: args.b1,
        b2_m: b2,
        alpha_rad: alpha,
        beta_rad: beta,
        d1_m: d1,
        d2_m: d2,
        radius_m: radius,
    };
    let a = crate::safety::analyse(&robot, &case).map_err(|m| bad("--b1", m))?;
    if args.json {
        println!("{}", serde_json::to_string(&a).unwrap_or_default());
    } else {
        print!("{}", a.human());
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_validate(args: &ValidateArgs) -> Result<ExitCode, Error> {
    let robot = crate::validate::robot_of(&args.robot, &[])?;
    if !["patch", "lumped"].contains(&args.ground.as_str()) {
        return Err(InputError::Cli {
            flag: "--ground".into(),
            message: format!("`{}`: allowed patch, lumped", args.ground),
        }
        .into());
    }
    let pi = std::f64::consts::PI;
    let min_w = robot.track_width_m.max(robot.link_width_m);
    let grid = crate::validate::Grid {
        widths_m: parse_in("--widths", &args.widths, (min_w, 100.0), true)?,
        alphas_rad: parse_in("--alphas", &args.alphas, (0.0, pi), false)?,
        betas_rad: parse_in("--betas", &args.betas, (0.0, pi), false)?,
        d1_fracs: parse_in("--d1-fracs", &args.d1_fracs, (0.0, 1.0), false)?,
    };
    let cases = grid.cases(&robot);
    let t0 = std::time::Instant::now();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| InputError::Cli {
            flag: "--threads".into(),
            message: e.to_string(),
        })?;
    let rows = pool.install(|| crate::validate::validate(&args.robot, &args.ground, &robot, &cases));
    let secs = t0.elapsed().as_secs_f64();
    use crate::validate::Confusion;
    let paper = Confusion::of(rows.iter().map(|r| (r.analysis.paper.safe, r.sim.safe)));
    let exact = Confusion::of(rows.iter().map(|r| (r.analysis.exact.safe, r.sim.safe)));
    let swept = Confusion::of(rows.iter().map(|r| (r.analysis.swept.safe, r.sim.safe)));
    println!(
        "validate: {} cases ({} widths x {} alphas x {} betas x {} offsets), robot {}, ground {}, {:.1} s on {} threads",
        rows.len(),
        grid.widths_m.len(),
        grid.alphas_rad.len(),
        grid.betas_rad.len(),
        grid.d1_fracs.len(),
        args.robot,
        args.ground,
        secs,
        pool.current_num_threads()
    );
    print!(
        "{}{}{}",
        paper.table("paper"),
        exact.table("exact"),
        swept.table("swept")
    );
    let mut shown = 0;
    println!("disagreements (analytic verdict vs simulation):");
    for r in &rows {
        let a = &r.analysis;
        if (a.paper.safe != r.sim.safe || a.exact.safe != r.sim.safe) && shown < args.show {
            shown += 1;
            let c = &a.case;
            println!(
                "  B {:.2} alpha {:.3}pi beta {:.2}pi d1 {:.3}: paper {} (in {:+.3} out {:+.3} fold {:+.3}), exact {} (in {:+.3} out {:+.3} fold {:+.3}), swept {:+.3}; sim {} ({} contacts{}, min clearance {:.3} m{})",
                c.b1_m,
                c.alpha_rad / std::f64::consts::PI,
                c.beta_rad / std::f64::consts::PI,
                c.d1_m,
                if a.paper.safe { "safe" } else { "unsafe" },
                a.paper.inner.margin_m,
                a.paper.outer.margin_m,
                a.paper.fold.margin_m,
                if a.exact.safe { "safe" } else { "unsafe" },
                a.exact.inner.margin_m,
                a.exact.outer.margin_m,
                a.exact.fold.margin_m,
                a.swept.clearance_m,
                if r.sim.safe { "safe" } else { "unsafe" },
                r.sim.contacts,
                r.sim
                    .first_contact
                    .as_deref()
                    .map_or(String::new(), |b| format!(", first {b}")),
                r.sim.min_clearance_m,
                if r.sim.completed { "" } else { ", incomplete" }
            );
        }
    }
    crate::interrupt::check("validation results")?;
    if let Some(path) = &args.csv {
        let text = crate::validate::csv(&rows);
        write_atomic(path, |w| w.write_all(text.as_bytes()))?;
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn describe_best(o: &crate::optimize::Optimum) -> String {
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

fn cmd_optimize(args: &OptimizeArgs) -> Result<ExitCode, Error> {
    use crate::optimize::{Corner, Search};
    use std::f64::consts::PI;
    let bad = |flag: &str, m: String| InputError::Cli {
        flag: flag.into(),
        message: m,
    };
    let robot = crate::validate::robot_of(&args.robot, &[])?;
    if !["patch", "lumped"].contains(&args.ground.as_str()) {
        return Err(bad("--ground", format!("`{}`: allowed patch, lumped", args.ground)).into());
    }
    let speeds = crate::cli::parse_in("--v-t", &args.v_t, (0.0, 10.0), false)?;
    if args.table && speeds.len() != 1 {
        return Err(bad("--v-t", "Table 2 takes one belt speed".into()).into());
    }
    let v_t = speeds[0];
    let search = Search {
        betas_rad: parse_in("--betas", &args.betas, (0.0, PI), false)?,
        offset_fracs: parse_in("--offsets", &args.offsets, (0.0, 1.0), false)?,
        refine_steps: args.refine,
        fold_modes: args
            .fold
            .split(',')
            .map(|m| match m.trim() {
                "stopped" => Ok(crate::manoeuvre::FoldMode::Stopped),
                "driving" => Ok(crate::manoeuvre::FoldMode::Driving),
                other => Err(bad(
                    "--fold",
                    format!("`{other}`: allowed stopped, driving (comma-separated)"),
                )),
            })
            .collect::<Result<_, _>>()?,
    };
    let min_w = robot.track_width_m.max(robot.link_width_m);
    let corner = |b1: f64, b2: f64, alpha: f64| Corner {
        robot: args.robot.clone(),
        ground: args.ground.clone(),
        b1_m: b1,
        b2_m: b2,
        alpha_rad: alpha,
        v_t_m_s: v_t,
    };
    if !args.table {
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
        let alpha = crate::angle::parse_angle(args.alpha.as_deref().unwrap_or("")).map_err(|m| bad("--alpha", m))?;
        if !(alpha > 0.0 && alpha < PI) {
            return Err(bad("--alpha", format!("{alpha:.4} rad: allowed (0, pi)")).into());
        }
        let t0 = std::time::Instant::now();
        let o = crate::optimize::optimize_speeds(&corner(b1, b2, alpha), &search, &speeds)?;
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
            let case = crate::optimize::turn_case(&robot, c, b.beta_rad, b.d1_m, b.d2_m);
            let text = format!(
                "# The winner of `ameoba optimize --b1 {b1} --b2 {b2} --alpha {:.6}` ({:.3} J); `ameoba run` replays it.\n{}",
                alpha,
                b.total_j,
                crate::optimize::manoeuvre_scene(c, &case, b.fold, "")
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
    let t0 = std::time::Instant::now();
    let cells = crate::optimize::table2(&args.robot, &args.ground, v_t, &search)?;
    crate::interrupt::check("Table 2")?;
    let total_s = t0.elapsed().as_secs_f64();
    let a = crate::optimize::agreement(&cells, crate::optimize::Objective::Eq30);
    let mut md = crate::optimize::table2_md(&cells);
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
    let csv = crate::optimize::table2_csv(&cells);
    let candidates = crate::optimize::table2_candidates_csv(&cells);
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|e| InputError::Io {
            path: dir.clone(),
            message: format!("cannot create: {e}"),
        })?;
        write_atomic(&dir.join("table2.csv"), |w| w.write_all(csv.as_bytes()))?;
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

fn cmd_compare(args: &CompareArgs) -> Result<ExitCode, Error> {
    use std::f64::consts::PI;
    let bad = |flag: &str, m: String| InputError::Cli {
        flag: flag.into(),
        message: m,
    };
    let robot = crate::validate::robot_of(&args.robot, &[])?;
    let b2 = args.b2.unwrap_or(args.b1);
    let min_w = robot.track_width_m.max(robot.link_width_m);
    for (flag, w) in [("--b1", args.b1), ("--b2", b2)] {
        if !(w.is_finite() && w >= min_w && w <= 100.0) {
            return Err(bad(flag, format!("{w} m: allowed [{min_w}, 100] m")).into());
        }
    }
    let alpha = crate::angle::parse_angle(&args.alpha).map_err(|m| bad("--alpha", m))?;
    if !(alpha > 0.0 && alpha < PI) {
        return Err(bad("--alpha", format!("{alpha:.4} rad: allowed (0, pi)")).into());
    }
    let beta = crate::angle::parse_angle(&args.beta).map_err(|m| bad("--beta", m))?;
    if !(beta > 0.0 && beta < PI) {
        return Err(bad("--beta", format!("{beta:.4} rad: allowed (0, pi)")).into());
    }
    if !(args.v2_ratio >= -1.0 && args.v2_ratio <= 1.0) {
        return Err(bad("--v2-ratio", format!("{}: allowed [-1, 1]", args.v2_ratio)).into());
    }
    let corner = crate::optimize::Corner {
        robot: args.robot.clone(),
        ground: "patch".into(),
        b1_m: args.b1,
        b2_m: b2,
        alpha_rad: alpha,
        v_t_m_s: 1.0,
    };
    let rows = crate::optimize::compare(&corner, beta, args.v2_ratio, &crate::optimize::Search::default())?;
    if args.json {
        println!("{}", serde_json::to_string(&rows).unwrap_or_default());
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "corner B1 {} m, B2 {b2} m, alpha {:.4}pi, v_t 1 m/s",
        args.b1,
        alpha / PI
    );
    print!("{}", crate::optimize::strategy_table(&rows));
    Ok(ExitCode::SUCCESS)
}

fn cmd_drive(args: &DriveArgs) -> Result<ExitCode, Error> {
    use crate::scene::{ControlKind, ControlSpec, CornerPlanSpec};
    use rayon::prelude::*;
    use std::f64::consts::PI;
    let (mut spec, source) = crate::scene::load(&args.scene, &args.set)?;
    // The corridor and robot, compiled with a placeholder controller.
    let mut probe = spec.clone();
    probe.control = ControlSpec {
        beta: Some(crate::angle::Angle::from_rad(PI)),
        v_t_m_s: Some(0.0),
        ..ControlSpec::empty(ControlKind::Constant)
    };
    probe.expect = None;
    // Park the probe robot on the centreline start, with the ends open, so that it cannot
    // overlap a wall whatever the scene's [initial] says.
    if let Some(c) = probe.corridor.as_mut() {
        let start = c.start.unwrap_or([0.0, 0.0]);
        probe.initial = crate::scene::InitialSpec {
            x_m: Some(start[0]),
            y_m: Some(start[1]),
            heading: c.heading,
            beta: Some(crate::angle::Angle::from_rad(PI)),
        };
        c.ends = Some(crate::corridor::Ends::Open);
    }
    let model = crate::model::compile(&probe, &source)?;
    let bad = |field: &str, m: &str| InputError::Field {
        location: source.locate(field),
        field: field.into(),
        message: m.into(),
    };
    let corr = model
        .corridor
        .as_ref()
        .filter(|c| !c.corners.is_empty())
        .ok_or_else(|| {
            bad(
                "corridor",
                "ameoba drive needs a segment-chain corridor with at least one corner",
            )
        })?;
    let preset = spec.robot.preset.clone().ok_or_else(|| {
        bad(
            "robot.preset",
            "ameoba drive optimises turns for a robot preset (prototype, paper-sim)",
        )
    })?;
    let ground = match model.ground.kind {
        crate::scene::GroundKind::Patch => "patch",
        crate::scene::GroundKind::Lumped => "lumped",
    };
    let v = spec.control.v_t_m_s.unwrap_or(1.0);
    let search = if args.quick {
        crate::optimize::Search {
            betas_rad: (1..=9).map(|k| k as f64 * 0.1 * PI).collect(),
            offset_fracs: vec![0.5],
            refine_steps: 0,
            ..crate::optimize::Search::default()
        }
    } else {
        crate::optimize::Search::default()
    };
    // One optimisation per distinct corner geometry.
    let key = |k: usize| {
        (
            corr.segments[k].width_m.to_bits(),
            corr.segments[k + 1].width_m.to_bits(),
            corr.corners[k].alpha_rad.abs().to_bits(),
        )
    };
    let mut keys: Vec<(u64, u64, u64)> = (0..corr.corners.len()).map(key).collect();
    keys.sort_unstable();
    keys.dedup();
    let t0 = std::time::Instant::now();
    let optima: Vec<((u64, u64, u64), crate::optimize::Optimum)> = keys
        .par_iter()
        .map(|k| {
            let corner = crate::optimize::Corner {
                robot: preset.clone(),
                ground: ground.into(),
                b1_m: f64::from_bits(k.0),
                b2_m: f64::from_bits(k.1),
                alpha_rad: f64::from_bits(k.2),
                v_t_m_s: v,
            };
            crate::optimize::optimize(&corner, &search).map(|o| (*k, o))
        })
        .collect::<Result<_, _>>()?;
    let plan_s = t0.elapsed().as_secs_f64();
    let mut plans = Vec::new();
    let mut stop: Option<(usize, String)> = None;
    for k in 0..corr.corners.len() {
        let o = &optima
            .iter()
            .find(|(kk, _)| *kk == key(k))
            .expect("every corner optimised")
            .1;
        match &o.best {
            Some(b) => plans.push(CornerPlanSpec {
                beta: crate::angle::Angle::from_rad(b.beta_rad),
                d1_m: b.d1_m,
                d2_m: b.d2_m,
                fold: Some(b.fold.to_string()),
            }),
            None => {
                stop = Some((k, o.why_none.clone().unwrap_or_else(|| "no safe manoeuvre".into())));
                break;
            }
        }
    }
    spec.control = ControlSpec {
        v_t_m_s: Some(v),
        plan: plans.clone(),
        stop_before_corner: stop.as_ref().map(|(k, _)| *k as i64),
        ..ControlSpec::empty(ControlKind::Drive)
    };
    if spec.sim.duration_s.is_none() {
        let length: f64 = corr.segments.iter().map(|s| (s.end - s.start).norm()).sum();
        spec.sim.duration_s = Some(length / (0.5 * v) + 8.0 * corr.corners.len() as f64);
    }
    let model = crate::model::compile(&spec, &source)?;
    let o = run_with_record(model, &args.record)?;
    let mut stdout = std::io::stdout().lock();
    let contacts = o
        .summary
        .collisions
        .iter()
        .filter(|c| c.kind == crate::contact::ContactKind::Start)
        .count();
    if args.json {
        let _ = writeln!(stdout, "{}", serde_json::to_string(&o.summary).unwrap_or_default());
    } else {
        let _ = writeln!(
            stdout,
            "# plans chosen by the optimiser in {plan_s:.1} s ({} distinct corners); paste into [control] to replay",
            keys.len()
        );
        let _ = writeln!(stdout, "[control]\ntype = \"drive\"\nv_t_m_s = {v}");
        for p in &plans {
            let _ = writeln!(
                stdout,
                "[[control.plan]]\nbeta = \"{:.4}pi\"\nd1_m = {:.4}\nd2_m = {:.4}\nfold = \"{}\"",
                p.beta.rad / PI,
                p.d1_m,
                p.d2_m,
                p.fold.as_deref().unwrap_or("stopped")
            );
        }
        if let Some((k, _)) = &stop {
            let _ = writeln!(stdout, "stop_before_corner = {k}");
        }
        let _ = write!(stdout, "{}", o.summary.human());
        let done = o.summary.phases.last().map(|p| p.1.clone()).unwrap_or_default();
        let _ = writeln!(
            stdout,
            "drive   {} of {} corners, {} wall contacts, motor energy {:.2} J, {:.2} s to `{done}`",
            plans.len(),
            corr.corners.len(),
            contacts,
            o.summary.energy.electrical_j,
            o.summary.phases.last().map_or(0.0, |p| p.0)
        );
    }
    if let Some(f) = o.fault {
        return Err(f.into());
    }
    if let Some((k, why)) = stop {
        eprintln!(
            "ameoba: stopped before corner {k} (alpha {:.3}pi, widths {} m -> {} m): no safe manoeuvre: {why}",
            corr.corners[k].alpha_rad / PI,
            corr.segments[k].width_m,
            corr.segments[k + 1].width_m
        );
        return Ok(ExitCode::from(1));
    }
    Ok(if contacts == 0 && o.summary.expectations_ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn cmd_calibrate(args: &CalibrateArgs) -> Result<ExitCode, Error> {
    let _ = crate::validate::robot_of(&args.robot, &[])?;
    if !["patch", "lumped"].contains(&args.ground.as_str()) {
        return Err(InputError::Cli {
            flag: "--ground".into(),
            message: format!("`{}`: allowed patch, lumped", args.ground),
        }
        .into());
    }
    if !(args.v_t.is_finite() && args.v_t > 0.0 && args.v_t <= 10.0) {
        return Err(InputError::Cli {
            flag: "--v-t".into(),
            message: format!("{} m/s: allowed (0, 10]", args.v_t),
        }
        .into());
    }
    let betas = parse_in("--betas", &args.betas, (0.0, std::f64::consts::PI), false)?;
    let cal = crate::validate::calibrate(&args.robot, &args.ground, args.v_t, &betas)?;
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

/// `ameoba run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Override a scene field by its dotted path, e.g. `--set control.beta=0.5pi`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write `trajectory.csv` and `summary.json` into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Recording options.
    #[command(flatten)]
    pub record: RecordArgs,
}

/// Rerun recording flags, shared by every simulating command.
#[derive(Debug, Clone, clap::Args)]
pub struct RecordArgs {
    /// Write a Rerun recording to FILE (`.rrd`; open it with `rerun FILE`).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["spawn", "connect"])]
    pub rrd: Option<PathBuf>,
    /// Stream the recording to a newly spawned Rerun viewer (`rerun` on PATH).
    #[arg(long, conflicts_with = "connect")]
    pub spawn: bool,
    /// Stream the recording to a running viewer [default: rerun+http://127.0.0.1:9876/proxy].
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = crate::record::DEFAULT_CONNECT)]
    pub connect: Option<String>,
    /// Recording frames per simulated second.
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub log_hz: f64,
    /// Also record every patch element's force.
    #[arg(long)]
    pub patch_forces: bool,
    /// LZ4-compress the `.rrd` file's chunks (about half the size; the recording then
    /// costs about 25% more).
    #[arg(long, requires = "rrd")]
    pub compress: bool,
}

impl RecordArgs {
    /// The recording options, if any sink was asked for.
    pub fn options(&self) -> Option<crate::record::RecordOptions> {
        use crate::record::{RecordOptions, Sink};
        let sink = match (&self.rrd, self.spawn, &self.connect) {
            (Some(p), _, _) => Sink::File(p.clone()),
            (None, true, _) => Sink::Spawn,
            (None, false, Some(a)) => Sink::Connect(a.clone()),
            (None, false, None) => return None,
        };
        Some(RecordOptions {
            sink,
            rate_hz: self.log_hz,
            patch_forces: self.patch_forces,
            compress: self.compress,
        })
    }
}

/// Result of running a scene: the model, the (possibly partial) run and its summary.
pub struct Outcome {
    /// The compiled scene.
    pub model: Model,
    /// The run.
    pub run: Run,
    /// Its summary.
    pub summary: Summary,
    /// The simulation fault that ended it early, if any.
    pub fault: Option<crate::error::SimError>,
}

/// Loads, compiles and runs a scene file.
pub fn run_scene(path: &Path, overrides: &[String]) -> Result<Outcome, InputError> {
    let model = crate::model::load(path, overrides)?;
    Ok(run_model(model))
}

/// Runs a compiled model.
pub fn run_model(model: Model) -> Outcome {
    run_model_with(model, &mut NoObserver)
}

/// Runs a compiled model, recording it when `record` asks for a sink; the recording is
/// flushed (complete, or marked partial) before the caller reports anything.
pub fn run_with_record(model: Model, record: &RecordArgs) -> Result<Outcome, InputError> {
    match record.options() {
        None => Ok(run_model(model)),
        Some(opts) => {
            let mut rec = crate::record::Recorder::start(&model, &opts)?;
            let o = run_model_with(model, &mut rec);
            rec.finish(o.fault.as_ref())?;
            Ok(o)
        }
    }
}

/// Runs a compiled model with an observer (e.g. a recorder) watching every step.
pub fn run_model_with(model: Model, observer: &mut dyn crate::sim::Observer) -> Outcome {
    let (run, fault) = match crate::sim::run(&model, observer) {
        Ok(run) => (run, None),
        Err((e, run)) => (run, Some(e)),
    };
    let summary = Summary::new(&model, &run, fault.as_ref());
    Outcome {
        model,
        run,
        summary,
        fault,
    }
}

fn write_outputs(dir: &Path, o: &Outcome) -> Result<(), InputError> {
    std::fs::create_dir_all(dir).map_err(|e| InputError::Io {
        path: dir.to_owned(),
        message: format!("cannot create output directory: {e}"),
    })?;
    write_atomic(&dir.join("trajectory.csv"), |w| write_trajectory_csv(w, &o.run))?;
    write_atomic(&dir.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &o.summary)?;
        writeln!(w)
    })
}

fn cmd_run(args: &RunArgs) -> Result<ExitCode, Error> {
    let model = crate::model::load(&args.scene, &args.set)?;
    let o = run_with_record(model, &args.record)?;
    if let Some(dir) = &args.out {
        write_outputs(dir, &o)?;
    }
    let mut stdout = std::io::stdout().lock();
    let printed = if args.json {
        serde_json::to_string(&o.summary)
            .map(|s| writeln!(stdout, "{s}"))
            .unwrap_or(Ok(()))
    } else {
        write!(stdout, "{}", o.summary.human())
    };
    if let Err(e) = printed {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("ameoba: cannot write to stdout: {e}");
        }
    }
    if let Some(f) = o.fault {
        return Err(f.into());
    }
    Ok(if o.summary.expectations_ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Runs the command line: parses `args`, dispatches, prints any error once, returns the
/// exit code (0 ok, 1 failed expectation, 2 bad input, 3 simulation fault).
pub fn main_with(args: impl IntoIterator<Item = std::ffi::OsString>) -> ExitCode {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    crate::interrupt::install();
    let result = match &cli.command {
        Command::Run(a) => cmd_run(a),
        Command::Check(a) => cmd_check(a),
        Command::Safety(a) => cmd_safety(a),
        Command::Validate(a) => cmd_validate(a),
        Command::Calibrate(a) => cmd_calibrate(a),
        Command::Optimize(a) => cmd_optimize(a),
        Command::Compare(a) => cmd_compare(a),
        Command::Drive(a) => cmd_drive(a),
        Command::Sweep(a) => crate::cli_sweep::cmd_sweep(a),
        Command::Merge(a) => crate::cli_sweep::cmd_merge(a),
        Command::Plot(a) => crate::cli_sweep::cmd_plot(a),
        Command::Reproduce(a) => crate::cli_sweep::cmd_reproduce(a),
        Command::Accuracy(a) => crate::cli_sweep::cmd_accuracy(a),
    };
    // A command that computed through an interruption printed what it had; say so.
    let result = result.and_then(|code| crate::interrupt::check("complete results").map(|_| code));
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("ameoba: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
