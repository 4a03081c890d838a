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
//! | `world/map`, `world/map/image` | static: an occupancy map's image under the top view (free white, occupied dark, unknown grey), placed by its resolution and origin |
//! | `world/route`, `world/route/corners`, `world/route/corner_labels` | static: a drive's route (the segments' centreline), its corners (green where a turn is planned), and their labels, "k: beta 0.56pi" with the beta planned there; corners whose labels would cover each other at the top view's fit share one label at their middle ("1, 2: beta 0.56pi, 0.61pi") |
//! | `world/route/blocked` | static: the corner a drive stops before (no safe turn), with the reason; also an `events` entry |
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

use crate::output::rr::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial2DView, Tabs, TextDocumentView, TextLogView,
    TimePanel, TimeSeriesView, Vertical,
};
use crate::output::rr::{
    Angle, Arrows2D, Boxes2D, Ellipses2D, LineStrips2D, Points2D, RecordingStream, RecordingStreamBuilder,
    RotationAxisAngle, Scalars, SeriesLines, TextDocument, TextLog, TimeColumn, Transform3D,
};
use nalgebra::Vector2;

use crate::data::footprint::{instant_center, paper_swept_radii, robot_rects, swept_radii};
use crate::data::robot::BODY_NAMES;
use crate::error::{InputError, SimError};
use crate::model::Model;
use crate::sim::{Observer, Simulation, StepInfo};

mod frames;
mod layout;
pub mod overlay;
mod route;
mod sink;

use frames::Frames;
use sink::{check_listening, ends_with_rrd_footer, temp_name};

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
    file: Option<crate::output::rrd_file::RrdFile>,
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
                let file = crate::output::rrd_file::RrdFile::create(&tmp, opts.compress).map_err(io_err)?;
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
        if let Err(e) = r.log_static(&walls).and_then(|_| r.log_route()) {
            r.error.get_or_insert(e);
        }
        Ok(r)
    }

    /// Steps between frames.
    pub fn frame_every_steps(&self) -> u64 {
        self.every
    }
    /// Logs a verdict (an `[expect]` entry judged after the run) as an event at the
    /// simulated time and step at which it was decided: an error when it failed.
    pub fn verdict(&mut self, time_s: f64, step: u64, ok: bool, text: String) {
        let level = if ok {
            crate::output::rr::TextLogLevel::INFO
        } else {
            TextLogLevel_ERROR
        };
        self.event(time_s, step, level, text);
    }

    fn event(&mut self, time_s: f64, step: u64, level: &str, text: String) {
        self.rec.set_duration_secs("sim_time", time_s);
        self.rec.set_time_sequence("step", step as i64);
        if let Err(e) = self.rec.log("events", &TextLog::new(text).with_level(level)) {
            self.error.get_or_insert(rr_err(e));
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
const TextLogLevel_ERROR: &str = crate::output::rr::TextLogLevel::ERROR;

impl Observer for Recorder {
    fn step(&mut self, sim: &Simulation, info: &StepInfo) {
        let last = info.step == self.model.sim.steps;
        if info.step % self.every == 0 || last {
            self.push_frame(sim, info);
        }
        if let Some(m) = sim.contacts() {
            let new: Vec<crate::sim::contact::ContactEvent> = m.events[self.contacts_seen..].to_vec();
            self.contacts_seen = m.events.len();
            for e in new {
                let text = match e.kind {
                    crate::sim::contact::ContactKind::Start => format!("contact: {}", e.describe()),
                    crate::sim::contact::ContactKind::End => format!("contact ends: {}", e.describe()),
                };
                self.event(e.time_s, e.step, crate::output::rr::TextLogLevel::WARN, text);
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
                self.event(info.time_s, info.step, crate::output::rr::TextLogLevel::WARN, text);
            }
        }
    }

    fn start(&mut self, sim: &Simulation) {
        self.push_frame(sim, &sim.info_now());
    }

    fn phase(&mut self, time_s: f64, name: &str) {
        let step = (time_s / self.model.sim.dt_s).round() as u64;
        self.event(
            time_s,
            step,
            crate::output::rr::TextLogLevel::INFO,
            format!("phase: {name}"),
        );
    }
}
