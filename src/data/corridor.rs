//! Corridors: wall polylines built from a chain of straight segments joined at mitred
//! corners, given directly, or read from a file (`assets/corridors/*.txt`).
//!
//! A segment chain starts at a centreline point with a heading; each segment has a
//! length and a width, and each segment after the first turns by `turn` (alpha, rad;
//! positive = left, counter-clockwise) at the corner before it. Both walls are offset
//! lines of the centreline, each corner's wall points are the intersections of the two
//! offset lines (proper mitres, also for different widths). Ends are open or closed by a
//! cap across the corridor.
//! Wall files are read by [`crate::spec::corridor::parse_wall_file`].

use std::f64::consts::PI;

use crate::spec::corridor::{Ends, SegmentSpec, WallSpec};
use nalgebra::Vector2;

/// A wall polyline.
#[derive(Clone, Debug, PartialEq)]
pub struct Wall {
    /// Name in collision reports (`segment 1 left`, `start cap`, ...).
    pub name: String,
    /// Vertices (m).
    pub points: Vec<Vector2<f64>>,
}

impl Wall {
    /// The wall `w` of a scene or wall file, the `i`-th: named `wall i` if it has no name.
    pub fn from_spec(w: &WallSpec, i: usize) -> Self {
        Wall {
            name: w.name.clone().unwrap_or_else(|| format!("wall {i}")),
            points: w.points.iter().map(|p| Vector2::new(p[0], p[1])).collect(),
        }
    }
}

/// One segment of a compiled chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Centreline start (the previous corner) (m).
    pub start: Vector2<f64>,
    /// Centreline end (the next corner) (m).
    pub end: Vector2<f64>,
    /// Heading (rad).
    pub heading_rad: f64,
    /// Width (m).
    pub width_m: f64,
}

impl Segment {
    /// Unit direction.
    pub fn dir(&self) -> Vector2<f64> {
        Vector2::new(self.heading_rad.cos(), self.heading_rad.sin())
    }

    /// Unit left normal.
    pub fn left(&self) -> Vector2<f64> {
        let d = self.dir();
        Vector2::new(-d.y, d.x)
    }

    /// Signed lateral offset of `p` from the centreline (+ = left).
    pub fn lateral_m(&self, p: Vector2<f64>) -> f64 {
        (p - self.start).dot(&self.left())
    }

    /// Distance of `p` along the segment from its start.
    pub fn along_m(&self, p: Vector2<f64>) -> f64 {
        (p - self.start).dot(&self.dir())
    }
}

/// A corner of a chain, between segment `i` and `i + 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corner {
    /// Heading change (rad, + = left).
    pub alpha_rad: f64,
    /// The inner wall's corner point (m).
    pub inner: Vector2<f64>,
    /// The outer wall's corner point (m).
    pub outer: Vector2<f64>,
}

/// A compiled corridor: its walls, and for a segment chain its segments and corners.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Corridor {
    /// Wall polylines.
    pub walls: Vec<Wall>,
    /// Segments of the chain (empty for explicit walls).
    pub segments: Vec<Segment>,
    /// Corners of the chain: `corners[i]` joins `segments[i]` and `segments[i + 1]`.
    pub corners: Vec<Corner>,
    /// The occupancy map the walls were traced from. A segment chain given with it is a
    /// route over the map: its segments and corners guide the controller, its walls are
    /// the map's.
    pub map: Option<std::sync::Arc<crate::data::map::MapCorridor>>,
}

/// A corridor error: the field (dotted path) and the message.
pub type CorridorError = (String, String);

/// Where the line through `p` along `u` meets the line through `q` along `v`; `None`
/// for parallel lines.
pub fn intersect(p: Vector2<f64>, u: Vector2<f64>, q: Vector2<f64>, v: Vector2<f64>) -> Option<Vector2<f64>> {
    let den = u.x * v.y - u.y * v.x;
    if den.abs() < 1e-12 {
        return None;
    }
    let w = q - p;
    let t = (w.x * v.y - w.y * v.x) / den;
    Some(p + t * u)
}

fn segments_cross(a: Vector2<f64>, b: Vector2<f64>, c: Vector2<f64>, d: Vector2<f64>) -> bool {
    let cross = |o: Vector2<f64>, p: Vector2<f64>, q: Vector2<f64>| (p - o).x * (q - o).y - (p - o).y * (q - o).x;
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    ((d1 > 1e-12 && d2 < -1e-12) || (d1 < -1e-12 && d2 > 1e-12))
        && ((d3 > 1e-12 && d4 < -1e-12) || (d3 < -1e-12 && d4 > 1e-12))
}

impl Corridor {
    /// Builds a segment chain. `min_width_m` is the narrowest width the robot fits in.
    pub fn chain(
        start: Vector2<f64>,
        heading_rad: f64,
        specs: &[SegmentSpec],
        ends: Ends,
        min_width_m: f64,
    ) -> Result<Self, CorridorError> {
        let f = |i: usize, name: &str| format!("corridor.segment[{i}].{name}");
        let mut segments = Vec::with_capacity(specs.len());
        let (mut p, mut h) = (start, heading_rad);
        for (i, s) in specs.iter().enumerate() {
            match (i, s.turn) {
                (0, Some(_)) => {
                    return Err((
                        f(0, "turn"),
                        "the first segment has no corner before it; set corridor.heading".into(),
                    ));
                }
                (_, Some(a)) => {
                    if !(a.rad.is_finite() && a.rad > -PI && a.rad < PI && a.rad != 0.0) {
                        return Err((
                            f(i, "turn"),
                            format!(
                                "alpha = {:.4} rad must be in (-pi, pi) and not 0 (+ = left turn)",
                                a.rad
                            ),
                        ));
                    }
                    h += a.rad;
                }
                (i, None) if i > 0 => {
                    return Err((
                        f(i, "turn"),
                        "missing: the heading change alpha at the corner before this segment".into(),
                    ));
                }
                _ => {}
            }
            if !(s.length_m.is_finite() && s.length_m > 0.0 && s.length_m <= 1e4) {
                return Err((
                    f(i, "length_m"),
                    format!("must be a finite length in (0, 10000] m, got {}", s.length_m),
                ));
            }
            if !(s.width_m.is_finite() && s.width_m <= 100.0) || s.width_m < min_width_m {
                return Err((
                    f(i, "width_m"),
                    format!(
                        "{} m is narrower than the robot ({min_width_m} m wide in line configuration); \
                         allowed: [{min_width_m}, 100] m",
                        s.width_m
                    ),
                ));
            }
            let d = Vector2::new(h.cos(), h.sin());
            segments.push(Segment {
                start: p,
                end: p + s.length_m * d,
                heading_rad: h,
                width_m: s.width_m,
            });
            p += s.length_m * d;
        }
        if segments.is_empty() {
            return Err((
                "corridor.segment".into(),
                "a segment chain needs at least one [[corridor.segment]]".into(),
            ));
        }
        // Offset lines and mitres.
        let mut sides: [Vec<Vector2<f64>>; 2] = [Vec::new(), Vec::new()];
        let mut corners = Vec::new();
        for (k, sign) in [(0usize, 1.0), (1, -1.0)] {
            let s0 = &segments[0];
            sides[k].push(s0.start + sign * 0.5 * s0.width_m * s0.left());
            for i in 0..segments.len() - 1 {
                let (a, b) = (&segments[i], &segments[i + 1]);
                let pa = a.start + sign * 0.5 * a.width_m * a.left();
                let pb = b.start + sign * 0.5 * b.width_m * b.left();
                let m = intersect(pa, a.dir(), pb, b.dir())
                    .ok_or_else(|| (f(i + 1, "turn"), "parallel segments".to_string()))?;
                sides[k].push(m);
            }
            let sl = segments.last().unwrap();
            sides[k].push(sl.end + sign * 0.5 * sl.width_m * sl.left());
        }
        for i in 0..segments.len() - 1 {
            let alpha = segments[i + 1].heading_rad - segments[i].heading_rad;
            // A left turn's inner side is the left wall.
            let (inner, outer) = if alpha > 0.0 {
                (sides[0][i + 1], sides[1][i + 1])
            } else {
                (sides[1][i + 1], sides[0][i + 1])
            };
            corners.push(Corner {
                alpha_rad: alpha,
                inner,
                outer,
            });
        }
        // Every wall edge must run the way its segment runs: a corner too sharp for the
        // segment lengths turns an edge backwards (the walls would cross).
        for (k, side) in sides.iter().enumerate() {
            for (i, w) in side.windows(2).enumerate() {
                if (w[1] - w[0]).dot(&segments[i].dir()) <= 1e-9 {
                    return Err((
                        f(i, "length_m"),
                        format!(
                            "segment {i} is too short for its corners: its {} wall would run backwards \
                             (walls self-intersect); lengthen it or soften the turns",
                            if k == 0 { "left" } else { "right" }
                        ),
                    ));
                }
            }
        }
        let mut walls = vec![
            Wall {
                name: "left wall".into(),
                points: sides[0].clone(),
            },
            Wall {
                name: "right wall".into(),
                points: sides[1].clone(),
            },
        ];
        if matches!(ends, Ends::Closed | Ends::ClosedStart) {
            walls.push(Wall {
                name: "start cap".into(),
                points: vec![sides[0][0], sides[1][0]],
            });
        }
        if matches!(ends, Ends::Closed | Ends::ClosedEnd) {
            walls.push(Wall {
                name: "end cap".into(),
                points: vec![*sides[0].last().unwrap(), *sides[1].last().unwrap()],
            });
        }
        let c = Corridor {
            walls,
            segments,
            corners,
            map: None,
        };
        c.check_self_intersection("corridor.segment")?;
        Ok(c)
    }

    /// Walls given directly (`field` names them in errors).
    pub fn from_walls(walls: Vec<Wall>, field: &str) -> Result<Self, CorridorError> {
        for (i, w) in walls.iter().enumerate() {
            if w.points.len() < 2 {
                return Err((
                    format!("{field}[{i}].points"),
                    format!("wall `{}` needs at least 2 points", w.name),
                ));
            }
            if let Some(p) = w
                .points
                .iter()
                .find(|p| !(p.x.is_finite() && p.y.is_finite() && p.norm() < 1e5))
            {
                return Err((
                    format!("{field}[{i}].points"),
                    format!("wall `{}`: point {p:?} is not finite or beyond 1e5 m", w.name),
                ));
            }
            if w.points.windows(2).any(|e| (e[1] - e[0]).norm() < 1e-9) {
                return Err((
                    format!("{field}[{i}].points"),
                    format!("wall `{}` repeats a point", w.name),
                ));
            }
        }
        let c = Corridor {
            walls,
            segments: Vec::new(),
            corners: Vec::new(),
            map: None,
        };
        c.check_self_intersection(field)?;
        Ok(c)
    }

    fn check_self_intersection(&self, field: &str) -> Result<(), CorridorError> {
        let edges: Vec<(usize, usize, Vector2<f64>, Vector2<f64>)> = self
            .walls
            .iter()
            .enumerate()
            .flat_map(|(wi, w)| w.points.windows(2).enumerate().map(move |(ei, e)| (wi, ei, e[0], e[1])))
            .collect();
        for (n, a) in edges.iter().enumerate() {
            for b in &edges[n + 1..] {
                let adjacent = a.0 == b.0 && a.1.abs_diff(b.1) <= 1;
                if !adjacent && segments_cross(a.2, a.3, b.2, b.3) {
                    let where_ = if self.segments.is_empty() {
                        format!(
                            "{field}[{}] (`{}`) edge {} crosses `{}` edge {}",
                            a.0, self.walls[a.0].name, a.1, self.walls[b.0].name, b.1
                        )
                    } else {
                        format!("the walls of segments {} and {} cross", a.1.min(b.1), a.1.max(b.1))
                    };
                    return Err((field.to_owned(), format!("self-intersecting walls: {where_}")));
                }
            }
        }
        Ok(())
    }

    /// For a segment chain: whether `p` lies inside the corridor (the polygon of the two
    /// side walls, closed across both ends). `None` for explicit walls and maps.
    pub fn contains(&self, p: Vector2<f64>) -> Option<bool> {
        if self.segments.is_empty() || self.walls.len() < 2 || self.map.is_some() {
            return None;
        }
        let poly: Vec<Vector2<f64>> = self.walls[0]
            .points
            .iter()
            .chain(self.walls[1].points.iter().rev())
            .copied()
            .collect();
        let mut inside = false;
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
                inside = !inside;
            }
        }
        Some(inside)
    }

    /// Distance from `p` to the nearest wall (m).
    pub fn distance_to_walls(&self, p: Vector2<f64>) -> f64 {
        self.walls
            .iter()
            .flat_map(|w| w.points.windows(2).map(|e| point_segment_distance(p, e[0], e[1])))
            .fold(f64::INFINITY, f64::min)
    }
}

/// Distance from `p` to the segment `a`-`b` (to `a` when the segment is a point).
pub fn point_segment_distance(p: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let ab = b - a;
    if ab.norm_squared() == 0.0 {
        return (p - a).norm();
    }
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (a + t * ab - p).norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::angle::Angle;

    fn seg(turn: Option<f64>, length_m: f64, width_m: f64) -> SegmentSpec {
        SegmentSpec {
            turn: turn.map(Angle::from_rad),
            length_m,
            width_m,
        }
    }

    #[test]
    fn right_angle_chain_has_mitred_corners() {
        let c = Corridor::chain(
            Vector2::zeros(),
            0.0,
            &[seg(None, 2.0, 0.4), seg(Some(-PI / 2.0), 2.0, 0.6)],
            Ends::Open,
            0.15,
        )
        .unwrap();
        // Right turn: the inner side is the right wall (y = -0.2 on segment 0, x = 2 - 0.3
        // on segment 1); the inner corner is where they meet.
        let k = c.corners[0];
        assert!((k.inner - Vector2::new(1.7, -0.2)).norm() < 1e-12, "{:?}", k.inner);
        assert!((k.outer - Vector2::new(2.3, 0.2)).norm() < 1e-12, "{:?}", k.outer);
        assert_eq!(c.walls.len(), 2);
        assert!((c.distance_to_walls(Vector2::new(0.5, 0.0)) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_chains() {
        let e = Corridor::chain(Vector2::zeros(), 0.0, &[seg(None, 2.0, 0.1)], Ends::Open, 0.146).unwrap_err();
        assert_eq!(e.0, "corridor.segment[0].width_m");
        let e = Corridor::chain(
            Vector2::zeros(),
            0.0,
            &[seg(None, 2.0, 0.4), seg(Some(PI), 1.0, 0.4)],
            Ends::Open,
            0.1,
        )
        .unwrap_err();
        assert_eq!(e.0, "corridor.segment[1].turn");
        // A segment shorter than its corners' mitres.
        let e = Corridor::chain(
            Vector2::zeros(),
            0.0,
            &[seg(None, 2.0, 0.6), seg(Some(2.5), 0.1, 0.6), seg(Some(2.5), 2.0, 0.6)],
            Ends::Open,
            0.1,
        )
        .unwrap_err();
        assert_eq!(e.0, "corridor.segment[1].length_m", "{e:?}");
    }

    #[test]
    fn crossing_walls_are_rejected() {
        let w = |name: &str, pts: &[[f64; 2]]| Wall {
            name: name.into(),
            points: pts.iter().map(|p| Vector2::new(p[0], p[1])).collect(),
        };
        let e = Corridor::from_walls(
            vec![w("a", &[[0.0, 0.0], [2.0, 2.0]]), w("b", &[[0.0, 2.0], [2.0, 0.0]])],
            "corridor.wall",
        )
        .unwrap_err();
        assert!(e.1.contains("self-intersecting"), "{e:?}");
        let e = Corridor::from_walls(
            vec![w("z", &[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, -1.0]])],
            "corridor.wall",
        )
        .unwrap_err();
        assert!(e.1.contains("`z`"), "{e:?}");
    }
}
