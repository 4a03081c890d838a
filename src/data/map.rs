//! An occupancy map as corridor walls: the boundary between passable and blocked cells
//! traced into closed loops along the cell edges, drawn through the midpoints of its
//! unit edges (which cuts each corner of the staircase by at most 0.354 cells and makes
//! a diagonal wall a straight line), simplified by Douglas-Peucker within
//! [`TOLERANCE_CELLS`], and cut into walls of at most [`WALL_EDGES`] edges. Every wall
//! lies within [`WALL_ERROR_CELLS`] of the boundary of the blocked cells' squares
//! (docs/MODEL.md section 12).
//!
//! A cell is blocked when it is occupied, when it is unknown and the scene does not say
//! unknown space is free, and everywhere outside the map, so the map's border is a wall
//! wherever free space reaches it.

use std::path::PathBuf;

use nalgebra::Vector2;

use crate::data::corridor::Wall;
use crate::spec::occupancy::{Cell, OccupancyGrid};

/// How far the simplification may move a wall off the midpoint contour (cells).
pub const TOLERANCE_CELLS: f64 = 0.1;

/// How far a wall may lie from the boundary of the blocked cells' squares (cells): the
/// midpoint contour's corner cut, `sqrt(2) / 4`, plus [`TOLERANCE_CELLS`].
pub const WALL_ERROR_CELLS: f64 = std::f64::consts::SQRT_2 / 4.0 + TOLERANCE_CELLS;

/// The most edges in one wall: long loops are cut so that contact and clearance queries
/// see only the walls near the robot.
pub const WALL_EDGES: usize = 32;

/// A map read for a corridor: the grid, which cells block, and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct MapCorridor {
    /// The map's YAML file.
    pub path: PathBuf,
    /// The grid as read.
    pub grid: OccupancyGrid,
    /// Whether unknown cells are free (the scene's `unknown = "free"`).
    pub unknown_free: bool,
    /// Per cell, bottom row first: whether it blocks the robot.
    pub blocked: Vec<bool>,
}

impl MapCorridor {
    /// The map `grid` read from `path`; unknown cells block unless `unknown_free`.
    pub fn new(grid: OccupancyGrid, path: PathBuf, unknown_free: bool) -> Self {
        let blocked = grid
            .cells
            .iter()
            .map(|c| match c {
                Cell::Free => false,
                Cell::Occupied => true,
                Cell::Unknown => !unknown_free,
            })
            .collect();
        Self {
            path,
            grid,
            unknown_free,
            blocked,
        }
    }

    /// Cell size (m).
    pub fn resolution_m(&self) -> f64 {
        self.grid.meta.resolution_m
    }

    /// Whether cell (`col`, `row`) blocks; every cell outside the map does.
    pub fn is_blocked(&self, col: i64, row: i64) -> bool {
        if col < 0 || row < 0 || col >= self.grid.width as i64 || row >= self.grid.height as i64 {
            return true;
        }
        self.blocked[row as usize * self.grid.width + col as usize]
    }

    /// The lattice point (`i`, `j`) (cell corners; (0, 0) is the origin) in world
    /// coordinates (m).
    pub fn lattice(&self, i: f64, j: f64) -> Vector2<f64> {
        let r = self.resolution_m();
        let [x0, y0, yaw] = self.grid.meta.origin;
        let (s, c) = yaw.sin_cos();
        let (u, v) = (i * r, j * r);
        Vector2::new(x0 + c * u - s * v, y0 + s * u + c * v)
    }

    /// The centre of cell (`col`, `row`) in world coordinates (m).
    pub fn center(&self, col: i64, row: i64) -> Vector2<f64> {
        self.lattice(col as f64 + 0.5, row as f64 + 0.5)
    }

    /// The cell holding world point `p` (may lie outside the map).
    pub fn cell_of(&self, p: Vector2<f64>) -> (i64, i64) {
        let r = self.resolution_m();
        let [x0, y0, yaw] = self.grid.meta.origin;
        let (s, c) = yaw.sin_cos();
        let d = p - Vector2::new(x0, y0);
        let (u, v) = (c * d.x + s * d.y, -s * d.x + c * d.y);
        ((u / r).floor() as i64, (v / r).floor() as i64)
    }

    /// The map's extent in world coordinates (m): the least and greatest x and y of its
    /// four corners, the origin's yaw applied.
    pub fn extent(&self) -> (Vector2<f64>, Vector2<f64>) {
        let (w, h) = (self.grid.width as f64, self.grid.height as f64);
        let corners = [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h)].map(|(i, j)| self.lattice(i, j));
        let lo = corners.iter().fold(Vector2::repeat(f64::INFINITY), |a, c| a.inf(c));
        let hi = corners.iter().fold(Vector2::repeat(f64::NEG_INFINITY), |a, c| a.sup(c));
        (lo, hi)
    }

    /// Whether the map holds cell (`col`, `row`).
    pub fn inside(&self, col: i64, row: i64) -> bool {
        col >= 0 && row >= 0 && col < self.grid.width as i64 && row < self.grid.height as i64
    }

    /// The boundary loops between passable and blocked cells, in lattice coordinates,
    /// each closed (its first point not repeated) and running with free space on its
    /// left, reduced to the points where it turns.
    pub fn boundary_loops(&self) -> Vec<Vec<[i64; 2]>> {
        let (w, h) = (self.grid.width as i64, self.grid.height as i64);
        let stride = (w + 1) as usize;
        let vid = |i: i64, j: i64| j as usize * stride + i as usize;
        // Outgoing edge directions per lattice point: bit d for direction d
        // (0 +x, 1 +y, 2 -x, 3 -y).
        let mut out = vec![0u8; stride * (h + 1) as usize];
        for r in 0..h {
            for c in 0..w {
                if self.is_blocked(c, r) {
                    continue;
                }
                if self.is_blocked(c, r - 1) {
                    out[vid(c, r)] |= 1;
                }
                if self.is_blocked(c + 1, r) {
                    out[vid(c + 1, r)] |= 2;
                }
                if self.is_blocked(c, r + 1) {
                    out[vid(c + 1, r + 1)] |= 4;
                }
                if self.is_blocked(c - 1, r) {
                    out[vid(c, r + 1)] |= 8;
                }
            }
        }
        const STEP: [[i64; 2]; 4] = [[1, 0], [0, 1], [-1, 0], [0, -1]];
        let mut loops = Vec::new();
        for j in 0..=h {
            for i in 0..=w {
                while out[vid(i, j)] != 0 {
                    let start = [i, j];
                    let mut d = out[vid(i, j)].trailing_zeros() as usize;
                    let mut p = start;
                    let mut pts = Vec::new();
                    let mut last_d = usize::MAX;
                    loop {
                        if d != last_d {
                            pts.push(p);
                        }
                        out[vid(p[0], p[1])] &= !(1 << d);
                        p = [p[0] + STEP[d][0], p[1] + STEP[d][1]];
                        last_d = d;
                        if p == start {
                            break;
                        }
                        // Left turn first, then straight, then right: at a point where
                        // two free cells touch diagonally the loop keeps to one of them.
                        let bits = out[vid(p[0], p[1])];
                        d = [(d + 1) % 4, d, (d + 3) % 4]
                            .into_iter()
                            .find(|k| bits & (1 << k) != 0)
                            .expect("a boundary loop continues at every point it enters");
                    }
                    // The start point is a corner only if the loop turns there.
                    if pts.len() > 1 && last_d == out_dir(pts[0], pts[1]) {
                        pts.remove(0);
                    }
                    loops.push(pts);
                }
            }
        }
        loops
    }

    /// The map's walls: every boundary loop's midpoint contour simplified within
    /// [`TOLERANCE_CELLS`] and cut into walls of at most [`WALL_EDGES`] edges, in world
    /// coordinates.
    pub fn walls(&self) -> Vec<Wall> {
        let mut walls = Vec::new();
        for (k, lp) in self.boundary_loops().iter().enumerate() {
            let pts = midpoint_contour(lp);
            let mut closed = simplify_closed(&pts, TOLERANCE_CELLS);
            closed.push(closed[0]);
            let pieces = (closed.len() - 1).div_ceil(WALL_EDGES);
            for j in 0..pieces {
                let a = j * WALL_EDGES;
                let b = ((j + 1) * WALL_EDGES).min(closed.len() - 1);
                walls.push(Wall {
                    name: if pieces == 1 {
                        format!("map wall {k}")
                    } else {
                        format!("map wall {k}.{j}")
                    },
                    points: closed[a..=b].iter().map(|p| self.lattice(p[0], p[1])).collect(),
                });
            }
        }
        walls
    }
}

/// The closed polygon through the midpoints of a loop's unit edges, given the loop by
/// its turning points: each straight run contributes its first and last unit edge's
/// midpoints (the ones between are on the line joining them).
pub fn midpoint_contour(lp: &[[i64; 2]]) -> Vec<[f64; 2]> {
    let n = lp.len();
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(2 * n);
    for k in 0..n {
        let (a, b) = (lp[k], lp[(k + 1) % n]);
        let (dx, dy) = ((b[0] - a[0]).signum() as f64, (b[1] - a[1]).signum() as f64);
        let (a, b) = ([a[0] as f64, a[1] as f64], [b[0] as f64, b[1] as f64]);
        let first = [a[0] + 0.5 * dx, a[1] + 0.5 * dy];
        let last = [b[0] - 0.5 * dx, b[1] - 0.5 * dy];
        out.push(first);
        if last != first {
            out.push(last);
        }
    }
    out
}

/// A segment chain drawn into an occupancy grid at `resolution_m`: a cell is free when
/// its centre lies inside the corridor (its side walls closed across both ends), with
/// `margin_m` of occupied cells around it; the grid's origin is the lower-left corner of
/// that margin. `None` for a corridor that is not a segment chain. The way to hand a
/// segment corridor to tools that read maps, and to hold a map's walls to a corridor's.
pub fn rasterize(
    corridor: &crate::data::corridor::Corridor,
    resolution_m: f64,
    margin_m: f64,
) -> Option<OccupancyGrid> {
    use crate::spec::occupancy::MapMeta;
    corridor.contains(Vector2::zeros())?;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in corridor.walls.iter().flat_map(|w| w.points.iter()) {
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
    }
    let origin = [lo[0] - margin_m, lo[1] - margin_m];
    let width = ((hi[0] - lo[0] + 2.0 * margin_m) / resolution_m).ceil() as usize;
    let height = ((hi[1] - lo[1] + 2.0 * margin_m) / resolution_m).ceil() as usize;
    let mut cells = vec![Cell::Occupied; width * height];
    for row in 0..height {
        for col in 0..width {
            let c = Vector2::new(
                origin[0] + (col as f64 + 0.5) * resolution_m,
                origin[1] + (row as f64 + 0.5) * resolution_m,
            );
            if corridor.contains(c) == Some(true) {
                cells[row * width + col] = Cell::Free;
            }
        }
    }
    Some(OccupancyGrid {
        meta: MapMeta::saved("corridor.pgm", resolution_m, origin),
        width,
        height,
        cells,
    })
}

fn out_dir(a: [i64; 2], b: [i64; 2]) -> usize {
    match ((b[0] - a[0]).signum(), (b[1] - a[1]).signum()) {
        (1, 0) => 0,
        (0, 1) => 1,
        (-1, 0) => 2,
        _ => 3,
    }
}

fn point_line_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (ab, ap) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
    let l2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if l2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (dx, dy) = (ap[0] - t * ab[0], ap[1] - t * ab[1]);
    (dx * dx + dy * dy).sqrt()
}

/// Douglas-Peucker on the open chain `pts[a..=b]`: marks the points kept in `keep`.
fn simplify_range(pts: &[[f64; 2]], a: usize, b: usize, tol: f64, keep: &mut [bool]) {
    let mut stack = vec![(a, b)];
    while let Some((a, b)) = stack.pop() {
        let mut far = (0.0, a);
        for (k, p) in pts.iter().enumerate().take(b).skip(a + 1) {
            let d = point_line_distance(*p, pts[a], pts[b]);
            if d > far.0 {
                far = (d, k);
            }
        }
        if far.0 > tol {
            keep[far.1] = true;
            stack.push((a, far.1));
            stack.push((far.1, b));
        }
    }
}

/// A closed polygon (first point not repeated) simplified by Douglas-Peucker: every
/// point and edge of `pts` lies within `tol` of the result, whose points are a subset.
pub fn simplify_closed(pts: &[[f64; 2]], tol: f64) -> Vec<[f64; 2]> {
    if pts.len() <= 3 {
        return pts.to_vec();
    }
    // Anchors: the first point and the point farthest from it.
    let d2 = |p: &[f64; 2]| (p[0] - pts[0][0]).powi(2) + (p[1] - pts[0][1]).powi(2);
    let far = (1..pts.len())
        .max_by(|a, b| d2(&pts[*a]).total_cmp(&d2(&pts[*b])))
        .expect("more than three points");
    let mut ring = pts.to_vec();
    ring.push(pts[0]);
    let mut keep = vec![false; ring.len()];
    keep[0] = true;
    keep[far] = true;
    simplify_range(&ring, 0, far, tol, &mut keep);
    simplify_range(&ring, far, ring.len() - 1, tol, &mut keep);
    let kept: Vec<[f64; 2]> = ring[..pts.len()]
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(p, _)| *p)
        .collect();
    if kept.len() >= 3 { kept } else { pts.to_vec() }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::spec::occupancy::MapMeta;

    /// A map from rows of text, top row first: `#` occupied, `.` free, `?` unknown.
    pub(crate) fn grid(rows: &[&str], resolution_m: f64) -> OccupancyGrid {
        let height = rows.len();
        let width = rows[0].len();
        let mut cells = vec![Cell::Unknown; width * height];
        for (y, row) in rows.iter().enumerate() {
            for (x, ch) in row.chars().enumerate() {
                cells[(height - 1 - y) * width + x] = match ch {
                    '#' => Cell::Occupied,
                    '.' => Cell::Free,
                    _ => Cell::Unknown,
                };
            }
        }
        OccupancyGrid {
            meta: MapMeta::saved("m.pgm", resolution_m, [0.0, 0.0]),
            width,
            height,
            cells,
        }
    }

    fn loop_area(lp: &[[i64; 2]]) -> f64 {
        let n = lp.len();
        (0..n)
            .map(|k| {
                let (a, b) = (lp[k], lp[(k + 1) % n]);
                (a[0] * b[1] - b[0] * a[1]) as f64
            })
            .sum::<f64>()
            / 2.0
    }

    #[test]
    fn loops_enclose_the_free_cells() {
        // A room of 5 x 3 free cells with one pillar inside and an unknown notch.
        let g = grid(&["#######", "#.....#", "#..#..?", "#.....#", "#######"], 0.1);
        let m = MapCorridor::new(g.clone(), "m.yaml".into(), false);
        let loops = m.boundary_loops();
        // Free space on the left: the room's outline counter-clockwise (+15 cells), the
        // pillar's clockwise (-1).
        let mut areas: Vec<f64> = loops.iter().map(|l| loop_area(l)).collect();
        areas.sort_by(f64::total_cmp);
        assert_eq!(areas, vec![-1.0, 15.0 - 1.0 + 1.0]);
        // With unknown space free the notch opens the room to the map's border.
        let open = MapCorridor::new(g, "m.yaml".into(), true);
        let total: f64 = open.boundary_loops().iter().map(|l| loop_area(l)).sum();
        assert_eq!(total, 15.0 - 1.0 + 1.0);
        // Two walls, the room's and the pillar's, within the room's square [0.1, 0.6].
        let walls = m.walls();
        assert_eq!(walls.len(), 2);
        let xs: Vec<f64> = walls.iter().flat_map(|w| w.points.iter().map(|p| p.x)).collect();
        assert!(xs.iter().all(|x| (0.1 - 1e-12..=0.6 + 1e-12).contains(x)), "{xs:?}");
        assert!(xs.iter().any(|x| *x < 0.1 + 0.05 + 1e-12) && xs.iter().any(|x| *x > 0.6 - 0.05 - 1e-12));
    }

    #[test]
    fn a_staircase_becomes_a_line_within_the_stated_error() {
        // A triangle of free cells under a 45-degree staircase of 40 steps (its loop as
        // turning points): the walls are a handful of lines, and every point of the
        // staircase (every unit edge's ends) lies within WALL_ERROR_CELLS of them.
        let mut lp = Vec::new();
        for k in 0..40 {
            lp.push([k, k]);
            lp.push([k + 1, k]);
        }
        lp.push([40, 40]);
        lp.push([0, 40]);
        let s = simplify_closed(&midpoint_contour(&lp), TOLERANCE_CELLS);
        assert!(s.len() <= 6, "{s:?}");
        let dist = |p: [f64; 2]| {
            (0..s.len())
                .map(|k| point_line_distance(p, s[k], s[(k + 1) % s.len()]))
                .fold(f64::INFINITY, f64::min)
        };
        let mut worst: f64 = 0.0;
        for k in 0..lp.len() {
            let (a, b) = (lp[k], lp[(k + 1) % lp.len()]);
            let n = (b[0] - a[0]).abs().max((b[1] - a[1]).abs());
            for t in 0..=n {
                let f = t as f64 / n as f64;
                let p = [
                    a[0] as f64 + f * (b[0] - a[0]) as f64,
                    a[1] as f64 + f * (b[1] - a[1]) as f64,
                ];
                worst = worst.max(dist(p));
            }
        }
        assert!(worst <= WALL_ERROR_CELLS + 1e-12, "{worst}");
        // The staircase's corners are the bound's first term, reached.
        assert!(worst >= std::f64::consts::SQRT_2 / 4.0 - 1e-9, "{worst}");
        // Without the midpoints the simplification keeps every step.
        let corners: Vec<[f64; 2]> = lp.iter().map(|p| [p[0] as f64, p[1] as f64]).collect();
        assert!(simplify_closed(&corners, TOLERANCE_CELLS).len() > 60);
    }

    #[test]
    fn cells_and_points_convert_both_ways_with_a_yaw() {
        let mut g = grid(&["...", "..."], 0.05);
        g.meta.origin = [1.0, -2.0, 0.3];
        let m = MapCorridor::new(g, "m.yaml".into(), false);
        for (c, r) in [(0, 0), (2, 1), (1, 0)] {
            assert_eq!(m.cell_of(m.center(c, r)), (c, r));
        }
        assert!(m.is_blocked(3, 0) && m.is_blocked(-1, 0) && !m.is_blocked(2, 1));
    }
}
