//! Safe turning in a corridor (section 4.1, eqs. 20-23), three ways:
//!
//! - `paper`: the paper's formulas. r1 from eq. 20, r2 = sqrt(d^2/4 + r0^2) + b/2 (eq. 21),
//!   r_out and r_in from eq. 22, and eq. 23: `r1 >= r_in`, `r2 <= r_out`,
//!   `(b/2) sin(beta/2) + (l + p/2) cos(beta/2) <= min(d1, d2)`.
//! - `exact`: the same three tests on the compiled robot's true footprint (tracks, pitch
//!   arms, link as rectangles): r1, r2 = least and greatest distance of the footprint
//!   from the turn centre O, r_in = |O - inner corner|, r_out = distance from O to the
//!   outer wall polyline, and the footprint at the turn's start and end poses inside the
//!   corridor (the exact form of the third inequality, both walls).
//! - `swept`: the footprint rotated about O in 0.25 degree steps through alpha, each pose
//!   checked against every wall segment: the clearance of an ideal rigid rotation.
//!
//! Geometry as in docs/MODEL.md section 7: segment 1 of width B1, a corner turning by alpha,
//! segment 2 of width B2; the link centre `d1`, `d2` from the inner wall before and after;
//! O lies `r - d1` beyond inner wall 1 and `r - d2` beyond inner wall 2. The analysis is
//! for a right turn; a left turn is its mirror.

use std::f64::consts::PI;

use nalgebra::Vector2;
use serde::Serialize;

use crate::data::corridor::Corridor;
use crate::data::footprint::{Rect, footprint_at, paper_swept_radii};
use crate::data::plan::TurnPlan;
use crate::data::robot::Robot;
use crate::spec::corridor::{Ends, SegmentSpec};

/// What to analyse.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TurnCase {
    /// Width of segment 1 (m).
    pub b1_m: f64,
    /// Width of segment 2 (m).
    pub b2_m: f64,
    /// Turn angle alpha (rad, > 0; the analysis turns right).
    pub alpha_rad: f64,
    /// Configuration angle (rad, in (0, pi)).
    pub beta_rad: f64,
    /// Offset of the link centre from inner wall 1 (m).
    pub d1_m: f64,
    /// Offset from inner wall 2 (m).
    pub d2_m: f64,
    /// Radius of the link centre's turn (m): r0(beta) unless calibrated.
    pub radius_m: f64,
}

/// One inequality and its margin (>= 0 means satisfied).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Check {
    /// Left-hand side.
    pub lhs: f64,
    /// Right-hand side.
    pub rhs: f64,
    /// Margin (m): how far the inequality holds (negative: violated by that much).
    pub margin_m: f64,
}

impl Check {
    fn ge(lhs: f64, rhs: f64) -> Self {
        Self {
            lhs,
            rhs,
            margin_m: lhs - rhs,
        }
    }
    fn le(lhs: f64, rhs: f64) -> Self {
        Self {
            lhs,
            rhs,
            margin_m: rhs - lhs,
        }
    }
    /// True when satisfied.
    pub fn ok(&self) -> bool {
        self.margin_m >= 0.0
    }
}

/// The radii and checks of one method.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// Innermost swept radius (m).
    pub r1_m: f64,
    /// Outermost swept radius (m).
    pub r2_m: f64,
    /// Distance from O to the inner corner (m).
    pub r_in_m: f64,
    /// Distance from O to the outer walls (m).
    pub r_out_m: f64,
    /// `r1 >= r_in`.
    pub inner: Check,
    /// `r2 <= r_out`.
    pub outer: Check,
    /// The folded robot fits beside the inner wall at the start and end (eq. 23's third
    /// inequality; the exact method checks the whole footprint against both walls).
    pub fold: Check,
    /// All satisfied.
    pub safe: bool,
}

/// Clearance of an ideal rigid rotation of the footprint about O through alpha.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Swept {
    /// Least distance from the rotating footprint to any wall (m; 0 = touching).
    pub clearance_m: f64,
    /// Rotation (rad) at which it occurs.
    pub at_rad: f64,
    /// True when the footprint never touches a wall.
    pub safe: bool,
}

/// The analysis of a turn.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Analysis {
    /// The case.
    pub case: TurnCase,
    /// Kinematic radius r0(beta) (m).
    pub r0_m: f64,
    /// Turn centre O in the analysis frame (segment 1 along +x, inner wall 1 on y = 0,
    /// corner at x = 0) (m).
    pub center_m: [f64; 2],
    /// Paper's formulas.
    pub paper: Verdict,
    /// Exact footprint, radii from O.
    pub exact: Verdict,
    /// Exact footprint, swept through alpha.
    pub swept: Swept,
}

/// A two-segment corridor for the case: segment 1 along +x ending at the corner, inner
/// (right) wall 1 on `y = 0` up to the inner corner at the origin, then a right turn by
/// alpha. Segment lengths `len_m` (m) each.
pub fn corner_corridor(case: &TurnCase, len_m: f64) -> Result<Corridor, String> {
    // Centreline start so that inner wall 1 lies on y = 0 and the inner corner at x = 0.
    let c = Corridor::chain(
        Vector2::zeros(),
        0.0,
        &[
            SegmentSpec {
                turn: None,
                length_m: len_m,
                width_m: case.b1_m,
            },
            SegmentSpec {
                turn: Some(crate::spec::angle::Angle::from_rad(-case.alpha_rad)),
                length_m: len_m,
                width_m: case.b2_m,
            },
        ],
        Ends::Open,
        0.0,
    )
    .map_err(|(f, m)| format!("{f}: {m}"))?;
    let shift = -c.corners[0].inner;
    let moved = |p: Vector2<f64>| p + shift;
    Ok(Corridor {
        walls: c
            .walls
            .iter()
            .map(|w| crate::data::corridor::Wall {
                name: w.name.clone(),
                points: w.points.iter().map(|p| moved(*p)).collect(),
            })
            .collect(),
        segments: c
            .segments
            .iter()
            .map(|s| crate::data::corridor::Segment {
                start: moved(s.start),
                end: moved(s.end),
                ..*s
            })
            .collect(),
        corners: c
            .corners
            .iter()
            .map(|k| crate::data::corridor::Corner {
                inner: moved(k.inner),
                outer: moved(k.outer),
                ..*k
            })
            .collect(),
        map: None,
    })
}

fn wall_edges(c: &Corridor) -> Vec<(Vector2<f64>, Vector2<f64>)> {
    c.walls
        .iter()
        .flat_map(|w| w.points.windows(2).map(|e| (e[0], e[1])))
        .collect()
}

fn rects_clearance(rects: &[Rect], edges: &[(Vector2<f64>, Vector2<f64>)]) -> f64 {
    rects
        .iter()
        .flat_map(|r| edges.iter().map(move |(a, b)| r.distance_to_segment(*a, *b)))
        .fold(f64::INFINITY, f64::min)
}

/// Analyses one case for a robot.
pub fn analyse(robot: &Robot, case: &TurnCase) -> Result<Analysis, String> {
    let (l, p, b) = (robot.track_length_m, robot.pitch_length_m, robot.track_width_m);
    let beta = case.beta_rad;
    let (s, c) = (0.5 * beta).sin_cos();
    let r = case.radius_m;
    let r0 = robot.kinematic_radius_m(beta);
    let (e1, e2) = (r - case.d1_m, r - case.d2_m);
    let alpha = case.alpha_rad;

    // The paper (eqs. 20-23).
    let (pr1, pr2) = paper_swept_radii(robot, beta, r);
    let p_out = (e1 + case.b1_m).min(e2 + case.b2_m);
    let p_in = (((e1 - e2 * alpha.cos()) / alpha.sin()).powi(2) + e2 * e2).sqrt();
    let p_depth = 0.5 * b * s + (l + 0.5 * p) * c;
    let (inner, outer, fold) = (
        Check::ge(pr1, p_in),
        Check::le(pr2, p_out),
        Check::le(p_depth, case.d1_m.min(case.d2_m)),
    );
    let paper = Verdict {
        r1_m: pr1,
        r2_m: pr2,
        r_in_m: p_in,
        r_out_m: p_out,
        inner,
        outer,
        fold,
        safe: inner.ok() && outer.ok() && fold.ok(),
    };

    // Exact: the compiled footprint, in a concrete corridor.
    let corridor = corner_corridor(case, 4.0 + 2.0 * r)?;
    let (seg1, seg2, corner) = (corridor.segments[0], corridor.segments[1], corridor.corners[0]);
    let plan = TurnPlan::new(seg1, seg2, corner, beta, 1.0, case.d1_m, case.d2_m, r);
    let o = plan.center;
    let start = footprint_at(robot, plan.beta_rad, plan.turn_start, seg1.heading_rad);
    let end = footprint_at(robot, plan.beta_rad, plan.turn_end, seg2.heading_rad);
    let r1 = start.iter().map(|q| q.distance_to(o)).fold(f64::INFINITY, f64::min);
    let r2 = start.iter().map(|q| q.max_distance_to(o)).fold(0.0, f64::max);
    let r_in = (corner.inner - o).norm();
    let outer_wall = corridor
        .walls
        .iter()
        .find(|w| w.name == "left wall")
        .ok_or("no outer wall")?;
    let r_out = outer_wall
        .points
        .windows(2)
        .map(|e| crate::data::corridor::point_segment_distance(o, e[0], e[1]))
        .fold(f64::INFINITY, f64::min);
    let edges = wall_edges(&corridor);
    // The folded footprint at the start and end poses: its clearance to the walls when
    // it lies inside the corridor, minus how far its corners reach outside otherwise.
    let fit_margin = [&start, &end]
        .iter()
        .map(|rects| {
            let outside = rects
                .iter()
                .flat_map(|q| q.corners())
                .filter(|p| corridor.contains(*p) == Some(false))
                .map(|p| corridor.distance_to_walls(p))
                .fold(0.0, f64::max);
            if outside > 0.0 {
                -outside
            } else {
                rects_clearance(&rects[..], &edges)
            }
        })
        .fold(f64::INFINITY, f64::min);
    let (inner, outer) = (Check::ge(r1, r_in), Check::le(r2, r_out));
    let fold = Check {
        lhs: fit_margin,
        rhs: 0.0,
        margin_m: fit_margin,
    };
    let exact = Verdict {
        r1_m: r1,
        r2_m: r2,
        r_in_m: r_in,
        r_out_m: r_out,
        inner,
        outer,
        fold,
        safe: inner.ok() && outer.ok() && fold.margin_m > 0.0,
    };

    // Swept: rotate the start footprint about O through alpha (clockwise).
    let steps = ((alpha / (0.25f64).to_radians()).ceil() as usize).max(1);
    let mut best = (f64::INFINITY, 0.0);
    for k in 0..=steps {
        let ang = -alpha * k as f64 / steps as f64;
        let rects: Vec<Rect> = start.iter().map(|q| q.rotated_about(o, ang)).collect();
        let cl = rects_clearance(&rects, &edges);
        if cl < best.0 {
            best = (cl, -ang);
        }
    }
    let swept = Swept {
        clearance_m: best.0,
        at_rad: best.1,
        safe: best.0 > 0.0,
    };
    Ok(Analysis {
        case: *case,
        r0_m: r0,
        center_m: [o.x, o.y],
        paper,
        exact,
        swept,
    })
}

impl Analysis {
    /// A human-readable table.
    pub fn human(&self) -> String {
        use std::fmt::Write;
        let c = &self.case;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "turn    B1 {:.3} m, B2 {:.3} m, alpha {:.4}pi, beta {:.4}pi, d1 {:.3} m, d2 {:.3} m",
            c.b1_m,
            c.b2_m,
            c.alpha_rad / PI,
            c.beta_rad / PI,
            c.d1_m,
            c.d2_m
        );
        let _ = writeln!(
            o,
            "radius  r0 {:.4} m, planned r {:.4} m, centre O ({:.4}, {:.4}) m",
            self.r0_m, c.radius_m, self.center_m[0], self.center_m[1]
        );
        let _ = writeln!(
            o,
            "{:<8}{:>9}{:>9}{:>9}{:>9}  {:>22}  {:>22}  {:>22}  verdict",
            "method", "r1", "r2", "r_in", "r_out", "r1 >= r_in", "r2 <= r_out", "fold fits"
        );
        for (name, v) in [("paper", &self.paper), ("exact", &self.exact)] {
            let chk = |k: &Check| format!("{:>+9.4} {}", k.margin_m, if k.ok() { "ok" } else { "FAIL" });
            let _ = writeln!(
                o,
                "{:<8}{:>9.4}{:>9.4}{:>9.4}{:>9.4}  {:>22}  {:>22}  {:>22}  {}",
                name,
                v.r1_m,
                v.r2_m,
                v.r_in_m,
                v.r_out_m,
                chk(&v.inner),
                chk(&v.outer),
                chk(&v.fold),
                if v.safe { "safe" } else { "UNSAFE" }
            );
        }
        let _ = writeln!(
            o,
            "swept   clearance {:+.4} m (least at {:.1} deg of the turn): {}",
            self.swept.clearance_m,
            self.swept.at_rad.to_degrees(),
            if self.swept.safe { "safe" } else { "UNSAFE" }
        );
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prototype() -> Robot {
        crate::analysis::scenes::robot_of(&crate::spec::scene::RobotSpec::preset("prototype"), &[]).unwrap()
    }

    #[test]
    fn paper_r_in_matches_the_corner_geometry() {
        // Eq. 22's r_in is the distance from O to the inner corner: the exact method
        // measures it from the constructed corridor, independently.
        let r = prototype();
        for (alpha, beta, d1, d2) in [
            (PI / 2.0, 0.5 * PI, 0.3, 0.3),
            (PI / 3.0, 0.7 * PI, 0.25, 0.35),
            (2.0 * PI / 3.0, 0.4 * PI, 0.3, 0.2),
        ] {
            let case = TurnCase {
                b1_m: 0.6,
                b2_m: 0.6,
                alpha_rad: alpha,
                beta_rad: beta,
                d1_m: d1,
                d2_m: d2,
                radius_m: r.kinematic_radius_m(beta),
            };
            let a = analyse(&r, &case).unwrap();
            assert!(
                (a.paper.r_in_m - a.exact.r_in_m).abs() < 1e-9,
                "{} vs {}",
                a.paper.r_in_m,
                a.exact.r_in_m
            );
            // r1 from eq. 20 is exact for a centre on the symmetry axis: the footprint's
            // nearest point is a track's inner corner.
            assert!(
                (a.paper.r1_m - a.exact.r1_m).abs() < 1e-9,
                "r1 {} vs {}",
                a.paper.r1_m,
                a.exact.r1_m
            );
            // Eq. 21 bounds r2 from above (docs/MODEL.md section 7).
            assert!(a.paper.r2_m >= a.exact.r2_m - 1e-9);
        }
    }

    #[test]
    fn wide_corridor_is_safe_narrow_is_not() {
        let r = prototype();
        // At beta = pi/2 the folded prototype reaches (l + p) cos(beta/2) + (b/2) sin(beta/2)
        // = 0.40 m beside the link: it does not fit at d1 = 0.375 m (the paper's shorter
        // l + p/2 says it does); 0.7 pi folds less deep.
        let beta = 0.7 * PI;
        let wide = TurnCase {
            b1_m: 0.75,
            b2_m: 0.75,
            alpha_rad: PI / 2.0,
            beta_rad: beta,
            d1_m: 0.375,
            d2_m: 0.375,
            radius_m: r.kinematic_radius_m(beta),
        };
        let a = analyse(&r, &wide).unwrap();
        assert!(a.exact.safe && a.swept.safe, "{}", a.human());
        let narrow = TurnCase {
            b1_m: 0.2,
            b2_m: 0.2,
            d1_m: 0.1,
            d2_m: 0.1,
            ..wide
        };
        let half_pi = TurnCase {
            beta_rad: 0.5 * PI,
            radius_m: r.kinematic_radius_m(0.5 * PI),
            ..wide
        };
        let h = analyse(&r, &half_pi).unwrap();
        assert!(h.paper.fold.ok() && !h.exact.fold.ok(), "{}", h.human());
        assert!(
            (h.exact.fold.margin_m + (0.493 * (0.25 * PI).cos() + 0.073 * (0.25 * PI).sin() - 0.375)).abs() < 2e-3,
            "{}",
            h.human()
        );
        let a = analyse(&r, &narrow).unwrap();
        assert!(!a.paper.safe && !a.exact.safe && !a.swept.safe, "{}", a.human());
    }
}
