//! A run against a golden trajectory: its poses interpolated at the golden's times, the
//! largest deviations and when they happen.

use crate::data::golden::Golden;
use crate::data::robot::BODY_NAMES;
use crate::sim::Sample;

/// The pose `[x, y, theta]` of `body` at time `t`, linear between the run's samples
/// (heading unwrapped between them); `None` outside the run.
pub fn pose_at(samples: &[Sample], body: usize, t: f64) -> Option<[f64; 3]> {
    let k = samples.partition_point(|s| s.time_s < t);
    let exact = |s: &Sample| {
        let b = &s.bodies[body];
        [b.pos.x, b.pos.y, b.angle_rad]
    };
    if k < samples.len() && (samples[k].time_s - t).abs() <= 1e-9 {
        return Some(exact(&samples[k]));
    }
    if k == 0 || k >= samples.len() {
        return None;
    }
    let (a, b) = (&samples[k - 1], &samples[k]);
    let u = (t - a.time_s) / (b.time_s - a.time_s);
    let (pa, pb) = (exact(a), exact(b));
    let mut dth = pb[2] - pa[2];
    dth -= std::f64::consts::TAU * (dth / std::f64::consts::TAU).round();
    Some([
        pa[0] + u * (pb[0] - pa[0]),
        pa[1] + u * (pb[1] - pa[1]),
        pa[2] + u * dth,
    ])
}

/// The comparison of a run with a golden trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct Deviation {
    /// Largest position deviation over the golden's times and bodies (m).
    pub max_m: f64,
    /// When (s) and for which body.
    pub max_m_at: (f64, &'static str),
    /// Largest heading deviation (rad).
    pub max_rad: f64,
    /// When (s) and for which body.
    pub max_rad_at: (f64, &'static str),
    /// The first golden time the run did not reach, if any.
    pub missing_from_s: Option<f64>,
}

impl Deviation {
    /// Whether the run stays within the golden's tolerances at every golden time.
    pub fn ok(&self, g: &Golden) -> bool {
        self.missing_from_s.is_none() && self.max_m <= g.tol_m && self.max_rad <= g.tol_rad
    }
}

/// Compares `samples` with `golden` at the golden's times.
pub fn compare(samples: &[Sample], golden: &Golden) -> Deviation {
    let mut d = Deviation {
        max_m: 0.0,
        max_m_at: (0.0, ""),
        max_rad: 0.0,
        max_rad_at: (0.0, ""),
        missing_from_s: None,
    };
    for (k, &t) in golden.times_s.iter().enumerate() {
        for (body, poses) in &golden.bodies {
            let Some(p) = pose_at(samples, *body, t) else {
                d.missing_from_s.get_or_insert(t);
                continue;
            };
            let g = poses[k];
            let dm = (p[0] - g[0]).hypot(p[1] - g[1]);
            let mut dr = p[2] - g[2];
            dr -= std::f64::consts::TAU * (dr / std::f64::consts::TAU).round();
            if dm > d.max_m {
                d.max_m = dm;
                d.max_m_at = (t, BODY_NAMES[*body]);
            }
            if dr.abs() > d.max_rad {
                d.max_rad = dr.abs();
                d.max_rad_at = (t, BODY_NAMES[*body]);
            }
        }
    }
    d
}
