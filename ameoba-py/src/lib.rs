//! Python bindings of ameoba: scenes, runs and their trajectories as numpy arrays. The
//! Python package (`python/ameoba/`) wraps this module; the core crate knows nothing of
//! Python.

use std::path::PathBuf;

use numpy::IntoPyArray;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use ameoba::error::InputError;
use ameoba::output::record::RecordOptions;
use ameoba::spec::source::{self, Source};

mod env;

pyo3::create_exception!(_ameoba, Error, PyException, "Every error ameoba raises.");
pyo3::create_exception!(
    _ameoba,
    SceneError,
    Error,
    "A scene, robot or value that cannot be used."
);
pyo3::create_exception!(_ameoba, MapError, SceneError, "An occupancy map that cannot be read.");
pyo3::create_exception!(_ameoba, SimulationError, Error, "A simulation that could not go on.");

/// The exception for a bad input, with the text the command line prints.
pub(crate) fn input_error(e: &InputError) -> PyErr {
    let text = e.to_string();
    let is_map = match e {
        InputError::Field { field, .. } => field.starts_with("corridor.map"),
        InputError::Io { path, .. } => {
            matches!(
                path.extension().and_then(|x| x.to_str()),
                Some("yaml" | "yml" | "pgm" | "png" | "bmp")
            )
        }
        _ => false,
    };
    if is_map {
        MapError::new_err(text)
    } else {
        SceneError::new_err(text)
    }
}

/// The text of a panic's payload.
fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `f` without the GIL, a panic in it turned into `ameoba.Error` (the interpreter
/// lives on): for calls that take milliseconds at most.
pub(crate) fn guarded<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)))
        .map_err(|p| Error::new_err(format!("internal error (please report it): {}", panic_text(&*p))))
}

/// Runs `f` on a worker thread without the GIL while this thread checks Python's signals
/// every 50 ms: Ctrl-C (KeyboardInterrupt) asks every simulation to stop at its next step
/// boundary, waits for `f` to return and raises KeyboardInterrupt. A panic in `f` becomes
/// `ameoba.Error`.
pub(crate) fn interruptible<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    let (tx, rx) = std::sync::mpsc::channel();
    let (out, interrupted) = py.detach(move || {
        let mut interrupted = None;
        let out = std::thread::scope(|s| {
            s.spawn(move || {
                let _ = tx.send(std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
            });
            loop {
                match rx.recv_timeout(std::time::Duration::from_millis(50)) {
                    Ok(r) => break r,
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                        if interrupted.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                ameoba::interrupt::request();
                                interrupted = Some(e);
                            }
                        }
                    }
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                        break Err(
                            Box::new("the worker thread ended without a result") as Box<dyn std::any::Any + Send>
                        );
                    }
                }
            }
        });
        (out, interrupted)
    });
    if let Some(e) = interrupted {
        ameoba::interrupt::clear();
        return Err(e);
    }
    out.map_err(|p| Error::new_err(format!("internal error (please report it): {}", panic_text(&*p))))
}

/// A scene: its text, where it came from, and the `set` overrides applied to it.
#[pyclass(module = "ameoba._ameoba", frozen)]
#[derive(Clone)]
struct Scene {
    source: Source,
}

#[pymethods]
impl Scene {
    /// Reads a scene file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let (_, source) = source::load(&path, &[]).map_err(|e| input_error(&e))?;
        Ok(Self { source })
    }

    /// A scene from TOML text; `name` stands for its file in messages, and relative paths
    /// in it (a robot file, a map) are read from the current directory.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<scene>"))]
    fn from_toml(text: &str, name: &str) -> PyResult<Self> {
        let source = Source::inline(name, text);
        source::parse(&source).map_err(|e| input_error(&e))?;
        Ok(Self { source })
    }

    /// A copy with `path = value` set, exactly as `--set path=value` does; raises the
    /// error `--set` prints.
    fn set(&self, path: &str, value: &str) -> PyResult<Self> {
        let mut source = self.source.clone();
        let pair = source::parse_overrides(&[format!("{path}={value}")]).map_err(|e| input_error(&e))?;
        source.overrides.extend(pair);
        // Parsed at once (the path and the value's type); the ranges are checked when the
        // scene compiles with every set applied, as the command line checks its --set
        // flags together (a duration and a fit window set one after the other).
        source::parse(&source).map_err(|e| input_error(&e))?;
        Ok(Self { source })
    }

    /// The scene, overrides applied, as TOML (angles in radians).
    fn to_toml(&self) -> PyResult<String> {
        let spec = source::parse(&self.source).map_err(|e| input_error(&e))?;
        source::to_toml(&spec).map_err(SceneError::new_err)
    }

    /// The `set` overrides, as `path=value`, in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.source.overrides.iter().map(|(p, v)| format!("{p}={v}")).collect()
    }

    /// The file it was read from (or the name given).
    #[getter]
    fn path(&self) -> PathBuf {
        self.source.path.clone()
    }

    /// Compiles and simulates the scene, without the GIL (Ctrl-C stops it), recording it
    /// to `rrd` when given as `ameoba run --rrd` does. Returns (summary JSON, the
    /// trajectory's columns).
    #[pyo3(signature = (rrd = None, log_hz = 50.0))]
    fn _run<'py>(&self, py: Python<'py>, rrd: Option<PathBuf>, log_hz: f64) -> PyResult<(String, Bound<'py, PyDict>)> {
        let source = self.source.clone();
        let out = interruptible(py, move || -> Result<_, InputError> {
            let spec = source::parse(&source)?;
            let model = ameoba::model::compile(&spec, &source)?;
            let mut recorder = match rrd {
                Some(path) => Some(ameoba::output::record::Recorder::start(
                    &model,
                    &RecordOptions {
                        rate_hz: log_hz,
                        ..RecordOptions::file(path)
                    },
                )?),
                None => None,
            };
            let mut tap = LedgerTap {
                every: model.sim.record_every,
                last_step: model.sim.steps,
                rows: vec![ameoba::sim::Ledger::default()],
                latest: None,
                recorder: recorder.as_mut(),
            };
            let o = ameoba::run::run_model_with(model, &mut tap);
            let mut ledgers = tap.rows;
            if ledgers.len() < o.run.samples.len() {
                ledgers.extend(tap.latest);
            }
            if let Some(r) = recorder {
                r.finish(o.fault.as_ref())?;
            }
            Ok((o, ledgers))
        })?;
        let (o, ledgers) = out.map_err(|e| input_error(&e))?;
        if let Some(f) = &o.fault {
            if f.kind == ameoba::error::FaultKind::Interrupted {
                return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(f.to_string()));
            }
        }
        let summary = serde_json::to_string(&o.summary).map_err(|e| Error::new_err(e.to_string()))?;
        let cols = PyDict::new(py);
        let s = &o.run.samples;
        let col = |f: &dyn Fn(&ameoba::sim::Sample) -> f64| s.iter().map(f).collect::<Vec<f64>>();
        cols.set_item("t_s", col(&|x| x.time_s).into_pyarray(py))?;
        cols.set_item("beta_rad", col(&|x| x.beta_rad).into_pyarray(py))?;
        cols.set_item("beta_command_rad", col(&|x| x.command.beta_rad).into_pyarray(py))?;
        for (i, name) in ["module1", "module2", "link"].iter().enumerate() {
            cols.set_item(format!("{name}_x_m"), col(&|x| x.bodies[i].pos.x).into_pyarray(py))?;
            cols.set_item(format!("{name}_y_m"), col(&|x| x.bodies[i].pos.y).into_pyarray(py))?;
            cols.set_item(
                format!("{name}_angle_rad"),
                col(&|x| x.bodies[i].angle_rad).into_pyarray(py),
            )?;
            cols.set_item(format!("{name}_vx_m_s"), col(&|x| x.bodies[i].vel.x).into_pyarray(py))?;
            cols.set_item(format!("{name}_vy_m_s"), col(&|x| x.bodies[i].vel.y).into_pyarray(py))?;
            cols.set_item(
                format!("{name}_omega_rad_s"),
                col(&|x| x.bodies[i].omega_rad_s).into_pyarray(py),
            )?;
        }
        cols.set_item("v1t_m_s", col(&|x| x.command.v1t_m_s).into_pyarray(py))?;
        cols.set_item("v2t_m_s", col(&|x| x.command.v2t_m_s).into_pyarray(py))?;
        // The energy ledger at each sample (cumulative, J): each dissipating element and
        // each source.
        if ledgers.len() == s.len() {
            let eta = o.model.robot.drive.efficiency;
            let lcol = |f: &dyn Fn(&ameoba::sim::Ledger) -> f64| ledgers.iter().map(f).collect::<Vec<f64>>();
            cols.set_item("slip_j", lcol(&|l| l.slip_j).into_pyarray(py))?;
            cols.set_item("track_resistance_j", lcol(&|l| l.track_resistance_j).into_pyarray(py))?;
            cols.set_item("link_resistance_j", lcol(&|l| l.link_resistance_j).into_pyarray(py))?;
            cols.set_item("internal_loss_j", lcol(&|l| l.internal_loss_j).into_pyarray(py))?;
            cols.set_item(
                "contact_work_j",
                lcol(&|l| l.contact_normal_work_j + l.contact_friction_work_j).into_pyarray(py),
            )?;
            cols.set_item("track1_work_j", lcol(&|l| l.track_work_j[0]).into_pyarray(py))?;
            cols.set_item("track2_work_j", lcol(&|l| l.track_work_j[1]).into_pyarray(py))?;
            cols.set_item(
                "joint_work_j",
                lcol(&|l| l.joint_work_j[0] + l.joint_work_j[1]).into_pyarray(py),
            )?;
            cols.set_item("kinetic_j", lcol(&|l| l.kinetic_j).into_pyarray(py))?;
            cols.set_item("electrical_j", lcol(&|l| l.electrical_j(eta)).into_pyarray(py))?;
        }
        Ok((summary, cols))
    }

    fn __repr__(&self) -> String {
        format!("Scene({:?})", self.source.path.display().to_string())
    }
}

/// Keeps the ledger at every recorded sample (the steps the run's trajectory keeps) and
/// passes each step on to a recorder.
struct LedgerTap<'a> {
    every: u64,
    last_step: u64,
    rows: Vec<ameoba::sim::Ledger>,
    latest: Option<ameoba::sim::Ledger>,
    recorder: Option<&'a mut ameoba::output::record::Recorder>,
}

impl ameoba::sim::Observer for LedgerTap<'_> {
    fn start(&mut self, sim: &ameoba::sim::Simulation) {
        self.rows[0] = *sim.ledger();
        if let Some(r) = self.recorder.as_deref_mut() {
            r.start(sim);
        }
    }
    fn step(&mut self, sim: &ameoba::sim::Simulation, info: &ameoba::sim::StepInfo) {
        if info.step % self.every == 0 || info.step == self.last_step {
            self.rows.push(info.ledger);
            self.latest = None;
        } else {
            self.latest = Some(info.ledger);
        }
        if let Some(r) = self.recorder.as_deref_mut() {
            r.step(sim, info);
        }
    }
    fn phase(&mut self, time_s: f64, name: &str) {
        if let Some(r) = self.recorder.as_deref_mut() {
            r.phase(time_s, name);
        }
    }
}

/// The entity paths of an `.rrd` recording with their row counts (static entities
/// count 0 rows), read back with rerun's decoder.
#[pyfunction]
fn read_rrd(py: Python<'_>, path: PathBuf) -> PyResult<std::collections::BTreeMap<String, usize>> {
    let out = guarded(py, move || -> Result<_, String> {
        use ameoba::output::rr::external::re_log_encoding::DecoderApp;
        use ameoba::output::rr::external::re_log_types::{LogMsg, StoreKind};
        let f = std::fs::File::open(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let decoder = DecoderApp::decode_eager(std::io::BufReader::new(f))
            .map_err(|e| format!("{}: not a recording: {e}", path.display()))?;
        let mut rows = std::collections::BTreeMap::new();
        for msg in decoder {
            let msg = msg.map_err(|e| format!("{}: a message does not decode: {e}", path.display()))?;
            if let LogMsg::ArrowMsg(store, arrow) = msg {
                if store.kind() == StoreKind::Recording {
                    let chunk = ameoba::output::rr::log::Chunk::from_arrow_msg(&arrow)
                        .map_err(|e| format!("{}: a chunk does not decode: {e}", path.display()))?;
                    let n = if chunk.is_static() { 0 } else { chunk.num_rows() };
                    *rows.entry(chunk.entity_path().to_string()).or_insert(0) += n;
                }
            }
        }
        Ok(rows)
    })?;
    out.map_err(Error::new_err)
}

/// What the command line prints with `--json` (or writes with `--json FILE`) for `args`
/// (the words after `ameoba`), computed in this process: `optimize`, `steady`, `check`.
#[pyfunction]
fn _cli_json(py: Python<'_>, args: Vec<String>) -> PyResult<String> {
    let out = interruptible(py, move || ameoba::cli::json_of(&args))?;
    match out {
        Ok(v) => serde_json::to_string(&v).map_err(|e| Error::new_err(e.to_string())),
        Err(ameoba::error::Error::Input(e)) => Err(input_error(&e)),
        Err(ameoba::error::Error::Sim(e)) if e.kind == ameoba::error::FaultKind::Interrupted => {
            Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(e.to_string()))
        }
        Err(ameoba::error::Error::Interrupted(m)) => Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(m)),
        Err(e) => Err(SimulationError::new_err(e.to_string())),
    }
}

/// A Python value as a `--set` value, as a sweep file's TOML value is written.
fn set_value(v: &Bound<'_, PyAny>) -> PyResult<String> {
    use pyo3::types::{PyBool, PyFloat, PyInt, PyString};
    let t = if v.is_instance_of::<PyBool>() {
        toml::Value::Boolean(v.extract()?)
    } else if v.is_instance_of::<PyInt>() {
        toml::Value::Integer(v.extract()?)
    } else if v.is_instance_of::<PyFloat>() || v.hasattr("__float__")? && !v.is_instance_of::<PyString>() {
        toml::Value::Float(v.extract()?)
    } else if v.is_instance_of::<PyString>() {
        toml::Value::String(v.extract()?)
    } else {
        return Err(SceneError::new_err(format!(
            "sweep: value {}: allowed a number, a bool or a string (e.g. \"pi/2\")",
            v.repr()?
        )));
    };
    Ok(ameoba::spec::sweep::set_value(&t))
}

/// Runs the grid of `axes` ((field, values) pairs, the first slowest) over `scene` on
/// `threads` threads (None: every core); returns the header and the rows' fields as the
/// CSV of `ameoba sweep` holds them, and the CSV text.
#[pyfunction]
#[pyo3(signature = (scene, axes, metrics, threads = None))]
#[allow(clippy::type_complexity)]
fn _sweep(
    py: Python<'_>,
    scene: &Scene,
    axes: Vec<(String, Vec<Bound<'_, PyAny>>)>,
    metrics: Vec<String>,
    threads: Option<usize>,
) -> PyResult<(Vec<String>, Vec<Vec<String>>, String)> {
    let axes = axes
        .into_iter()
        .map(|(f, vs)| Ok((f, vs.iter().map(set_value).collect::<PyResult<Vec<_>>>()?)))
        .collect::<PyResult<Vec<_>>>()?;
    if threads == Some(0) {
        return Err(SceneError::new_err(
            "sweep: threads 0: allowed 1 or more, or None for every core",
        ));
    }
    let stem = scene
        .source
        .path
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
    let sweep =
        ameoba::spec::sweep::Sweep::in_code(&stem, scene.source.clone(), axes, metrics).map_err(|e| input_error(&e))?;
    let out = interruptible(py, move || -> Result<_, InputError> {
        sweep.check_metrics()?;
        let run = || sweep.run((0, 1), &|| {});
        let rows = match threads {
            None => run(),
            Some(n) => ameoba::batch::par::thread_pool(Some(n))?.install(run),
        };
        Ok((sweep, rows))
    })?;
    let (sweep, rows) = out.map_err(|e| input_error(&e))?;
    if rows.iter().any(|r| r.interrupted) {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err("sweep interrupted"));
    }
    let text = ameoba::batch::csv::csv_text(&sweep, &rows);
    let mut header = vec!["run".to_owned()];
    header.extend(sweep.fields.iter().cloned());
    header.extend(["status".to_owned(), "error".to_owned()]);
    header.extend(sweep.metrics.iter().cloned());
    let cells = rows
        .iter()
        .map(|r| {
            let mut f = vec![r.index.to_string()];
            f.extend(r.values.iter().map(|v| ameoba::spec::sweep::display_value(v)));
            f.push(r.status.as_str().into());
            f.push(r.error.clone());
            f.extend(r.metrics.iter().cloned());
            f
        })
        .collect();
    Ok((header, cells, text))
}

#[pymodule]
fn _ameoba(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Scene>()?;
    m.add_class::<env::Env>()?;
    m.add_class::<env::VecEnv>()?;
    m.add_function(wrap_pyfunction!(_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(read_rrd, m)?)?;
    m.add_function(wrap_pyfunction!(_cli_json, m)?)?;
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("MapError", py.get_type::<MapError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    Ok(())
}
