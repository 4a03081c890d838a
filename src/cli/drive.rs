//! `ameoba drive`: a multi-corner corridor driven end to end, each corner planned by the optimiser.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::run::{RecordArgs, run_with_record};
use crate::error::{Error, InputError};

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
    use crate::spec::scene::{ControlKind, ControlSpec, CornerPlanSpec};
    use rayon::prelude::*;
    use std::f64::consts::PI;
    let (mut spec, source) = crate::spec::source::load(&args.scene, &args.set)?;
    // The corridor and robot, compiled with a placeholder controller.
    let mut probe = spec.clone();
    probe.control = ControlSpec {
        beta: Some(crate::spec::angle::Angle::from_rad(PI)),
        v_t_m_s: Some(0.0),
        ..ControlSpec::empty(ControlKind::Constant)
    };
    probe.expect = None;
    // Park the probe robot on the centreline start, with the ends open, so that it cannot
    // overlap a wall whatever the scene's [initial] says.
    if let Some(c) = probe.corridor.as_mut() {
        let start = c.start.unwrap_or([0.0, 0.0]);
        probe.initial = crate::spec::scene::InitialSpec {
            x_m: Some(start[0]),
            y_m: Some(start[1]),
            heading: c.heading,
            beta: Some(crate::spec::angle::Angle::from_rad(PI)),
        };
        c.ends = Some(crate::spec::corridor::Ends::Open);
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
    let ground = model.ground.kind;
    let v = spec.control.v_t_m_s.unwrap_or(1.0);
    let search = if args.quick {
        crate::analysis::optimize::Search {
            betas_rad: (1..=9).map(|k| k as f64 * 0.1 * PI).collect(),
            offset_fracs: vec![0.5],
            refine_steps: 0,
            ..crate::analysis::optimize::Search::default()
        }
    } else {
        crate::analysis::optimize::Search::default()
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
    let optima: Vec<((u64, u64, u64), crate::analysis::optimize::Optimum)> = keys
        .par_iter()
        .map(|k| {
            let corner = crate::analysis::optimize::Corner {
                robot: preset.clone(),
                ground,
                b1_m: f64::from_bits(k.0),
                b2_m: f64::from_bits(k.1),
                alpha_rad: f64::from_bits(k.2),
                v_t_m_s: v,
            };
            crate::analysis::optimize::optimize(&corner, &search).map(|o| (*k, o))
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
                beta: crate::spec::angle::Angle::from_rad(b.beta_rad),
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
        .filter(|c| c.kind == crate::sim::contact::ContactKind::Start)
        .count();
    if args.json {
        let _ = writeln!(stdout, "{}", serde_json::to_string(&o.summary).unwrap_or_default());
    } else {
        let _ = writeln!(
            stdout,
            "# plans chosen by the optimiser in {plan_s:.1} s ({} distinct corners); paste into [control] to replay",
            keys.len()
        );
        #[derive(serde::Serialize)]
        struct ControlTable<'a> {
            control: &'a ControlSpec,
        }
        let _ = write!(
            stdout,
            "{}",
            toml::to_string(&ControlTable { control: &spec.control }).unwrap_or_default()
        );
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
