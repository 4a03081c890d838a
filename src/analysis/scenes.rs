//! Scenes built in code, as typed values compiled directly: the robot of a preset or file, the
//! turn manoeuvre of a corner case (what `validate` and the optimiser simulate, and what
//! `optimize --write-scene` saves), the steady turns of the calibration and of the
//! accuracy table. Generated numbers keep the rounding they had when these scenes were
//! text (corridor lengths to 1 mm, durations to 0.1 s), so results are unchanged.

use std::f64::consts::PI;

use crate::analysis::safety::TurnCase;
use crate::data::plan::FoldMode;
use crate::data::robot::Robot;
use crate::error::InputError;
use crate::model::compile_generated;
use crate::spec::angle::Angle;
use crate::spec::corridor::{CorridorSpec, SegmentSpec};
use crate::spec::scene::{
    ControlKind, ControlSpec, GroundKind, GroundSpec, MeasureSpec, RobotSpec, SceneSpec, SimSpec, TuningSpec,
};

/// `x` rounded to `decimals` decimals as a decimal number: the value that writing
/// `{x:.decimals$}` into a scene file and reading it back gives.
pub fn round_to(x: f64, decimals: usize) -> f64 {
    format!("{x:.decimals$}").parse().unwrap_or(x)
}

/// Constant inputs: configuration angle `beta_rad`, both belts at `v_t_m_s`.
pub fn constant(beta_rad: f64, v_t_m_s: f64) -> ControlSpec {
    ControlSpec {
        beta: Some(Angle::from_rad(beta_rad)),
        v_t_m_s: Some(v_t_m_s),
        ..ControlSpec::empty(ControlKind::Constant)
    }
}

/// The robot a robot table gives (a preset, a robot file or every field), with `robot.*`
/// overrides (`path=value`), checked as a scene's `[robot]` is.
pub fn robot_of(robot: &RobotSpec, overrides: &[String]) -> Result<Robot, InputError> {
    let spec = SceneSpec::new(robot.clone(), constant(PI, 0.0));
    Ok(compile_generated(&format!("--robot {}", robot_label(robot)), &spec, overrides)?.robot)
}

/// How a robot table is named to people: its preset, its file, or its name.
pub fn robot_label(robot: &RobotSpec) -> String {
    robot
        .preset
        .clone()
        .or_else(|| robot.file.clone())
        .or_else(|| robot.name.clone())
        .unwrap_or_else(|| "custom".into())
}

/// A robot as a command takes it: `--robot` names a preset (`prototype`, `paper-sim`) or
/// a robot file, and each `--set robot.FIELD=VALUE` changes a field, with the checks of a
/// scene's `[robot]`. Returns the robot table every scene the command generates carries
/// (the preset itself when nothing was changed; otherwise every field given, so that no
/// scene depends on where the file was) and the robot.
pub fn robot_choice(robot: &str, set: &[String]) -> Result<(RobotSpec, Robot), InputError> {
    let cli = |flag: &str, message: String| InputError::Cli {
        flag: flag.into(),
        message,
    };
    if let Some(s) = set.iter().find(|s| !s.trim_start().starts_with("robot.")) {
        return Err(cli(
            "--set",
            format!("`{s}`: this command takes robot fields only (robot.FIELD=VALUE)"),
        ));
    }
    let names: Vec<&str> = crate::data::robot::PRESETS.iter().map(|(n, _)| *n).collect();
    let is_preset = names.contains(&robot);
    let base = if is_preset {
        RobotSpec::preset(robot)
    } else {
        let path = std::path::Path::new(robot);
        if !path.is_file() {
            return Err(cli(
                "--robot",
                format!(
                    "`{robot}` is neither a preset ({}) nor a robot file (no such file)",
                    names.join(", ")
                ),
            ));
        }
        let abs = std::fs::canonicalize(path).map_err(|e| cli("--robot", format!("{robot}: {e}")))?;
        RobotSpec {
            file: Some(abs.to_string_lossy().into_owned()),
            ..RobotSpec::default()
        }
    };
    let spec = SceneSpec::new(base.clone(), constant(PI, 0.0));
    let r = compile_generated(&format!("--robot {robot}"), &spec, set)?.robot;
    let table = if is_preset && set.is_empty() {
        base
    } else {
        crate::model::robot_spec_of(&r)
    };
    Ok((table, r))
}

/// The turn manoeuvre of `case`: a two-segment corridor long enough to settle before and
/// after the corner, the closed-loop turn controller at 1 m/s, stopping when done.
pub fn turn_scene(robot: &RobotSpec, ground: GroundKind, case: &TurnCase, radius_model: Option<&str>) -> SceneSpec {
    let r = case.radius_m.max(0.3);
    let l1 = 2.5 + 2.0 * r;
    let l2 = 1.6 + 1.5 * r;
    let duration_s = 10.0 + (case.alpha_rad * r + l2) / 0.6;
    let control = ControlSpec {
        beta: Some(Angle::from_rad(case.beta_rad)),
        v_t_m_s: Some(1.0),
        d1_m: Some(case.d1_m),
        d2_m: Some(case.d2_m),
        radius_model: radius_model.map(str::to_owned),
        ..ControlSpec::empty(ControlKind::Turn)
    };
    SceneSpec {
        name: Some(format!(
            "turn B={:.3} alpha={:.4}pi beta={:.4}pi d1={:.3}",
            case.b1_m,
            case.alpha_rad / PI,
            case.beta_rad / PI,
            case.d1_m
        )),
        ground: GroundSpec {
            model: Some(ground),
            ..GroundSpec::default()
        },
        sim: SimSpec {
            duration_s: Some(round_to(duration_s, 1)),
            record_every: Some(50),
            stop_when_done: Some(true),
            ..SimSpec::default()
        },
        corridor: Some(CorridorSpec {
            segment: vec![
                SegmentSpec {
                    turn: None,
                    length_m: round_to(l1, 3),
                    width_m: case.b1_m,
                },
                SegmentSpec {
                    turn: Some(Angle::from_rad(-case.alpha_rad)),
                    length_m: round_to(l2, 3),
                    width_m: case.b2_m,
                },
            ],
            ..CorridorSpec::default()
        }),
        ..SceneSpec::new(robot.clone(), control)
    }
}

/// The optimiser's manoeuvre: [`turn_scene`] at belt speed `v_t_m_s` with fold mode
/// `fold` (and track 2 at `turn_v2t_ratio` of track 1 in the turn, if set), ending at
/// the first contact (only a colliding candidate's verdict matters); a slower belt gets
/// proportionally longer to finish.
pub fn manoeuvre_scene(
    robot: &RobotSpec,
    ground: GroundKind,
    v_t_m_s: f64,
    case: &TurnCase,
    fold: FoldMode,
    turn_v2t_ratio: Option<f64>,
) -> SceneSpec {
    let slow = (1.0 / v_t_m_s).max(1.0);
    let mut s = turn_scene(robot, ground, case, None);
    // Segment 2 reaches past the manoeuvre's exit gate (`EXIT_GATE_M` past the turn end,
    // where the objective ends, docs/MODEL.md section 8.3) by the stop margin, the
    // slow-down before the stop and 0.7 m more, whatever the angle: the gate is crossed at
    // full belt speed. The turn end lies `(e1 - e2 cos alpha) / sin alpha` along segment
    // 2, `e` the turn centre's offset from each centre line (as `TurnPlan::new` places it).
    let r = case.radius_m.max(0.3);
    let (e1, e2) = (0.5 * case.b1_m - case.d1_m + r, 0.5 * case.b2_m - case.d2_m + r);
    let (sa, ca) = case.alpha_rad.abs().sin_cos();
    let turn_end_m = if sa > 1e-3 { (e1 - e2 * ca) / sa } else { 0.0 };
    let tuning = crate::data::plan::TurnTuning::default();
    let needed_m = turn_end_m + crate::data::plan::EXIT_GATE_M + tuning.stop_margin_m + tuning.slow_down_m + 0.7;
    if let Some(seg2) = s.corridor.as_mut().and_then(|c| c.segment.get_mut(1)) {
        if seg2.length_m < needed_m {
            let extra_m = round_to(needed_m, 3) - seg2.length_m;
            seg2.length_m = round_to(needed_m, 3);
            s.sim.duration_s = s.sim.duration_s.map(|d| round_to(d + extra_m / 0.6, 1));
        }
    }
    s.sim.duration_s = s.sim.duration_s.map(|d| round_to(d * slow, 1));
    s.sim.stop_at_contact = Some(true);
    s.control.v_t_m_s = Some(v_t_m_s);
    s.control.fold = Some(fold.as_str().to_owned());
    s.control.turn_v2t_ratio = turn_v2t_ratio;
    s
}

/// A steady turn at `beta_rad`, both belts at `v_t_m_s`, for 16 s fitted over 6-16 s: one
/// point of the radius calibration.
pub fn calibration_scene(robot: &RobotSpec, ground: GroundKind, v_t_m_s: f64, beta_rad: f64) -> SceneSpec {
    SceneSpec {
        ground: GroundSpec {
            model: Some(ground),
            ..GroundSpec::default()
        },
        sim: SimSpec {
            duration_s: Some(16.0),
            ..SimSpec::default()
        },
        measure: MeasureSpec {
            fit_from_s: Some(6.0),
            fit_to_s: None,
        },
        ..SceneSpec::new(robot.clone(), constant(beta_rad, v_t_m_s))
    }
}

/// The turn controller's tuning from `name=value` pairs (`crawl_fraction=1`), read as
/// `--set control.tuning.name=value` on a turn scene would read them: unknown names and
/// wrong types are errors naming the pair; the ranges are checked when a scene compiles.
/// `None` when there are no pairs.
pub fn tuning_of(pairs: &[String]) -> Result<Option<TuningSpec>, InputError> {
    if pairs.is_empty() {
        return Ok(None);
    }
    let sets: Vec<String> = pairs.iter().map(|p| format!("control.tuning.{p}")).collect();
    let spec = SceneSpec::new(
        RobotSpec::preset("prototype"),
        ControlSpec {
            tuning: Some(TuningSpec::default()),
            ..ControlSpec::empty(ControlKind::Turn)
        },
    );
    let source = crate::spec::source::Source::generated("--tuning", &sets)?;
    Ok(crate::spec::source::apply_overrides(&spec, &source)?.control.tuning)
}
