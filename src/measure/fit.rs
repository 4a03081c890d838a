//! Measurements on a trajectory: least-squares circle fit and steady-turn metrics.

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::Serialize;

use crate::sim::Sample;

/// A fitted circle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CircleFit {
    /// Centre (m).
    pub center_m: [f64; 2],
    /// Radius (m).
    pub radius_m: f64,
    /// RMS of the geometric residuals `|p - c| - R` (m).
    pub rms_residual_m: f64,
}

/// Geometric least-squares circle through `points`: algebraic (Kasa) start, then
/// Gauss-Newton on the distances. `None` for fewer than 3 points or collinear ones.
pub fn fit_circle(points: &[Vector2<f64>]) -> Option<CircleFit> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let mean = points.iter().sum::<Vector2<f64>>() / n;
    // Kasa: minimise sum (u^2 + v^2 + D u + E v + F)^2 in centred coordinates.
    let mut ata = Matrix3::<f64>::zeros();
    let mut atb = Vector3::<f64>::zeros();
    for p in points {
        let q = p - mean;
        let row = Vector3::new(q.x, q.y, 1.0);
        ata += row * row.transpose();
        atb += row * -(q.norm_squared());
    }
    let sol = ata.lu().solve(&atb)?;
    let mut c = Vector2::new(-0.5 * sol.x, -0.5 * sol.y);
    let mut r = (c.norm_squared() - sol.z).max(0.0).sqrt();
    if !r.is_finite() || r <= 0.0 || r > 1e6 {
        return None;
    }
    // Gauss-Newton on r_i = |q_i - c| - R.
    for _ in 0..50 {
        let mut jtj = Matrix3::<f64>::zeros();
        let mut jtr = Vector3::<f64>::zeros();
        for p in points {
            let dq = (p - mean) - c;
            let dist = dq.norm();
            if dist == 0.0 {
                continue;
            }
            let jrow = Vector3::new(-dq.x / dist, -dq.y / dist, -1.0);
            let res = dist - r;
            jtj += jrow * jrow.transpose();
            jtr += jrow * res;
        }
        let Some(delta) = jtj.lu().solve(&(-jtr)) else {
            break;
        };
        c += Vector2::new(delta.x, delta.y);
        r += delta.z;
        if delta.norm() < 1e-13 * (1.0 + r) {
            break;
        }
    }
    let rms = (points.iter().map(|p| ((p - mean - c).norm() - r).powi(2)).sum::<f64>() / n).sqrt();
    let center = c + mean;
    (r.is_finite() && r > 0.0).then_some(CircleFit {
        center_m: [center.x, center.y],
        radius_m: r,
        rms_residual_m: rms,
    })
}

/// Unwraps a sequence of angles in (-pi, pi] into a continuous one.
pub fn unwrap_angles(angles: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for a in angles {
        match out.last() {
            None => out.push(a),
            Some(&prev) => {
                let mut d = a - prev;
                d -= std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
                out.push(prev + d);
            }
        }
    }
    out
}

/// Least-squares slope of `y` against `x`.
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    if sxx > 0.0 { sxy / sxx } else { 0.0 }
}

/// Steady-turn metrics of the link centre over a time window.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TurnMetrics {
    /// Fit window `[from, to]` (s).
    pub window_s: [f64; 2],
    /// Samples in the window.
    pub samples: usize,
    /// True when the heading changed by less than 0.01 rad over the window: no circle.
    pub straight: bool,
    /// Fitted radius (m), `None` when straight (the summary also withholds it from runs
    /// without a steady turn: see `measure::summary::TurnOut::not_steady`).
    pub radius_m: Option<f64>,
    /// Fitted centre (m).
    pub center_m: Option<[f64; 2]>,
    /// RMS residual of the circle fit (m), reported for every path a circle can be fitted to.
    pub fit_residual_m: Option<f64>,
    /// Distance between the centres fitted to the window's first and second halves (m):
    /// zero for a closed circle, large for a spiral; `None` unless each half turns by at
    /// least [`MIN_DRIFT_TURN_RAD`].
    pub center_drift_m: Option<f64>,
    /// Yaw rate of the link, least-squares slope of its unwrapped heading (rad/s;
    /// negative = clockwise).
    pub omega_rad_s: f64,
    /// Mean speed of the link centre (m/s).
    pub speed_m_s: f64,
    /// `speed / |omega|` (m), `None` when straight.
    pub radius_v_over_omega_m: Option<f64>,
    /// Heading change over the window (rad).
    pub heading_change_rad: f64,
    /// Mean measured configuration angle over the window (rad).
    pub beta_rad: f64,
}

/// The heading change each half of the fit window needs for the centre drift to be
/// measured (rad, about 3 degrees).
pub const MIN_DRIFT_TURN_RAD: f64 = 0.05;

/// Steady-turn metrics of the samples with `from <= t <= to`. `None` when fewer than 3
/// samples fall in the window.
pub fn turn_metrics(samples: &[Sample], from_s: f64, to_s: f64) -> Option<TurnMetrics> {
    let win: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.time_s >= from_s - 1e-9 && s.time_s <= to_s + 1e-9)
        .collect();
    if win.len() < 3 {
        return None;
    }
    let t: Vec<f64> = win.iter().map(|s| s.time_s).collect();
    let heading = unwrap_angles(win.iter().map(|s| s.bodies[2].angle_rad));
    let omega = slope(&t, &heading);
    let change = heading[heading.len() - 1] - heading[0];
    let speed = win.iter().map(|s| s.bodies[2].vel.norm()).sum::<f64>() / win.len() as f64;
    let beta = win.iter().map(|s| s.beta_rad).sum::<f64>() / win.len() as f64;
    let straight = change.abs() < 0.01;
    let pts: Vec<Vector2<f64>> = win.iter().map(|s| s.bodies[2].pos).collect();
    // The fit and the drift are measured whatever the path (a spiral shows in both); the
    // radius is reported only for a path that turns.
    let fit = fit_circle(&pts);
    let half = pts.len() / 2;
    // A centre is only a centre where the path turns: each half must turn by at least
    // MIN_DRIFT_TURN_RAD, or the drift means nothing (a near-straight path's fitted centres
    // lie kilometres away) and is not reported.
    let turns = |h: &[f64]| (h[h.len() - 1] - h[0]).abs() >= MIN_DRIFT_TURN_RAD;
    let drift = if half < 3 || !turns(&heading[..half]) || !turns(&heading[half..]) {
        None
    } else {
        match (fit_circle(&pts[..half]), fit_circle(&pts[half..])) {
            (Some(a), Some(b)) => {
                Some((Vector2::new(a.center_m[0], a.center_m[1]) - Vector2::new(b.center_m[0], b.center_m[1])).norm())
            }
            _ => None,
        }
    };
    Some(TurnMetrics {
        window_s: [t[0], t[t.len() - 1]],
        samples: win.len(),
        straight,
        radius_m: fit.filter(|_| !straight).map(|f| f.radius_m),
        center_m: fit.filter(|_| !straight).map(|f| f.center_m),
        fit_residual_m: fit.map(|f| f.rms_residual_m),
        center_drift_m: drift,
        omega_rad_s: omega,
        speed_m_s: speed,
        radius_v_over_omega_m: (!straight && omega != 0.0).then(|| speed / omega.abs()),
        heading_change_rad: change,
        beta_rad: beta,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_through_noisy_points() {
        let c = Vector2::new(1.5, -2.0);
        let pts: Vec<_> = (0..200)
            .map(|i| {
                let a = i as f64 * 0.02;
                let r = 0.7 + 0.001 * ((i * 7919) % 13) as f64 / 13.0;
                c + r * Vector2::new(a.cos(), a.sin())
            })
            .collect();
        let f = fit_circle(&pts).unwrap();
        assert!((f.radius_m - 0.7005).abs() < 1e-3, "{f:?}");
        assert!((f.center_m[0] - 1.5).abs() < 2e-3 && (f.center_m[1] + 2.0).abs() < 2e-3);
        assert!(f.rms_residual_m < 5e-4);
    }

    #[test]
    fn unwrap_is_continuous() {
        let a = unwrap_angles([3.0, -3.0, -2.0, 2.5]);
        assert!((a[1] - (-3.0 + std::f64::consts::TAU)).abs() < 1e-12);
        assert!(a.windows(2).all(|w| (w[1] - w[0]).abs() < std::f64::consts::PI));
    }
}
