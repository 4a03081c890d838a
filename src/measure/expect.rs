//! The `[expect]` verdicts of a run: each expectation's quantity measured from the summary
//! and judged by its criterion, beside the value and tolerance it was held to.

use crate::measure::summary::{ExpectResult, Summary};
use crate::model::Quantity;

/// A measured number as the check prints it: 6 significant digits, in exponent form when
/// that would hide them (a residual of 7.6e-8 is not `0.00000`).
fn significant(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() {
        format!("{v}")
    } else if (1e-3..1e6).contains(&a) {
        let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.5e}")
    }
}

impl Summary {
    pub(super) fn check(
        &self,
        e: &crate::model::Expectation,
        partial: bool,
        samples: &[crate::sim::Sample],
    ) -> ExpectResult {
        use crate::model::Criterion;
        if let Criterion::Golden(g) = &e.criterion {
            let d = crate::measure::golden::compare(samples, g);
            let measured = match d.missing_from_s {
                Some(t) => format!("the run ended before the golden's t = {t} s"),
                None => format!(
                    "max {:.5} m at t = {:.3} s ({}), max {:.5} rad at t = {:.3} s ({})",
                    d.max_m, d.max_m_at.0, d.max_m_at.1, d.max_rad, d.max_rad_at.0, d.max_rad_at.1
                ),
            };
            // The time of the worse deviation relative to its tolerance.
            let at = if d.max_rad / g.tol_rad > d.max_m / g.tol_m {
                d.max_rad_at.0
            } else {
                d.max_m_at.0
            };
            return ExpectResult {
                quantity: e.quantity,
                expected: format!("within {} m and {} rad of {}", g.tol_m, g.tol_rad, g.path.display()),
                measured: Some(measured),
                measured_value: Some(d.max_m),
                ok: d.ok(g) && !partial,
                fixed: e.fixed,
                at_s: Some(d.missing_from_s.unwrap_or(at)),
            };
        }
        let value = self.measure(e.quantity);
        let (expected, measured, ok) = match &e.criterion {
            Criterion::Flag(want) => {
                // Collisions: the count of contact starts, said as whether any happened
                // and, if so, how many and the first.
                let starts: Vec<_> = self.contact_starts().collect();
                let got = !starts.is_empty();
                let measured = match starts.first() {
                    None => "false: no contact".to_string(),
                    Some(c) => format!(
                        "true: {} contact{}, the first at t = {:.3} s, {} on {}",
                        starts.len(),
                        if starts.len() == 1 { "" } else { "s" },
                        c.time_s,
                        c.who(),
                        if c.wall.contains("wall") {
                            c.wall.clone()
                        } else {
                            format!("wall {}", c.wall)
                        }
                    ),
                };
                (want.to_string(), Some(measured), got == *want)
            }
            Criterion::Is(name) => {
                let first = self.contact_starts().next().map(|c| c.body.to_owned());
                let ok = first.as_deref() == Some(name.as_str());
                (name.clone(), Some(first.unwrap_or_else(|| "no contact".into())), ok)
            }
            c => {
                let ok = value.is_some_and(|m| match c {
                    Criterion::Near { value, tol } => (m - value).abs() <= *tol,
                    Criterion::AtMost(b) => m <= *b,
                    Criterion::AtLeast(b) => m >= *b,
                    Criterion::Within(lo, hi) => m >= *lo && m <= *hi,
                    Criterion::Is(_) | Criterion::Flag(_) | Criterion::Golden(_) => false,
                });
                let expected = match c {
                    Criterion::Near { value, tol } => format!("{value} +- {tol:.4}"),
                    Criterion::AtMost(b) => format!("<= {b}"),
                    Criterion::AtLeast(b) => format!(">= {b}"),
                    Criterion::Within(lo, hi) => format!("in [{lo}, {hi}]"),
                    Criterion::Is(n) => n.clone(),
                    Criterion::Flag(b) => b.to_string(),
                    Criterion::Golden(_) => String::new(),
                };
                (expected, value.map(significant), ok)
            }
        };
        ExpectResult {
            quantity: e.quantity,
            expected,
            measured,
            measured_value: value,
            ok: ok && !partial,
            fixed: e.fixed,
            at_s: None,
        }
    }

    fn measure(&self, q: Quantity) -> Option<f64> {
        let t = self.turn.as_ref().map(|t| &t.metrics);
        match q {
            Quantity::RadiusM => t.and_then(|t| t.radius_m),
            Quantity::OmegaRadS => t.map(|t| t.omega_rad_s),
            Quantity::SpeedMS => t.map(|t| t.speed_m_s),
            Quantity::FinalXM => Some(self.final_pose.x_m),
            Quantity::FinalYM => Some(self.final_pose.y_m),
            Quantity::FinalHeadingRad => Some(self.final_pose.heading_rad),
            Quantity::IdentityResidual => Some(self.energy.identity_residual),
            Quantity::HeadingChangeRad => Some(self.final_pose.heading_rad - self.initial_heading_rad),
            Quantity::Collisions => Some(self.contact_starts().count() as f64),
            Quantity::MinClearanceM => self.min_clearance_m.map(|c| c.overall),
            Quantity::FirstContact => None,
            Quantity::ElectricalJ => Some(self.energy.electrical_j),
            Quantity::Trajectory => None,
        }
    }

    /// True when every expectation passed (or there are none).
    pub fn expectations_ok(&self) -> bool {
        self.expectations.iter().all(|e| e.ok)
    }
}
