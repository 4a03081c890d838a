//! Rerun recordings of a run.
//!
//! Every simulating command can stream to a recording: a file (`--rrd FILE`), a viewer it
//! spawns (`--spawn`) or one already running (`--connect [ADDR]`). Frames are taken at a
//! configurable rate of simulated time (default 50 Hz) on the timelines `sim_time`
//! (simulated seconds) and `step` (step index), buffered, and sent in columns every
//! [`BATCH_FRAMES`] frames, so that recording costs little next to the simulation.
//!
//! Entity paths (fixed; `world/...` is the top view in metres, `plots/...` time series):
//!
//! | path | what |
//! |---|---|
//! | `meta` | static: scene, robot, ground and controller parameters (markdown) |
//! | `meta/status` | static: `complete`, or `partial` with the error that stopped the run |
//! | `world` | static: a y-flip (scale `(1, -1, 1)`) so the viewer's y-down 2D view shows +y up |
//! | `world/walls` | static: corridor walls (line strips), when the scene has a corridor |
//! | `world/robot/{module1,module2,link}` | body pose (transform: translation, rotation about z) |
//! | `world/robot/{module1,module2,link}/body` | static boxes in body frame (a module: its track and its arm) |
//! | `world/robot/joints` | the two joint positions |
//! | `world/paths/NNNN`, `world/paths/pieces`, `world/paths/runs`, `world/paths/heads` | the three bodies' paths (one strip per body in each): finished stretches of `PATH_TOP` frames; the current stretch's finished pieces of `PATH_PIECE` frames; the current piece's finished runs of `PATH_RUN` frames; the growing end |
//! | `world/turn/centers` | instant centre of rotation of the link (red, when turning) and the kinematic centre O (grey, r0 from the link) |
//! | `world/turn/radii` | innermost and outermost radius the footprint sweeps about the icr (purple, brown); the paper's eqs. 20-21 radii about O (grey) |
//! | `world/forces/ground` | ground forces as arrows (`FORCE_SCALE_M_PER_N` m per N): traction of module 1 and 2 (body colours), resistance of module 1, module 2 and the link (red) |
//! | `world/forces/{module1,module2}/patch` | patch element forces (with `--patch-forces`) |
//! | `plots/beta` (series: command, target, measured) | configuration angle (rad) |
//! | `plots/joints` (q1, q2, target - measured), `plots/joint_torque` (tau1, tau2) | joint angles (rad), actuator torques (N m) |
//! | `plots/tracks` (v1t, v2t, F_long 1, F_long 2) | belt speeds (m/s), track forces (N) |
//! | `plots/speed/link`, `plots/yaw_rate/link` | link speed (m/s), yaw rate (rad/s) |
//! | `plots/radius/{v_over_omega,kinematic_r0}` | instantaneous turning radius of the link and r0 (m) |
//! | `plots/energy` (track work, joint work, dissipated, kinetic change, slip, track and link resistance, residual, motor energy, internal loss) | ledger (J) |
//! | `plots/clearance/min` | clearance of the robot to the nearest wall (m), with a corridor |
//! | `events` | text log: controller phases, wall contacts, actuator saturation, faults |

use std::path::{Path, PathBuf};

use nalgebra::Vector2;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial2DView, Tabs, TextDocumentView, TextLogView,
    TimePanel, TimeSeriesView, Vertical,
};
use rerun::{
    Angle, Arrows2D, Boxes2D, Ellipses2D, LineStrips2D, Points2D, RecordingStream, RecordingStreamBuilder,
    RotationAxisAngle, Scalars, SeriesLines, TextDocument, TextLog, TimeColumn, Transform3D,
};

use crate::error::{InputError, SimError};
use crate::footprint::{instant_center, paper_swept_radii, robot_rects, swept_radii};
use crate::model::Model;
use crate::sim::{BODY_NAMES, Observer, Simulation, StepInfo};

/// Frames buffered before they are sent.
pub const BATCH_FRAMES: usize = 2500;
/// Arrow length per newton of force (m/N).
pub const FORCE_SCALE_M_PER_N: f64 = 0.01;
/// A body's path is drawn as nested stretches so that a frame sends a few points and a
/// recording has few entities (rerun encodes every entity of every batch as its own chunk,
/// about 0.5 M instructions each, the largest part of a recording's cost; docs/PERFORMANCE.md).
/// Frames per run: `world/paths/heads` holds at most this many segments.
const PATH_RUN: usize = 10;
/// Frames per piece: `world/paths/runs` (sent when a run finishes) holds at most this many.
const PATH_PIECE: usize = 100;
/// Frames per stretch: `world/paths/pieces` (sent when a piece finishes) holds at most this
/// many; a finished stretch becomes its own entity `world/paths/NNNN`.
const PATH_TOP: usize = 1000;
const RED: [u8; 3] = [214, 39, 40];
const GREY: [u8; 3] = [150, 150, 150];
const LIGHT_GREY: [u8; 3] = [190, 190, 190];
/// Colours of the arrows of `world/forces/ground`.
const FORCE_COLORS: [[u8; 3]; 5] = [COLORS[0], RED, COLORS[1], RED, RED];
/// Yaw rates below this count as not turning (rad/s).
const MIN_TURN_RATE: f64 = 0.02;
/// Instant centres farther than this from the link are not drawn (m).
const MAX_ICR_DISTANCE_M: f64 = 8.0;
/// How long closing a recording may take before it counts as failed.
const FLUSH_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(20);
/// The viewer version this SDK speaks to.
pub const VIEWER_VERSION: &str = "0.36.3";

const COLORS: [[u8; 3]; 3] = [[31, 119, 180], [255, 127, 14], [44, 160, 44]];

/// Where a recording goes.
#[derive(Clone, Debug, PartialEq)]
pub enum Sink {
    /// An `.rrd` file, written under a temporary name and renamed when closed.
    File(PathBuf),
    /// A newly spawned viewer (the `rerun` executable on `PATH`).
    Spawn,
    /// A running viewer at a gRPC address (`rerun+http://HOST:PORT/proxy`).
    Connect(String),
}

/// Recording settings.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordOptions {
    /// Destination.
    pub sink: Sink,
    /// Frames per simulated second.
    pub rate_hz: f64,
    /// Also draw every patch element's force.
    pub patch_forces: bool,
    /// LZ4-compress the chunks of a file recording (rerun's own file sink always does;
    /// uncompressed files are about twice the size and cheaper to write).
    pub compress: bool,
}

impl RecordOptions {
    /// A file recording at 50 Hz.
    pub fn file(path: impl Into<PathBuf>) -> Self {
        Self {
            sink: Sink::File(path.into()),
            rate_hz: 50.0,
            patch_forces: false,
            compress: false,
        }
    }
}

/// Default address of a local viewer's gRPC server.
pub const DEFAULT_CONNECT: &str = "rerun+http://127.0.0.1:9876/proxy";

type P2 = [f32; 2];

fn p2(v: Vector2<f64>) -> P2 {
    [v.x as f32, v.y as f32]
}

#[derive(Default)]
struct Frames {
    times: Vec<f64>,
    steps: Vec<i64>,
    poses: [Vec<([f32; 3], f32)>; 3],
    joints: Vec<[P2; 2]>,
    /// The growing ends, three strips (module1, module2, link) per frame.
    heads: Vec<Vec<P2>>,
    /// Rows of `world/paths/runs` and `world/paths/pieces`: (frame in this batch, strips).
    runs: Vec<(usize, [Vec<P2>; 3])>,
    pieces: Vec<(usize, [Vec<P2>; 3])>,
    /// Turn centres (point, colour, radius) and how many per frame.
    centers: Vec<(P2, [u8; 3], f32)>,
    centers_lens: Vec<usize>,
    /// Circles (centre, radius, colour, line radius) and how many per frame.
    circles: Vec<(P2, f32, [u8; 3], f32)>,
    circles_lens: Vec<usize>,
    /// Arrows (origin, vector): module1 traction, module1 resistance, module2 traction,
    /// module2 resistance, link resistance.
    arrows: Vec<[(P2, P2); 5]>,
    patch: [Vec<Vec<(P2, P2)>>; 2],
    scalars: Vec<Vec<Option<f64>>>,
}

/// (entity path, series name) of every scalar, in the order of `Frames::scalars`. Scalars
/// that always have a value share one entity per plot (one series per instance, named by
/// the entity's static `SeriesLines`): fewer rows per frame, which is most of what a
/// recording costs (docs/PERFORMANCE.md). Scalars that may be missing keep their own.
const SCALARS: [(&str, &str); 27] = [
    ("plots/beta", "beta command (rad)"),
    ("plots/beta", "beta target (rad)"),
    ("plots/beta", "beta measured (rad)"),
    ("plots/joints", "q1 (rad)"),
    ("plots/joints", "q2 (rad)"),
    ("plots/joint_torque", "tau1 (N m)"),
    ("plots/joint_torque", "tau2 (N m)"),
    ("plots/tracks", "v1t (m/s)"),
    ("plots/tracks", "v2t (m/s)"),
    ("plots/speed/link", "link speed (m/s)"),
    ("plots/yaw_rate/link", "link yaw rate (rad/s)"),
    ("plots/radius/v_over_omega", "|v|/|omega| (m)"),
    ("plots/radius/kinematic_r0", "kinematic r0 (m)"),
    ("plots/energy", "track work (J)"),
    ("plots/energy", "joint work (J)"),
    ("plots/energy", "dissipated (J)"),
    ("plots/energy", "kinetic energy change (J)"),
    ("plots/energy", "slip dissipation (J)"),
    ("plots/energy", "track resistance loss (J)"),
    ("plots/energy", "link resistance loss (J)"),
    ("plots/energy", "identity residual (J)"),
    ("plots/tracks", "F_long track 1 (N)"),
    ("plots/tracks", "F_long track 2 (N)"),
    ("plots/joints", "beta target - measured (rad)"),
    ("plots/clearance/min", "clearance to the nearest wall (m)"),
    ("plots/energy", "motor energy drawn (J)"),
    ("plots/energy", "internal drive loss (J)"),
];

/// The scalar entities: each path with the indices of its members in [`SCALARS`], in
/// order of first appearance.
fn scalar_entities() -> Vec<(&'static str, Vec<usize>)> {
    let mut out: Vec<(&'static str, Vec<usize>)> = Vec::new();
    for (k, (path, _)) in SCALARS.iter().enumerate() {
        match out.iter_mut().find(|(p, _)| p == path) {
            Some((_, m)) => m.push(k),
            None => out.push((path, vec![k])),
        }
    }
    out
}

/// A recording in progress; an [`Observer`] of the simulation.
pub struct Recorder {
    rec: RecordingStream,
    /// The file being written, with `--rrd`.
    file: Option<crate::rrd_file::RrdFile>,
    tmp_path: Option<PathBuf>,
    final_path: Option<PathBuf>,
    model: Model,
    every: u64,
    patch_forces: bool,
    frames: Frames,
    /// Points of the current stretch of each body's path.
    path: [Vec<P2>; 3],
    /// Finished stretches.
    stretches: usize,
    saturated: [bool; 2],
    contacts_seen: usize,
    frames_total: u64,
    last_logged_step: Option<u64>,
    error: Option<String>,
}

fn rr_err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

impl Recorder {
    /// Opens the sink and logs the static data (metadata, robot boxes, styles, walls).
    pub fn start(model: &Model, opts: &RecordOptions) -> Result<Self, InputError> {
        let walls: Vec<Vec<Vector2<f64>>> = model
            .corridor
            .iter()
            .flat_map(|c| c.walls.iter().map(|w| w.points.clone()))
            .collect();
        if !(opts.rate_hz.is_finite() && opts.rate_hz > 0.0 && opts.rate_hz <= 1.0e4) {
            return Err(InputError::Cli {
                flag: "--log-hz".into(),
                message: format!("must be a finite rate in (0, 10000] Hz, got {}", opts.rate_hz),
            });
        }
        let builder = RecordingStreamBuilder::new("ameoba").default_enabled(true);
        let (rec, file, tmp_path, final_path) = match &opts.sink {
            Sink::File(path) => {
                let tmp = temp_name(path);
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    if !dir.is_dir() {
                        return Err(InputError::Io {
                            path: path.clone(),
                            message: format!("cannot write the recording: directory {} does not exist", dir.display()),
                        });
                    }
                }
                let io_err = |e: String| InputError::Io {
                    path: path.clone(),
                    message: format!("cannot write the recording: {e}"),
                };
                let file = crate::rrd_file::RrdFile::create(&tmp, opts.compress).map_err(io_err)?;
                let rec = builder.buffered().map_err(|e| io_err(e.to_string()))?;
                rec.set_sink(Box::new(file.clone()));
                (rec, Some(file), Some(tmp), Some(path.clone()))
            }
            Sink::Spawn => {
                let rec = builder.spawn().map_err(|e| InputError::Cli {
                    flag: "--spawn".into(),
                    message: format!(
                        "cannot start a Rerun viewer ({e}); install the viewer matching this build with \
                         `pip install rerun-sdk=={VIEWER_VERSION}` or \
                         `cargo install rerun-cli --version {VIEWER_VERSION} --locked`, or record to a file with --rrd"
                    ),
                })?;
                (rec, None, None, None)
            }
            Sink::Connect(addr) => {
                check_listening(addr)?;
                let rec = builder.connect_grpc_opts(addr.clone()).map_err(|e| InputError::Cli {
                    flag: "--connect".into(),
                    message: format!("cannot connect to a Rerun viewer at {addr}: {e}"),
                })?;
                (rec, None, None, None)
            }
        };
        rec.set_log_time_enabled(false);
        let every = ((1.0 / (opts.rate_hz * model.sim.dt_s)).round() as u64).max(1);
        let mut r = Recorder {
            rec,
            file,
            tmp_path,
            final_path,
            model: model.clone(),
            every,
            patch_forces: opts.patch_forces,
            frames: Frames {
                scalars: vec![Vec::new(); SCALARS.len()],
                ..Frames::default()
            },
            path: Default::default(),
            stretches: 0,
            saturated: [false; 2],
            contacts_seen: 0,
            frames_total: 0,
            last_logged_step: None,
            error: None,
        };
        if let Err(e) = r.log_static(&walls) {
            r.error.get_or_insert(e);
        }
        Ok(r)
    }

    /// Steps between frames.
    pub fn frame_every_steps(&self) -> u64 {
        self.every
    }

    fn log_static(&mut self, walls: &[Vec<Vector2<f64>>]) -> Result<(), String> {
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

    fn event(&mut self, time_s: f64, step: u64, level: &str, text: String) {
        self.rec.set_duration_secs("sim_time", time_s);
        self.rec.set_time_sequence("step", step as i64);
        if let Err(e) = self.rec.log("events", &TextLog::new(text).with_level(level)) {
            self.error.get_or_insert(rr_err(e));
        }
    }

    fn push_frame(&mut self, sim: &Simulation, info: &StepInfo) {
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

    fn flush_frames(&mut self) {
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

    /// Sends what is buffered, marks the recording complete or partial, flushes and closes
    /// it; a file is renamed to its final name only once everything is written.
    /// Returns the path of the finished file, if any.
    pub fn finish(mut self, fault: Option<&SimError>) -> Result<Option<PathBuf>, InputError> {
        self.flush_frames();
        let status = match fault {
            None => "complete".to_owned(),
            Some(e) => {
                self.event(e.time_s, e.step, TextLogLevel_ERROR, e.to_string());
                format!("partial: {e}")
            }
        };
        if let Err(e) = self.rec.log_static("meta/status", &TextDocument::new(status)) {
            self.error.get_or_insert(rr_err(e));
        }
        // A finite timeout: a viewer that went away can otherwise keep a gRPC flush
        // waiting (a file sink, ours, writes on the stream's thread and returns its error).
        let flushed = self.rec.flush_with_timeout(FLUSH_TIMEOUT);
        let Recorder {
            rec,
            file,
            tmp_path,
            final_path,
            error,
            ..
        } = self;
        if flushed.is_ok() {
            // Dropping the stream stops its threads; the file is finished below.
            drop(rec);
        } else {
            // Its threads may wait forever on a dead connection; let them be.
            std::mem::forget(rec);
        }
        let fail = |message: String| {
            if let Some(t) = &tmp_path {
                let _ = std::fs::remove_file(t);
            }
            match &final_path {
                Some(p) => InputError::Io {
                    path: p.clone(),
                    message,
                },
                None => InputError::Cli {
                    flag: "--connect/--spawn".into(),
                    message,
                },
            }
        };
        if let Err(e) = flushed {
            let hint = if final_path.is_some() {
                " (is the disk full, or the file unwritable?)"
            } else {
                " (did the viewer go away?)"
            };
            return Err(fail(format!("cannot write the recording: {e}{hint}")));
        }
        if let Some(e) = error {
            return Err(fail(format!("recording failed: {e}")));
        }
        if let Some(file) = file {
            file.finish()
                .map_err(|e| fail(format!("cannot write the recording: {e} (is the disk full?)")))?;
        }
        match (&tmp_path, &final_path) {
            (Some(tmp), Some(path)) => {
                if !ends_with_rrd_footer(tmp) {
                    return Err(fail(
                        "cannot write the recording: the file was cut short before its footer (is the disk full?)"
                            .into(),
                    ));
                }
                std::fs::rename(tmp, path).map_err(|e| fail(format!("cannot write the recording: {e}")))?;
                Ok(Some(path.clone()))
            }
            _ => Ok(None),
        }
    }

    /// Frames logged so far.
    pub fn frames(&self) -> u64 {
        self.frames_total
    }
}

#[allow(non_upper_case_globals)]
const TextLogLevel_ERROR: &str = rerun::TextLogLevel::ERROR;

impl Observer for Recorder {
    fn step(&mut self, sim: &Simulation, info: &StepInfo) {
        let last = info.step == self.model.sim.steps;
        if info.step % self.every == 0 || last {
            self.push_frame(sim, info);
        }
        if let Some(m) = sim.contacts() {
            let new: Vec<crate::contact::ContactEvent> = m.events[self.contacts_seen..].to_vec();
            self.contacts_seen = m.events.len();
            for e in new {
                let text = match e.kind {
                    crate::contact::ContactKind::Start => format!("contact: {}", e.describe()),
                    crate::contact::ContactKind::End => format!("contact ends: {}", e.describe()),
                };
                self.event(e.time_s, e.step, rerun::TextLogLevel::WARN, text);
            }
        }
        let max_torque = self.model.robot.joint.max_torque_nm;
        for i in 0..2 {
            let sat = info.joint_torque_nm[i].abs() >= max_torque * (1.0 - 1e-9);
            if sat != self.saturated[i] {
                self.saturated[i] = sat;
                let text = if sat {
                    format!("joint {} actuator saturated at {:.1} N m", i + 1, max_torque)
                } else {
                    format!("joint {} actuator back within its torque limit", i + 1)
                };
                self.event(info.time_s, info.step, rerun::TextLogLevel::WARN, text);
            }
        }
    }

    fn start(&mut self, sim: &Simulation) {
        self.push_frame(sim, &sim.info_now());
    }

    fn phase(&mut self, time_s: f64, name: &str) {
        let step = (time_s / self.model.sim.dt_s).round() as u64;
        self.event(time_s, step, rerun::TextLogLevel::INFO, format!("phase: {name}"));
    }
}

fn send_frames(rec: &RecordingStream, f: Frames, patch: bool) -> Result<(), String> {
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

/// The default layout: the top view on the left, the key time series and the event log
/// on the right, the time cursor following the latest data.
fn default_blueprint() -> Blueprint {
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
            .with_play_state(rerun::blueprint::components::PlayState::Following),
    )
}

/// Whether a finished `.rrd` file ends with rerun's stream footer (`RRF2`, `FOOT`, a
/// 32-bit count), i.e. its writer got to the end.
fn ends_with_rrd_footer(path: &Path) -> bool {
    use std::io::{Read, Seek, SeekFrom};
    let mut tail = [0u8; 12];
    std::fs::File::open(path)
        .and_then(|mut f| {
            f.seek(SeekFrom::End(-12))?;
            f.read_exact(&mut tail)
        })
        .is_ok()
        && &tail[0..4] == b"RRF2"
        && &tail[4..8] == b"FOOT"
}

fn temp_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "recording.rrd".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Checks that something listens at a gRPC viewer address before streaming to it, so a
/// missing viewer is a clear error instead of a silent, buffered stream.
fn check_listening(addr: &str) -> Result<(), InputError> {
    let bad = |m: String| InputError::Cli {
        flag: "--connect".into(),
        message: m,
    };
    let rest = addr
        .strip_prefix("rerun+http://")
        .or_else(|| addr.strip_prefix("rerun+https://"))
        .or_else(|| addr.strip_prefix("rerun://"))
        .ok_or_else(|| bad(format!("`{addr}` is not a viewer address like {DEFAULT_CONNECT}")))?;
    let host_port = rest.split('/').next().unwrap_or(rest);
    use std::net::ToSocketAddrs;
    let sockets: Vec<_> = host_port
        .to_socket_addrs()
        .map_err(|e| bad(format!("`{addr}`: cannot resolve {host_port}: {e}")))?
        .collect();
    let ok = sockets
        .iter()
        .any(|s| std::net::TcpStream::connect_timeout(s, std::time::Duration::from_millis(500)).is_ok());
    if ok {
        Ok(())
    } else {
        Err(bad(format!(
            "no Rerun viewer is listening at {addr}; start one with `rerun` (viewer {VIEWER_VERSION}: \
             `pip install rerun-sdk=={VIEWER_VERSION}`), or record to a file with --rrd"
        )))
    }
}

fn metadata_markdown(m: &Model) -> String {
    use std::f64::consts::PI;
    let r = &m.robot;
    let g = &m.ground;
    let control = match &m.control {
        crate::control::ControlProgram::Constant(c) => format!(
            "constant: beta = {:.4}pi, v1t = {} m/s, v2t = {} m/s",
            c.beta_rad / PI,
            c.v1t_m_s,
            c.v2t_m_s
        ),
        crate::control::ControlProgram::Schedule(p) => {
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
        crate::control::ControlProgram::Drive { plans, stop, .. } => {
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
        crate::control::ControlProgram::Turn { plan, .. } => format!(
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
