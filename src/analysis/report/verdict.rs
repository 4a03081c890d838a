//! Verdicts: each statement of the paper held against the data by a fixed criterion.
//! The report prints the criterion and what was measured beside the verdict. The
//! criteria are fixed here, not tuned to the numbers they judge.
//!
//! A verdict judges only what ran: over a grid it is given only when every point of the
//! grid it judges ran and gave a finite value; otherwise it is `not judged (k of N points
//! missing: the reasons)`. Reductions (a worst error, a largest drift) start from the
//! first datum, never from 0.

use std::f64::consts::PI;

/// A sweep metric over one axis: the points that ran with a finite value, sorted by the
/// axis value, and the grid points that did not, each with its axis value and the reason.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Grid {
    /// `(axis value, metric)` of the points that ran with a finite value.
    pub pts: Vec<(f64, f64)>,
    /// `(axis value, why it is missing)` of the others.
    pub missing: Vec<(f64, String)>,
}

impl std::ops::Deref for Grid {
    type Target = [(f64, f64)];
    fn deref(&self) -> &[(f64, f64)] {
        &self.pts
    }
}

impl Grid {
    /// A complete grid of these points.
    pub fn of(pts: Vec<(f64, f64)>) -> Self {
        Grid {
            pts,
            missing: Vec::new(),
        }
    }

    /// Grid points asked for.
    pub fn len_grid(&self) -> usize {
        self.pts.len() + self.missing.len()
    }

    /// The part of the grid whose axis values satisfy `keep`.
    pub fn restrict(&self, keep: impl Fn(f64) -> bool) -> Grid {
        Grid {
            pts: self.pts.iter().copied().filter(|p| keep(p.0)).collect(),
            missing: self.missing.iter().filter(|m| keep(m.0)).cloned().collect(),
        }
    }

    /// `None` when every point is there; else `k of N points missing: reasons`.
    pub fn gap(&self) -> Option<String> {
        if self.missing.is_empty() && !self.pts.is_empty() {
            return None;
        }
        if self.len_grid() == 0 {
            return Some("no grid points".into());
        }
        let reasons: Vec<&str> = self.missing.iter().map(|m| m.1.as_str()).collect();
        Some(format!(
            "{} of {} points missing: {}",
            self.missing.len(),
            self.len_grid(),
            reasons.join("; ")
        ))
    }

    /// The largest of `f` over the points, `None` when there are none (never 0 for
    /// nothing).
    pub fn max_of(&self, f: impl Fn(&(f64, f64)) -> f64) -> Option<f64> {
        self.pts.iter().map(f).reduce(f64::max)
    }
}

/// The largest value of an iterator, `None` when it is empty.
pub fn max_of(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    v.into_iter().reduce(f64::max)
}

/// A statement of the paper judged on data.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// Whether the data meets the criterion (false when not judged).
    pub holds: bool,
    /// Why it was not judged (the points missing), when it was not.
    pub not_judged: Option<String>,
    /// The criterion, in words.
    pub criterion: String,
    /// What the data shows, in numbers.
    pub measured: String,
}

impl Verdict {
    /// `agrees`, `disagrees` or `not judged`.
    pub fn word(&self) -> &'static str {
        match (&self.not_judged, self.holds) {
            (Some(_), _) => "not judged",
            (None, true) => "agrees",
            (None, false) => "disagrees",
        }
    }

    /// `**agrees** (criterion: ...; measured: ...)`, or `**not judged** (k of N points
    /// missing: ...; criterion: ...)`, for the report.
    pub fn md(&self) -> String {
        match &self.not_judged {
            Some(why) => format!("**not judged** ({why}; criterion: {})", self.criterion),
            None => format!(
                "**{}** (criterion: {}; measured: {})",
                self.word(),
                self.criterion,
                self.measured
            ),
        }
    }
}

fn at(p: &[(f64, f64)], x: f64) -> Option<f64> {
    p.iter().find(|q| (q.0 - x).abs() < 1e-6).map(|q| q.1)
}

fn verdict(holds: bool, criterion: &str, measured: String) -> Verdict {
    Verdict {
        holds,
        not_judged: None,
        criterion: criterion.to_owned(),
        measured,
    }
}

/// `not judged` on `criterion`, for the reason `why`.
pub fn not_judged(criterion: &str, why: String) -> Verdict {
    Verdict {
        holds: false,
        not_judged: Some(why),
        criterion: criterion.to_owned(),
        measured: String::new(),
    }
}

/// `judge()` when every point of `grid` is there, else `not judged` on `criterion`.
fn on_grid(grid: &Grid, criterion: &str, judge: impl FnOnce() -> Verdict) -> Verdict {
    match grid.gap() {
        Some(why) => not_judged(criterion, why),
        None => judge(),
    }
}

/// Fig. 7, "r rises with beta": r strictly increasing at every grid step of `p` (beta, r).
pub fn rises_with_beta(p: &Grid) -> Verdict {
    const C: &str = "r strictly increasing at every beta step";
    on_grid(p, C, || {
        let steps = p.len().saturating_sub(1);
        let rising = p.windows(2).filter(|w| w[1].1 > w[0].1).count();
        verdict(
            steps > 0 && rising == steps,
            C,
            format!("{rising} of {steps} steps rise"),
        )
    })
}

/// The mean slopes of r over (0, pi/2) and (pi/2, 0.9pi) (m/rad).
pub fn slopes(p: &[(f64, f64)]) -> (f64, f64) {
    let s = |lo: f64, hi: f64| match (at(p, lo), at(p, hi)) {
        (Some(a), Some(b)) => (b - a) / (hi - lo),
        _ => f64::NAN,
    };
    (s(0.0, 0.5 * PI), s(0.5 * PI, 0.9 * PI))
}

/// Fig. 7, "beta regulates r strongly above pi/2": both mean slopes positive (r rising, as
/// the statement presumes; a ratio to a slope <= 0 says nothing) and the one on (pi/2,
/// 0.9pi) at least 3 times the one on (0, pi/2).
pub fn regulates_above_half_pi(p: &Grid) -> Verdict {
    const C: &str = "mean slopes on (0, pi/2) and (pi/2, 0.9pi) both > 0, the second >= 3 x the first";
    on_grid(p, C, || {
        let (low, high) = slopes(p);
        let measured = if low > 0.0 {
            format!("{high:.3} m/rad against {low:.3} m/rad, {:.1} times", high / low)
        } else {
            format!("{high:.3} m/rad against {low:.3} m/rad: the slope below pi/2 is not positive")
        };
        verdict(low > 0.0 && high > 0.0 && high >= 3.0 * low, C, measured)
    })
}

/// Fig. 8, "r falls as v_t rises": r(4 m/s) <= 0.9 r(0.1 m/s), and no rise of more than 1%
/// between neighbouring speeds of `p` (v_t, r).
pub fn falls_with_speed(p: &Grid) -> Verdict {
    const C: &str = "r(4 m/s) <= 0.9 r(0.1 m/s) and no rise over 1% between neighbouring speeds";
    on_grid(p, C, || {
        let (Some(slow), Some(fast), Some(worst_rise)) = (
            at(p, 0.1),
            at(p, 4.0),
            max_of(p.windows(2).map(|w| w[1].1 / w[0].1 - 1.0)),
        ) else {
            return not_judged(C, "the grid lacks 0.1 or 4 m/s, or has one speed".into());
        };
        verdict(
            fast <= 0.9 * slow && worst_rise <= 0.01,
            C,
            format!(
                "r(4 m/s) / r(0.1 m/s) = {:.3}, largest rise between neighbours {:+.2}%",
                fast / slow,
                100.0 * worst_rise
            ),
        )
    })
}

/// Fig. 8, "at high speed the path spirals": the fit centre drifts at least 1 mm at
/// 4 m/s and at least 10 times as far as at 1 m/s (`drift_4`, `drift_1` in m).
pub fn spirals_at_speed(drift_4: Result<f64, String>, drift_1: Result<f64, String>) -> Verdict {
    const C: &str = "centre drift at 4 m/s >= 1 mm and >= 10 x the drift at 1 m/s";
    match (drift_4, drift_1) {
        (Ok(d4), Ok(d1)) => verdict(
            d4 >= 1e-3 && d4 >= 10.0 * d1,
            C,
            format!("{:.2} mm at 4 m/s, {:.3} mm at 1 m/s", 1e3 * d4, 1e3 * d1),
        ),
        (a, b) => {
            let why: Vec<String> = [a.err(), b.err()].into_iter().flatten().collect();
            not_judged(C, format!("{} of 2 points missing: {}", why.len(), why.join("; ")))
        }
    }
}

/// Fig. 9, "r stays near 0.7 m when both tracks run the same way": every v2t > 0 of `p`
/// (v2t, r) within 15% of 0.7 m.
pub fn near_07_when_same_way(p: &Grid) -> Verdict {
    const C: &str = "every v2t > 0 within 15% of 0.7 m";
    let same = p.restrict(|v| v > 1e-9);
    on_grid(&same, C, || {
        let worst = same.max_of(|q| (q.1 / 0.7 - 1.0).abs()).unwrap_or(f64::NAN);
        let lo = same.iter().map(|q| q.1).reduce(f64::min).unwrap_or(f64::NAN);
        let hi = same.iter().map(|q| q.1).reduce(f64::max).unwrap_or(f64::NAN);
        verdict(
            worst <= 0.15,
            C,
            format!(
                "r = {lo:.3}-{hi:.3} m over {} speeds, at most {:.0}% from 0.7 m",
                same.len(),
                100.0 * worst
            ),
        )
    })
}

/// Fig. 9, "r falls as the speed difference grows": r non-increasing as v2t goes from
/// 0.9 down to 0 (the points of `p` with 0 <= v2t <= 0.9).
pub fn falls_as_difference_grows(p: &Grid) -> Verdict {
    const C: &str = "r non-increasing as v2t goes from 0.9 down to 0";
    let part = p.restrict(|v| (-1e-9..=0.9 + 1e-9).contains(&v));
    on_grid(&part, C, || {
        let mut q = part.pts.clone();
        q.sort_by(|a, b| b.0.total_cmp(&a.0));
        let steps = q.len().saturating_sub(1);
        let falling = q.windows(2).filter(|w| w[1].1 <= w[0].1).count();
        verdict(
            steps > 0 && falling == steps,
            C,
            format!("{falling} of {steps} steps do not rise"),
        )
    })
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
    const C: &str = "feasibility equal to the paper's in >= 40 of 48 cells";
    if cells < 48 {
        return not_judged(C, format!("{} of 48 cells missing", 48 - cells));
    }
    verdict(matching >= 40, C, format!("{matching} of {cells} cells"))
}

/// Table 2, optimal beta: within 0.05pi of the paper's in at least half of the cells
/// feasible in both.
pub fn table2_optimal_beta(within: usize, both_feasible: usize, cells: usize) -> Verdict {
    const C: &str = "optimal beta within 0.05pi of the paper's in at least half of the cells feasible in both";
    if cells < 48 {
        return not_judged(C, format!("{} of 48 cells missing", 48 - cells));
    }
    if both_feasible == 0 {
        return not_judged(C, "no cell feasible in both".into());
    }
    verdict(
        2 * within >= both_feasible,
        C,
        format!("{within} of {both_feasible} cells"),
    )
}

/// Conclusion (a), "beta regulates r more strongly and more stably than the track
/// speed": r spans a larger ratio over the beta grid than over the speed grid, the fit
/// circle's centre drifts less than 1 mm at every beta, and the path spirals at speed.
pub fn beta_beats_speed(r_beta: &Grid, drift_beta: &Grid, r_speed: &Grid, spirals: &Verdict) -> Verdict {
    const C: &str = "r's max/min ratio larger over beta than over v_t, centre drift < 1 mm at every beta, and the Fig. 8 spiral verdict holds";
    let gaps: Vec<String> = [
        ("r over beta", r_beta),
        ("the centre drift over beta", drift_beta),
        ("r over v_t", r_speed),
    ]
    .iter()
    .filter_map(|(what, g)| g.gap().map(|why| format!("{what}: {why}")))
    .chain(spirals.not_judged.as_ref().map(|w| format!("the spiral verdict: {w}")))
    .collect();
    if !gaps.is_empty() {
        return not_judged(C, gaps.join("; "));
    }
    let span = |p: &Grid| {
        let lo = p.iter().map(|q| q.1).reduce(f64::min).unwrap_or(f64::NAN);
        let hi = p.iter().map(|q| q.1).reduce(f64::max).unwrap_or(f64::NAN);
        hi / lo
    };
    let (sb, sv) = (span(r_beta), span(r_speed));
    let drift = drift_beta.max_of(|q| q.1).unwrap_or(f64::NAN);
    verdict(
        sb > sv && drift < 1e-3 && spirals.holds,
        C,
        format!(
            "ratio {sb:.1} over beta, {sv:.1} over v_t; drift at most {:.2} mm over beta; spiral {}",
            1e3 * drift,
            spirals.word()
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points `(x, f(x))` on a grid, all there.
    fn grid(xs: impl Iterator<Item = f64>, f: impl Fn(f64) -> f64) -> Grid {
        Grid::of(xs.map(|x| (x, f(x))).collect())
    }

    fn map(g: &Grid, f: impl Fn(f64, f64) -> f64) -> Grid {
        Grid::of(g.iter().map(|(x, y)| (*x, f(*x, *y))).collect())
    }

    /// `g` with the point at `x` failed.
    fn without(g: &Grid, x: f64) -> Grid {
        let mut out = g.clone();
        out.pts.retain(|p| (p.0 - x).abs() > 1e-9);
        out.missing.push((x, format!("x = {x}: failed: guard fault")));
        assert_eq!(out.len_grid(), g.len_grid());
        out
    }

    fn betas() -> impl Iterator<Item = f64> {
        (0..10).map(|k| k as f64 * 0.1 * PI)
    }

    /// `v` is `not judged`, naming 1 missing point of `n`.
    fn one_missing(v: &Verdict, n: usize) {
        assert_eq!(v.word(), "not judged", "{v:?}");
        assert!(!v.holds);
        assert!(
            v.md()
                .starts_with(&format!("**not judged** (1 of {n} points missing: x = ")),
            "{}",
            v.md()
        );
        assert!(v.md().contains("failed: guard fault"), "{}", v.md());
    }

    #[test]
    fn fig7_verdicts_flip_when_the_radius_falls_with_beta() {
        // The shape of the simulation: flat below pi/2, steep above.
        let real = grid(betas(), |b| {
            0.3 + 0.05 * b + if b > 0.5 * PI { 2.0 * (b - 0.5 * PI) } else { 0.0 }
        });
        assert!(rises_with_beta(&real).holds);
        assert!(regulates_above_half_pi(&real).holds);
        let doctored = map(&real, |_, r| 5.0 - r);
        assert!(!rises_with_beta(&doctored).holds, "{:?}", rises_with_beta(&doctored));
        assert!(!regulates_above_half_pi(&doctored).holds);
        // Rising, but evenly: no stronger regulation above pi/2.
        let linear = grid(betas(), |b| 0.3 + b);
        assert!(rises_with_beta(&linear).holds && !regulates_above_half_pi(&linear).holds);
        // Falling below pi/2 and rising above: a ratio to a negative slope is no
        // regulation "strongly above pi/2" (it passed before, 3 x a negative slope).
        let dip = grid(betas(), |b| (b - 0.5 * PI).abs());
        let v = regulates_above_half_pi(&dip);
        assert!(!v.holds && v.measured.contains("not positive"), "{v:?}");
        assert_eq!(rises_with_beta(&doctored).word(), "disagrees");
        assert!(rises_with_beta(&real).md().starts_with("**agrees** (criterion: "));
        // One point failed: neither is judged, wherever it is.
        one_missing(&rises_with_beta(&without(&real, 0.3 * PI)), 10);
        one_missing(&regulates_above_half_pi(&without(&real, 0.7 * PI)), 10);
        one_missing(&rises_with_beta(&without(&doctored, 0.0)), 10);
    }

    #[test]
    fn fig8_verdicts_flip_without_a_fall_or_a_drift() {
        let speeds = [0.1, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0];
        let real = Grid::of(speeds.iter().map(|v| (*v, 1.0 - 0.05 * v * v)).collect());
        assert!(falls_with_speed(&real).holds);
        let flat = map(&real, |_, _| 1.0);
        assert!(!falls_with_speed(&flat).holds);
        // A rise of 2% between neighbours breaks it even with the overall fall.
        let mut bump = real.clone();
        bump.pts[3].1 = bump.pts[2].1 * 1.02;
        assert!(!falls_with_speed(&bump).holds);
        one_missing(&falls_with_speed(&without(&real, 2.0)), 7);
        let ok = |x: f64| Ok::<f64, String>(x);
        assert!(spirals_at_speed(ok(0.012), ok(0.0004)).holds);
        assert!(!spirals_at_speed(ok(0.0), ok(0.0)).holds, "no centre drift at 4 m/s");
        assert!(!spirals_at_speed(ok(0.0009), ok(0.0)).holds, "under 1 mm");
        assert!(
            !spirals_at_speed(ok(0.005), ok(0.001)).holds,
            "only 5 times the 1 m/s drift"
        );
        // No drift measured at 4 m/s: not judged (it was "disagrees" on a NaN before).
        let v = spirals_at_speed(Err("v_t = 4.0: failed: guard fault".into()), ok(0.0));
        assert_eq!(v.word(), "not judged");
        assert!(
            v.md().contains("1 of 2 points missing: v_t = 4.0: failed"),
            "{}",
            v.md()
        );
    }

    #[test]
    fn fig9_verdicts_flip_on_the_radius_level_and_its_order() {
        let v2 = (-9..=9).map(|k| k as f64 / 10.0);
        let near = grid(v2, |v| 0.65 + 0.05 * v.max(0.0));
        assert!(near_07_when_same_way(&near).holds);
        assert!(falls_as_difference_grows(&near).holds);
        let far = map(&near, |_, r| r + 0.3);
        assert!(!near_07_when_same_way(&far).holds);
        let rising = map(&near, |_, r| 2.0 - r);
        assert!(!falls_as_difference_grows(&rising).holds);
        // One speed of each verdict's own range missing: not judged (9 speeds > 0; 10
        // in [0, 0.9]). A missing speed outside its range leaves it judged.
        one_missing(&near_07_when_same_way(&without(&near, 0.5)), 9);
        one_missing(&falls_as_difference_grows(&without(&near, 0.0)), 10);
        assert!(near_07_when_same_way(&without(&near, -0.5)).holds);
        assert!(falls_as_difference_grows(&without(&near, -0.5)).holds);
    }

    #[test]
    fn fig10_and_table2_verdicts_flip_at_their_bounds() {
        assert!(near_measured(0.60, 0.56).holds);
        assert!(!near_measured(0.70, 0.56).holds);
        assert!(table2_feasibility(44, 48).holds);
        assert!(!table2_feasibility(39, 48).holds);
        // The optimum at 0.3pi everywhere against the paper's spread of angles: few cells
        // within 0.05pi.
        assert!(table2_optimal_beta(20, 40, 48).holds);
        assert!(!table2_optimal_beta(7, 40, 48).holds);
        assert_eq!(table2_optimal_beta(0, 0, 48).word(), "not judged");
        // A cell that did not run: neither is judged.
        assert_eq!(table2_feasibility(44, 47).word(), "not judged");
        assert!(table2_feasibility(44, 47).md().contains("1 of 48 cells missing"));
        assert_eq!(table2_optimal_beta(20, 40, 47).word(), "not judged");
    }

    #[test]
    fn conclusion_a_needs_the_wider_span_the_steady_circles_and_the_spiral() {
        let beta = grid(betas(), |b| 0.3 + b * b);
        let speed = Grid::of([0.1, 1.0, 4.0].iter().map(|v| (*v, 1.0 - 0.1 * v)).collect());
        let drift = |d: f64| grid(betas(), |_| d);
        let spiral = spirals_at_speed(Ok(0.01), Ok(0.0));
        assert!(beta_beats_speed(&beta, &drift(1e-5), &speed, &spiral).holds);
        assert!(!beta_beats_speed(&beta, &drift(2e-3), &speed, &spiral).holds);
        let no_spiral = spirals_at_speed(Ok(0.0), Ok(0.0));
        assert!(!beta_beats_speed(&beta, &drift(1e-5), &speed, &no_spiral).holds);
        assert!(!beta_beats_speed(&speed, &drift(1e-5), &beta, &spiral).holds);
        // No drift data at all was "< 1 mm" (a maximum folded from 0): now not judged.
        let none = Grid {
            pts: Vec::new(),
            missing: betas()
                .map(|b| (b, format!("x = {b}: no turn.center_drift_m")))
                .collect(),
        };
        let v = beta_beats_speed(&beta, &none, &speed, &spiral);
        assert_eq!(v.word(), "not judged", "{v:?}");
        assert!(
            v.md().contains("the centre drift over beta: 10 of 10 points missing"),
            "{}",
            v.md()
        );
        let v = beta_beats_speed(&without(&beta, 0.2 * PI), &drift(1e-5), &speed, &spiral);
        assert!(v.md().contains("r over beta: 1 of 10 points missing"), "{}", v.md());
    }

    #[test]
    fn reductions_start_from_the_first_datum() {
        assert_eq!(max_of([-3.0, -1.0]), Some(-1.0));
        assert_eq!(max_of(std::iter::empty()), None);
        let g = Grid::of(vec![(0.0, -2.0), (1.0, -5.0)]);
        assert_eq!(g.max_of(|p| p.1), Some(-2.0));
        assert_eq!(Grid::default().gap().as_deref(), Some("no grid points"));
    }
}
