//! The controller, compiled: constant inputs, a schedule's phases on absolute times, or
//! the corner manoeuvres planned on the corridor (turn circle, offsets, fold mode,
//! radius model).

use std::f64::consts::PI;
use std::path::Path;

use crate::data::plan::{Command, ControlProgram, Phase, TurnTuning};
use crate::data::robot::Robot;
use crate::error::InputError;
use crate::model::Ctx;
use crate::spec::scene::{ControlKind, Ramp, SceneSpec, TuningSpec};

pub(super) fn beta_range(robot: &Robot) -> (f64, f64) {
    let lim = robot.joint.limit_rad;
    ((PI - 2.0 * lim).max(0.0), (PI + 2.0 * lim).min(2.0 * PI))
}

pub(super) fn check_beta(cx: &Ctx, field: &str, beta: f64, robot: &Robot) -> Result<f64, InputError> {
    let (lo, hi) = beta_range(robot);
    if beta.is_finite() && beta >= lo - 1e-12 && beta <= hi + 1e-12 {
        Ok(beta)
    } else {
        Err(cx.err(
            field,
            format!(
                "beta = {beta:.4} rad ({:.4}pi) is outside [{lo:.4}, {hi:.4}] rad ([{:.3}pi, {:.3}pi]): \
                 0 = side by side, pi = straight line, (pi, 2pi) = mirror V; the joint limit \
                 robot.joint.limit = {:.3}pi bounds it",
                beta / PI,
                lo / PI,
                hi / PI,
                robot.joint.limit_rad / PI
            ),
        ))
    }
}

pub(super) fn speed(cx: &Ctx, field: &str, v: f64) -> Result<f64, InputError> {
    cx.range(field, v, -10.0, 10.0, false, " m/s")
}

/// Compiled controller, its initial beta, and (for manoeuvres) a default initial pose
/// `(x, y, heading)`.
pub(super) type CompiledControl = (ControlProgram, f64, Option<[f64; 3]>);

pub(super) fn compile_turn(
    cx: &Ctx,
    spec: &SceneSpec,
    robot: &Robot,
    corridor: Option<&crate::data::corridor::Corridor>,
    scene_dir: &Path,
) -> Result<CompiledControl, InputError> {
    use crate::data::plan::{Calibration, RadiusModel, TurnPlan};
    let c = &spec.control;
    cx.reject(
        &[
            ("v1t_m_s", c.v1t_m_s.is_some()),
            ("v2t_m_s", c.v2t_m_s.is_some()),
            ("phase", !c.phase.is_empty()),
        ],
        "a turn manoeuvre takes beta, v_t_m_s, corner, d1_m, d2_m, radius_model",
    )?;
    let Some(corr) = corridor.filter(|k| !k.corners.is_empty()) else {
        return Err(cx.err(
            "control.type",
            "a turn manoeuvre needs a [corridor] segment chain with at least one corner (two [[corridor.segment]] tables)",
        ));
    };
    let n = corr.corners.len() as i64;
    let k = cx.count("control.corner", c.corner.unwrap_or(0), 0, n - 1)?;
    let (seg1, seg2, corner) = (corr.segments[k], corr.segments[k + 1], corr.corners[k]);
    let beta = cx
        .required(
            "control.beta",
            c.beta,
            "the turn's configuration angle, in (0, pi) (e.g. \"0.6pi\")",
        )?
        .rad;
    let (lo, _) = beta_range(robot);
    if !(beta >= lo.max(0.0) && beta < PI) {
        return Err(cx.err(
            "control.beta",
            format!(
                "beta = {:.4}pi must be in [{:.3}pi, pi): the fold of the V, 0 = side by side (left turns fold to the mirror V by themselves)",
                beta / PI,
                lo / PI
            ),
        ));
    }
    let v = cx.positive("control.v_t_m_s", c.v_t_m_s.unwrap_or(1.0), 10.0, " m/s")?;
    let v2_ratio = cx.range(
        "control.turn_v2t_ratio",
        c.turn_v2t_ratio.unwrap_or(1.0),
        -1.0,
        1.0,
        false,
        " (v2t / v1t during the turn)",
    )?;
    let d1 = c.d1_m.unwrap_or(0.5 * seg1.width_m);
    let d1 = cx.range("control.d1_m", d1, 0.0, seg1.width_m, true, " m (within segment 1)")?;
    let d2 = c.d2_m.unwrap_or(0.5 * seg2.width_m);
    let d2 = cx.range("control.d2_m", d2, 0.0, seg2.width_m, true, " m (within segment 2)")?;
    let model = match c.radius_model.as_deref().unwrap_or("kinematic") {
        "kinematic" => {
            if c.calibration.is_some() {
                return Err(cx.err("control.calibration", "only used with radius_model = \"calibrated\""));
            }
            RadiusModel::Kinematic
        }
        "calibrated" => {
            let f = cx.required(
                "control.calibration",
                c.calibration.as_ref(),
                "the calibration file written by `ameoba calibrate`",
            )?;
            let path = scene_dir.join(f);
            let text = crate::spec::source::read_input(&path)
                .map_err(|e| cx.err("control.calibration", format!("cannot read {}: {e}", path.display())))?;
            let cal: Calibration = toml::from_str(&text)
                .map_err(|e| cx.err("control.calibration", format!("{}: {}", path.display(), e.message())))?;
            cal.to_model()
                .map_err(|m| cx.err("control.calibration", format!("{}: {m}", path.display())))?
        }
        other => {
            return Err(cx.err(
                "control.radius_model",
                format!("unknown `{other}`; allowed: kinematic, calibrated"),
            ));
        }
    };
    let radius = model.radius_m(beta, robot.kinematic_radius_m(beta));
    let fold = match c.fold.as_deref().unwrap_or("stopped") {
        "stopped" => crate::data::plan::FoldMode::Stopped,
        "driving" => crate::data::plan::FoldMode::Driving,
        other => return Err(cx.err("control.fold", format!("unknown `{other}`; allowed: stopped, driving"))),
    };
    let tuning = compile_tuning(cx, c.tuning.as_ref())?;
    let rate = fold_rate_rad_s(robot, &tuning);
    let mut plan = TurnPlan::new(seg1, seg2, corner, beta, v, d1, d2, radius)
        .with_tuning(tuning)
        .with_fold(fold, rate);
    plan.turn_v2t_ratio = v2_ratio;
    // Start on segment 1's path, 1 m before the turn, but with the whole robot inside.
    let half_length = 0.5 * robot.joint_spacing_m + robot.track_length_m + robot.pitch_length_m;
    let along_turn = seg1.along_m(plan.turn_start);
    if along_turn < half_length {
        return Err(cx.err(
            "corridor.segment",
            format!(
                "segment {k} is too short: the planned turn starts {along_turn:.3} m from its start, the robot needs {half_length:.3} m behind it",
            ),
        ));
    }
    let along0 = (along_turn - 1.0).max(half_length + 0.02).min(along_turn);
    let lateral = plan.inner_side * (0.5 * seg1.width_m - d1);
    let p0 = seg1.start + along0 * seg1.dir() + lateral * seg1.left();
    let program = ControlProgram::Turn {
        plan,
        arm_m: robot.arm_m(),
        d_m: robot.joint_spacing_m,
    };
    Ok((program, PI, Some([p0.x, p0.y, seg1.heading_rad])))
}

pub(super) fn compile_drive(
    cx: &Ctx,
    spec: &SceneSpec,
    robot: &Robot,
    corridor: Option<&crate::data::corridor::Corridor>,
) -> Result<CompiledControl, InputError> {
    use crate::data::plan::{FoldMode, TurnPlan};
    let c = &spec.control;
    let Some(corr) = corridor.filter(|k| !k.segments.is_empty()) else {
        return Err(cx.err(
            "control.type",
            "a drive needs a [corridor] segment chain ([[corridor.segment]] tables)",
        ));
    };
    cx.reject(
        &[
            ("beta", c.beta.is_some()),
            ("v1t_m_s", c.v1t_m_s.is_some()),
            ("v2t_m_s", c.v2t_m_s.is_some()),
            ("corner", c.corner.is_some()),
            ("d1_m", c.d1_m.is_some()),
            ("d2_m", c.d2_m.is_some()),
        ],
        "a drive takes v_t_m_s, [[control.plan]] and stop_before_corner",
    )?;
    let v = cx.positive("control.v_t_m_s", c.v_t_m_s.unwrap_or(1.0), 10.0, " m/s")?;
    let n = corr.corners.len();
    let stop = c
        .stop_before_corner
        .map(|k| cx.count("control.stop_before_corner", k, 0, n as i64 - 1))
        .transpose()?;
    let needed = stop.unwrap_or(n);
    if c.plan.len() != needed {
        return Err(cx.err(
            "control.plan",
            format!(
                "needs one [[control.plan]] per corner driven through ({needed}), got {}; `ameoba drive SCENE` chooses them with the optimiser",
                c.plan.len()
            ),
        ));
    }
    let tuning = compile_tuning(cx, c.tuning.as_ref())?;
    let rate = fold_rate_rad_s(robot, &tuning);
    let mut plans = Vec::with_capacity(needed);
    for (k, p) in c.plan.iter().enumerate() {
        let f = |name: &str| format!("control.plan[{k}].{name}");
        let (seg1, seg2, corner) = (corr.segments[k], corr.segments[k + 1], corr.corners[k]);
        let beta = p.beta.rad;
        if !(beta >= 0.0 && beta < PI) {
            return Err(cx.err(&f("beta"), format!("{:.4}pi: allowed [0, pi)", beta / PI)));
        }
        let d1 = cx.range(&f("d1_m"), p.d1_m, 0.0, seg1.width_m, true, " m (within the segment)")?;
        let d2 = cx.range(&f("d2_m"), p.d2_m, 0.0, seg2.width_m, true, " m (within the segment)")?;
        let fold = match p.fold.as_deref().unwrap_or("stopped") {
            "stopped" => FoldMode::Stopped,
            "driving" => FoldMode::Driving,
            other => return Err(cx.err(&f("fold"), format!("unknown `{other}`; allowed: stopped, driving"))),
        };
        let mut plan = TurnPlan::new(seg1, seg2, corner, beta, v, d1, d2, robot.kinematic_radius_m(beta))
            .with_tuning(tuning)
            .with_fold(fold, rate);
        if k + 1 < n {
            // Hand over to the next corner's approach rather than stopping.
            plan.stop_before_end_m = 0.0;
        }
        plans.push(plan);
    }
    let half_length = 0.5 * robot.joint_spacing_m + robot.track_length_m + robot.pitch_length_m;
    let stop = match stop {
        Some(k) => {
            let seg = corr.segments[k];
            let next_w = corr.segments[k + 1].width_m;
            Some((seg, 0.5 * seg.width_m, half_length + 0.5 * next_w + 0.1))
        }
        // A chain of one segment: held along its middle to the stop margin before its end,
        // as the last corner's departure would be.
        None if n == 0 => Some((corr.segments[0], 0.5 * corr.segments[0].width_m, tuning.stop_margin_m)),
        None => None,
    };
    let seg0 = corr.segments[0];
    let (lat, _) = match plans.first() {
        Some(p) => (p.inner_side * (0.5 * seg0.width_m - p.d1_m), ()),
        None => (0.0, ()),
    };
    let p0 = seg0.start + (half_length + 0.05) * seg0.dir() + lat * seg0.left();
    let program = ControlProgram::Drive {
        plans,
        arm_m: robot.arm_m(),
        d_m: robot.joint_spacing_m,
        stop,
        v_t_m_s: v,
        tuning,
    };
    Ok((program, PI, Some([p0.x, p0.y, seg0.heading_rad])))
}

pub(super) fn compile_control(
    cx: &Ctx,
    spec: &SceneSpec,
    robot: &Robot,
    corridor: Option<&crate::data::corridor::Corridor>,
    scene_dir: &Path,
) -> Result<CompiledControl, InputError> {
    let c = &spec.control;
    if c.kind != ControlKind::Turn {
        cx.reject(
            &[
                ("corner", c.corner.is_some()),
                ("d1_m", c.d1_m.is_some()),
                ("d2_m", c.d2_m.is_some()),
                ("radius_model", c.radius_model.is_some()),
                ("calibration", c.calibration.is_some()),
                ("fold", c.fold.is_some()),
                ("turn_v2t_ratio", c.turn_v2t_ratio.is_some()),
            ],
            "only used with control.type = \"turn\"",
        )?;
    }
    if c.kind != ControlKind::Drive && (!c.plan.is_empty() || c.stop_before_corner.is_some()) {
        return Err(cx.err("control.plan", "only used with control.type = \"drive\""));
    }
    if matches!(c.kind, ControlKind::Constant | ControlKind::Schedule) && c.tuning.is_some() {
        return Err(cx.err(
            "control.tuning",
            "only used with control.type = \"turn\" or \"drive\" (the manoeuvre controller's constants)",
        ));
    }
    match c.kind {
        ControlKind::Turn => compile_turn(cx, spec, robot, corridor, scene_dir),
        ControlKind::Drive => compile_drive(cx, spec, robot, corridor),
        ControlKind::Constant => {
            if !c.phase.is_empty() {
                return Err(cx.err(
                    "control.phase",
                    "phases are only allowed with control.type = \"schedule\"",
                ));
            }
            let beta = cx.required(
                "control.beta",
                c.beta,
                "a constant controller needs beta (e.g. \"0.5pi\")",
            )?;
            let beta = check_beta(cx, "control.beta", beta.rad, robot)?;
            let both = c.v_t_m_s.map(|v| speed(cx, "control.v_t_m_s", v)).transpose()?;
            let hint = "give v_t_m_s (both tracks) or v1t_m_s and v2t_m_s";
            let v1 = speed(
                cx,
                "control.v1t_m_s",
                cx.required("control.v1t_m_s", c.v1t_m_s.or(both), hint)?,
            )?;
            let v2 = speed(
                cx,
                "control.v2t_m_s",
                cx.required("control.v2t_m_s", c.v2t_m_s.or(both), hint)?,
            )?;
            let initial = match &spec.initial.beta {
                Some(b) => check_beta(cx, "initial.beta", b.rad, robot)?,
                None => beta,
            };
            Ok((
                ControlProgram::Constant(Command {
                    beta_rad: beta,
                    v1t_m_s: v1,
                    v2t_m_s: v2,
                }),
                initial,
                None,
            ))
        }
        ControlKind::Schedule => {
            cx.reject(
                &[
                    ("beta", c.beta.is_some()),
                    ("v_t_m_s", c.v_t_m_s.is_some()),
                    ("v1t_m_s", c.v1t_m_s.is_some()),
                    ("v2t_m_s", c.v2t_m_s.is_some()),
                ],
                "a schedule takes its inputs from [[control.phase]] tables, not from [control]",
            )?;
            if c.phase.is_empty() {
                return Err(cx.err("control.phase", "a schedule needs at least one [[control.phase]]"));
            }
            // The robot starts at rest in the initial configuration.
            let first_beta = c.phase[0].beta.map(|b| b.rad);
            let initial = match (&spec.initial.beta, first_beta, c.phase[0].ramp.unwrap_or_default()) {
                (Some(b), _, _) => check_beta(cx, "initial.beta", b.rad, robot)?,
                (None, Some(b), Ramp::Step) => check_beta(cx, "control.phase[0].beta", b, robot)?,
                _ => PI,
            };
            let mut prev = Command {
                beta_rad: initial,
                v1t_m_s: 0.0,
                v2t_m_s: 0.0,
            };
            let mut t = 0.0;
            let mut phases = Vec::with_capacity(c.phase.len());
            for (i, ph) in c.phase.iter().enumerate() {
                let f = |name: &str| format!("control.phase[{i}].{name}");
                let dur = cx.positive(&f("duration_s"), ph.duration_s, 1e5, " s")?;
                let beta = match ph.beta {
                    Some(b) => check_beta(cx, &f("beta"), b.rad, robot)?,
                    None => prev.beta_rad,
                };
                let both = ph.v_t_m_s.map(|v| speed(cx, &f("v_t_m_s"), v)).transpose()?;
                let v1 = ph.v1t_m_s.or(both).map(|v| speed(cx, &f("v1t_m_s"), v)).transpose()?;
                let v2 = ph.v2t_m_s.or(both).map(|v| speed(cx, &f("v2t_m_s"), v)).transpose()?;
                let to = Command {
                    beta_rad: beta,
                    v1t_m_s: v1.unwrap_or(prev.v1t_m_s),
                    v2t_m_s: v2.unwrap_or(prev.v2t_m_s),
                };
                phases.push(Phase {
                    name: ph.name.clone().unwrap_or_else(|| format!("phase{i}")),
                    start_s: t,
                    end_s: t + dur,
                    from: prev,
                    to,
                    ramp: ph.ramp.unwrap_or_default(),
                });
                t += dur;
                prev = to;
            }
            Ok((ControlProgram::Schedule(phases), initial, None))
        }
    }
}

/// `[control.tuning]`, each field checked against its range, unset fields at their defaults.
pub(super) fn compile_tuning(cx: &Ctx, spec: Option<&TuningSpec>) -> Result<TurnTuning, InputError> {
    let d = TurnTuning::default();
    let Some(t) = spec else { return Ok(d) };
    let f = |name: &str| format!("control.tuning.{name}");
    let pos = |name: &str, v: Option<f64>, default: f64, hi: f64, unit: &str| {
        cx.positive(&f(name), v.unwrap_or(default), hi, unit)
    };
    Ok(TurnTuning {
        path_gain_y_per_m2: cx.range(
            &f("path_gain_y_per_m2"),
            t.path_gain_y_per_m2.unwrap_or(d.path_gain_y_per_m2),
            0.0,
            1e3,
            false,
            " 1/m^2",
        )?,
        path_gain_psi_per_m: cx.range(
            &f("path_gain_psi_per_m"),
            t.path_gain_psi_per_m.unwrap_or(d.path_gain_psi_per_m),
            0.0,
            1e3,
            false,
            " 1/m",
        )?,
        max_steer_rad: cx.range(
            &f("max_steer_rad"),
            t.max_steer_rad.unwrap_or(d.max_steer_rad),
            0.0,
            0.5 * PI,
            false,
            " rad",
        )?,
        slow_down_m: pos("slow_down_m", t.slow_down_m, d.slow_down_m, 100.0, " m")?,
        slow_down_rad: pos("slow_down_rad", t.slow_down_rad, d.slow_down_rad, PI, " rad")?,
        crawl_fraction: pos("crawl_fraction", t.crawl_fraction, d.crawl_fraction, 1.0, "")?,
        stop_tolerance_m: pos("stop_tolerance_m", t.stop_tolerance_m, d.stop_tolerance_m, 1.0, " m")?,
        stop_tolerance_rad: pos(
            "stop_tolerance_rad",
            t.stop_tolerance_rad,
            d.stop_tolerance_rad,
            0.5,
            " rad",
        )?,
        settle_tolerance_rad: pos(
            "settle_tolerance_rad",
            t.settle_tolerance_rad,
            d.settle_tolerance_rad,
            0.5,
            " rad",
        )?,
        settle_rate_rad_s: pos(
            "settle_rate_rad_s",
            t.settle_rate_rad_s,
            d.settle_rate_rad_s,
            10.0,
            " rad/s",
        )?,
        settle_time_s: cx.range(
            &f("settle_time_s"),
            t.settle_time_s.unwrap_or(d.settle_time_s),
            0.0,
            100.0,
            false,
            " s",
        )?,
        fold_timeout_s: pos("fold_timeout_s", t.fold_timeout_s, d.fold_timeout_s, 1e4, " s")?,
        stop_margin_m: cx.range(
            &f("stop_margin_m"),
            t.stop_margin_m.unwrap_or(d.stop_margin_m),
            0.0,
            100.0,
            false,
            " m",
        )?,
        fallback_fold_rate_rad_s: pos(
            "fallback_fold_rate_rad_s",
            t.fallback_fold_rate_rad_s,
            d.fallback_fold_rate_rad_s,
            100.0,
            " rad/s",
        )?,
    })
}

/// The fold rate a driving fold is timed with: the robot's joint limit, or the tuning's
/// stand-in for a robot without one (rad/s).
fn fold_rate_rad_s(robot: &Robot, tuning: &TurnTuning) -> f64 {
    if robot.joint.max_fold_rate_rad_s > 0.0 {
        robot.joint.max_fold_rate_rad_s
    } else {
        tuning.fallback_fold_rate_rad_s
    }
}
