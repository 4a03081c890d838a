//! The learning environment and its vector form, for `ameoba.gym`.

use std::sync::Mutex;

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use ameoba::analysis::env::{self as core, EnvConfig, StepReport};
use ameoba::output::record::{RecordOptions, Sink};
use ameoba::spec::scene::RobotSpec;

use crate::{guarded, input_error};

/// The settings from keyword arguments (`None`: the default).
fn config(kw: Option<&Bound<'_, PyDict>>) -> PyResult<EnvConfig> {
    let mut c = EnvConfig::default();
    let Some(kw) = kw else { return Ok(c) };
    for (k, v) in kw.iter() {
        let key: String = k.extract()?;
        let f = |v: &Bound<'_, PyAny>| v.extract::<f64>();
        match key.as_str() {
            "robot" => {
                let r: String = v.extract()?;
                let names: Vec<&str> = ameoba::data::robot::PRESETS.iter().map(|(n, _)| *n).collect();
                c.robot = if names.contains(&r.as_str()) {
                    RobotSpec::preset(&r)
                } else {
                    RobotSpec {
                        file: Some(std::path::absolute(&r).map(|p| p.display().to_string()).unwrap_or(r)),
                        ..RobotSpec::default()
                    }
                };
            }
            "rays" => c.rays = v.extract()?,
            "ray_range_m" => c.ray_range_m = f(&v)?,
            "control_period_s" => c.control_period_s = f(&v)?,
            "time_limit_s" => c.time_limit_s = f(&v)?,
            "max_belt_m_s" => c.max_belt_m_s = f(&v)?,
            "energy_weight_per_j" => c.energy_weight_per_j = f(&v)?,
            "contact_penalty" => c.contact_penalty = f(&v)?,
            "wedged_after_s" => c.wedged_after_s = f(&v)?,
            "exit_margin_m" => c.exit_margin_m = f(&v)?,
            "expert" => c.expert = v.extract()?,
            "expert_quick" => c.expert_quick = v.extract()?,
            "corners" => c.corridors.corners = v.extract()?,
            "width_m" => c.corridors.width_m = v.extract()?,
            "turn_rad" => c.corridors.turn_rad = v.extract()?,
            "length_m" => c.corridors.length_m = v.extract()?,
            "first_length_m" => c.corridors.first_length_m = f(&v)?,
            other => {
                return Err(crate::SceneError::new_err(format!(
                    "environment settings: unknown setting `{other}`; allowed: robot, rays, ray_range_m, control_period_s, time_limit_s, max_belt_m_s, energy_weight_per_j, contact_penalty, wedged_after_s, exit_margin_m, expert, expert_quick, corners, width_m, turn_rad, length_m, first_length_m"
                )));
            }
        }
    }
    Ok(c)
}

fn report_dict<'py>(py: Python<'py>, r: &StepReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("success", r.success)?;
    d.set_item("wedged", r.wedged)?;
    d.set_item("fault", r.fault.clone())?;
    d.set_item("progress_m", r.progress_m)?;
    d.set_item("length_m", r.length_m)?;
    d.set_item("time_s", r.time_s)?;
    d.set_item("electrical_j", r.electrical_j)?;
    let l = &r.ledger;
    d.set_item("track_work_j", l.track_work_j[0] + l.track_work_j[1])?;
    d.set_item("joint_work_j", l.joint_work_j[0] + l.joint_work_j[1])?;
    d.set_item("slip_j", l.slip_j)?;
    d.set_item("track_resistance_j", l.track_resistance_j)?;
    d.set_item("link_resistance_j", l.link_resistance_j)?;
    d.set_item("internal_loss_j", l.internal_loss_j)?;
    d.set_item("kinetic_j", l.kinetic_j)?;
    d.set_item("contact", r.contact)?;
    d.set_item("contacts", r.contacts)?;
    d.set_item("min_clearance_m", r.min_clearance_m)?;
    Ok(d)
}

/// One robot in a corridor per episode.
#[pyclass(module = "ameoba._ameoba")]
pub struct Env {
    inner: Mutex<core::Env>,
}

fn lock(m: &Mutex<core::Env>) -> std::sync::MutexGuard<'_, core::Env> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

fn sink_of(target: &str) -> Sink {
    match target {
        "spawn" => Sink::Spawn,
        t if t.starts_with("rerun+http://") || t.starts_with("rerun://") => Sink::Connect(t.to_owned()),
        t => Sink::File(t.into()),
    }
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (**kw))]
    fn new(kw: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let cfg = config(kw)?;
        let env = core::Env::new(cfg).map_err(|e| input_error(&e))?;
        Ok(Self { inner: Mutex::new(env) })
    }

    /// (low, high) bounds of the observation.
    fn obs_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let (lo, hi) = core::obs_bounds(lock(&self.inner).config());
        (lo.into_pyarray(py), hi.into_pyarray(py))
    }

    /// Names of the observation's entries.
    fn obs_names(&self) -> Vec<String> {
        let n = lock(&self.inner).config().rays;
        core::OBS_NAMES
            .iter()
            .map(|s| (*s).to_owned())
            .chain((0..n).map(|j| format!("ray_{j}_m")))
            .collect()
    }

    /// Simulation steps per agent step, and the simulation step (s).
    fn timing(&self) -> (u64, f64) {
        let e = lock(&self.inner);
        (e.substeps(), e.config().control_period_s / e.substeps() as f64)
    }

    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let out = guarded(py, || lock(&self.inner).reset(seed))?;
        let (obs, r) = out.map_err(|e| input_error(&e))?;
        Ok((obs.into_pyarray(py), report_dict(py, &r)?))
    }

    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool, Bound<'py, PyDict>)> {
        let a = action.as_slice()?;
        if a.len() != 3 {
            return Err(crate::SceneError::new_err(format!(
                "environment step: field `action`: {} values, expected 3",
                a.len()
            )));
        }
        let a = [a[0], a[1], a[2]];
        let out = guarded(py, || lock(&self.inner).step(a))?;
        let s = out.map_err(|e| input_error(&e))?;
        Ok((
            s.obs.into_pyarray(py),
            s.reward,
            s.terminated,
            s.truncated,
            report_dict(py, &s.report)?,
        ))
    }

    /// A top-down RGB picture, `(height, width, 3)` bytes.
    fn render_rgb<'py>(&self, py: Python<'py>, width: usize, height: usize) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let e = lock(&self.inner);
        let Some((walls, rects)) = e.scene_now() else {
            return Err(crate::Error::new_err("render: no episode yet; call reset first"));
        };
        let img = core::render::draw(&walls, &rects, width.clamp(16, 4096), height.clamp(16, 4096));
        let arr = numpy::ndarray::Array3::from_shape_vec((img.height, img.width, 3), img.rgb)
            .map_err(|e| crate::Error::new_err(e.to_string()))?;
        Ok(arr.into_pyarray(py))
    }

    /// Record the next episode to `target`: an `.rrd` path, `spawn` (a new viewer) or a
    /// viewer's `rerun+http://` address; `None` stops recording.
    #[pyo3(signature = (target, rate_hz = 50.0))]
    fn record_next(&self, target: Option<&str>, rate_hz: f64) {
        lock(&self.inner).record_next(target.map(|t| RecordOptions {
            sink: sink_of(t),
            rate_hz,
            ..RecordOptions::file("")
        }));
    }

    fn close(&self) -> PyResult<()> {
        lock(&self.inner).close().map_err(|e| input_error(&e))
    }
}

/// Many robots stepped together in parallel, without the GIL.
#[pyclass(module = "ameoba._ameoba")]
pub struct VecEnv {
    inner: Mutex<core::vector::VecEnv>,
}

type Batch<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyDict>,
);

fn batch<'py>(py: Python<'py>, b: core::vector::Batch, obs_len: usize) -> PyResult<Batch<'py>> {
    let n = b.reward.len();
    let obs = numpy::ndarray::Array2::from_shape_vec((n, obs_len), b.obs)
        .map_err(|e| crate::Error::new_err(e.to_string()))?;
    let info = PyDict::new(py);
    let col = |f: &dyn Fn(&StepReport) -> f64| b.reports.iter().map(f).collect::<Vec<f64>>();
    let flag = |f: &dyn Fn(&StepReport) -> bool| b.reports.iter().map(f).collect::<Vec<bool>>();
    let all = vec![true; n];
    for (k, v) in [
        ("success", flag(&|r| r.success)),
        ("wedged", flag(&|r| r.wedged)),
        ("contact", flag(&|r| r.contact)),
        ("faulted", flag(&|r| r.fault.is_some())),
    ] {
        info.set_item(k, v.into_pyarray(py))?;
        info.set_item(format!("_{k}"), all.clone().into_pyarray(py))?;
    }
    for (k, v) in [
        ("progress_m", col(&|r| r.progress_m)),
        ("length_m", col(&|r| r.length_m)),
        ("time_s", col(&|r| r.time_s)),
        ("electrical_j", col(&|r| r.electrical_j)),
        ("slip_j", col(&|r| r.ledger.slip_j)),
        ("contacts", col(&|r| r.contacts as f64)),
        ("min_clearance_m", col(&|r| r.min_clearance_m)),
    ] {
        info.set_item(k, v.into_pyarray(py))?;
        info.set_item(format!("_{k}"), all.clone().into_pyarray(py))?;
    }
    Ok((
        obs.into_pyarray(py),
        b.reward.into_pyarray(py),
        b.terminated.into_pyarray(py),
        b.truncated.into_pyarray(py),
        info,
    ))
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (num_envs, threads = 0, **kw))]
    fn new(num_envs: usize, threads: usize, kw: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let cfg = config(kw)?;
        let v = core::vector::VecEnv::new(cfg, num_envs, threads).map_err(|e| input_error(&e))?;
        Ok(Self { inner: Mutex::new(v) })
    }

    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<Batch<'py>> {
        let out = guarded(py, || {
            let mut v = self.inner.lock().unwrap_or_else(|p| p.into_inner());
            let len = v.obs_len();
            v.reset(seed).map(|b| (b, len))
        })?;
        let (b, len) = out.map_err(|e| input_error(&e))?;
        batch(py, b, len)
    }

    /// Resets environment i with `seeds[i]`.
    fn reset_each<'py>(&self, py: Python<'py>, seeds: Vec<u64>) -> PyResult<Batch<'py>> {
        let out = guarded(py, || {
            let mut v = self.inner.lock().unwrap_or_else(|p| p.into_inner());
            let len = v.obs_len();
            v.reset_each(&seeds).map(|b| (b, len))
        })?;
        let (b, len) = out.map_err(|e| input_error(&e))?;
        batch(py, b, len)
    }

    fn step<'py>(&self, py: Python<'py>, actions: PyReadonlyArray2<'py, f32>) -> PyResult<Batch<'py>> {
        let a = actions.as_slice()?.to_vec();
        let out = guarded(py, || {
            let mut v = self.inner.lock().unwrap_or_else(|p| p.into_inner());
            let len = v.obs_len();
            v.step(&a).map(|b| (b, len))
        })?;
        let (b, len) = out.map_err(|e| input_error(&e))?;
        batch(py, b, len)
    }

    /// A top-down RGB picture of environment `i`.
    fn render_rgb<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        width: usize,
        height: usize,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let v = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        let Some((walls, rects)) = v.envs().get(i).and_then(|e| e.scene_now()) else {
            return Err(crate::Error::new_err("render: no such environment, or no episode yet"));
        };
        let img = core::render::draw(&walls, &rects, width.clamp(16, 4096), height.clamp(16, 4096));
        let arr = numpy::ndarray::Array3::from_shape_vec((img.height, img.width, 3), img.rgb)
            .map_err(|e| crate::Error::new_err(e.to_string()))?;
        Ok(arr.into_pyarray(py))
    }

    fn close(&self) -> PyResult<()> {
        let mut v = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        v.close().map_err(|e| input_error(&e))
    }
}
