//! A leg's free strip on the map (docs/MODEL.md section 12.3, step 4): the lines legs run
//! along, their fits, and the strip across a line among the blocked cells of its slab.

use nalgebra::Vector2;

use super::{MAX_DEVIATION_M, MAX_SIDE_M};
use crate::data::map::{MapCorridor, WALL_ERROR_CELLS};

/// Distance from `p` along the unit vector `n` to the first blocked cell, less the walls'
/// tracing error and the march step (m), at most [`MAX_SIDE_M`].
pub fn free_distance(map: &MapCorridor, p: Vector2<f64>, n: Vector2<f64>) -> f64 {
    let res = map.resolution_m();
    let step = 0.25 * res;
    let margin = (WALL_ERROR_CELLS + 0.25) * res;
    let mut t = 0.0;
    while t <= MAX_SIDE_M + margin {
        let (c, r) = map.cell_of(p + t * n);
        if map.is_blocked(c, r) {
            return (t - margin).max(0.0);
        }
        t += step;
    }
    MAX_SIDE_M
}

/// The free strip along a line: the least free distance on each side and where.
pub(super) struct Strip {
    pub(super) left: (f64, Vector2<f64>),
    pub(super) right: (f64, Vector2<f64>),
}

impl Strip {
    pub(super) fn width(&self) -> f64 {
        self.left.0 + self.right.0
    }
}

/// The free strip along `l` between the projections of `a` and `b`: every blocked cell
/// (the outside of the map counts as blocked) whose square reaches into the slab between
/// those ends and within [`MAX_SIDE_M`] of the line blocks the offsets its square covers
/// across the line, widened by the walls' tracing error. The strip is the free interval
/// of offsets that holds the line; if a blocked cell lies on the line itself (the line
/// cuts a speckle or a wall's corner the grid path went round), the widest free interval
/// whose near edge lies within [`MAX_DEVIATION_M`] of it, which the line then moves to.
pub(super) fn strip(map: &MapCorridor, l: &Line, a: Vector2<f64>, b: Vector2<f64>) -> Strip {
    let (a, b) = (l.project(a), l.project(b));
    let len = (b - a).dot(&l.d).max(0.0);
    let n = l.left();
    let res = map.resolution_m();
    // A cell's square projected on the line's direction and across it: half extents.
    let (ht, ho) = (
        0.5 * res * (l.d.x.abs() + l.d.y.abs()),
        0.5 * res * (n.x.abs() + n.y.abs()),
    );
    let reach = ho + WALL_ERROR_CELLS * res;
    // Blocked offsets: (lowest, highest offset covered, where along the line).
    let mut blocked: Vec<(f64, f64, Vector2<f64>)> = Vec::new();
    let side = MAX_SIDE_M + reach;
    let corners = [a + side * n, a - side * n, b + side * n, b - side * n];
    let cells: Vec<(i64, i64)> = corners.iter().map(|p| map.cell_of(*p)).collect();
    let (c0, c1) = (
        cells.iter().map(|c| c.0).min().unwrap() - 1,
        cells.iter().map(|c| c.0).max().unwrap() + 1,
    );
    let (r0, r1) = (
        cells.iter().map(|c| c.1).min().unwrap() - 1,
        cells.iter().map(|c| c.1).max().unwrap() + 1,
    );
    for r in r0..=r1 {
        for c in c0..=c1 {
            if !map.is_blocked(c, r) {
                continue;
            }
            let q = map.center(c, r) - a;
            let t = q.dot(&l.d);
            if t < -ht || t > len + ht {
                continue;
            }
            let o = q.dot(&n);
            if o.abs() > side {
                continue;
            }
            blocked.push((o - reach, o + reach, a + t.clamp(0.0, len) * l.d));
        }
    }
    blocked.sort_by(|x, y| x.0.total_cmp(&y.0));
    // The free intervals between the blocked ones, within MAX_SIDE_M each side: (low,
    // its bounding point, high, its bounding point).
    let mut gaps: Vec<((f64, Vector2<f64>), (f64, Vector2<f64>))> = Vec::new();
    let mut low = (-MAX_SIDE_M, a);
    for (lo, hi, at) in &blocked {
        if *lo > low.0 {
            gaps.push((low, (lo.min(MAX_SIDE_M), *at)));
        }
        if *hi > low.0 {
            low = (*hi, *at);
        }
    }
    if low.0 < MAX_SIDE_M {
        gaps.push((low, (MAX_SIDE_M, a)));
    }
    let holding = gaps.iter().find(|g| g.0.0 <= 0.0 && g.1.0 >= 0.0);
    let near = || {
        gaps.iter()
            .filter(|g| g.0.0.abs().min(g.1.0.abs()) <= MAX_DEVIATION_M)
            .max_by(|x, y| (x.1.0 - x.0.0).total_cmp(&(y.1.0 - y.0.0)))
    };
    match holding.or_else(near) {
        // Offsets to the left are positive: the strip reaches `high` to the left and
        // `-low` to the right of the line.
        Some((lo, hi)) => Strip {
            left: *hi,
            right: (-lo.0, lo.1),
        },
        None => Strip {
            left: (0.0, a),
            right: (0.0, a),
        },
    }
}

/// The width of the straight strip along the chord from `a` to `b`; `None` for a chord
/// of no length.
pub(super) fn chord_width(map: &MapCorridor, a: Vector2<f64>, b: Vector2<f64>) -> Option<f64> {
    let d = b - a;
    (d.norm() >= 1e-9).then(|| strip(map, &Line { p: a, d: d.normalize() }, a, b).width())
}

/// A straight line: a point on it and its unit direction.
#[derive(Clone, Copy, Debug)]
pub(super) struct Line {
    pub(super) p: Vector2<f64>,
    pub(super) d: Vector2<f64>,
}

impl Line {
    pub(super) fn left(&self) -> Vector2<f64> {
        Vector2::new(-self.d.y, self.d.x)
    }
    pub(super) fn project(&self, q: Vector2<f64>) -> Vector2<f64> {
        self.p + (q - self.p).dot(&self.d) * self.d
    }
}

/// The total-least-squares line through `pts`, directed along `along`.
pub(super) fn fit(pts: &[Vector2<f64>], along: Vector2<f64>) -> Line {
    let n = pts.len() as f64;
    let c = pts.iter().sum::<Vector2<f64>>() / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in pts {
        let d = p - c;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let mut d = Vector2::new(angle.cos(), angle.sin());
    if d.dot(&along) < 0.0 {
        d = -d;
    }
    Line { p: c, d }
}

/// Whether every point of the line from `a` to `b`, sampled every half cell, lies on a
/// cell with at least `needed_m` of `clearance`.
pub(super) fn clear_line(
    map: &MapCorridor,
    clearance: &crate::analysis::route::clearance::Clearance,
    needed_m: f64,
    a: Vector2<f64>,
    b: Vector2<f64>,
) -> bool {
    let step = 0.5 * map.resolution_m();
    let n = ((b - a).norm() / step).ceil().max(1.0) as usize;
    (0..=n).all(|k| {
        let (c, r) = map.cell_of(a + (k as f64 / n as f64) * (b - a));
        clearance.at(c, r) >= needed_m
    })
}
