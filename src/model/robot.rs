//! The robot and the ground, compiled: a preset or robot file merged with the scene's
//! overrides, masses and inertias defaulted (eq. 19), ranges checked; the time-step
//! limits the ground's and the actuators' stiffness impose on the explicit step.

use std::f64::consts::PI;
use std::path::Path;

use crate::data::ground::GroundParams;
use crate::data::robot::{JointParams, PRESETS, Robot};
use crate::error::InputError;
use crate::model::Ctx;
use crate::spec::scene::{GroundKind, Integrator, RobotSpec, SceneSpec};

/// Parses a bundled robot preset by name.
pub fn preset(name: &str) -> Option<RobotSpec> {
    PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .and_then(|(_, text)| toml::from_str(text).ok())
}

pub(super) fn overlay(base: RobotSpec, top: &RobotSpec) -> RobotSpec {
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
    out.joint = Some(crate::spec::scene::JointSpec {
        kp_nm_rad: tj.kp_nm_rad.or(bj.kp_nm_rad),
        kd_nm_s_rad: tj.kd_nm_s_rad.or(bj.kd_nm_s_rad),
        ki_nm_rad_s: tj.ki_nm_rad_s.or(bj.ki_nm_rad_s),
        max_torque_nm: tj.max_torque_nm.or(bj.max_torque_nm),
        limit: tj.limit.or(bj.limit),
        max_fold_rate_rad_s: tj.max_fold_rate_rad_s.or(bj.max_fold_rate_rad_s),
    });
    let bd = base.drive.unwrap_or_default();
    let td = top.drive.clone().unwrap_or_default();
    out.drive = Some(crate::spec::scene::DriveSpec {
        efficiency: td.efficiency.or(bd.efficiency),
        internal_loss_torque_nm: td.internal_loss_torque_nm.or(bd.internal_loss_torque_nm),
        sprocket_radius_m: td.sprocket_radius_m.or(bd.sprocket_radius_m),
    });
    out
}

pub(super) fn compile_robot(cx: &Ctx, spec: &RobotSpec, scene_dir: &Path) -> Result<Robot, InputError> {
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
            let text = crate::spec::source::read_input(&path)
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
    // The ranges a real tracked robot can have (also the schema's: a test holds the two
    // to each other).
    let len = |field: &str, v: Option<f64>, lo: f64, hi: f64| -> Result<f64, InputError> {
        cx.range(
            &format!("robot.{field}"),
            cx.required(&format!("robot.{field}"), v, &hint)?,
            lo,
            hi,
            false,
            " m",
        )
    };
    let l = len("track_length_m", r.track_length_m, 0.05, 3.0)?;
    let b = len("track_width_m", r.track_width_m, 0.01, 1.5)?;
    let p = len("pitch_length_m", r.pitch_length_m, 0.005, 2.0)?;
    let d = len("joint_spacing_m", r.joint_spacing_m, 0.01, 3.0)?;
    let link_w = len("link_width_m", r.link_width_m.or(Some(b)), 0.01, 1.5)?;
    let arm_w = len("arm_width_m", r.arm_width_m.or(Some(0.05)), 0.005, 1.0)?;
    let mass = |field: &str, v: Option<f64>, lo: f64| -> Result<f64, InputError> {
        let f = format!("robot.{field}");
        cx.range(&f, cx.required(&f, v, &hint)?, lo, 500.0, false, " kg")
    };
    let m = mass("drive_mass_kg", r.drive_mass_kg, 0.1)?;
    let m3 = mass("link_mass_kg", r.link_mass_kg, 0.05)?;
    // An inertia is at most that of the whole mass at the footprint's farthest point.
    let inertia = |field: &str, v: f64, mass_kg: f64, reach_m: f64| -> Result<f64, InputError> {
        let f = format!("robot.{field}");
        let v = cx.range(&f, v, 1e-5, 500.0, false, " kg m^2")?;
        let most = mass_kg * reach_m * reach_m;
        if v > most {
            return Err(cx.err(
                &f,
                format!(
                    "{v} kg m^2 is more than the module's mass at its footprint's farthest point from its \
                     centre gives ({mass_kg} kg x ({reach_m:.4} m)^2 = {most:.4} kg m^2)"
                ),
            ));
        }
        Ok(v)
    };
    let drive_reach = (l / 2.0 + p).hypot(b / 2.0);
    let link_reach = (d / 2.0).hypot(link_w / 2.0);
    let i1 = inertia(
        "drive_inertia_kg_m2",
        r.drive_inertia_kg_m2.unwrap_or(m * l * l / 12.0),
        m,
        drive_reach,
    )?;
    let i3 = inertia(
        "link_inertia_kg_m2",
        r.link_inertia_kg_m2.unwrap_or(m3 * d * d / 12.0),
        m3,
        link_reach,
    )?;
    let j = r.joint.unwrap_or_default();
    let joint = JointParams {
        kp_nm_rad: cx.range(
            "robot.joint.kp_nm_rad",
            j.kp_nm_rad.unwrap_or(400.0),
            1.0,
            1e5,
            false,
            " N m/rad",
        )?,
        kd_nm_s_rad: cx.range(
            "robot.joint.kd_nm_s_rad",
            j.kd_nm_s_rad.unwrap_or(4.0),
            0.0,
            1e3,
            false,
            " N m s/rad",
        )?,
        ki_nm_rad_s: cx.range(
            "robot.joint.ki_nm_rad_s",
            j.ki_nm_rad_s.unwrap_or(2000.0),
            0.0,
            1e5,
            false,
            " N m/(rad s)",
        )?,
        max_torque_nm: cx.range(
            "robot.joint.max_torque_nm",
            j.max_torque_nm.unwrap_or(30.0),
            0.01,
            5000.0,
            false,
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
            20.0,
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
            crate::data::robot::DriveParams {
                efficiency: cx.range(
                    "robot.drive.efficiency",
                    d.efficiency.unwrap_or(1.0),
                    0.05,
                    1.0,
                    false,
                    "",
                )?,
                internal_loss_torque_nm: cx.range(
                    "robot.drive.internal_loss_torque_nm",
                    d.internal_loss_torque_nm.unwrap_or(0.0),
                    0.0,
                    50.0,
                    false,
                    " N m",
                )?,
                sprocket_radius_m: cx.range(
                    "robot.drive.sprocket_radius_m",
                    d.sprocket_radius_m.unwrap_or(0.04),
                    0.005,
                    0.5,
                    false,
                    " m",
                )?,
            }
        },
    })
}

pub(super) fn compile_ground(cx: &Ctx, spec: &SceneSpec) -> Result<GroundParams, InputError> {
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

/// Explicit-integration limits of the time step: each stiff term of the ground model
/// and the joint actuators, as `(what, field to change, dt_max)`. The ground forces are
/// computed from the velocities at the start of a step and held over it, so a term of
/// slope `c` (N per m/s) on a mass `m` needs `c dt / m <= 1` to stay non-oscillating.
///
/// The implicit integrator solves these terms with their Jacobians (linearised backward
/// Euler, unconditionally stable for dissipative terms), so none of them limits its step.
pub fn dt_limits(robot: &Robot, g: &GroundParams, integrator: Integrator) -> Vec<(&'static str, &'static str, f64)> {
    if integrator == Integrator::Implicit {
        return Vec::new();
    }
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

/// The robot as a robot table with every field given (no preset, no file): compiled
/// again, it gives the same robot. What a generated scene carries when the robot came from
/// a file or was changed field by field, and what a robot file written for a design holds.
pub fn robot_spec_of(r: &Robot) -> RobotSpec {
    RobotSpec {
        preset: None,
        file: None,
        name: Some(r.name.clone()),
        track_length_m: Some(r.track_length_m),
        track_width_m: Some(r.track_width_m),
        pitch_length_m: Some(r.pitch_length_m),
        joint_spacing_m: Some(r.joint_spacing_m),
        link_width_m: Some(r.link_width_m),
        arm_width_m: Some(r.arm_width_m),
        drive_mass_kg: Some(r.drive_mass_kg),
        link_mass_kg: Some(r.link_mass_kg),
        drive_inertia_kg_m2: Some(r.drive_inertia_kg_m2),
        link_inertia_kg_m2: Some(r.link_inertia_kg_m2),
        joint: Some(crate::spec::scene::JointSpec {
            kp_nm_rad: Some(r.joint.kp_nm_rad),
            kd_nm_s_rad: Some(r.joint.kd_nm_s_rad),
            ki_nm_rad_s: Some(r.joint.ki_nm_rad_s),
            max_torque_nm: Some(r.joint.max_torque_nm),
            limit: Some(crate::spec::angle::Angle::from_rad(r.joint.limit_rad)),
            max_fold_rate_rad_s: Some(r.joint.max_fold_rate_rad_s),
        }),
        drive: Some(crate::spec::scene::DriveSpec {
            efficiency: Some(r.drive.efficiency),
            internal_loss_torque_nm: Some(r.drive.internal_loss_torque_nm),
            sprocket_radius_m: Some(r.drive.sprocket_radius_m),
        }),
    }
}
