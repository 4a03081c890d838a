//! What a recording holds before its first frame: the static entities (the y-flip, the
//! walls, the robot's boxes in body frame, the series' styles), the scene's metadata as
//! markdown, and the viewer layout (blueprint) it opens with.

use super::*;

impl Recorder {
    pub(super) fn log_static(&mut self, walls: &[Vec<Vector2<f64>>]) -> Result<(), String> {
        let m = &self.model;
        let rec = &self.rec;
        default_blueprint()
            .send(
                rec,
                BlueprintActivation {
                    make_active: true,
                    make_default: true,
                },
            )
            .map_err(rr_err)?;
        rec.log_static("meta", &TextDocument::from_markdown(metadata_markdown(m)))
            .map_err(rr_err)?;
        // The viewer's 2D views draw +y downwards; flip `world` once so that the top view
        // shows the simulation's frame with +y up (a clockwise turn looks clockwise).
        // Everything below `world` is in simulation coordinates.
        rec.log_static("world", &Transform3D::from_scale((1.0, -1.0, 1.0)))
            .map_err(rr_err)?;
        let r = &m.robot;
        let a = r.arm_m();
        let arm_c = (a - 0.5 * r.pitch_length_m) as f32;
        for (i, side) in [(0usize, 1.0f32), (1, -1.0)] {
            let name = BODY_NAMES[i];
            rec.log_static(
                format!("world/robot/{name}/body"),
                &Boxes2D::from_centers_and_half_sizes(
                    [(0.0, 0.0), (side * arm_c, 0.0)],
                    [
                        (0.5 * r.track_length_m as f32, 0.5 * r.track_width_m as f32),
                        (0.5 * r.pitch_length_m as f32, 0.5 * r.arm_width_m as f32),
                    ],
                )
                .with_colors([COLORS[i], [120, 120, 120]])
                .with_labels([name, ""]),
            )
            .map_err(rr_err)?;
        }
        rec.log_static(
            "world/robot/link/body",
            &Boxes2D::from_half_sizes([(0.5 * r.joint_spacing_m as f32, 0.5 * r.link_width_m as f32)])
                .with_colors([COLORS[2]])
                .with_labels(["link"]),
        )
        .map_err(rr_err)?;
        if self.patch_forces {
            for name in ["module1", "module2"] {
                rec.log_static(
                    format!("world/forces/{name}/patch"),
                    &Arrows2D::update_fields()
                        .with_colors([[120, 120, 120]])
                        .with_radii([0.002]),
                )
                .map_err(rr_err)?;
            }
        }
        for (path, members) in scalar_entities() {
            rec.log_static(
                path,
                &SeriesLines::new().with_names(members.iter().map(|k| SCALARS[*k].1)),
            )
            .map_err(rr_err)?;
        }
        if !walls.is_empty() {
            let strips: Vec<Vec<P2>> = walls.iter().map(|w| w.iter().map(|p| p2(*p)).collect()).collect();
            let n = strips.len();
            rec.log_static(
                "world/walls",
                &LineStrips2D::new(strips)
                    .with_colors(std::iter::repeat_n([60, 60, 60], n))
                    .with_radii(std::iter::repeat_n(0.01, n)),
            )
            .map_err(rr_err)?;
        }
        Ok(())
    }
}

/// The default layout: the top view on the left, the key time series and the event log
/// on the right, the time cursor following the latest data.
pub(super) fn default_blueprint() -> Blueprint {
    let series = |name: &str, origin: &str| ContainerLike::from(TimeSeriesView::new(name).with_origin(origin));
    let right = Vertical::new([
        series("configuration angle beta (rad)", "plots/beta"),
        ContainerLike::from(
            TimeSeriesView::new("speed (m/s), yaw rate (rad/s)").with_contents(["plots/speed/**", "plots/yaw_rate/**"]),
        ),
        series("turning radius (m)", "plots/radius"),
        series("energy ledger (J)", "plots/energy"),
        ContainerLike::from(Tabs::new([
            ContainerLike::from(TextLogView::new("events").with_origin("events")),
            series("joint angles (rad)", "plots/joints"),
            series("joint torques (N m)", "plots/joint_torque"),
            series("tracks (m/s, N)", "plots/tracks"),
            ContainerLike::from(TextDocumentView::new("scene").with_origin("meta")),
        ])),
    ])
    .with_row_shares([1.0, 1.0, 1.0, 1.0, 1.2]);
    let root = Horizontal::new([
        ContainerLike::from(
            Spatial2DView::new("top view (m), +y up")
                .with_origin("/")
                .with_contents(["+ /world/**"]),
        ),
        right.into(),
    ])
    .with_column_shares([1.4, 1.0]);
    Blueprint::new(root).with_time_panel(
        TimePanel::new()
            .with_timeline("sim_time")
            .with_play_state(crate::output::rr::blueprint::components::PlayState::Following),
    )
}

pub(super) fn metadata_markdown(m: &Model) -> String {
    use std::f64::consts::PI;
    let r = &m.robot;
    let g = &m.ground;
    let control = match &m.control {
        crate::data::plan::ControlProgram::Constant(c) => format!(
            "constant: beta = {:.4}pi, v1t = {} m/s, v2t = {} m/s",
            c.beta_rad / PI,
            c.v1t_m_s,
            c.v2t_m_s
        ),
        crate::data::plan::ControlProgram::Schedule(p) => {
            let phases: Vec<String> = p
                .iter()
                .map(|ph| {
                    format!(
                        "{} ({:.2}-{:.2} s, beta {:.3}pi, v {}/{} m/s)",
                        ph.name,
                        ph.start_s,
                        ph.end_s,
                        ph.to.beta_rad / PI,
                        ph.to.v1t_m_s,
                        ph.to.v2t_m_s
                    )
                })
                .collect();
            format!("schedule: {}", phases.join("; "))
        }
        crate::data::plan::ControlProgram::Drive { plans, stop, .. } => {
            let corners: Vec<String> = plans
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    format!(
                        "corner {k}: alpha {:.3}pi, beta {:.3}pi, fold {:?}, d1 {:.3} m, d2 {:.3} m",
                        p.corner.alpha_rad / PI,
                        p.beta_rad / PI,
                        p.fold,
                        p.d1_m,
                        p.d2_m
                    )
                })
                .collect();
            format!(
                "drive: {}{}",
                corners.join("; "),
                if stop.is_some() {
                    "; then stop before an impossible corner"
                } else {
                    ""
                }
            )
        }
        crate::data::plan::ControlProgram::Turn { plan, .. } => format!(
            "turn manoeuvre: alpha = {:.4}pi, beta = {:.4}pi, v_t = {} m/s, d1 = {:.3} m, d2 = {:.3} m, \
             planned radius {:.4} m about ({:.3}, {:.3}) m, turn from ({:.3}, {:.3}) to ({:.3}, {:.3}) m",
            plan.corner.alpha_rad / PI,
            plan.beta_rad / PI,
            plan.v_t_m_s,
            plan.d1_m,
            plan.d2_m,
            plan.radius_m,
            plan.center.x,
            plan.center.y,
            plan.turn_start.x,
            plan.turn_start.y,
            plan.turn_end.x,
            plan.turn_end.y
        ),
    };
    format!(
        "# {}\n\nScene file: `{}`\n\n## Robot `{}`\n\n| parameter | value |\n|---|---|\n\
         | track length l | {} m |\n| track width b | {} m |\n| pitch length p | {} m |\n| joint spacing d | {} m |\n\
         | drive mass m1 = m2 | {} kg |\n| link mass m3 | {} kg |\n| inertias I1, I3 | {:.5}, {:.5} kg m^2 |\n\
         | joint PID | kp {} N m/rad, ki {}, kd {} N m s/rad, limit {} N m |\n\n\
         ## Ground `{:?}`\n\nmu_x {}, mu_y {}, mu_d {}, k {}, mu_r {}, link mu_y {}, g {} m/s^2, patch {} x {}, \
         v_floor {} m/s, v_eps {} m/s\n\n## Control\n\n{}\n\n## Simulation\n\ndt {} s, {} steps ({} s), \
         {} solver iterations\n",
        m.name,
        m.source_path.display(),
        r.name,
        r.track_length_m,
        r.track_width_m,
        r.pitch_length_m,
        r.joint_spacing_m,
        r.drive_mass_kg,
        r.link_mass_kg,
        r.drive_inertia_kg_m2,
        r.link_inertia_kg_m2,
        r.joint.kp_nm_rad,
        r.joint.ki_nm_rad_s,
        r.joint.kd_nm_s_rad,
        r.joint.max_torque_nm,
        g.kind,
        g.mu_x,
        g.mu_y,
        g.mu_d,
        g.k,
        g.mu_r,
        g.link_mu_y,
        g.g_m_s2,
        g.n_l,
        g.n_b,
        g.v_floor_m_s,
        g.v_eps_m_s,
        control,
        m.sim.dt_s,
        m.sim.steps,
        m.sim.duration_s(),
        m.sim.solver_iterations,
    )
}
