//! A multi-corner corridor driven end to end: every distinct corner (widths before and
//! after, turn angle) planned by the optimiser, the plans put into the scene's
//! `[control]` as a `drive` controller, stopping before the first corner no fold gets
//! through.

use std::f64::consts::PI;

use rayon::prelude::*;

use crate::analysis::optimize::{Corner, Optimum, Search, optimize};
use crate::data::corridor::Corridor;
use crate::error::InputError;
use crate::spec::angle::Angle;
use crate::spec::scene::{ControlKind, ControlSpec, CornerPlanSpec, InitialSpec, RobotSpec, SceneSpec};
use crate::spec::source::Source;

/// The drive of a corridor, planned.
pub struct DrivePlan {
    /// The scene with its `[control]` replaced by the plans (and a duration if it had none).
    pub spec: SceneSpec,
    /// The corridor, compiled.
    pub corridor: Corridor,
    /// Corners with a plan (from the first, in order).
    pub planned: usize,
    /// The corner the drive stops before, and why no manoeuvre gets through it.
    pub stop: Option<(usize, String)>,
    /// How many distinct corner geometries were optimised.
    pub distinct_corners: usize,
}

/// `spec` with a robot standing still in line configuration for its controller and no
/// expectations: what compiles a drive's corridor and robot before its plans exist.
pub fn standing(spec: &SceneSpec) -> SceneSpec {
    let mut probe = spec.clone();
    probe.control = ControlSpec {
        beta: Some(Angle::from_rad(PI)),
        v_t_m_s: Some(0.0),
        ..ControlSpec::empty(ControlKind::Constant)
    };
    probe.expect = None;
    probe
}

/// Plans the drive of `spec`'s segment-chain corridor; `quick`: a coarser search (beta by
/// 0.1pi, centred, no refinement).
pub fn plan_drive(mut spec: SceneSpec, source: &Source, quick: bool) -> Result<DrivePlan, InputError> {
    // The corridor and robot, compiled with a placeholder controller.
    let mut probe = standing(&spec);
    // Park the probe robot on the centreline start, with the ends open, so that it cannot
    // overlap a wall whatever the scene's [initial] says.
    if let Some(c) = probe.corridor.as_mut() {
        let start = c.start.unwrap_or([0.0, 0.0]);
        probe.initial = InitialSpec {
            x_m: Some(start[0]),
            y_m: Some(start[1]),
            heading: c.heading,
            beta: Some(Angle::from_rad(PI)),
        };
        c.ends = Some(crate::spec::corridor::Ends::Open);
    }
    let model = crate::model::compile(&probe, source)?;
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
    // The scene's robot as every generated corner carries it: the preset as it stands,
    // or (from a robot file or with fields changed) every field.
    let robot_table = match &spec.robot.preset {
        Some(p) if spec.robot == RobotSpec::preset(p) => spec.robot.clone(),
        _ => crate::model::robot_spec_of(&model.robot),
    };
    let v = spec.control.v_t_m_s.unwrap_or(1.0);
    let corners = plan_corners(corr, &robot_table, model.ground.kind, v, quick)?;
    let (plans, stop) = (corners.plans, corners.stop);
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
    Ok(DrivePlan {
        spec,
        corridor: corr.clone(),
        planned: plans.len(),
        stop,
        distinct_corners: corners.distinct,
    })
}

/// A corner's plan in a drive scene from the optimiser's best candidate.
pub fn plan_of(best: &crate::analysis::optimize::Evaluation) -> CornerPlanSpec {
    CornerPlanSpec {
        beta: Angle::from_rad(best.beta_rad),
        d1_m: best.d1_m,
        d2_m: best.d2_m,
        fold: Some(best.fold.to_string()),
    }
}

/// Each corner's turn, chosen by the optimiser.
pub struct CornerPlans {
    /// The plans of the corners from the first up to the first impassable one.
    pub plans: Vec<CornerPlanSpec>,
    /// The first corner no manoeuvre gets through, and why.
    pub stop: Option<(usize, String)>,
    /// How many distinct corner geometries were optimised.
    pub distinct: usize,
    /// Each corner's optimum, in corner order (an impassable corner's too).
    pub optima: Vec<Optimum>,
}

/// Plans every corner of the segment chain `corr` for the robot `robot_table` at belt
/// speed `v`: one optimisation per distinct geometry (widths before and after, angle),
/// in parallel; `quick`: the coarser search.
pub fn plan_corners(
    corr: &Corridor,
    robot_table: &RobotSpec,
    ground: crate::spec::scene::GroundKind,
    v: f64,
    quick: bool,
) -> Result<CornerPlans, InputError> {
    let search = if quick { Search::quick() } else { Search::default() };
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
    let optima: Vec<((u64, u64, u64), Optimum)> = keys
        .par_iter()
        .map(|k| {
            let corner = Corner {
                robot: robot_table.clone(),
                ground,
                b1_m: f64::from_bits(k.0),
                b2_m: f64::from_bits(k.1),
                alpha_rad: f64::from_bits(k.2),
                v_t_m_s: v,
                tuning: None,
                sim: None,
            };
            optimize(&corner, &search).map(|o| (*k, o))
        })
        .collect::<Result<_, _>>()?;
    let mut plans = Vec::new();
    let mut stop: Option<(usize, String)> = None;
    let mut per_corner = Vec::new();
    for k in 0..corr.corners.len() {
        let o = &optima
            .iter()
            .find(|(kk, _)| *kk == key(k))
            .expect("every corner optimised")
            .1;
        per_corner.push(o.clone());
        if stop.is_some() {
            continue;
        }
        match &o.best {
            Some(b) => plans.push(plan_of(b)),
            None => stop = Some((k, o.why_none.clone().unwrap_or_else(|| "no safe manoeuvre".into()))),
        }
    }
    Ok(CornerPlans {
        plans,
        stop,
        distinct: keys.len(),
        optima: per_corner,
    })
}
