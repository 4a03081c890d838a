//! `ameoba drive`: a multi-corner corridor driven end to end, each corner planned by the optimiser.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::run::{RecordArgs, run_with_record};
use crate::error::Error;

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

pub(crate) fn cmd_drive(args: &DriveArgs) -> Result<ExitCode, Error> {
    use std::f64::consts::PI;
    let (spec, source) = crate::spec::source::load(&args.scene, &args.set)?;
    let t0 = std::time::Instant::now();
    let plan = crate::analysis::drive::plan_drive(spec, &source, args.quick)?;
    let plan_s = t0.elapsed().as_secs_f64();
    let corr = &plan.corridor;
    let stop = plan.stop.clone();
    let model = crate::model::compile(&plan.spec, &source)?;
    let o = run_with_record(model, &args.record)?;
    let mut stdout = std::io::stdout().lock();
    let contacts = o
        .summary
        .collisions
        .iter()
        .filter(|c| c.kind == crate::sim::contact::ContactKind::Start)
        .count();
    if args.json {
        let _ = writeln!(stdout, "{}", serde_json::to_string(&o.summary).unwrap_or_default());
    } else {
        let _ = writeln!(
            stdout,
            "# plans chosen by the optimiser in {plan_s:.1} s ({} distinct corners); paste into [control] to replay",
            plan.distinct_corners
        );
        #[derive(serde::Serialize)]
        struct ControlTable<'a> {
            control: &'a crate::spec::scene::ControlSpec,
        }
        let _ = write!(
            stdout,
            "{}",
            toml::to_string(&ControlTable {
                control: &plan.spec.control
            })
            .unwrap_or_default()
        );
        let _ = write!(stdout, "{}", o.summary.human());
        let done = o.summary.phases.last().map(|p| p.1.clone()).unwrap_or_default();
        let _ = writeln!(
            stdout,
            "drive   {} of {} corners, {} wall contacts, motor energy {:.2} J, {:.2} s to `{done}`",
            plan.planned,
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
