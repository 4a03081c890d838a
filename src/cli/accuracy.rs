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
    /// The widened table instead: Fig. 7 radii, fold-turn-unfold pose and energy, first
    /// wall contact and 12 Table 2 cells, per integrator and step, against the explicit
    /// integrator at 0.25 ms with 4 substeps, and the default step it implies.
    #[arg(long)]
    pub widened: bool,
    /// With --widened: the integrators to try.
    #[arg(long, default_value = "explicit,implicit", requires = "widened")]
    pub integrators: String,
    /// With --widened: the steps to try (ms; range or list).
    #[arg(long, default_value = "0.5:10:0.5", requires = "widened")]
    pub steps_ms: String,
}

pub(crate) fn cmd_accuracy(args: &AccuracyArgs) -> Result<ExitCode, Error> {
    if args.widened {
        return cmd_widened(args);
    }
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

fn cmd_widened(args: &AccuracyArgs) -> Result<ExitCode, Error> {
    use crate::analysis::widened::{
        REFERENCE, Row, Setup, compare, default_step, largest_within, markdown, measure, winners,
    };
    use crate::spec::scene::Integrator;
    let mut integrators = Vec::new();
    for name in args.integrators.split(',').map(str::trim) {
        integrators.push(match name {
            "explicit" => Integrator::Explicit,
            "implicit" => Integrator::Implicit,
            other => return Err(bad("--integrators", format!("`{other}`: allowed explicit, implicit")).into()),
        });
    }
    let steps = crate::cli::parse_in("--steps-ms", &args.steps_ms, (0.05, 10.0), true)?;
    let t = std::time::Instant::now();
    let winners = winners()?;
    let winners_s = t.elapsed().as_secs_f64();
    let reference = measure(&REFERENCE, &winners)?;
    println!(
        "Widened accuracy against the explicit integrator at 0.25 ms with 4 substeps ({:.1} s): Fig. 7 radii \
         (paper-sim, patch), the prototype's fold-turn-unfold, the same schedule into the wall of a 1.4 m corridor, \
         and the reference's Table 2 winners at B = 0.40, 0.60, 0.75 m for every alpha (prototype, patch; \
         found in {winners_s:.1} s). Bounds: radius 0.1%, energies 1% (the fold-turn-unfold's, each winner's run and its eq. 30 energy), final position 5 mm and heading 5 mrad, \
         first contact 10 ms and 5 mm, every cell's feasibility; wall time on this machine's threads.\n",
        reference.wall_s
    );
    let mut rows: Vec<Row> = Vec::new();
    let mut rejected = Vec::new();
    for integrator in &integrators {
        for dt_ms in &steps {
            let setup = Setup {
                integrator: *integrator,
                dt_s: dt_ms * 1e-3,
                substeps: 1,
                pgs: None,
            };
            match measure(&setup, &winners) {
                Ok(m) => rows.push(compare(setup, &reference, &m)),
                Err(e) => rejected.push(format!("{} at {dt_ms} ms: {e}", integrator.name())),
            }
        }
    }
    let chosen: Vec<(Integrator, Option<f64>)> = integrators.iter().map(|i| (*i, default_step(&rows, *i))).collect();
    let default = chosen
        .iter()
        .find(|(i, _)| *i == Integrator::Implicit)
        .and_then(|(i, d)| d.map(|d| (*i, d)));
    print!("{}", markdown(&rows, default));
    for r in &rejected {
        println!("rejected: {r}");
    }
    for (i, d) in chosen {
        match (largest_within(&rows, i), d) {
            (Some(top), Some(d)) => println!(
                "{}: largest step within every bound (0.5 ms grid): {} ms; the largest at or below it that divides \
                 0.1 s: {} ms",
                i.name(),
                crate::analysis::scenes::round_to(top * 1e3, 3),
                crate::analysis::scenes::round_to(d * 1e3, 3)
            ),
            _ => println!("{}: no step on the grid is within every bound", i.name()),
        }
    }

    Ok(ExitCode::SUCCESS)
}
