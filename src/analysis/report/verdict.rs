//! Verdicts: each statement of the paper held against the data by a fixed criterion.
//! The report prints the criterion and what was measured beside the verdict. The
//! criteria are fixed here (issue 15), not tuned to the numbers they judge.

use std::f64::consts::PI;

/// A statement of the paper judged on data.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// Whether the data meets the criterion.
    pub holds: bool,
    /// The criterion, in words.
    pub criterion: String,
    /// What the data shows, in numbers.
    pub measured: String,
}

impl Verdict {
    /// `agrees` or `disagrees`.
    pub fn word(&self) -> &'static str {
        if self.holds { "agrees" } else { "disagrees" }
    }

    /// `**agrees** (criterion: ...; measured: ...)`, for the report.
    pub fn md(&self) -> String {
        format!(
            "**{}** (criterion: {}; measured: {})",
            self.word(),
            self.criterion,
            self.measured
        )
    }
}

fn at(p: &[(f64, f64)], x: f64) -> Option<f64> {
    p.iter().find(|q| (q.0 - x).abs() < 1e-6).map(|q| q.1)
}

fn verdict(holds: bool, criterion: &str, measured: String) -> Verdict {
    Verdict {
        holds,
        criterion: criterion.to_owned(),
        measured,
    }
}

/// Fig. 7, "r rises with beta": r strictly increasing at every grid step of `p` (beta, r).
pub fn rises_with_beta(p: &[(f64, f64)]) -> Verdict {
    let steps = p.len().saturating_sub(1);
    let rising = p.windows(2).filter(|w| w[1].1 > w[0].1).count();
    verdict(
        steps > 0 && rising == steps,
        "r strictly increasing at every beta step",
        format!("{rising} of {steps} steps rise"),
    )
}

/// The mean slopes of r over (0, pi/2) and (pi/2, 0.9pi) (m/rad).
pub fn slopes(p: &[(f64, f64)]) -> (f64, f64) {
    let s = |lo: f64, hi: f64| match (at(p, lo), at(p, hi)) {
        (Some(a), Some(b)) => (b - a) / (hi - lo),
        _ => f64::NAN,
    };
    (s(0.0, 0.5 * PI), s(0.5 * PI, 0.9 * PI))
}

/// Fig. 7, "beta regulates r strongly above pi/2": the mean slope on (pi/2, 0.9pi) is
/// positive and at least 3 times the mean slope on (0, pi/2).
pub fn regulates_above_half_pi(p: &[(f64, f64)]) -> Verdict {
    let (low, high) = slopes(p);
    verdict(
        high > 0.0 && high >= 3.0 * low,
        "mean slope on (pi/2, 0.9pi) > 0 and >= 3 x the mean slope on (0, pi/2)",
        format!("{high:.3} m/rad against {low:.3} m/rad, {:.1} times", high / low),
    )
}

/// Fig. 8, "r falls as v_t rises": r(4 m/s) <= 0.9 r(0.1 m/s), and no rise of more than 1%
/// between neighbouring speeds of `p` (v_t, r).
pub fn falls_with_speed(p: &[(f64, f64)]) -> Verdict {
    let (slow, fast) = (at(p, 0.1).unwrap_or(f64::NAN), at(p, 4.0).unwrap_or(f64::NAN));
    let worst_rise = p
        .windows(2)
        .map(|w| w[1].1 / w[0].1 - 1.0)
        .fold(f64::NEG_INFINITY, f64::max);
    verdict(
        fast <= 0.9 * slow && p.len() >= 2 && worst_rise <= 0.01,
        "r(4 m/s) <= 0.9 r(0.1 m/s) and no rise over 1% between neighbouring speeds",
        format!(
            "r(4 m/s) / r(0.1 m/s) = {:.3}, largest rise between neighbours {:+.2}%",
            fast / slow,
            100.0 * worst_rise
        ),
    )
}

/// Fig. 8, "at high speed the path spirals": the fit centre drifts at least 1 mm at
/// 4 m/s and at least 10 times as far as at 1 m/s (`drift_4`, `drift_1` in m).
pub fn spirals_at_speed(drift_4: f64, drift_1: f64) -> Verdict {
    verdict(
        drift_4 >= 1e-3 && drift_4 >= 10.0 * drift_1,
        "centre drift at 4 m/s >= 1 mm and >= 10 x the drift at 1 m/s",
        format!("{:.2} mm at 4 m/s, {:.3} mm at 1 m/s", 1e3 * drift_4, 1e3 * drift_1),
    )
}

/// Fig. 9, "r stays near 0.7 m when both tracks run the same way": every v2t > 0 of `p`
/// (v2t, r) within 15% of 0.7 m.
pub fn near_07_when_same_way(p: &[(f64, f64)]) -> Verdict {
    let same: Vec<&(f64, f64)> = p.iter().filter(|q| q.0 > 1e-9).collect();
    let worst = same.iter().map(|q| (q.1 / 0.7 - 1.0).abs()).fold(0.0, f64::max);
    let (lo, hi) = same
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| (a.min(q.1), b.max(q.1)));
    verdict(
        !same.is_empty() && worst <= 0.15,
        "every v2t > 0 within 15% of 0.7 m",
        format!(
            "r = {lo:.3}-{hi:.3} m over {} speeds, at most {:.0}% from 0.7 m",
            same.len(),
            100.0 * worst
        ),
    )
}

/// Fig. 9, "r falls as the speed difference grows": r non-increasing as v2t goes from
/// 0.9 down to 0 (the points of `p` with 0 <= v2t <= 0.9).
pub fn falls_as_difference_grows(p: &[(f64, f64)]) -> Verdict {
    let mut q: Vec<(f64, f64)> = p
        .iter()
        .copied()
        .filter(|q| q.0 >= -1e-9 && q.0 <= 0.9 + 1e-9)
        .collect();
    q.sort_by(|a, b| b.0.total_cmp(&a.0));
    let steps = q.len().saturating_sub(1);
    let falling = q.windows(2).filter(|w| w[1].1 <= w[0].1).count();
    verdict(
        steps > 0 && falling == steps,
        "r non-increasing as v2t goes from 0.9 down to 0",
        format!("{falling} of {steps} steps do not rise"),
    )
}

/// Fig. 10: a simulated radius within 15% of the measured one.
pub fn near_measured(simulated_m: f64, measured_m: f64) -> Verdict {
    let e = simulated_m / measured_m - 1.0;
    verdict(
        e.abs() <= 0.15,
        "within 15% of the measured radius",
        format!("{simulated_m:.3} m against {measured_m} m, {:+.1}%", 100.0 * e),
    )
}

/// Table 2, feasibility: our verdict (a safe turn exists or not) equals the paper's in at
/// least 40 of the 48 cells.
pub fn table2_feasibility(matching: usize, cells: usize) -> Verdict {
    verdict(
        matching >= 40,
        "feasibility equal to the paper's in >= 40 of 48 cells",
        format!("{matching} of {cells} cells"),
    )
}

/// Table 2, optimal beta: within 0.05pi of the paper's in at least half of the cells
/// feasible in both.
pub fn table2_optimal_beta(within: usize, both_feasible: usize) -> Verdict {
    verdict(
        both_feasible > 0 && 2 * within >= both_feasible,
        "optimal beta within 0.05pi of the paper's in at least half of the cells feasible in both",
        format!("{within} of {both_feasible} cells"),
    )
}

/// Conclusion (a), "beta regulates r more strongly and more stably than the track
/// speed": r spans a larger ratio over the beta grid than over the speed grid, the fit
/// circle's centre drifts less than 1 mm at every beta, and the path spirals at speed.
pub fn beta_beats_speed(
    r_beta: &[(f64, f64)],
    max_drift_beta_m: f64,
    r_speed: &[(f64, f64)],
    spirals: &Verdict,
) -> Verdict {
    let span = |p: &[(f64, f64)]| {
        let (lo, hi) = p
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| (a.min(q.1), b.max(q.1)));
        hi / lo
    };
    let (sb, sv) = (span(r_beta), span(r_speed));
    verdict(
        sb > sv && max_drift_beta_m < 1e-3 && spirals.holds,
        "r's max/min ratio larger over beta than over v_t, centre drift < 1 mm at every beta, and the Fig. 8 spiral verdict holds",
        format!(
            "ratio {sb:.1} over beta, {sv:.1} over v_t; drift at most {:.2} mm over beta; spiral {}",
            1e3 * max_drift_beta_m,
            spirals.word()
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points `(x, f(x))` on a grid.
    fn grid(xs: impl Iterator<Item = f64>, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
        xs.map(|x| (x, f(x))).collect()
    }

    fn betas() -> impl Iterator<Item = f64> {
        (0..10).map(|k| k as f64 * 0.1 * PI)
    }

    #[test]
    fn fig7_verdicts_flip_when_the_radius_falls_with_beta() {
        // The shape of the simulation: flat below pi/2, steep above.
        let real = grid(betas(), |b| {
            0.3 + 0.05 * b + if b > 0.5 * PI { 2.0 * (b - 0.5 * PI) } else { 0.0 }
        });
        assert!(rises_with_beta(&real).holds);
        assert!(regulates_above_half_pi(&real).holds);
        let doctored: Vec<(f64, f64)> = real.iter().map(|(b, r)| (*b, 5.0 - r)).collect();
        assert!(!rises_with_beta(&doctored).holds, "{:?}", rises_with_beta(&doctored));
        assert!(!regulates_above_half_pi(&doctored).holds);
        // Rising, but evenly: no stronger regulation above pi/2.
        let linear = grid(betas(), |b| 0.3 + b);
        assert!(rises_with_beta(&linear).holds && !regulates_above_half_pi(&linear).holds);
        assert_eq!(rises_with_beta(&doctored).word(), "disagrees");
        assert!(rises_with_beta(&real).md().starts_with("**agrees** (criterion: "));
    }

    #[test]
    fn fig8_verdicts_flip_without_a_fall_or_a_drift() {
        let speeds = [0.1, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0];
        let real: Vec<(f64, f64)> = speeds.iter().map(|v| (*v, 1.0 - 0.05 * v * v)).collect();
        assert!(falls_with_speed(&real).holds);
        let flat: Vec<(f64, f64)> = speeds.iter().map(|v| (*v, 1.0)).collect();
        assert!(!falls_with_speed(&flat).holds);
        // A rise of 2% between neighbours breaks it even with the overall fall.
        let mut bump = real.clone();
        bump[3].1 = bump[2].1 * 1.02;
        assert!(!falls_with_speed(&bump).holds);
        assert!(spirals_at_speed(0.012, 0.0004).holds);
        assert!(!spirals_at_speed(0.0, 0.0).holds, "no centre drift at 4 m/s");
        assert!(!spirals_at_speed(0.0009, 0.0).holds, "under 1 mm");
        assert!(!spirals_at_speed(0.005, 0.001).holds, "only 5 times the 1 m/s drift");
    }

    #[test]
    fn fig9_verdicts_flip_on_the_radius_level_and_its_order() {
        let v2: Vec<f64> = (-9..=9).map(|k| k as f64 / 10.0).collect();
        let near: Vec<(f64, f64)> = v2.iter().map(|v| (*v, 0.65 + 0.05 * v.max(0.0))).collect();
        assert!(near_07_when_same_way(&near).holds);
        assert!(falls_as_difference_grows(&near).holds);
        let far: Vec<(f64, f64)> = near.iter().map(|(v, r)| (*v, r + 0.3)).collect();
        assert!(!near_07_when_same_way(&far).holds);
        let rising: Vec<(f64, f64)> = near.iter().map(|(v, r)| (*v, 2.0 - r)).collect();
        assert!(!falls_as_difference_grows(&rising).holds);
    }

    #[test]
    fn fig10_and_table2_verdicts_flip_at_their_bounds() {
        assert!(near_measured(0.60, 0.56).holds);
        assert!(!near_measured(0.70, 0.56).holds);
        assert!(table2_feasibility(44, 48).holds);
        assert!(!table2_feasibility(39, 48).holds);
        // The optimum at 0.3pi everywhere against the paper's spread of angles: few cells
        // within 0.05pi.
        assert!(table2_optimal_beta(20, 40).holds);
        assert!(!table2_optimal_beta(7, 40).holds);
        assert!(!table2_optimal_beta(0, 0).holds);
    }

    #[test]
    fn conclusion_a_needs_the_wider_span_the_steady_circles_and_the_spiral() {
        let beta = grid(betas(), |b| 0.3 + b * b);
        let speed: Vec<(f64, f64)> = [0.1, 1.0, 4.0].iter().map(|v| (*v, 1.0 - 0.1 * v)).collect();
        let spiral = spirals_at_speed(0.01, 0.0);
        assert!(beta_beats_speed(&beta, 1e-5, &speed, &spiral).holds);
        assert!(!beta_beats_speed(&beta, 2e-3, &speed, &spiral).holds);
        assert!(!beta_beats_speed(&beta, 1e-5, &speed, &spirals_at_speed(0.0, 0.0)).holds);
        assert!(!beta_beats_speed(&speed, 1e-5, &beta, &spiral).holds);
    }
}
