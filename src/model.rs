//! The compile step: scene spec -> validated, immutable [`Model`].
//!
//! Every check happens here, once: presets are merged, units and ranges checked,
//! inertias defaulted per eq. 19, the time step checked against the stiffness of the
//! ground model and the joint actuators. The simulation never re-checks its inputs.
//! Every error names the file, line and column of the field (or the `--set` that set
//! it), the field, and the allowed range.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use crate::control::{Command, ControlProgram, Phase};
use crate::error::InputError;
use crate::ground::GroundParams;
use crate::robot::{JointParams, PRESETS, Robot};
use crate::scene::{ControlKind, GroundKind, Ramp, RobotSpec, SceneSpec, Source, Tolerance};

/// Simulation settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SimParams {
    /// Time step (s).
    pub dt_s: f64,
    /// Number of steps (duration / dt, rounded).
    pub steps: u64,
    /// rapier solver iterations per step (substeps).
    pub solver_iterations: usize,
    /// rapier PGS iterations inside each substep.
    pub pgs_iterations: usize,
    /// Trajectory sample every this many steps.
    pub record_every: u64,
    /// End the run once the controller is `done` and the robot is at rest.
    pub stop_when_done: bool,
    /// End the run at the first wall contact.
    pub stop_at_contact: bool,
}

impl SimParams {
    /// Simulated duration (s).
    pub fn duration_s(&self) -> f64 {
        self.steps as f64 * self.dt_s
    }
}

/// Initial pose of the link module and configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct InitialPose {
    /// Link centre x (m).
    pub x_m: f64,
    /// Link centre y (m).
    pub y_m: f64,
    /// Heading of the link's +x axis (rad).
    pub heading_rad: f64,
    /// Configuration angle (rad).
    pub beta_rad: f64,
}

/// What an expectation compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Steady-turn radius (m).
    RadiusM,
    /// Steady yaw rate (rad/s).
    OmegaRadS,
    /// Mean speed over the fit window (m/s).
    SpeedMS,
    /// Final link x (m).
    FinalXM,
    /// Final link y (m).
    FinalYM,
    /// Final link heading (rad).
    FinalHeadingRad,
    /// Heading change from start to end (rad).
    HeadingChangeRad,
    /// Energy identity relative residual.
    IdentityResidual,
    /// Number of wall contacts.
    Collisions,
    /// Minimum clearance to the walls (m).
    MinClearanceM,
    /// The body that touched a wall first.
    FirstContact,
    /// Motor energy drawn over the run (J).
    ElectricalJ,
}

impl Quantity {
    /// The field name in `[expect]`.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::RadiusM => "radius_m",
            Quantity::OmegaRadS => "omega_rad_s",
            Quantity::SpeedMS => "speed_m_s",
            Quantity::FinalXM => "final_x_m",
            Quantity::FinalYM => "final_y_m",
            Quantity::FinalHeadingRad => "final_heading_rad",
            Quantity::HeadingChangeRad => "heading_change_rad",
            Quantity::IdentityResidual => "max_identity_residual",
            Quantity::Collisions => "collision",
            Quantity::MinClearanceM => "min_clearance_m",
            Quantity::FirstContact => "first_contact",
            Quantity::ElectricalJ => "electrical_j",
        }
    }
}

/// How an expectation judges its quantity.
#[derive(Clone, Debug, PartialEq)]
pub enum Criterion {
    /// `|measured - value| <= tol`.
    Near {
        /// Expected value.
        value: f64,
        /// Allowed deviation (the larger of abs_tol and rel_tol |value|).
        tol: f64,
    },
    /// `measured <= bound`.
    AtMost(f64),
    /// `measured >= bound`.
    AtLeast(f64),
    /// `min <= measured <= max`.
    Within(f64, f64),
    /// The measured name equals this.
    Is(String),
}

/// One compiled expectation.
#[derive(Clone, Debug, PartialEq)]
pub struct Expectation {
    /// What is compared.
    pub quantity: Quantity,
    /// How.
    pub criterion: Criterion,
}

/// A compiled scene: everything a run needs, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Scene name.
    pub name: String,
    /// Path of the scene file.
    pub source_path: PathBuf,
    /// The robot.
    pub robot: Robot,
    /// The ground.
    pub ground: GroundParams,
    /// The controller.
    pub control: ControlProgram,
    /// Simulation settings.
    pub sim: SimParams,
    /// Initial state.
    pub initial: InitialPose,
    /// Steady-turn fit window start (s).
    pub fit_from_s: f64,
    /// Steady-turn fit window end (s).
    pub fit_to_s: f64,
    /// Expectations.
    pub expect: Vec<Expectation>,
    /// Corridor walls, if the scene has a corridor.
    pub corridor: Option<crate::corridor::Corridor>,
}

struct Ctx<'a> {
    source: &'a Source,
}

impl Ctx<'_> {
    fn err(&self, field: &str, message: impl Into<String>) -> InputError {
        InputError::Field {
            location: self.source.locate(field),
            field: field.to_owned(),
            message: message.into(),
        }
    }

    /// A finite value in `[lo, hi]` (`open_lo` excludes lo).
    fn range(&self, field: &str, v: f64, lo: f64, hi: f64, open_lo: bool, unit: &str) -> Result<f64, InputError> {
        let ok = v.is_finite() && (if open_lo { v > lo } else { v >= lo }) && v <= hi;
        if ok {
            Ok(v)
        } else {
            let b = if open_lo { "(" } else { "[" };
            Err(self.err(
                field,
                format!("must be a finite number in {b}{lo}, {hi}]{unit}, got {v}"),
            ))
        }
    }

    fn positive(&self, field: &str, v: f64, hi: f64, unit: &str) -> Result<f64, InputError> {
        self.range(field, v, 0.0, hi, true, unit)
    }

    fn required<T>(&self, field: &str, v: Option<T>, hint: &str) -> Result<T, InputError> {
        v.ok_or_else(|| self.err(field, format!("missing; {hint}")))
    }

    /// An error for the first field of `fields` (names under `control.`) that is set.
    fn reject(&self, fields: &[(&str, bool)], message: &str) -> Result<(), InputError> {
        match fields.iter().find(|(_, set)| *set) {
            Some((f, _)) => Err(self.err(&format!("control.{f}"), message)),
            None => Ok(()),
        }
    }

    fn count(&self, field: &str, v: i64, lo: i64, hi: i64) -> Result<usize, InputError> {
        if (lo..=hi).contains(&v) {
            Ok(v as usize)
        } else {
            Err(self.err(field, format!("must be an integer in [{lo}, {hi}], got {v}")))
        }
    }
}

/// Parses a bundled robot preset by name.
pub fn preset(name: &str) -> Option<RobotSpec> {
    PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .and_then(|(_, text)| toml::from_str(text).ok())
}

fn overlay(base: RobotSpec, top: &RobotSpec) -> RobotSpec {
    macro_rules! pick {
        ($($f:ident),*) => { RobotSpec { preset: None, file: None, $($f: top.$f.clone().or(base.$f),)* joint: None, drive: None } };
    }
    let mut out = pick!(
        name,
        track_length_m,
        track_width_m,
        pitch_length_m,
        joint_spacing_m,
        link_width_m,
        arm_width_m,
        drive_mass_kg,
        link_mass_kg,
        drive_inertia_kg_m2,
        link_inertia_kg_m2
    );
    let bj = base.joint.unwrap_or_default();
    let tj = top.joint.clone().unwrap_or_default();
    out.joint = Some(crate::scene::JointSpec {
        kp_nm_rad: tj.kp_nm_rad.or(bj.kp_nm_rad),
        kd_nm_s_rad: tj.kd_nm_s_rad.or(bj.kd_nm_s_rad),
        ki_nm_rad_s: tj.ki_nm_rad_s.or(bj.ki_nm_rad_s),
        max_torque_nm: tj.max_torque_nm.or(bj.max_torque_nm),
        limit: tj.limit.or(bj.limit),
        max_fold_rate_rad_s: tj.max_fold_rate_rad_s.or(bj.max_fold_rate_rad_s),
    });
    let bd = base.drive.unwrap_or_default();
    let td = top.drive.clone().unwrap_or_default();
    out.drive = Some(crate::scene::DriveSpec {
        efficiency: td.efficiency.or(bd.efficiency),
        internal_loss_torque_nm: td.internal_loss_torque_nm.or(bd.internal_loss_torque_nm),
        sprocket_radius_m: td.sprocket_radius_m.or(bd.sprocket_radius_m),
    });
    out
}

fn compile_robot(cx: &Ctx, spec: &RobotSpec, scene_dir: &Path) -> Result<Robot, InputError> {
    let names: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
    let base = match (&spec.preset, &spec.file) {
        (Some(_), Some(_)) => {
            return Err(cx.err("robot.file", "give either robot.preset or robot.file, not both"));
        }
        (Some(p), None) => preset(p).ok_or_else(|| {
            cx.err(
                "robot.preset",
                format!("unknown preset `{p}`; allowed: {}", names.join(", ")),
            )
        })?,
        (None, Some(f)) => {
            let path = scene_dir.join(f);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| cx.err("robot.file", format!("cannot read robot file {}: {e}", path.display())))?;
            let rs: RobotSpec = toml::from_str(&text).map_err(|e| {
                let (line, col) = e.span().map_or((0, 0), |s| {
                    let before = &text[..s.start];
                    (
                        before.matches('\n').count() + 1,
                        before.rsplit('\n').next().map_or(0, str::len) + 1,
                    )
                });
                InputError::Syntax {
                    path: path.clone(),
                    line,
                    col,
                    message: e.message().trim().to_owned(),
                }
            })?;
            if rs.preset.is_some() || rs.file.is_some() {
                return Err(InputError::Syntax {
                    path,
                    line: 0,
                    col: 0,
                    message: "a robot file cannot itself name a preset or file".into(),
                });
            }
            rs
        }
        (None, None) => RobotSpec::default(),
    };
    let name_default = spec
        .preset
        .clone()
        .or_else(|| {
            spec.file.as_ref().map(|f| {
                Path::new(f)
                    .file_stem()
                    .map_or(f.clone(), |s| s.to_string_lossy().into())
            })
        })
        .unwrap_or_else(|| "custom".into());
    let r = overlay(base, spec);
    let hint = format!("set it, or use a preset ({})", names.join(", "));
    let len = |field: &str, v: Option<f64>| -> Result<f64, InputError> {
        cx.positive(
            &format!("robot.{field}"),
            cx.required(&format!("robot.{field}"), v, &hint)?,
            10.0,
            " m",
        )
    };
    let l = len("track_length_m", r.track_length_m)?;
    let b = len("track_width_m", r.track_width_m)?;
    let p = len("pitch_length_m", r.pitch_length_m)?;
    let d = len("joint_spacing_m", r.joint_spacing_m)?;
    let link_w = len("link_width_m", r.link_width_m.or(Some(b)))?;
    let arm_w = len("arm_width_m", r.arm_width_m.or(Some(0.05)))?;
    let m = cx.positive(
        "robot.drive_mass_kg",
        cx.required("robot.drive_mass_kg", r.drive_mass_kg, &hint)?,
        1000.0,
        " kg",
    )?;
    let m3 = cx.positive(
        "robot.link_mass_kg",
        cx.required("robot.link_mass_kg", r.link_mass_kg, &hint)?,
        1000.0,
        " kg",
    )?;
    let i1 = cx.positive(
        "robot.drive_inertia_kg_m2",
        r.drive_inertia_kg_m2.unwrap_or(m * l * l / 12.0),
        1e4,
        " kg m^2",
    )?;
    let i3 = cx.positive(
        "robot.link_inertia_kg_m2",
        r.link_inertia_kg_m2.unwrap_or(m3 * d * d / 12.0),
        1e4,
        " kg m^2",
    )?;
    let j = r.joint.unwrap_or_default();
    let joint = JointParams {
        kp_nm_rad: cx.positive("robot.joint.kp_nm_rad", j.kp_nm_rad.unwrap_or(400.0), 1e7, " N m/rad")?,
        kd_nm_s_rad: cx.range(
            "robot.joint.kd_nm_s_rad",
            j.kd_nm_s_rad.unwrap_or(4.0),
            0.0,
            1e6,
            false,
            " N m s/rad",
        )?,
        ki_nm_rad_s: cx.range(
            "robot.joint.ki_nm_rad_s",
            j.ki_nm_rad_s.unwrap_or(2000.0),
            0.0,
            1e8,
            false,
            " N m/(rad s)",
        )?,
        max_torque_nm: cx.positive(
            "robot.joint.max_torque_nm",
            j.max_torque_nm.unwrap_or(30.0),
            1e5,
            " N m",
        )?,
        limit_rad: cx.range(
            "robot.joint.limit",
            j.limit.map_or(0.55 * PI, |a| a.rad),
            0.0,
            PI,
            true,
            " rad (0 < limit <= pi)",
        )?,
        max_fold_rate_rad_s: cx.range(
            "robot.joint.max_fold_rate_rad_s",
            j.max_fold_rate_rad_s.unwrap_or(0.0),
            0.0,
            100.0,
            false,
            " rad/s (0 = no limit)",
        )?,
    };
    Ok(Robot {
        name: r.name.unwrap_or(name_default),
        track_length_m: l,
        track_width_m: b,
        pitch_length_m: p,
        joint_spacing_m: d,
        link_width_m: link_w,
        arm_width_m: arm_w,
        drive_mass_kg: m,
        link_mass_kg: m3,
        drive_inertia_kg_m2: i1,
        link_inertia_kg_m2: i3,
        joint,
        drive: {
            let d = r.drive.clone().unwrap_or_default();
            crate::robot::DriveParams {
                efficiency: cx.positive("robot.drive.efficiency", d.efficiency.unwrap_or(1.0), 1.0, "")?,
                internal_loss_torque_nm: cx.range(
                    "robot.drive.internal_loss_torque_nm",
                    d.internal_loss_torque_nm.unwrap_or(0.0),
                    0.0,
                    100.0,
                    false,
                    " N m",
                )?,
                sprocket_radius_m: cx.positive(
                    "robot.drive.sprocket_radius_m",
                    d.sprocket_radius_m.unwrap_or(0.04),
                    1.0,
                    " m",
                )?,
            }
        },
    })
}

fn compile_ground(cx: &Ctx, spec: &SceneSpec) -> Result<GroundParams, InputError> {
    let g = &spec.ground;
    let d = GroundParams::default();
    let mu_y = cx.range("ground.mu_y", g.mu_y.unwrap_or(d.mu_y), 0.0, 5.0, false, "")?;
    Ok(GroundParams {
        kind: g.model.unwrap_or(d.kind),
        mu_x: cx.range("ground.mu_x", g.mu_x.unwrap_or(d.mu_x), 0.0, 5.0, false, "")?,
        mu_y,
        mu_d: cx.positive("ground.mu_d", g.mu_d.unwrap_or(d.mu_d), 5.0, "")?,
        k: cx.positive("ground.k", g.k.unwrap_or(d.k), 100.0, "")?,
        mu_r: cx.range("ground.mu_r", g.mu_r.unwrap_or(mu_y), 0.0, 5.0, false, "")?,
        link_mu_y: cx.range("ground.link_mu_y", g.link_mu_y.unwrap_or(mu_y), 0.0, 5.0, false, "")?,
        g_m_s2: cx.positive("ground.g_m_s2", g.g_m_s2.unwrap_or(d.g_m_s2), 100.0, " m/s^2")?,
        n_l: cx.count("ground.n_l", g.n_l.unwrap_or(d.n_l as i64), 1, 1000)?,
        n_b: cx.count("ground.n_b", g.n_b.unwrap_or(d.n_b as i64), 1, 100)?,
        v_floor_m_s: cx.positive(
            "ground.v_floor_m_s",
            g.v_floor_m_s.unwrap_or(d.v_floor_m_s),
            10.0,
            " m/s",
        )?,
        v_eps_m_s: cx.positive("ground.v_eps_m_s", g.v_eps_m_s.unwrap_or(d.v_eps_m_s), 1.0, " m/s")?,
    })
}

fn beta_range(robot: &Robot) -> (f64, f64) {
    let lim = robot.joint.limit_rad;
    ((PI - 2.0 * lim).max(0.0), (PI + 2.0 * lim).min(2.0 * PI))
}

fn check_beta(cx: &Ctx, field: &str, beta: f64, robot: &Robot) -> Result<f64, InputError> {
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

fn speed(cx: &Ctx, field: &str, v: f64) -> Result<f64, InputError> {
    cx.range(field, v, -10.0, 10.0, false, " m/s")
}

/// Compiled controller, its initial beta, and (for manoeuvres) a default initial pose
/// `(x, y, heading)`.
type CompiledControl = (ControlProgram, f64, Option<[f64; 3]>);

fn compile_turn(
    cx: &Ctx,
    spec: &SceneSpec,
    robot: &Robot,
    corridor: Option<&crate::corridor::Corridor>,
    scene_dir: &Path,
) -> Result<CompiledControl, InputError> {
    use crate::manoeuvre::{Calibration, RadiusModel, TurnPlan};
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
            let text = std::fs::read_to_string(&path)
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
        "stopped" => crate::manoeuvre::FoldMode::Stopped,
        "driving" => crate::manoeuvre::FoldMode::Driving,
        other => return Err(cx.err("control.fold", format!("unknown `{other}`; allowed: stopped, driving"))),
    };
    let rate = if robot.joint.max_fold_rate_rad_s > 0.0 {
        robot.joint.max_fold_rate_rad_s
    } else {
        2.0
    };
    let mut plan = TurnPlan::new(seg1, seg2, corner, beta, v, d1, d2, radius).with_fold(fold, rate);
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

fn compile_drive(
    cx: &Ctx,
    spec: &SceneSpec,
    robot: &Robot,
    corridor: Option<&crate::corridor::Corridor>,
) -> Result<CompiledControl, InputError> {
    use crate::manoeuvre::{FoldMode, TurnPlan};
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
    let rate = if robot.joint.max_fold_rate_rad_s > 0.0 {
        robot.joint.max_fold_rate_rad_s
    } else {
        2.0
    };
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
        let mut plan =
            TurnPlan::new(seg1, seg2, corner, beta, v, d1, d2, robot.kinematic_radius_m(beta)).with_fold(fold, rate);
        if k + 1 < n {
            // Hand over to the next corner's approach rather than stopping.
            plan.stop_before_end_m = 0.0;
        }
        plans.push(plan);
    }
    let half_length = 0.5 * robot.joint_spacing_m + robot.track_length_m + robot.pitch_length_m;
    let stop = stop.map(|k| {
        let seg = corr.segments[k];
        let next_w = corr.segments[k + 1].width_m;
        (seg, 0.5 * seg.width_m, half_length + 0.5 * next_w + 0.1)
    });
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
    };
    Ok((program, PI, Some([p0.x, p0.y, seg0.heading_rad])))
}

fn compile_control(
    cx: &Ctx,
    spec: &SceneSpec,
    robot: &Robot,
    corridor: Option<&crate::corridor::Corridor>,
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

fn compile_expect(cx: &Ctx, spec: &SceneSpec) -> Result<Vec<Expectation>, InputError> {
    let Some(e) = &spec.expect else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    let items: [(Quantity, &Option<Tolerance>); 8] = [
        (Quantity::ElectricalJ, &e.electrical_j),
        (Quantity::HeadingChangeRad, &e.heading_change_rad),
        (Quantity::RadiusM, &e.radius_m),
        (Quantity::OmegaRadS, &e.omega_rad_s),
        (Quantity::SpeedMS, &e.speed_m_s),
        (Quantity::FinalXM, &e.final_x_m),
        (Quantity::FinalYM, &e.final_y_m),
        (Quantity::FinalHeadingRad, &e.final_heading_rad),
    ];
    for (q, t) in items {
        let Some(t) = t else { continue };
        let field = format!("expect.{}", q.name());
        let value = cx.range(&format!("{field}.value"), t.value, -1e6, 1e6, false, "")?;
        let rel = t
            .rel_tol
            .map(|r| cx.range(&format!("{field}.rel_tol"), r, 0.0, 10.0, false, ""))
            .transpose()?;
        let abs = t
            .abs_tol
            .map(|a| cx.range(&format!("{field}.abs_tol"), a, 0.0, 1e6, false, ""))
            .transpose()?;
        if rel.is_none() && abs.is_none() {
            return Err(cx.err(&field, "needs rel_tol or abs_tol (or both; the larger bound is used)"));
        }
        let tol = rel.map_or(0.0, |r| r * value.abs()).max(abs.unwrap_or(0.0));
        out.push(Expectation {
            quantity: q,
            criterion: Criterion::Near { value, tol },
        });
    }
    if let Some(m) = e.max_identity_residual {
        let v = cx.positive("expect.max_identity_residual", m, 1.0, " (relative)")?;
        out.push(Expectation {
            quantity: Quantity::IdentityResidual,
            criterion: Criterion::AtMost(v),
        });
    }
    let walls_needed = |field: &str| -> Result<(), InputError> {
        if spec.corridor.is_none() {
            Err(cx.err(field, "needs a [corridor]: without walls there is nothing to touch"))
        } else {
            Ok(())
        }
    };
    if let Some(c) = e.collision {
        walls_needed("expect.collision")?;
        let criterion = if c {
            Criterion::AtLeast(1.0)
        } else {
            Criterion::AtMost(0.0)
        };
        out.push(Expectation {
            quantity: Quantity::Collisions,
            criterion,
        });
    }
    if let Some(b) = &e.first_contact {
        walls_needed("expect.first_contact")?;
        if !crate::sim::BODY_NAMES.contains(&b.as_str()) {
            return Err(cx.err(
                "expect.first_contact",
                format!("unknown body `{b}`; allowed: module1, module2, link"),
            ));
        }
        out.push(Expectation {
            quantity: Quantity::FirstContact,
            criterion: Criterion::Is(b.clone()),
        });
    }
    if let Some(b) = &e.min_clearance_m {
        walls_needed("expect.min_clearance_m")?;
        let lo = b
            .min
            .map(|v| cx.range("expect.min_clearance_m.min", v, 0.0, 1e3, false, " m"))
            .transpose()?;
        let hi = b
            .max
            .map(|v| cx.range("expect.min_clearance_m.max", v, 0.0, 1e3, false, " m"))
            .transpose()?;
        let criterion = match (lo, hi) {
            (Some(l), Some(h)) if l <= h => Criterion::Within(l, h),
            (Some(_), Some(_)) => return Err(cx.err("expect.min_clearance_m", "min must not exceed max")),
            (Some(l), None) => Criterion::AtLeast(l),
            (None, Some(h)) => Criterion::AtMost(h),
            (None, None) => return Err(cx.err("expect.min_clearance_m", "give min, max or both (m)")),
        };
        out.push(Expectation {
            quantity: Quantity::MinClearanceM,
            criterion,
        });
    }
    Ok(out)
}

fn compile_corridor(
    cx: &Ctx,
    spec: &crate::corridor::CorridorSpec,
    robot: &Robot,
    scene_dir: &Path,
) -> Result<crate::corridor::Corridor, InputError> {
    use crate::corridor::{Corridor, Wall};
    use nalgebra::Vector2;
    let kinds = [!spec.segment.is_empty(), !spec.wall.is_empty(), spec.file.is_some()];
    if kinds.iter().filter(|k| **k).count() != 1 {
        return Err(cx.err(
            "corridor",
            "give exactly one of: [[corridor.segment]] tables (a segment chain), [[corridor.wall]] polylines, or corridor.file",
        ));
    }
    let fail = |(field, msg): (String, String)| cx.err(&field, msg);
    if !spec.segment.is_empty() {
        let start = spec.start.unwrap_or([0.0, 0.0]);
        if !(start[0].is_finite() && start[1].is_finite()) {
            return Err(cx.err("corridor.start", "must be two finite numbers [x, y] in metres"));
        }
        let min_width = robot.track_width_m.max(robot.link_width_m);
        return Corridor::chain(
            Vector2::new(start[0], start[1]),
            spec.heading.map_or(0.0, |a| a.rad),
            &spec.segment,
            spec.ends.unwrap_or_default(),
            min_width,
        )
        .map_err(fail);
    }
    if spec.ends.is_some() || spec.start.is_some() || spec.heading.is_some() {
        return Err(cx.err("corridor.ends", "start, heading and ends apply to segment chains only"));
    }
    if let Some(f) = &spec.file {
        let path = scene_dir.join(f);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            cx.err(
                "corridor.file",
                format!("cannot read corridor file {}: {e}", path.display()),
            )
        })?;
        let walls = Corridor::parse_wall_file(&text, &path).map_err(|m| cx.err("corridor.file", m))?;
        return Corridor::from_walls(walls, "corridor.file").map_err(fail);
    }
    let walls = spec
        .wall
        .iter()
        .enumerate()
        .map(|(i, w)| Wall {
            name: w.name.clone().unwrap_or_else(|| format!("wall {i}")),
            points: w.points.iter().map(|p| Vector2::new(p[0], p[1])).collect(),
        })
        .collect();
    Corridor::from_walls(walls, "corridor.wall").map_err(fail)
}

/// Explicit-integration limits of the time step: each stiff term of the ground model
/// and the joint actuators, as `(what, field to change, dt_max)`. The ground forces are
/// computed from the velocities at the start of a step and held over it, so a term of
/// slope `c` (N per m/s) on a mass `m` needs `c dt / m <= 1` to stay non-oscillating.
pub fn dt_limits(robot: &Robot, g: &GroundParams) -> Vec<(&'static str, &'static str, f64)> {
    let (l, b) = (robot.track_length_m, robot.track_width_m);
    let shape = 1.0 + (b / l).powi(2);
    let mut out = vec![
        (
            "slip stiffness of the track patch at rest (mu_d g k / v_floor)",
            "ground.v_floor_m_s",
            g.v_floor_m_s / (g.mu_d * g.g_m_s2 * g.k * shape),
        ),
        (
            "rolling resistance regularisation (mu_x g / v_eps)",
            "ground.v_eps_m_s",
            g.v_eps_m_s / (g.mu_x * g.g_m_s2).max(1e-300),
        ),
        (
            "link lateral resistance regularisation (link_mu_y g / v_eps)",
            "ground.v_eps_m_s",
            g.v_eps_m_s / (g.link_mu_y * g.g_m_s2).max(1e-300),
        ),
    ];
    if g.kind == GroundKind::Lumped {
        out.push((
            "lateral resistance regularisation (mu_y g / v_eps)",
            "ground.v_eps_m_s",
            g.v_eps_m_s / (g.mu_y * g.g_m_s2).max(1e-300),
        ));
        out.push((
            "turning moment regularisation (mu_r g / v_eps)",
            "ground.v_eps_m_s",
            g.v_eps_m_s / (g.mu_r * g.g_m_s2 * shape).max(1e-300),
        ));
    }
    // Lightest joint mode: the link rotating between the two nearly aligned modules
    // (beta near pi), where both joint torques act on the link's own inertia. The
    // explicit PD needs 2 kd dt / I3 < 2 (1.5 kept as margin) and sqrt(2 kp / I3) dt <= 0.5.
    let i3 = robot.link_inertia_kg_m2;
    let j = &robot.joint;
    out.push((
        "joint actuator stiffness on the link inertia (2 kp / I3)",
        "robot.joint.kp_nm_rad",
        0.5 / (2.0 * j.kp_nm_rad / i3).sqrt(),
    ));
    if j.kd_nm_s_rad > 0.0 {
        out.push((
            "joint actuator damping on the link inertia (2 kd / I3)",
            "robot.joint.kd_nm_s_rad",
            1.5 * i3 / (2.0 * j.kd_nm_s_rad),
        ));
    }
    out
}

/// Compiles a parsed scene into a validated model.
pub fn compile(spec: &SceneSpec, source: &Source) -> Result<Model, InputError> {
    let cx = Ctx { source };
    let scene_dir = source.path.parent().unwrap_or(Path::new("."));
    let robot = compile_robot(&cx, &spec.robot, scene_dir)?;
    let ground = compile_ground(&cx, spec)?;
    let corridor = spec
        .corridor
        .as_ref()
        .map(|c| compile_corridor(&cx, c, &robot, scene_dir))
        .transpose()?;
    let (control, initial_beta, default_pose) = compile_control(&cx, spec, &robot, corridor.as_ref(), scene_dir)?;

    let s = &spec.sim;
    let dt = cx.range("sim.dt_s", s.dt_s.unwrap_or(0.001), 0.0, 0.01, true, " s")?;
    let duration = cx.positive("sim.duration_s", s.duration_s.unwrap_or(10.0), 1e5, " s")?;
    let steps = (duration / dt).round() as u64;
    if steps == 0 {
        return Err(cx.err(
            "sim.duration_s",
            format!("{duration} s is shorter than one step of {dt} s"),
        ));
    }
    let solver_iterations = cx.count("sim.solver_iterations", s.solver_iterations.unwrap_or(1), 1, 64)?;
    let pgs_iterations = cx.count("sim.pgs_iterations", s.pgs_iterations.unwrap_or(1), 1, 64)?;
    let record_every = cx.count("sim.record_every", s.record_every.unwrap_or(10), 1, 1_000_000)? as u64;
    for (what, knob, dt_max) in dt_limits(&robot, &ground) {
        if dt > dt_max {
            return Err(cx.err(
                "sim.dt_s",
                format!(
                    "{dt} s is too large for the {what}: explicit stability needs dt_s <= {dt_max:.3e} s; \
                     lower sim.dt_s or change {knob}"
                ),
            ));
        }
    }
    let sim = SimParams {
        dt_s: dt,
        steps,
        solver_iterations,
        pgs_iterations,
        record_every,
        stop_when_done: s.stop_when_done.unwrap_or(false),
        stop_at_contact: s.stop_at_contact.unwrap_or(false),
    };
    let duration = sim.duration_s();

    let i = &spec.initial;
    let initial = InitialPose {
        x_m: cx.range(
            "initial.x_m",
            i.x_m.or(default_pose.map(|p| p[0])).unwrap_or(0.0),
            -1e4,
            1e4,
            false,
            " m",
        )?,
        y_m: cx.range(
            "initial.y_m",
            i.y_m.or(default_pose.map(|p| p[1])).unwrap_or(0.0),
            -1e4,
            1e4,
            false,
            " m",
        )?,
        heading_rad: cx.range(
            "initial.heading",
            i.heading.map(|a| a.rad).or(default_pose.map(|p| p[2])).unwrap_or(0.0),
            -4.0 * PI,
            4.0 * PI,
            false,
            " rad",
        )?,
        beta_rad: initial_beta,
    };

    let fit_from = spec.measure.fit_from_s.unwrap_or(0.5 * duration);
    let fit_from = cx.range(
        "measure.fit_from_s",
        fit_from,
        0.0,
        duration,
        false,
        " s (within the run)",
    )?;
    let fit_to = spec.measure.fit_to_s.unwrap_or(duration);
    let fit_to = cx.range(
        "measure.fit_to_s",
        fit_to,
        fit_from,
        duration,
        true,
        " s (after fit_from_s, within the run)",
    )?;

    if let Some(c) = &corridor {
        let pos = nalgebra::Vector2::new(initial.x_m, initial.y_m);
        let rects = crate::footprint::footprint_at(&robot, initial.beta_rad, pos, initial.heading_rad);
        let parts = ["module1 track", "module1 arm", "module2 track", "module2 arm", "link"];
        for (rect, part) in rects.iter().zip(parts) {
            for w in &c.walls {
                if w.points.windows(2).any(|e| rect.distance_to_segment(e[0], e[1]) <= 0.0) {
                    return Err(cx.err(
                        "initial",
                        format!(
                            "the robot's initial footprint ({part}) overlaps `{}`; move the robot ([initial] x_m, y_m, heading, beta) or change the corridor",
                            w.name
                        ),
                    ));
                }
            }
        }
    }
    let expect = compile_expect(&cx, spec)?;
    let name = spec.name.clone().unwrap_or_else(|| {
        source
            .path
            .file_stem()
            .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned())
    });
    Ok(Model {
        name,
        source_path: source.path.clone(),
        robot,
        ground,
        control,
        sim,
        initial,
        fit_from_s: fit_from,
        fit_to_s: fit_to,
        expect,
        corridor,
    })
}

/// Loads, overrides and compiles a scene file in one call.
pub fn load(path: &Path, overrides: &[String]) -> Result<Model, InputError> {
    let (spec, source) = crate::scene::load(path, overrides)?;
    compile(&spec, &source)
}

/// Compiles scene text that does not come from a file (tests, generated scenes), with
/// `--set`-style overrides (`path=value`).
pub fn from_str(name: &str, text: &str, overrides: &[String]) -> Result<Model, InputError> {
    let mut source = Source::inline(name, text);
    source.overrides = crate::scene::parse_overrides(overrides)?;
    let spec = crate::scene::parse(&source)?;
    compile(&spec, &source)
}
