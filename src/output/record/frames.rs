//! Per-step logging: a frame of every entity taken at the recording rate, buffered in
//! columns and sent every [`BATCH_FRAMES`] frames on the `sim_time` and `step` timelines.

use super::*;

#[derive(Default)]
pub(super) struct Frames {
    pub(super) times: Vec<f64>,
    pub(super) steps: Vec<i64>,
    pub(super) poses: [Vec<([f32; 3], f32)>; 3],
    pub(super) joints: Vec<[P2; 2]>,
    /// The growing ends, three strips (module1, module2, link) per frame.
    pub(super) heads: Vec<Vec<P2>>,
    /// Rows of `world/paths/runs` and `world/paths/pieces`: (frame in this batch, strips).
    pub(super) runs: Vec<(usize, [Vec<P2>; 3])>,
    pub(super) pieces: Vec<(usize, [Vec<P2>; 3])>,
    /// Turn centres (point, colour, radius) and how many per frame.
    pub(super) centers: Vec<(P2, [u8; 3], f32)>,
    pub(super) centers_lens: Vec<usize>,
    /// Circles (centre, radius, colour, line radius) and how many per frame.
    pub(super) circles: Vec<(P2, f32, [u8; 3], f32)>,
    pub(super) circles_lens: Vec<usize>,
    /// Arrows (origin, vector): module1 traction, module1 resistance, module2 traction,
    /// module2 resistance, link resistance.
    pub(super) arrows: Vec<[(P2, P2); 5]>,
    pub(super) patch: [Vec<Vec<(P2, P2)>>; 2],
    pub(super) scalars: Vec<Vec<Option<f64>>>,
}

impl Recorder {
    pub(super) fn push_frame(&mut self, sim: &Simulation, info: &StepInfo) {
        let m = &self.model;
        let f = &mut self.frames;
        f.times.push(info.time_s);
        f.steps.push(info.step as i64);
        let b = &info.bodies;
        for i in 0..3 {
            f.poses[i].push(([b[i].pos.x as f32, b[i].pos.y as f32, 0.0], b[i].angle_rad as f32));
            self.path[i].push(p2(b[i].pos));
        }
        // Segments in the current stretch; each level's strip runs from its parent's last
        // boundary to its own (contiguous, so the four levels draw the whole path).
        let n = self.path[0].len() - 1;
        let frame = f.times.len() - 1;
        if n == PATH_TOP {
            let strips = self.path.clone();
            self.rec.set_duration_secs("sim_time", info.time_s);
            self.rec.set_time_sequence("step", info.step as i64);
            let style = LineStrips2D::new(strips).with_colors(COLORS).with_radii([0.006]);
            if let Err(e) = self.rec.log(format!("world/paths/{:04}", self.stretches), &style) {
                self.error.get_or_insert(rr_err(e));
            }
            self.stretches += 1;
            for p in &mut self.path {
                let last = p[n];
                p.clear();
                p.push(last);
            }
            let dot = || self.path.clone();
            f.pieces.push((frame, dot()));
            f.runs.push((frame, dot()));
            f.heads.extend(dot());
        } else {
            let strip =
                |from: usize, to: usize| -> [Vec<P2>; 3] { std::array::from_fn(|i| self.path[i][from..=to].to_vec()) };
            if n > 0 && n % PATH_PIECE == 0 {
                f.pieces.push((frame, strip(0, n)));
            }
            if n > 0 && n % PATH_RUN == 0 {
                f.runs.push((frame, strip(n / PATH_PIECE * PATH_PIECE, n)));
            }
            f.heads.extend(strip(n / PATH_RUN * PATH_RUN, n));
        }
        let hd = 0.5 * m.robot.joint_spacing_m;
        let h3 = b[2].heading();
        f.joints.push([p2(b[2].pos - hd * h3), p2(b[2].pos + hd * h3)]);

        let icr = instant_center(&b[2], MIN_TURN_RATE).filter(|c| (c - b[2].pos).norm() < MAX_ICR_DISTANCE_M);
        let (centers0, circles0) = (f.centers.len(), f.circles.len());
        if let Some(c) = icr {
            let (r1, r2) = swept_radii(&robot_rects(&m.robot, b), c);
            f.centers.push((p2(c), RED, 0.02));
            f.circles.push((p2(c), r1 as f32, [148, 103, 189], 0.004));
            f.circles.push((p2(c), r2 as f32, [140, 86, 75], 0.004));
        }
        let r0 = m.robot.kinematic_radius_m(info.beta_rad);
        let turning_side = if info.beta_rad <= std::f64::consts::PI {
            -1.0
        } else {
            1.0
        };
        if r0.is_finite() && r0 < MAX_ICR_DISTANCE_M {
            let n3 = Vector2::new(-h3.y, h3.x);
            let o = b[2].pos + turning_side * r0 * n3;
            let (pr1, pr2) = paper_swept_radii(&m.robot, info.beta_rad, r0);
            f.centers.push((p2(o), GREY, 0.015));
            if pr1 > 0.0 {
                f.circles.push((p2(o), pr1 as f32, LIGHT_GREY, 0.003));
            }
            f.circles.push((p2(o), pr2 as f32, LIGHT_GREY, 0.003));
        }
        f.centers_lens.push(f.centers.len() - centers0);
        f.circles_lens.push(f.circles.len() - circles0);
        let w = &info.wrenches;
        let arrow = |origin: Vector2<f64>, force: Vector2<f64>| (p2(origin), p2(force * FORCE_SCALE_M_PER_N));
        f.arrows.push([
            arrow(b[0].pos, w[0].traction_n),
            arrow(b[0].pos, w[0].resistance_n),
            arrow(b[1].pos, w[1].traction_n),
            arrow(b[1].pos, w[1].resistance_n),
            arrow(b[2].pos, w[2].resistance_n),
        ]);
        if self.patch_forces {
            for i in 0..2 {
                let v_t = if i == 0 {
                    info.command.v1t_m_s
                } else {
                    info.command.v2t_m_s
                };
                let els = sim.ground().element_forces(&b[i], v_t);
                f.patch[i].push(els.into_iter().map(|(p, fo)| arrow(p, fo)).collect());
            }
        }
        let (mq1, mq2) = sim.joint_angles();
        let speed = b[2].vel.norm();
        let l = &info.ledger;
        let clearance = sim.clearance_now().map(|c| c[0].min(c[1]).min(c[2]));
        let values: [Option<f64>; 27] = [
            Some(info.command.beta_rad),
            Some(info.beta_target_rad),
            Some(info.beta_rad),
            Some(mq1),
            Some(mq2),
            Some(info.joint_torque_nm[0]),
            Some(info.joint_torque_nm[1]),
            Some(info.command.v1t_m_s),
            Some(info.command.v2t_m_s),
            Some(speed),
            Some(b[2].omega_rad_s),
            (b[2].omega_rad_s.abs() >= MIN_TURN_RATE)
                .then(|| speed / b[2].omega_rad_s.abs())
                .filter(|r| *r < MAX_ICR_DISTANCE_M),
            r0.is_finite().then_some(r0).filter(|r| *r < MAX_ICR_DISTANCE_M),
            Some(l.track_work_j.iter().sum()),
            Some(l.joint_work_j.iter().sum()),
            Some(l.dissipated_j()),
            Some(l.kinetic_j - l.kinetic_start_j),
            Some(l.slip_j),
            Some(l.track_resistance_j),
            Some(l.link_resistance_j),
            Some(l.residual_j()),
            Some(w[0].f_long_n),
            Some(w[1].f_long_n),
            Some(info.beta_target_rad - info.beta_rad),
            clearance,
            Some(l.electrical_j(m.robot.drive.efficiency)),
            Some(l.internal_loss_j),
        ];
        for (col, v) in f.scalars.iter_mut().zip(values) {
            col.push(v);
        }
        self.frames_total += 1;
        self.last_logged_step = Some(info.step);
        if self.frames.times.len() >= BATCH_FRAMES {
            self.flush_frames();
        }
    }

    pub(super) fn flush_frames(&mut self) {
        if self.frames.times.is_empty() {
            return;
        }
        let f = std::mem::replace(
            &mut self.frames,
            Frames {
                scalars: vec![Vec::new(); SCALARS.len()],
                ..Frames::default()
            },
        );
        if let Err(e) = send_frames(&self.rec, f, self.patch_forces) {
            self.error.get_or_insert(e);
        }
    }
}

pub(super) fn send_frames(rec: &RecordingStream, f: Frames, patch: bool) -> Result<(), String> {
    let n = f.times.len();
    let times = || {
        [
            TimeColumn::new_duration_secs("sim_time", f.times.iter().copied()),
            TimeColumn::new_sequence("step", f.steps.iter().copied()),
        ]
    };
    for (i, name) in BODY_NAMES.iter().enumerate() {
        let tr = Transform3D::update_fields()
            .with_many_translation(f.poses[i].iter().map(|(t, _)| *t))
            .with_many_rotation_axis_angle(
                f.poses[i]
                    .iter()
                    .map(|(_, a)| RotationAxisAngle::new([0.0, 0.0, 1.0], Angle::from_radians(*a))),
            );
        rec.send_columns(
            format!("world/robot/{name}"),
            times(),
            tr.columns_of_unit_batches().map_err(rr_err)?,
        )
        .map_err(rr_err)?;
    }
    // Paths: three strips (module1, module2, link) per row.
    let strips = |rows: usize, strips: Vec<Vec<P2>>| {
        LineStrips2D::new(strips)
            .with_colors((0..rows).flat_map(|_| COLORS))
            .with_radii(std::iter::repeat_n(0.006, 3 * rows))
            .columns(std::iter::repeat_n(3, rows))
            .map_err(rr_err)
    };
    rec.send_columns("world/paths/heads", times(), strips(n, f.heads)?)
        .map_err(rr_err)?;
    for (path, rows) in [("world/paths/runs", f.runs), ("world/paths/pieces", f.pieces)] {
        if rows.is_empty() {
            continue;
        }
        let row_times = [
            TimeColumn::new_duration_secs("sim_time", rows.iter().map(|r| f.times[r.0])),
            TimeColumn::new_sequence("step", rows.iter().map(|r| f.steps[r.0])),
        ];
        let k = rows.len();
        rec.send_columns(
            path,
            row_times,
            strips(k, rows.into_iter().flat_map(|r| r.1).collect())?,
        )
        .map_err(rr_err)?;
    }
    let joints = Points2D::new(f.joints.iter().flatten().copied())
        .with_colors(std::iter::repeat_n([0, 0, 0], 2 * n))
        .with_radii(std::iter::repeat_n(0.012, 2 * n));
    rec.send_columns(
        "world/robot/joints",
        times(),
        joints.columns(std::iter::repeat_n(2, n)).map_err(rr_err)?,
    )
    .map_err(rr_err)?;
    let centers = Points2D::new(f.centers.iter().map(|c| c.0))
        .with_colors(f.centers.iter().map(|c| c.1))
        .with_radii(f.centers.iter().map(|c| c.2));
    rec.send_columns(
        "world/turn/centers",
        times(),
        centers.columns(f.centers_lens.iter().copied()).map_err(rr_err)?,
    )
    .map_err(rr_err)?;
    let circles =
        Ellipses2D::from_centers_and_half_sizes(f.circles.iter().map(|c| c.0), f.circles.iter().map(|c| [c.1, c.1]))
            .with_colors(f.circles.iter().map(|c| c.2))
            .with_line_radii(f.circles.iter().map(|c| c.3));
    rec.send_columns(
        "world/turn/radii",
        times(),
        circles.columns(f.circles_lens.iter().copied()).map_err(rr_err)?,
    )
    .map_err(rr_err)?;
    let arrows = Arrows2D::from_vectors(f.arrows.iter().flatten().map(|(_, v)| *v))
        .with_origins(f.arrows.iter().flatten().map(|(o, _)| *o))
        .with_colors((0..n).flat_map(|_| FORCE_COLORS))
        .with_radii(std::iter::repeat_n(0.004, 5 * n));
    rec.send_columns(
        "world/forces/ground",
        times(),
        arrows.columns(std::iter::repeat_n(5, n)).map_err(rr_err)?,
    )
    .map_err(rr_err)?;
    if patch {
        for (i, name) in ["module1", "module2"].iter().enumerate() {
            let lens: Vec<usize> = f.patch[i].iter().map(Vec::len).collect();
            let all: Vec<(P2, P2)> = f.patch[i].iter().flatten().copied().collect();
            let arrows = Arrows2D::from_vectors(all.iter().map(|(_, v)| *v)).with_origins(all.iter().map(|(o, _)| *o));
            rec.send_columns(
                format!("world/forces/{name}/patch"),
                times(),
                arrows.columns(lens).map_err(rr_err)?,
            )
            .map_err(rr_err)?;
        }
    }
    for (path, members) in scalar_entities() {
        // Per frame, the members that have a value (a shared entity's members always do).
        let mut lens = Vec::with_capacity(n);
        let mut values = Vec::with_capacity(n * members.len());
        for j in 0..n {
            let row: Vec<f64> = members.iter().filter_map(|k| f.scalars[*k][j]).collect();
            lens.push(row.len());
            values.extend(row);
        }
        let s = Scalars::new(values);
        rec.send_columns(path, times(), s.columns(lens).map_err(rr_err)?)
            .map_err(rr_err)?;
    }
    Ok(())
}
