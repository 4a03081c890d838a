//! Several runs in one recording, overlaid on one top view: each run's walls, its robot's
//! outline over time and its driven path under its own entity (`world/runs/LABEL`), and
//! its beta and motor energy as one series each in shared plots. Each run is drawn with
//! its corridor's first inner corner at the origin, so that runs of one corner through
//! corridors of different lengths meet there. A design study records
//! the robots it chose turning through the same corner this way.

use super::*;

/// One run's frames, collected while it runs (an [`Observer`]).
pub struct Track {
    label: String,
    robot: crate::data::robot::Robot,
    walls: Vec<Vec<P2>>,
    every: u64,
    last_step: u64,
    offset: nalgebra::Vector2<f64>,
    times: Vec<f64>,
    outlines: Vec<Vec<Vec<P2>>>,
    beta: Vec<f64>,
    energy: Vec<f64>,
    path: Vec<P2>,
}

/// Frames per simulated second of an overlay.
const OVERLAY_HZ: f64 = 25.0;

/// Colours of the overlaid runs, in order (a run past the last takes the first again).
const RUN_COLORS: [[u8; 3]; 4] = [[31, 119, 180], [214, 39, 40], [44, 160, 44], [148, 103, 189]];

impl Track {
    /// A track for a run of `model`, shown as `label` (an entity path part: letters,
    /// digits, `-` and `_`).
    pub fn new(label: &str, model: &Model) -> Self {
        let offset = -model
            .corridor
            .as_ref()
            .and_then(|c| c.corners.first())
            .map_or(nalgebra::Vector2::zeros(), |c| c.inner);
        Self {
            label: label.to_owned(),
            robot: model.robot.clone(),
            walls: model
                .corridor
                .iter()
                .flat_map(|c| {
                    c.walls
                        .iter()
                        .map(|w| w.points.iter().map(|p| p2(*p + offset)).collect())
                })
                .collect(),
            offset,
            every: ((1.0 / (OVERLAY_HZ * model.sim.dt_s)).round() as u64).max(1),
            last_step: model.sim.steps,
            times: Vec::new(),
            outlines: Vec::new(),
            beta: Vec::new(),
            energy: Vec::new(),
            path: Vec::new(),
        }
    }

    fn push(&mut self, info: &StepInfo) {
        let rects = robot_rects(&self.robot, &info.bodies);
        self.outlines.push(
            rects
                .iter()
                .map(|r| {
                    let c = r.corners();
                    let q = |v: nalgebra::Vector2<f64>| p2(v + self.offset);
                    vec![q(c[0]), q(c[1]), q(c[2]), q(c[3]), q(c[0])]
                })
                .collect(),
        );
        self.times.push(info.time_s);
        self.beta.push(info.beta_rad);
        self.energy.push(info.ledger.motor_positive_work_j.iter().sum());
        self.path.push(p2(info.bodies[2].pos + self.offset));
    }

    /// Frames collected.
    pub fn frames(&self) -> usize {
        self.times.len()
    }
}

impl Observer for Track {
    fn start(&mut self, sim: &Simulation) {
        self.push(&sim.info_now());
    }

    fn step(&mut self, _sim: &Simulation, info: &StepInfo) {
        if info.step % self.every == 0 || info.step == self.last_step {
            self.push(info);
        }
    }
}

/// Writes `tracks` into one recording at `path` (under a temporary name, renamed when
/// complete), with `about` (markdown) as its description.
pub fn write_overlay(path: &Path, tracks: &[Track], about: &str) -> Result<PathBuf, InputError> {
    let tmp = temp_name(path);
    let fail = |message: String| {
        let _ = std::fs::remove_file(&tmp);
        InputError::Io {
            path: path.to_owned(),
            message: format!("cannot write the recording: {message}"),
        }
    };
    let file = crate::output::rrd_file::RrdFile::create(&tmp, false).map_err(&fail)?;
    let rec = RecordingStreamBuilder::new("ameoba")
        .default_enabled(true)
        .buffered()
        .map_err(|e| fail(e.to_string()))?;
    rec.set_sink(Box::new(file.clone()));
    rec.set_log_time_enabled(false);
    let logged = log_tracks(&rec, tracks, about);
    let flushed = rec.flush_with_timeout(FLUSH_TIMEOUT);
    drop(rec);
    logged.map_err(&fail)?;
    flushed.map_err(|e| fail(e.to_string()))?;
    file.finish().map_err(&fail)?;
    if !ends_with_rrd_footer(&tmp) {
        return Err(fail(
            "the file was cut short before its footer (is the disk full?)".into(),
        ));
    }
    std::fs::rename(&tmp, path).map_err(|e| fail(e.to_string()))?;
    Ok(path.to_owned())
}

fn log_tracks(rec: &RecordingStream, tracks: &[Track], about: &str) -> Result<(), String> {
    let series = |name: &str, origin: &str| ContainerLike::from(TimeSeriesView::new(name).with_origin(origin));
    Blueprint::new(Horizontal::new([
        ContainerLike::from(
            Spatial2DView::new("top view (m), +y up")
                .with_origin("/")
                .with_contents(["+ /world/**"]),
        ),
        Vertical::new([
            series("configuration angle beta (rad)", "plots/beta"),
            series("motor energy drawn (J)", "plots/energy"),
            ContainerLike::from(TextDocumentView::new("about").with_origin("meta")),
        ])
        .into(),
    ]))
    .send(
        rec,
        BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )
    .map_err(rr_err)?;
    rec.log_static("meta", &TextDocument::from_markdown(about))
        .map_err(rr_err)?;
    rec.log_static("world", &Transform3D::from_scale((1.0, -1.0, 1.0)))
        .map_err(rr_err)?;
    for (k, t) in tracks.iter().enumerate() {
        let c = RUN_COLORS[k % RUN_COLORS.len()];
        let root = format!("world/runs/{}", t.label);
        rec.log_static(
            format!("{root}/walls"),
            &LineStrips2D::new(t.walls.clone())
                .with_colors([[90, 90, 90]])
                .with_radii([0.004]),
        )
        .map_err(rr_err)?;
        rec.log_static(
            format!("{root}/path"),
            &LineStrips2D::new([t.path.clone()])
                .with_colors([c])
                .with_radii([0.004])
                .with_labels([t.label.clone()]),
        )
        .map_err(rr_err)?;
        for (p, name) in [("plots/beta", "beta (rad)"), ("plots/energy", "motor energy (J)")] {
            rec.log_static(
                format!("{p}/{}", t.label),
                &SeriesLines::new()
                    .with_colors([c])
                    .with_names([format!("{} {name}", t.label)]),
            )
            .map_err(rr_err)?;
        }
        let n = t.frames();
        let times = || [TimeColumn::new_duration_secs("sim_time", t.times.iter().copied())];
        rec.send_columns(
            format!("{root}/robot"),
            times(),
            LineStrips2D::new(t.outlines.iter().flatten().cloned())
                .with_colors(std::iter::repeat_n(c, 5 * n))
                .with_radii(std::iter::repeat_n(0.005, 5 * n))
                .columns(std::iter::repeat_n(5, n))
                .map_err(rr_err)?,
        )
        .map_err(rr_err)?;
        for (p, v) in [("plots/beta", &t.beta), ("plots/energy", &t.energy)] {
            rec.send_columns(
                format!("{p}/{}", t.label),
                times(),
                Scalars::new(v.iter().copied())
                    .columns_of_unit_batches()
                    .map_err(rr_err)?,
            )
            .map_err(rr_err)?;
        }
    }
    Ok(())
}
