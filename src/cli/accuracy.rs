//! `ameoba accuracy`: steady-radius error against a 0.25 ms reference.

use std::process::ExitCode;

use crate::cli::bad;
use crate::error::{Error, InputError};

/// `ameoba accuracy`.
#[derive(Debug, clap::Args)]
pub struct AccuracyArgs {
    /// Ground model.
    #[arg(long, default_value = "patch")]
    pub ground: String,
    /// Time steps to try (ms).
    #[arg(long, default_value = "0.5,1,2,4")]
    pub dts_ms: String,
    /// rapier substeps (sim.solver_iterations) to try.
    #[arg(long, default_value = "1,2,4")]
    pub substeps: String,
    /// PGS iterations per substep (sim.pgs_iterations) to try.
    #[arg(long, default_value = "1")]
    pub pgs: String,
}

pub(crate) fn cmd_accuracy(args: &AccuracyArgs) -> Result<ExitCode, Error> {
    use crate::analysis::accuracy::{Settings, defaults, markdown, measure, reference};
    if !["patch", "lumped"].contains(&args.ground.as_str()) {
        return Err(bad("--ground", format!("`{}`: allowed patch, lumped", args.ground)).into());
    }
    let counts = |flag: &str, text: &str| -> Result<Vec<usize>, InputError> {
        crate::cli::parse_in(flag, text, (1.0, 64.0), true).map(|v| v.iter().map(|x| x.round() as usize).collect())
    };
    let dts = crate::cli::parse_in("--dts-ms", &args.dts_ms, (0.01, 20.0), true)?;
    let (subs, pgs) = (counts("--substeps", &args.substeps)?, counts("--pgs", &args.pgs)?);
    let t0 = std::time::Instant::now();
    let r = reference(&args.ground)?;
    let ref_s = t0.elapsed().as_secs_f64();
    let mut rows = Vec::new();
    for dt in &dts {
        for s in &subs {
            for p in &pgs {
                rows.push(measure(
                    Settings {
                        dt_s: dt * 1e-3,
                        substeps: *s,
                        pgs: *p,
                    },
                    &r,
                    &args.ground,
                ));
            }
        }
    }
    println!(
        "Fig. 7 points (paper-sim, v_t = 1 m/s, beta = 0 .. 0.9pi, ground {}), steady radius against the \
         0.25 ms / 4 substeps reference ({ref_s:.1} s); cost on one thread, fastest of three passes:\n",
        args.ground
    );
    print!("{}", markdown(&rows, defaults()));
    Ok(ExitCode::SUCCESS)
}
