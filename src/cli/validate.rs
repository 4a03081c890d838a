//! `ameoba validate`: analytic safe-turn verdicts against simulated manoeuvres over a grid.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::parse_in;
use crate::error::Error;
use crate::output::files::write_atomic;

/// `ameoba validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    #[command(flatten)]
    pub robot: crate::cli::RobotArgs,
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
    /// How the simulated manoeuvre folds: `stopped` (the paper's sequence) or `driving`.
    #[arg(long, default_value = "stopped")]
    pub fold: String,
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

pub(crate) fn cmd_validate(args: &ValidateArgs) -> Result<ExitCode, Error> {
    let fold = match args.fold.as_str() {
        "stopped" => crate::data::plan::FoldMode::Stopped,
        "driving" => crate::data::plan::FoldMode::Driving,
        o => {
            return Err(crate::cli::bad("--fold", format!("`{o}`: allowed stopped, driving")).into());
        }
    };
    let (robot_table, robot) = args.robot.resolve()?;
    let ground = crate::cli::ground_kind(&args.ground)?;
    let pi = std::f64::consts::PI;
    let min_w = robot.track_width_m.max(robot.link_width_m);
    let grid = crate::analysis::validate::Grid {
        widths_m: parse_in("--widths", &args.widths, (min_w, 100.0), true)?,
        alphas_rad: parse_in("--alphas", &args.alphas, (0.0, pi), false)?,
        betas_rad: parse_in("--betas", &args.betas, (0.0, pi), false)?,
        d1_fracs: parse_in("--d1-fracs", &args.d1_fracs, (0.0, 1.0), false)?,
    };
    let cases = grid.cases(&robot);
    let t0 = std::time::Instant::now();
    let pool = crate::batch::par::thread_pool(args.threads)?;
    let rows = pool.install(|| crate::analysis::validate::validate(&robot_table, ground, &robot, &cases, fold));
    let secs = t0.elapsed().as_secs_f64();
    use crate::analysis::validate::Confusion;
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
        args.robot.label(),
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
        let text = crate::analysis::validate::csv(&rows);
        write_atomic(path, |w| w.write_all(text.as_bytes()))?;
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
