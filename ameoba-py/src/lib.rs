//! Python bindings of ameoba: scenes, runs and their trajectories as numpy arrays. The
//! Python package (`python/ameoba/`) wraps this module; the core crate knows nothing of
//! Python.

use std::path::PathBuf;

use numpy::IntoPyArray;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use ameoba::error::InputError;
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
        source::parse(&source).map_err(|e| input_error(&e))?;
        Ok(Self { source })
    }

    /// The scene, overrides applied, as TOML (angles in radians).
    fn to_toml(&self) -> PyResult<String> {
        let spec = source::parse(&self.source).map_err(|e| input_error(&e))?;
        source::to_toml(&spec).map_err(SceneError::new_err)
    }

    /// The file it was read from (or the name given).
    #[getter]
    fn path(&self) -> PathBuf {
        self.source.path.clone()
    }

    /// Compiles and simulates the scene, without the GIL. Returns (summary JSON, the
    /// trajectory's columns).
    fn _run<'py>(&self, py: Python<'py>) -> PyResult<(String, Bound<'py, PyDict>)> {
        let source = self.source.clone();
        let out = interruptible(py, move || -> Result<_, InputError> {
            let spec = source::parse(&source)?;
            let model = ameoba::model::compile(&spec, &source)?;
            Ok(ameoba::run::run_model(model))
        })?;
        let o = out.map_err(|e| input_error(&e))?;
        let summary = serde_json::to_string(&o.summary).map_err(|e| Error::new_err(e.to_string()))?;
        let cols = PyDict::new(py);
        let s = &o.run.samples;
        let col = |f: &dyn Fn(&ameoba::sim::Sample) -> f64| s.iter().map(f).collect::<Vec<f64>>();
        cols.set_item("t_s", col(&|x| x.time_s).into_pyarray(py))?;
        cols.set_item("beta_rad", col(&|x| x.beta_rad).into_pyarray(py))?;
        for (i, name) in ["module1", "module2", "link"].iter().enumerate() {
            cols.set_item(format!("{name}_x_m"), col(&|x| x.bodies[i].pos.x).into_pyarray(py))?;
            cols.set_item(format!("{name}_y_m"), col(&|x| x.bodies[i].pos.y).into_pyarray(py))?;
            cols.set_item(
                format!("{name}_angle_rad"),
                col(&|x| x.bodies[i].angle_rad).into_pyarray(py),
            )?;
        }
        cols.set_item("v1t_m_s", col(&|x| x.command.v1t_m_s).into_pyarray(py))?;
        cols.set_item("v2t_m_s", col(&|x| x.command.v2t_m_s).into_pyarray(py))?;
        Ok((summary, cols))
    }

    fn __repr__(&self) -> String {
        format!("Scene({:?})", self.source.path.display().to_string())
    }
}

#[pymodule]
fn _ameoba(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Scene>()?;
    m.add_class::<env::Env>()?;
    m.add_class::<env::VecEnv>()?;
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("MapError", py.get_type::<MapError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    Ok(())
}
