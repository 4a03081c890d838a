//! The one run entry: a compiled model simulated to its end (or its first fault) and
//! summarised, with an optional observer (a recorder) watching every step. Every command,
//! sweep and analysis runs scenes through here.

use std::path::Path;

use crate::error::{InputError, SimError};
use crate::measure::summary::Summary;
use crate::model::Model;
use crate::sim::{NoObserver, Observer, Run};

/// Result of running a scene: the model, the (possibly partial) run and its summary.
pub struct Outcome {
    /// The compiled scene.
    pub model: Model,
    /// The run.
    pub run: Run,
    /// Its summary.
    pub summary: Summary,
    /// The simulation fault that ended it early, if any.
    pub fault: Option<SimError>,
}

/// Loads, compiles and runs a scene file.
pub fn run_scene(path: &Path, overrides: &[String]) -> Result<Outcome, InputError> {
    let model = crate::model::load(path, overrides)?;
    Ok(run_model(model))
}

/// Runs a compiled model.
pub fn run_model(model: Model) -> Outcome {
    run_model_with(model, &mut NoObserver)
}

/// Runs a compiled model with an observer (e.g. a recorder) watching every step.
pub fn run_model_with(model: Model, observer: &mut dyn Observer) -> Outcome {
    run_model_until(model, observer, None)
}

/// [`run_model_with`], stopped at the first step boundary after `timeout_s` seconds of
/// wall time (a [`crate::error::FaultKind::TimedOut`] fault), if given.
pub fn run_model_until(model: Model, observer: &mut dyn Observer, timeout_s: Option<f64>) -> Outcome {
    let deadline = timeout_s.map(|t| {
        (
            std::time::Instant::now() + std::time::Duration::from_secs_f64(t.max(0.0)),
            t,
        )
    });
    let (run, fault) = match crate::sim::run_until(&model, observer, deadline) {
        Ok(run) => (run, None),
        Err((e, run)) => (run, Some(e)),
    };
    let summary = Summary::new(&model, &run, fault.as_ref());
    Outcome {
        model,
        run,
        summary,
        fault,
    }
}
