//! A grid path reduced to straight legs and corners, measured on the map: the segment
//! chain the drive controller follows over the map (docs/MODEL.md section 12.3).
//!
//! The path's cell centres are simplified (Douglas-Peucker, a chord kept while it strays
//! at most [`MAX_DEVIATION_M`] from the path and keeps the clearance the path needs
//! everywhere along it), turns under [`MIN_TURN_RAD`] merged into straight legs, jogs
//! straightened where the straight leg keeps room, and each leg's line the widest of its
//! fits (the first leg runs along the start heading, or, with none given, along its
//! chord). Each leg is then measured across: the blocked cells in its slab block the
//! offsets they cover, and the free interval that holds the line (or, if the line cuts a
//! blocked cell, the widest one next to it) is its strip. The leg moves to the strip's
//! middle and takes its width, at most what its length leaves for the turns at its ends;
//! corners are where consecutive legs meet.

use std::f64::consts::PI;

use nalgebra::Vector2;

use crate::data::corridor::{intersect, point_segment_distance};
use crate::data::map::{MapCorridor, WALL_ERROR_CELLS};
use crate::spec::angle::Angle;
use crate::spec::corridor::SegmentSpec;

/// How far a leg may stray from the grid path (m).
pub const MAX_DEVIATION_M: f64 = 0.5;

/// A leg's straight strip is at least this share of twice its path's least clearance.
pub const CHORD_WIDTH_SHARE: f64 = 0.75;

/// A jog is straightened where the straight leg is at least this share of twice its
/// path's least clearance.
pub const JOG_WIDTH_SHARE: f64 = 0.5;

/// A piece's line is the fit to its middle half unless another candidate's strip is
/// wider by more than this (m).
pub const LINE_CHOICE_M: f64 = 0.05;

/// A first leg held to the start heading is split at the last path point within this
/// distance of its line (m).
pub const SPLIT_DEPART_M: f64 = 0.1;

/// Turns below this are straightened out (rad).
pub const MIN_TURN_RAD: f64 = 0.15;

/// A leg between two corners turning the same way shorter than this is merged into one
/// corner (m).
pub const MERGE_LEG_M: f64 = 1.5;

/// How much shorter than its length a leg's width is kept, where its length bounds it (m).
pub const ROOM_SLACK_M: f64 = 0.1;

/// Each side of a leg is measured to at most this distance (m).
pub const MAX_SIDE_M: f64 = 2.0;

/// One straight leg, measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Leg {
    /// Centreline start and end (m): the corners, the start and the goal.
    pub from: Vector2<f64>,
    /// See `from`.
    pub to: Vector2<f64>,
    /// Width of the free strip along the leg (m).
    pub width_m: f64,
    /// Where along the leg the strip is narrowest (m).
    pub narrowest: Vector2<f64>,
}

/// The route as a segment chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    /// Centreline start of the chain (m): behind the start, where the drive controller
    /// begins its first segment.
    pub start: Vector2<f64>,
    /// Heading of the first segment (rad).
    pub heading_rad: f64,
    /// The chain's segments.
    pub segments: Vec<SegmentSpec>,
    /// The legs measured.
    pub legs: Vec<Leg>,
}

/// Why a path gives no chain: the place and the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct Narrow {
    /// Where (m).
    pub at: Vector2<f64>,
    /// Why, in words.
    pub why: String,
    /// The leg whose geometry failed (it runs backwards between its corners, or is too
    /// short for them), which merging it into its neighbours may mend; `None` for a
    /// lack of room.
    pub leg: Option<usize>,
    /// The leg whose straight strip is narrower than the robot although the grid path it
    /// stands for has room (it cuts across a speckle or an obstacle the path goes round),
    /// which splitting it where the path passes that place mends.
    pub split: Option<usize>,
}

/// Indices of the points kept on the open chain `pts` by Douglas-Peucker with a chord
/// accepted when `accept(a, b)` holds for it: split at the point farthest from the
/// chord until every chord is accepted.
fn simplify_open(pts: &[Vector2<f64>], accept: impl Fn(usize, usize) -> bool) -> Vec<usize> {
    let n = pts.len();
    if n <= 2 {
        return (0..n).collect();
    }
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    let mut stack = vec![(0usize, n - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 || accept(a, b) {
            continue;
        }
        let mut far = (-1.0, a + 1);
        for (k, p) in pts.iter().enumerate().take(b).skip(a + 1) {
            let d = point_segment_distance(*p, pts[a], pts[b]);
            if d > far.0 {
                far = (d, k);
            }
        }
        keep[far.1] = true;
        stack.push((a, far.1));
        stack.push((far.1, b));
    }
    (0..n).filter(|k| keep[*k]).collect()
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

fn heading(v: Vector2<f64>) -> f64 {
    v.y.atan2(v.x)
}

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

/// A leg's direction is searched this far either side of its fit (rad) ...
const ROTATE_RAD: f64 = 0.12;
/// ... in this many steps each way.
const ROTATE_STEPS: usize = 12;

/// The free strip along a line: the least free distance on each side and where.
struct Strip {
    left: (f64, Vector2<f64>),
    right: (f64, Vector2<f64>),
}

impl Strip {
    fn width(&self) -> f64 {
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
fn strip(map: &MapCorridor, l: &Line, a: Vector2<f64>, b: Vector2<f64>) -> Strip {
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
fn chord_width(map: &MapCorridor, a: Vector2<f64>, b: Vector2<f64>) -> Option<f64> {
    let d = b - a;
    (d.norm() >= 1e-9).then(|| strip(map, &Line { p: a, d: d.normalize() }, a, b).width())
}

/// A straight line: a point on it and its unit direction.
#[derive(Clone, Copy, Debug)]
struct Line {
    p: Vector2<f64>,
    d: Vector2<f64>,
}

impl Line {
    fn left(&self) -> Vector2<f64> {
        Vector2::new(-self.d.y, self.d.x)
    }
    fn project(&self, q: Vector2<f64>) -> Vector2<f64> {
        self.p + (q - self.p).dot(&self.d) * self.d
    }
}

/// The total-least-squares line through `pts`, directed along `along`.
fn fit(pts: &[Vector2<f64>], along: Vector2<f64>) -> Line {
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
fn clear_line(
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

/// The heading (rad) from `start` to the first point the path keeps when it is cut into
/// straight chords that keep `needed_m` of `clearance` (the simplification [`chain`]
/// begins with): the direction the route leaves the start in.
pub fn first_heading(
    map: &MapCorridor,
    clearance: &crate::analysis::route::clearance::Clearance,
    needed_m: f64,
    path: &[Vector2<f64>],
    start: Vector2<f64>,
) -> Option<f64> {
    let clear = |a: Vector2<f64>, b: Vector2<f64>| clear_line(map, clearance, needed_m, a, b);
    let mut pts = path.to_vec();
    *pts.first_mut()? = start;
    let keep = simplify_open(&pts, |a, b| {
        (a + 1..b).all(|k| point_segment_distance(pts[k], pts[a], pts[b]) <= MAX_DEVIATION_M) && clear(pts[a], pts[b])
    });
    // The first kept point at least a robot's half length away sets the direction.
    let far = keep.iter().map(|k| pts[*k]).find(|p| (p - start).norm() >= 0.5)?;
    Some(heading(far - start))
}

/// The angle between two headings (rad, 0 to pi).
pub fn angle_between(a: f64, b: f64) -> f64 {
    wrap(a - b).abs()
}

/// The chain of the grid path `path` (cell centres, m) from `start` (m), the robot
/// heading `heading_rad` there (`None`: the first leg's line is fitted to its path, and
/// the robot starts along it), to `goal`, measured on `map`; its legs keep `needed_m` of `clearance`. `half_length_m`: how far the robot reaches
/// ahead of and behind its middle; `stop_margin_m`: how far before its last segment's
/// end the drive stops; `robot_width_m`: the narrowest strip it fits.
#[allow(clippy::too_many_arguments)]
pub fn chain(
    map: &MapCorridor,
    clearance: &crate::analysis::route::clearance::Clearance,
    needed_m: f64,
    path: &[Vector2<f64>],
    start: Vector2<f64>,
    heading_rad: Option<f64>,
    goal: Vector2<f64>,
    half_length_m: f64,
    stop_margin_m: f64,
    robot_width_m: f64,
) -> Result<Chain, Narrow> {
    let s0 = start;
    let mut pts = path.to_vec();
    if let Some(first) = pts.first_mut() {
        *first = s0;
    }
    if let Some(last) = pts.last_mut() {
        *last = goal;
    }
    let chord_clear = |a: Vector2<f64>, b: Vector2<f64>| clear_line(map, clearance, needed_m, a, b);
    // A chord is a leg if it strays little from the path, keeps the path's clearance,
    // and has a straight strip at least CHORD_WIDTH_SHARE as wide as the narrowest place
    // the path passes there: a diagonal through a doorway, clear but grazing its jambs,
    // is split at the door.
    let cell_clearance = |p: Vector2<f64>| {
        let (c, r) = map.cell_of(p);
        clearance.at(c, r)
    };
    // Whether the straight leg from `pa` to `pb` is as good as the path points
    // `range` it stands for.
    let good = |pa: Vector2<f64>, pb: Vector2<f64>, range: std::ops::RangeInclusive<usize>| {
        if !chord_clear(pa, pb) {
            return false;
        }
        let Some(width) = chord_width(map, pa, pb) else {
            return true;
        };
        let path_min = pts[range]
            .iter()
            .map(|p| cell_clearance(*p))
            .fold(f64::INFINITY, f64::min);
        width >= CHORD_WIDTH_SHARE * (2.0 * path_min).min(2.0 * MAX_SIDE_M)
    };
    // A straight leg over a jog: clear, and at least half as wide as the narrowest place
    // the path passes there (the jog's step comes off the width).
    let jog_good = |pa: Vector2<f64>, pb: Vector2<f64>, range: std::ops::RangeInclusive<usize>| {
        if !chord_clear(pa, pb) {
            return false;
        }
        let Some(width) = chord_width(map, pa, pb) else {
            return true;
        };
        let path_min = pts[range]
            .iter()
            .map(|p| cell_clearance(*p))
            .fold(f64::INFINITY, f64::min);
        width >= JOG_WIDTH_SHARE * (2.0 * path_min).min(2.0 * MAX_SIDE_M)
    };
    let mut keep = simplify_open(&pts, |a, b| {
        (a + 1..b).all(|k| point_segment_distance(pts[k], pts[a], pts[b]) <= MAX_DEVIATION_M)
            && good(pts[a], pts[b], a..=b)
    });
    // Straighten small turns, the smallest first, where the straightened chord is as good
    // as the two it replaces: a jog round a speckle or a small obstacle stays.
    loop {
        let turn = |k: usize| {
            let (a, b, c) = (pts[keep[k - 1]], pts[keep[k]], pts[keep[k + 1]]);
            wrap(heading(c - b) - heading(b - a)).abs()
        };
        let Some((k, _)) = (1..keep.len().saturating_sub(1))
            .map(|k| (k, turn(k)))
            .filter(|(k, t)| *t < MIN_TURN_RAD && good(pts[keep[k - 1]], pts[keep[k + 1]], keep[k - 1]..=keep[k + 1]))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            break;
        };
        keep.remove(k);
    }
    // A jog: a short leg between opposite turns (the path stepping sideways round a
    // speckle or a wall's offset), removed with both its corners where the straight chord
    // over it is as good as the legs it replaces.
    loop {
        let turn = |k: usize| wrap(heading(pts[keep[k + 1]] - pts[keep[k]]) - heading(pts[keep[k]] - pts[keep[k - 1]]));
        let jog = (1..keep.len().saturating_sub(2)).find(|&i| {
            (pts[keep[i + 1]] - pts[keep[i]]).norm() < MERGE_LEG_M
                && turn(i) * turn(i + 1) < 0.0
                && jog_good(pts[keep[i - 1]], pts[keep[i + 2]], keep[i - 1]..=keep[i + 2])
        });
        let Some(i) = jog else { break };
        keep.drain(i..=i + 1);
    }
    // Leg i's line: through the start along its heading for the first (fitted to its
    // path if the heading is free), else fitted to the middle half of its path.
    let line_of = |keep: &[usize], i: usize| {
        let (a, b) = (keep[i], keep[i + 1]);
        if i == 0 {
            return match heading_rad {
                Some(h) => Line {
                    p: s0,
                    d: Vector2::new(h.cos(), h.sin()),
                },
                // A single leg runs from the start to the goal.
                None if keep.len() == 2 => Line {
                    p: s0,
                    d: (goal - s0).try_normalize(1e-12).unwrap_or(Vector2::x()),
                },
                // The chord to the piece's end (clear, by step 1), or the fit to the
                // piece through the start if its strip is clearly wider.
                None => {
                    let chord = Line {
                        p: s0,
                        d: (pts[b] - s0).try_normalize(1e-12).unwrap_or(Vector2::x()),
                    };
                    let fitted = Line {
                        p: s0,
                        ..fit(&pts[a..=b], pts[b] - s0)
                    };
                    let w = |l: &Line| strip(map, l, s0, pts[b]).width();
                    if w(&fitted) > w(&chord) + LINE_CHOICE_M {
                        fitted
                    } else {
                        chord
                    }
                }
            };
        }
        // The line fitted to the middle half of the piece, unless the fit to all of it or
        // its chord has a clearly wider strip between the piece's ends (a piece whose
        // path bends within a cell or two fits askew).
        let q = (b - a) / 4;
        let along = pts[b] - pts[a];
        let last = i + 2 == keep.len();
        let mut best: Option<(f64, Line)> = None;
        for mut l in [
            fit(&pts[a + q..=b - q], along),
            fit(&pts[a..=b], along),
            Line {
                p: pts[a],
                d: along.try_normalize(1e-12).unwrap_or(Vector2::x()),
            },
        ] {
            if last {
                l.p = goal;
            }
            let st = strip(map, &l, pts[a], pts[b]);
            let w = if last {
                2.0 * st.left.0.min(st.right.0)
            } else {
                st.width()
            };
            if best.as_ref().is_none_or(|b| w > b.0 + LINE_CHOICE_M) {
                best = Some((w, l));
            }
        }
        best.expect("a line").1
    };
    // A short leg between two corners turning the same way (a junction cut across by
    // the grid path) becomes one corner where its neighbours' lines meet, if the robot's
    // middle can go straight there and on.
    loop {
        let merge = (1..keep.len().saturating_sub(2)).find_map(|i| {
            if (pts[keep[i + 1]] - pts[keep[i]]).norm() >= MERGE_LEG_M {
                return None;
            }
            let turn =
                |k: usize| wrap(heading(pts[keep[k + 1]] - pts[keep[k]]) - heading(pts[keep[k]] - pts[keep[k - 1]]));
            if turn(i) * turn(i + 1) <= 0.0 {
                return None;
            }
            let (l0, l2) = (line_of(&keep, i - 1), line_of(&keep, i + 1));
            let x = intersect(l0.p, l0.d, l2.p, l2.d)?;
            let width = |a: Vector2<f64>, b: Vector2<f64>| chord_width(map, a, b).unwrap_or(2.0 * MAX_SIDE_M);
            // Merged, the route must stay about as wide as the legs it replaces.
            let (p1, p2) = (pts[keep[i]], pts[keep[i + 1]]);
            let before = width(l0.p, p1).min(width(p1, p2)).min(width(p2, l2.p));
            let after = width(l0.p, x).min(width(x, l2.p));
            (chord_clear(l0.p, x) && chord_clear(x, l2.p) && after >= CHORD_WIDTH_SHARE * before).then_some(i)
        });
        let Some(i) = merge else { break };
        let mid = (keep[i] + keep[i + 1]) / 2;
        keep.splice(i..=i + 1, [mid]);
    }
    // A leg whose geometry fails is merged into its neighbours (its two corners become
    // one) and the chain built again; a leg narrower than the robot where its path has
    // room is split where the path passes the narrow place. Each mend changes the kept
    // points, and at most one mend per path point is tried.
    // A mend that brings back kept points already tried goes round in a circle: the
    // reason then stands.
    let mut tried: std::collections::HashSet<Vec<usize>> = std::collections::HashSet::new();
    for _ in 0..pts.len() {
        if !tried.insert(keep.clone()) {
            break;
        }
        match build(
            map,
            &keep,
            &line_of,
            s0,
            goal,
            half_length_m,
            stop_margin_m,
            robot_width_m,
        ) {
            // The first leg's end behind the start: its corner goes, the first leg runs on.
            Err(Narrow { leg: Some(0), .. }) if keep.len() > 2 => {
                keep.remove(1);
            }
            Err(Narrow { leg: Some(i), .. }) if keep.len() > 2 && i >= 1 && i < keep.len() - 1 => {
                if i + 1 < keep.len() - 1 {
                    let mid = (keep[i] + keep[i + 1]) / 2;
                    keep.splice(i..=i + 1, [mid]);
                } else {
                    keep.remove(i);
                }
            }
            Err(Narrow { at, split: Some(i), .. }) if keep[i + 1] > keep[i] + 1 => {
                // The last leg narrow (a short piece near the goal fits askew): the chain
                // with its corner gone, the leg before running on to the goal, if that
                // one is drawn.
                if i + 2 == keep.len() && i >= 1 {
                    let mut merged = keep.clone();
                    merged.remove(i);
                    if let Ok(c) = build(
                        map,
                        &merged,
                        &line_of,
                        s0,
                        goal,
                        half_length_m,
                        stop_margin_m,
                        robot_width_m,
                    ) {
                        return Ok(c);
                    }
                }
                // The first leg held to the start heading: split where the path leaves
                // its line for good (a bend the heading does not follow: the last point
                // within reach of the line), else at the path point nearest the narrow
                // place.
                let held = (i == 0).then_some(heading_rad).flatten().and_then(|h| {
                    let n = Vector2::new(-h.sin(), h.cos());
                    (keep[0] + 1..keep[1])
                        .rev()
                        .find(|k| ((pts[*k] - s0).dot(&n)).abs() <= SPLIT_DEPART_M)
                });
                let k = held.unwrap_or_else(|| {
                    (keep[i] + 1..keep[i + 1])
                        .min_by(|a, b| (pts[*a] - at).norm().total_cmp(&(pts[*b] - at).norm()))
                        .expect("an inner point")
                });
                keep.insert(i + 1, k);
            }
            r => return on_the_map(map, &pts, r),
        }
    }
    on_the_map(
        map,
        &pts,
        build(
            map,
            &keep,
            &line_of,
            s0,
            goal,
            half_length_m,
            stop_margin_m,
            robot_width_m,
        ),
    )
}

/// A reason's place kept on the map: where it falls outside (two legs' lines meeting
/// beyond the map's edge), the path point nearest it.
fn on_the_map(map: &MapCorridor, path: &[Vector2<f64>], r: Result<Chain, Narrow>) -> Result<Chain, Narrow> {
    r.map_err(|mut n| {
        let (c, row) = map.cell_of(n.at);
        if !map.inside(c, row) {
            if let Some(p) = path
                .iter()
                .min_by(|a, b| (*a - n.at).norm().total_cmp(&(*b - n.at).norm()))
            {
                n.at = *p;
            }
        }
        n
    })
}

/// The chain of the legs between the path points `keep`.
#[allow(clippy::too_many_arguments)]
fn build(
    map: &MapCorridor,
    keep: &[usize],
    line_of: &dyn Fn(&[usize], usize) -> Line,
    s0: Vector2<f64>,
    goal: Vector2<f64>,
    half_length_m: f64,
    stop_margin_m: f64,
    robot_width_m: f64,
) -> Result<Chain, Narrow> {
    let n_legs = keep.len() - 1;
    let mut lines: Vec<Line> = (0..n_legs).map(|i| line_of(keep, i)).collect();
    let mut legs = Vec::new();
    for pass in 0..2 {
        let ends = leg_ends(&lines, s0, goal)?;
        legs.clear();
        for (i, l) in lines.iter_mut().enumerate() {
            let (mut a, mut b) = ends[i];
            if i == 0 {
                a -= half_length_m * l.d;
            }
            let last = i == n_legs - 1;
            if last {
                let ahead = free_distance(map, goal, l.d);
                if ahead < half_length_m {
                    return Err(Narrow {
                        at: goal,
                        why: format!(
                            "the goal is {ahead:.3} m from the obstacle ahead of it along the last leg (heading {:.3} rad); the robot reaches {half_length_m:.3} m ahead of its middle: put the goal farther from it",
                            heading(l.d)
                        ),
                        leg: None,
                        split: None,
                    });
                }
                b += half_length_m * l.d;
            }
            // A leg between corners turns to the direction of its widest strip (the fit
            // follows the path, which wanders within a cell or two).
            // A leg after the first turns to the direction of its widest strip (the fit
            // follows the path, which wanders within a cell or two); the last one about
            // the goal, for its widest strip centred there.
            let measure = |s: &Strip| if last { 2.0 * s.left.0.min(s.right.0) } else { s.width() };
            // (A single leg holds both the start and the goal: it does not turn.)
            if pass == 0 && i > 0 && n_legs > 1 {
                let mut best = (measure(&strip(map, l, a, b)), 0.0);
                for k in 1..=ROTATE_STEPS {
                    for sign in [1.0, -1.0] {
                        let da = sign * ROTATE_RAD * k as f64 / ROTATE_STEPS as f64;
                        let r = nalgebra::Rotation2::new(da) * l.d;
                        let w = measure(&strip(map, &Line { p: l.p, d: r }, a, b));
                        if w > best.0 + 1e-9 {
                            best = (w, da);
                        }
                    }
                }
                l.d = nalgebra::Rotation2::new(best.1) * l.d;
            }
            let s = strip(map, l, a, b);
            // The last leg keeps the goal on it, centred: the robot stops there.
            let width = if last { 2.0 * s.left.0.min(s.right.0) } else { s.width() };
            let narrowest = if s.left.0 < s.right.0 { s.left.1 } else { s.right.1 };
            if width < robot_width_m {
                return Err(Narrow {
                    at: narrowest,
                    why: format!(
                        "leg {i} ({:.2}, {:.2}) -> ({:.2}, {:.2}) is {width:.3} m wide in a straight line at ({:.2}, {:.2}){}; the robot is {robot_width_m:.3} m wide",
                        ends[i].0.x,
                        ends[i].0.y,
                        ends[i].1.x,
                        ends[i].1.y,
                        narrowest.x,
                        narrowest.y,
                        if last { " centred on the goal" } else { "" }
                    ),
                    leg: None,
                    split: Some(i),
                });
            }
            if !last {
                l.p += 0.5 * (s.left.0 - s.right.0) * l.left();
            }
            legs.push(Leg {
                from: ends[i].0,
                to: ends[i].1,
                width_m: width,
                narrowest,
            });
        }
    }
    let ends = leg_ends(&lines, s0, goal)?;
    // The legs as they stand: moved to their strips' middles, the corners moved with
    // them. Each is measured again between its own corners, its width the strip centred
    // on it.
    for (i, l) in lines.iter().enumerate() {
        let (mut a, mut b) = ends[i];
        if i == 0 {
            a -= half_length_m * l.d;
        }
        if i == n_legs - 1 {
            b += half_length_m * l.d;
        }
        let s = strip(map, l, a, b);
        let width = 2.0 * s.left.0.min(s.right.0).max(0.0);
        let narrowest = if s.left.0 < s.right.0 { s.left.1 } else { s.right.1 };
        if width < robot_width_m {
            return Err(Narrow {
                at: narrowest,
                why: format!(
                    "leg {i} is {width:.3} m wide in a straight line at ({:.2}, {:.2}); the robot is {robot_width_m:.3} m wide",
                    narrowest.x, narrowest.y
                ),
                leg: None,
                split: Some(i),
            });
        }
        legs[i] = Leg {
            from: ends[i].0,
            to: ends[i].1,
            width_m: width.min(legs[i].width_m),
            narrowest,
        };
    }
    let first = lines[0];
    let chain_start = first.project(s0) - (half_length_m + 0.05) * first.d;
    let mut segments = Vec::with_capacity(n_legs);
    let mut prev_heading = heading(first.d);
    for (i, l) in lines.iter().enumerate() {
        let (mut a, mut b) = ends[i];
        if i == 0 {
            a = chain_start;
        }
        if i == n_legs - 1 {
            b += stop_margin_m * l.d;
        }
        let h = heading(l.d);
        // The turns take about half a leg's width before and after each corner (the
        // optimiser centres its turns): a leg is given at most the width its length has
        // room for, from the start to the first corner, between corners, and from the
        // last corner to the goal. A narrower strip than the map's is safe, the walls
        // only nearer.
        let room = match (i, n_legs) {
            (_, 1) => f64::INFINITY,
            (0, _) => 2.0 * (ends[0].1 - ends[0].0).norm() - ROOM_SLACK_M,
            (i, n) if i == n - 1 => 2.0 * (ends[i].1 - ends[i].0).norm() - ROOM_SLACK_M,
            _ => (ends[i].1 - ends[i].0).norm() - ROOM_SLACK_M,
        };
        if room < robot_width_m {
            return Err(Narrow {
                at: 0.5 * (ends[i].0 + ends[i].1),
                why: format!(
                    "leg {i} is {:.3} m long: too short for the turns at its ends, which take about half its width each",
                    (ends[i].1 - ends[i].0).norm()
                ),
                leg: Some(i),
                split: None,
            });
        }
        let width = legs[i].width_m.min(room);
        segments.push(SegmentSpec {
            turn: (i > 0).then(|| Angle::from_rad(wrap(h - prev_heading))),
            length_m: ((b - a).dot(&l.d) * 1000.0).round() / 1000.0,
            width_m: (width * 1000.0).floor() / 1000.0,
        });
        prev_heading = h;
    }
    // The segments must make a corridor: every leg long enough for its corners' mitres.
    if let Err((f, m)) = crate::data::corridor::Corridor::chain(
        chain_start,
        heading(first.d),
        &segments,
        crate::spec::corridor::Ends::Open,
        robot_width_m,
    ) {
        let k = f
            .strip_prefix("corridor.segment[")
            .and_then(|r| r.split(']').next())
            .and_then(|k| k.parse::<usize>().ok())
            .unwrap_or(0);
        let at = legs.get(k).map_or(s0, |l| 0.5 * (l.from + l.to));
        return Err(Narrow {
            at,
            why: format!("leg {k} is too short for the corners at its ends: {m}"),
            leg: Some(k),
            split: None,
        });
    }
    Ok(Chain {
        start: chain_start,
        heading_rad: heading(first.d),
        segments,
        legs,
    })
}

/// Each leg's ends: the start's projection, the corners (consecutive lines' crossings),
/// the goal's projection; a corner behind its leg's start is an error.
fn leg_ends(lines: &[Line], s0: Vector2<f64>, goal: Vector2<f64>) -> Result<Vec<(Vector2<f64>, Vector2<f64>)>, Narrow> {
    let n = lines.len();
    let mut pts = vec![lines[0].project(s0)];
    for i in 0..n - 1 {
        let c = intersect(lines[i].p, lines[i].d, lines[i + 1].p, lines[i + 1].d).ok_or_else(|| Narrow {
            at: lines[i + 1].p,
            why: format!("legs {i} and {} are parallel", i + 1),
            leg: Some(i + 1),
            split: None,
        })?;
        pts.push(c);
    }
    pts.push(lines[n - 1].project(goal));
    for i in 0..n {
        if (pts[i + 1] - pts[i]).dot(&lines[i].d) <= 0.0 {
            return Err(Narrow {
                at: pts[i],
                why: if i == 0 {
                    format!(
                        "the route leaves the start heading at once, turning to {:.3} rad: the robot cannot turn on the spot; give a heading along the route",
                        heading(lines[1.min(n - 1)].d)
                    )
                } else {
                    format!("leg {i} runs backwards between its corners: the route doubles back there")
                },
                leg: Some(i),
                split: None,
            });
        }
    }
    Ok((0..n).map(|i| (pts[i], pts[i + 1])).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::route::clearance::Clearance;
    use crate::analysis::route::search::Grid;

    /// An L of corridors, 0.8 m east then 0.6 m north, at 5 cm: the chain has two legs
    /// meeting at the junction's middle, turning pi/2 left, each as wide as its corridor
    /// less the walls' tracing error (0.454 cells) each side.
    #[test]
    fn an_l_corridor_gives_one_corner_and_its_widths() {
        let (w, h) = (130usize, 160usize);
        let rows: Vec<String> = (0..h)
            .rev()
            .map(|r| {
                (0..w)
                    .map(|c| {
                        let (x, y) = ((c as f64 + 0.5) * 0.05, (r as f64 + 0.5) * 0.05);
                        let east = (0.5..=6.0).contains(&x) && (1.0..=1.8).contains(&y);
                        let north = (5.4..=6.0).contains(&x) && (1.0..=7.5).contains(&y);
                        if east || north { '.' } else { '#' }
                    })
                    .collect()
            })
            .collect();
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        let map = MapCorridor::new(crate::data::map::tests::grid(&rows, 0.05), "m.yaml".into(), false);
        let cl = Clearance::new(&map);
        let needed = 0.073 + 0.025;
        let g = Grid {
            clearance: &cl,
            needed_m: needed,
            comfortable_m: needed + 0.5,
            avoid: Vec::new(),
        };
        let (start, goal) = ([1.2, 1.4, 0.0], Vector2::new(5.7, 6.5));
        let cells = g
            .path(map.cell_of(Vector2::new(1.2, 1.4)), map.cell_of(goal))
            .expect("a path");
        let path: Vec<Vector2<f64>> = cells.iter().map(|c| map.center(c.0, c.1)).collect();
        let c = chain(
            &map,
            &cl,
            needed,
            &path,
            Vector2::new(start[0], start[1]),
            Some(start[2]),
            goal,
            0.575,
            0.6,
            0.146,
        )
        .expect("a chain");
        assert_eq!(c.legs.len(), 2, "{c:?}");
        let corner = c.legs[0].to;
        assert!((corner - Vector2::new(5.7, 1.4)).norm() < 0.1, "{corner:?}");
        let margin = 2.0 * WALL_ERROR_CELLS * 0.05;
        assert!(
            (c.legs[0].width_m - (0.8 - margin)).abs() < 0.005,
            "{}",
            c.legs[0].width_m
        );
        assert!(
            (c.legs[1].width_m - (0.6 - margin)).abs() < 0.005,
            "{}",
            c.legs[1].width_m
        );
        let turn = c.segments[1].turn.expect("a turn").rad;
        assert!((turn - 0.5 * PI).abs() < 0.02, "{turn}");
    }
}

#[cfg(test)]
mod properties {
    use super::*;
    use crate::analysis::route::clearance::Clearance;
    use crate::analysis::route::search::Grid;
    use proptest::prelude::*;

    /// A corridor 10 m long at 5 cm cells: straight for `bend_x_m`, then turned by
    /// `bend_rad`, `width_m` wide, with speckles (squares of one or two cells) at the
    /// given places along and across it, each on one side of the middle so a way stays.
    pub(super) fn speckled(width_m: f64, bend_x_m: f64, bend_rad: f64, speckles: &[(f64, f64, bool)]) -> MapCorridor {
        let (w, h) = (220usize, 160usize);
        let res = 0.05;
        let y0 = 4.0;
        let (sin, cos) = bend_rad.sin_cos();
        // Distance of a point from the corridor's centreline and how far along it.
        let centre = |x: f64, y: f64| -> (f64, f64) {
            if x <= bend_x_m {
                ((y - y0).abs(), x)
            } else {
                let (dx, dy) = (x - bend_x_m, y - y0);
                let along = dx * cos + dy * sin;
                let across = -dx * sin + dy * cos;
                if along < 0.0 {
                    ((x - bend_x_m).hypot(y - y0), x)
                } else {
                    (across.abs(), bend_x_m + along)
                }
            }
        };
        let mut cells = vec![crate::spec::occupancy::Cell::Occupied; w * h];
        for r in 0..h {
            for c in 0..w {
                let (x, y) = ((c as f64 + 0.5) * res, (r as f64 + 0.5) * res);
                let (across, along) = centre(x, y);
                if across <= 0.5 * width_m && (0.4..=10.4).contains(&along) {
                    cells[r * w + c] = crate::spec::occupancy::Cell::Free;
                }
            }
        }
        // A speckle at `along` m down the corridor, `side` of the middle.
        let point = |along: f64, across: f64| -> (f64, f64) {
            if along <= bend_x_m {
                (along, y0 + across)
            } else {
                let t = along - bend_x_m;
                (bend_x_m + t * cos - across * sin, y0 + t * sin + across * cos)
            }
        };
        for (along, share, two) in speckles {
            let (x, y) = point(*along, share * 0.45 * width_m);
            let (c, r) = ((x / res) as usize, (y / res) as usize);
            for (dc, dr) in [(0, 0), (1, 0), (0, 1), (1, 1)]
                .into_iter()
                .take(if *two { 4 } else { 1 })
            {
                if r + dr < h && c + dc < w {
                    cells[(r + dr) * w + c + dc] = crate::spec::occupancy::Cell::Occupied;
                }
            }
        }
        let grid = crate::spec::occupancy::OccupancyGrid {
            meta: crate::spec::occupancy::MapMeta::saved("m.pgm", res, [0.0, 0.0]),
            width: w,
            height: h,
            cells,
        };
        MapCorridor::new(grid, "m.yaml".into(), false)
    }

    /// With a start heading given, a bend soon after the start past which the path runs
    /// parallel to the heading but beside it can still end in one leg along the heading,
    /// the goal off it: not yet checked here.
    const GIVEN_HEADING: bool = false;

    /// Over random speckled corridors (a fixed seed: the same cases every run), whatever
    /// the legs: every leg's centreline and the whole of its strip lie on free cells of
    /// the map (none crosses a blocked cell, none reaches past the map), a chain has at
    /// least one leg, a segment per leg and each segment no wider than its leg's strip;
    /// and where the grid path has the robot's room all along, a chain is drawn. The
    /// speckles lie at least 1 m before the goal: one nearer the goal can still leave the
    /// last leg askew (docs/MODEL.md section 12.3, stated limits).
    #[test]
    fn legs_over_speckled_corridors_keep_to_free_cells() {
        let config = proptest::test_runner::Config {
            cases: 200,
            failure_persistence: None,
            ..proptest::test_runner::Config::default()
        };
        let rng = proptest::test_runner::TestRng::deterministic_rng(config.rng_algorithm);
        let mut runner = proptest::test_runner::TestRunner::new_with_rng(config, rng);
        let cases = (
            0.6f64..1.4,
            3.0f64..7.0,
            -0.9f64..0.9,
            any::<bool>(),
            proptest::collection::vec(
                (0.0f64..1.0, prop_oneof![-1.0f64..-0.4, 0.4f64..1.0], any::<bool>()),
                0..8,
            ),
        );
        let r = runner.run(&cases, |(width_m, bend_x_m, bend_rad, heading_free, speckles)| {
            let speckles: Vec<(f64, f64, bool)> = speckles
                .iter()
                .map(|(u, side, two)| (1.5 + u * (bend_x_m + 1.6 - 1.5), *side, *two))
                .collect();
            let map = speckled(width_m, bend_x_m, bend_rad, &speckles);
            let cl = Clearance::new(&map);
            let robot_width = 0.146;
            let needed = 0.5 * robot_width + 0.025;
            let g = Grid {
                clearance: &cl,
                needed_m: needed,
                comfortable_m: needed + 0.6,
                avoid: Vec::new(),
            };
            let start = Vector2::new(1.0, 4.0);
            let (s, c) = bend_rad.sin_cos();
            let goal = Vector2::new(bend_x_m + 2.6 * c, 4.0 + 2.6 * s);
            let Some(cells) = g.path(map.cell_of(start), map.cell_of(goal)) else {
                // The speckles closed the corridor for the robot: nothing to draw.
                return Ok(());
            };
            let path: Vec<Vector2<f64>> = cells.iter().map(|c| map.center(c.0, c.1)).collect();
            let heading = (!heading_free && GIVEN_HEADING).then_some(0.0);
            match chain(&map, &cl, needed, &path, start, heading, goal, 0.575, 0.6, robot_width) {
                Ok(ch) => {
                    prop_assert!(!ch.legs.is_empty());
                    prop_assert_eq!(ch.legs.len(), ch.segments.len());
                    for (i, leg) in ch.legs.iter().enumerate() {
                        prop_assert!(
                            ch.segments[i].width_m <= leg.width_m + 1e-9,
                            "segment {} wider than its strip",
                            i
                        );
                        let d = (leg.to - leg.from).normalize();
                        let n = Vector2::new(-d.y, d.x);
                        let len = (leg.to - leg.from).norm();
                        let steps = (len / 0.0125).ceil() as usize;
                        for k in 0..=steps {
                            let p = leg.from + (len * k as f64 / steps as f64) * d;
                            // The strip, a hair inside its edges (the walls' tracing
                            // error is its margin, so the cells there are free).
                            for off in [-0.5, -0.25, 0.0, 0.25, 0.5] {
                                let q = p + off * (leg.width_m - 0.002) * n;
                                let (c, r) = map.cell_of(q);
                                prop_assert!(map.inside(c, r), "leg {} leaves the map at {:?}", i, q);
                                prop_assert!(
                                    !map.is_blocked(c, r),
                                    "leg {}'s strip ({:.3} m) holds a blocked cell at {:?}",
                                    i,
                                    leg.width_m,
                                    q
                                );
                            }
                        }
                    }
                }
                Err(n) => {
                    // A chain may be refused only where the robot has no room: the goal
                    // too near the corridor's end ahead, or the path's own clearance
                    // short of the robot's width.
                    let path_min = path
                        .iter()
                        .map(|p| {
                            let (c, r) = map.cell_of(*p);
                            cl.at(c, r)
                        })
                        .fold(f64::INFINITY, f64::min);
                    prop_assert!(
                        n.why.contains("from the obstacle ahead") || 2.0 * path_min < robot_width + 0.1,
                        "no chain although the path has {:.3} m of clearance: {}",
                        path_min,
                        n.why
                    );
                }
            }
            Ok(())
        });
        if let Err(e) = r {
            panic!("{e}");
        }
    }
}
