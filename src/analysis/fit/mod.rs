//! Ground parameters fitted to measured steady turns (`ameoba calibrate --measured`):
//! Levenberg-Marquardt on the logarithms of the chosen parameters, each residual the
//! relative error of a simulated steady radius (the rapier world, as `ameoba run` runs
//! it, 16 s fitted over 6-16 s) against a measured one. The Jacobian is taken by forward
//! differences, every simulation of an iteration in parallel. The standard errors and
//! correlations come from the Jacobian at the optimum; beside each fitted radius the
//! independent steady-state solver's (docs/MODEL.md section 5) at the fitted parameters.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use crate::analysis::scenes::calibration_scene;
use crate::error::InputError;
use crate::model::compile_generated;
use crate::spec::measured::MeasuredTurn;
use crate::spec::scene::{GroundSpec, RobotSpec};

/// The ground fields a fit may choose, with the range it keeps them in.
pub const FITTABLE: &[(&str, f64, f64)] = &[
    ("mu_x", 1e-3, 5.0),
    ("mu_y", 1e-3, 5.0),
    ("mu_d", 1e-3, 5.0),
    ("k", 1e-2, 100.0),
    ("mu_r", 1e-3, 5.0),
    ("link_mu_y", 1e-3, 5.0),
];

/// What to fit.
#[derive(Clone, Debug)]
pub struct Request {
    /// The robot.
    pub robot: RobotSpec,
    /// The ground the fit starts from (its model and every field not fitted).
    pub ground: GroundSpec,
    /// The fields to fit, names of `FITTABLE`.
    pub params: Vec<String>,
    /// The measured turns.
    pub measured: Vec<MeasuredTurn>,
    /// The belt speed of a turn whose row gives none (m/s).
    pub v_t_m_s: f64,
}

/// One measured turn beside the fit.
#[derive(Clone, Debug)]
pub struct Row {
    /// The configuration angle (rad).
    pub beta_rad: f64,
    /// The belt speeds (m/s).
    pub v1t_m_s: f64,
    /// The belt speeds (m/s).
    pub v2t_m_s: f64,
    /// Measured radius (m).
    pub measured_m: f64,
    /// Simulated radius at the starting parameters (m).
    pub start_m: f64,
    /// Simulated radius at the fitted parameters (m).
    pub fitted_m: f64,
    /// The steady-state solver's radius at the fitted parameters (m), when it converges.
    pub solver_m: Option<f64>,
}

/// The fit.
#[derive(Clone, Debug)]
pub struct Fit {
    /// The fitted fields, in the request's order.
    pub names: Vec<String>,
    /// Their starting values.
    pub start: Vec<f64>,
    /// Their fitted values.
    pub values: Vec<f64>,
    /// Their standard errors (from the residuals' scatter; none with as many parameters
    /// as turns).
    pub std_err: Vec<Option<f64>>,
    /// The correlation matrix of the fitted values (row-major, names' order).
    pub correlation: Vec<Vec<f64>>,
    /// RMS relative radius error at the start and at the fit.
    pub rms_start: f64,
    /// RMS relative radius error at the fit.
    pub rms_fit: f64,
    /// The turns.
    pub rows: Vec<Row>,
    /// Levenberg-Marquardt iterations, and simulations run.
    pub iterations: usize,
    /// Simulations run.
    pub simulations: usize,
    /// The ground table with the fitted values.
    pub ground: GroundSpec,
}

fn set(g: &mut GroundSpec, name: &str, v: f64) {
    match name {
        "mu_x" => g.mu_x = Some(v),
        "mu_y" => g.mu_y = Some(v),
        "mu_d" => g.mu_d = Some(v),
        "k" => g.k = Some(v),
        "mu_r" => g.mu_r = Some(v),
        "link_mu_y" => g.link_mu_y = Some(v),
        _ => unreachable!("checked against FITTABLE"),
    }
}

fn get(g: &crate::data::ground::GroundParams, name: &str) -> f64 {
    match name {
        "mu_x" => g.mu_x,
        "mu_y" => g.mu_y,
        "mu_d" => g.mu_d,
        "k" => g.k,
        "mu_r" => g.mu_r,
        "link_mu_y" => g.link_mu_y,
        _ => unreachable!("checked against FITTABLE"),
    }
}

impl Request {
    fn speeds(&self, t: &MeasuredTurn) -> (f64, f64) {
        (t.v1t_m_s.unwrap_or(self.v_t_m_s), t.v2t_m_s.unwrap_or(self.v_t_m_s))
    }

    fn model(&self, ground: &GroundSpec, t: &MeasuredTurn) -> Result<crate::model::Model, InputError> {
        let (v1, v2) = self.speeds(t);
        let kind = ground.model.unwrap_or(crate::spec::scene::GroundKind::Patch);
        let mut spec = calibration_scene(&self.robot, kind, v1, t.beta_rad);
        spec.ground = ground.clone();
        spec.control.v_t_m_s = None;
        spec.control.v1t_m_s = Some(v1);
        spec.control.v2t_m_s = Some(v2);
        compile_generated("calibrate.toml", &spec, &[])
    }

    /// The simulated steady radius of every turn with the parameters `x` (logarithms).
    fn radii(&self, x: &[f64]) -> Result<Vec<f64>, InputError> {
        let mut g = self.ground.clone();
        for (n, v) in self.params.iter().zip(x) {
            set(&mut g, n, v.exp());
        }
        let models: Vec<_> = self
            .measured
            .iter()
            .map(|t| self.model(&g, t))
            .collect::<Result<_, _>>()?;
        models
            .into_par_iter()
            .zip(self.measured.par_iter())
            .map(|(m, t)| {
                let o = crate::run::run_model(m);
                o.summary
                    .turn
                    .as_ref()
                    .and_then(|s| s.metrics.radius_m)
                    .ok_or_else(|| InputError::Syntax {
                        path: "--measured".into(),
                        line: t.line,
                        col: 0,
                        message: format!(
                            "no steady turn simulated at beta = {:.4}pi with {}",
                            t.beta_rad / std::f64::consts::PI,
                            describe(&self.params, x)
                        ),
                    })
            })
            .collect()
    }
}

fn describe(names: &[String], x: &[f64]) -> String {
    names
        .iter()
        .zip(x)
        .map(|(n, v)| format!("{n} = {:.4}", v.exp()))
        .collect::<Vec<_>>()
        .join(", ")
}

fn residuals(r: &[f64], measured: &[MeasuredTurn]) -> DVector<f64> {
    DVector::from_iterator(r.len(), r.iter().zip(measured).map(|(s, t)| s / t.radius_m - 1.0))
}

/// Fits the request's parameters.
pub fn fit(req: &Request) -> Result<Fit, InputError> {
    let bad = |m: String| InputError::Cli {
        flag: "--fit".into(),
        message: m,
    };
    if req.params.is_empty() {
        return Err(bad("no parameter to fit".into()));
    }
    let mut bounds = Vec::new();
    for (i, n) in req.params.iter().enumerate() {
        let Some(&(_, lo, hi)) = FITTABLE.iter().find(|(k, ..)| k == n) else {
            let names: Vec<&str> = FITTABLE.iter().map(|(k, ..)| *k).collect();
            return Err(bad(format!("`{n}`: allowed {}", names.join(", "))));
        };
        if req.params[..i].contains(n) {
            return Err(bad(format!("`{n}` is named twice")));
        }
        bounds.push((lo.ln(), hi.ln()));
    }
    let (p, n) = (req.params.len(), req.measured.len());
    if n < p {
        return Err(bad(format!(
            "{p} parameters from {n} measured turns: at least as many turns as parameters"
        )));
    }
    // The starting values: the ground as compiled (defaults filled in).
    let base = req.model(&req.ground, &req.measured[0])?;
    let start: Vec<f64> = req.params.iter().map(|k| get(&base.ground, k)).collect();
    let mut x: Vec<f64> = start.iter().map(|v| v.ln()).collect();
    let clamp = |x: &mut Vec<f64>| {
        for (v, (lo, hi)) in x.iter_mut().zip(&bounds) {
            *v = v.clamp(*lo, *hi);
        }
    };
    let mut sims = 0;
    let r_start = req.radii(&x)?;
    sims += n;
    let mut r = r_start.clone();
    let mut e = residuals(&r, &req.measured);
    let mut cost = e.norm_squared();
    let mut lambda = 1e-2;
    // A 2% change of a parameter: large enough to rise above the steady fit's own
    // rounding, small enough to stay linear.
    let h = 0.02;
    let mut iterations = 0;
    let mut jac = DMatrix::<f64>::zeros(n, p);
    for _ in 0..20 {
        iterations += 1;
        // Forward differences: every perturbed parameter set in parallel.
        let columns: Vec<Result<Vec<f64>, InputError>> = (0..p)
            .into_par_iter()
            .map(|j| {
                let mut xj = x.clone();
                xj[j] += h;
                req.radii(&xj)
            })
            .collect();
        sims += n * p;
        for (j, c) in columns.into_iter().enumerate() {
            let ej = residuals(&c?, &req.measured);
            jac.set_column(j, &((ej - &e) / h));
        }
        let jtj = jac.transpose() * &jac;
        let g = jac.transpose() * &e;
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj.clone();
            for d in 0..p {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
            }
            let Some(step) = a.lu().solve(&(-&g)) else { break };
            // At most a factor e^0.5 per parameter and iteration: a step to the bounds on
            // a flat direction would leave the region where the turns are steady.
            let longest = step.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let shrink = if longest > 0.5 { 0.5 / longest } else { 1.0 };
            let mut xn: Vec<f64> = x.iter().zip(step.iter()).map(|(a, b)| a + shrink * b).collect();
            clamp(&mut xn);
            sims += n;
            // A step whose turns are not all steady is a worse step, not an error.
            let Ok(rn) = req.radii(&xn) else {
                lambda *= 4.0;
                continue;
            };
            let en = residuals(&rn, &req.measured);
            let cn = en.norm_squared();
            if cn < cost {
                let moved = xn.iter().zip(&x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                let gain = (cost - cn) / cost.max(1e-300);
                (x, r, e, cost) = (xn, rn, en, cn);
                lambda = (lambda / 3.0).max(1e-9);
                improved = gain > 1e-6 && moved > 1e-6;
                break;
            }
            lambda *= 4.0;
        }
        if !improved || cost < 1e-14 {
            break;
        }
    }
    // Uncertainty at the optimum (the last Jacobian, taken at or next to it).
    let dof = n.saturating_sub(p);
    let cov = (jac.transpose() * &jac).try_inverse();
    let s2 = if dof > 0 { cost / dof as f64 } else { f64::NAN };
    let values: Vec<f64> = x.iter().map(|v| v.exp()).collect();
    let std_err: Vec<Option<f64>> = (0..p)
        .map(|j| match (&cov, dof) {
            (Some(c), d) if d > 0 => Some(values[j] * (s2 * c[(j, j)]).sqrt()),
            _ => None,
        })
        .collect();
    let correlation = (0..p)
        .map(|i| {
            (0..p)
                .map(|j| match &cov {
                    Some(c) => c[(i, j)] / (c[(i, i)] * c[(j, j)]).sqrt(),
                    None => f64::NAN,
                })
                .collect()
        })
        .collect();
    let mut ground = req.ground.clone();
    for (k, v) in req.params.iter().zip(&values) {
        set(&mut ground, k, *v);
    }
    let rows = req
        .measured
        .iter()
        .zip(r_start.iter().zip(&r))
        .map(|(t, (s, f))| {
            let (v1, v2) = req.speeds(t);
            let solver_m = req.model(&ground, t).ok().and_then(|m| {
                let cmd = crate::analysis::steady::steady_command(&m).ok()?;
                crate::analysis::steady::solve(&m.robot, &m.ground, &cmd).ok()?.radius_m
            });
            Row {
                beta_rad: t.beta_rad,
                v1t_m_s: v1,
                v2t_m_s: v2,
                measured_m: t.radius_m,
                start_m: *s,
                fitted_m: *f,
                solver_m,
            }
        })
        .collect();
    let rms = |rr: &[f64]| (residuals(rr, &req.measured).norm_squared() / n as f64).sqrt();
    Ok(Fit {
        names: req.params.clone(),
        start,
        values,
        std_err,
        correlation,
        rms_start: rms(&r_start),
        rms_fit: rms(&r),
        rows,
        iterations,
        simulations: sims,
        ground,
    })
}
