//! A grid path reduced to straight legs and corners, measured on the map: the segment
//! chain the drive controller follows over the map (docs/MODEL.md section 12.3).
//!
//! The path's cell centres are simplified (Douglas-Peucker, a chord kept while it strays
//! at most [`MAX_DEVIATION_M`] from the path and keeps the clearance the path needs
//! everywhere along it), turns under [`MIN_TURN_RAD`] merged into straight legs, and each leg's
//! direction fitted to the path's middle half (the first leg runs along the start
//! heading, and the path holding steers the robot onto the leg's middle). Each leg is
//! then measured: at stations every half cell along it, rays left
//! and right to the first blocked cell; the narrowest left and right distances bound the
//! widest straight strip along the leg that no station sees blocked. The leg moves to the
//! strip's middle and takes its width; corners are where consecutive legs meet.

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

/// Turns below this are straightened out (rad).
pub const MIN_TURN_RAD: f64 = 0.15;

/// A leg between two corners turning the same way shorter than this is merged into one
/// corner (m).
pub const MERGE_LEG_M: f64 = 1.5;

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

/// The strip along `l` between the projections of `a` and `b`, from stations every half
/// cell.
fn strip(map: &MapCorridor, l: &Line, a: Vector2<f64>, b: Vector2<f64>) -> Strip {
    let (a, b) = (l.project(a), l.project(b));
    let len = (b - a).dot(&l.d);
    let stations = ((len / (0.5 * map.resolution_m())).ceil() as usize).max(1);
    let mut s = Strip {
        left: (MAX_SIDE_M, a),
        right: (MAX_SIDE_M, a),
    };
    for k in 0..=stations {
        let p = a + (len * k as f64 / stations as f64) * l.d;
        let dl = free_distance(map, p, l.left());
        let dr = free_distance(map, p, -l.left());
        if dl < s.left.0 {
            s.left = (dl, p);
        }
        if dr < s.right.0 {
            s.right = (dr, p);
        }
    }
    s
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

/// The chain of the grid path `path` (cell centres, m) from the pose `start` (x, y,
/// heading) to `goal`, measured on `map`; its legs keep `needed_m` of `clearance`. `half_length_m`: how far the robot reaches
/// ahead of and behind its middle; `stop_margin_m`: how far before its last segment's
/// end the drive stops; `robot_width_m`: the narrowest strip it fits.
#[allow(clippy::too_many_arguments)]
pub fn chain(
    map: &MapCorridor,
    clearance: &crate::analysis::route::clearance::Clearance,
    needed_m: f64,
    path: &[Vector2<f64>],
    start: [f64; 3],
    goal: Vector2<f64>,
    half_length_m: f64,
    stop_margin_m: f64,
    robot_width_m: f64,
) -> Result<Chain, Narrow> {
    let s0 = Vector2::new(start[0], start[1]);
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
    let h0 = Vector2::new(start[2].cos(), start[2].sin());
    // Leg i's line: along the start heading for the first, else fitted to the middle half
    // of its path.
    let line_of = |keep: &[usize], i: usize| {
        let (a, b) = (keep[i], keep[i + 1]);
        if i == 0 {
            return Line { p: s0, d: h0 };
        }
        let q = (b - a) / 4;
        let mut l = fit(&pts[a + q..=b - q], pts[b] - pts[a]);
        if i + 2 == keep.len() {
            l.p = goal;
        }
        l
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
    for _ in 0..pts.len() {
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
            Err(Narrow { leg: Some(i), .. }) if keep.len() > 2 && i >= 1 && i < keep.len() - 1 => {
                if i + 1 < keep.len() - 1 {
                    let mid = (keep[i] + keep[i + 1]) / 2;
                    keep.splice(i..=i + 1, [mid]);
                } else {
                    keep.remove(i);
                }
            }
            Err(Narrow { at, split: Some(i), .. }) if keep[i + 1] > keep[i] + 1 => {
                let k = (keep[i] + 1..keep[i + 1])
                    .min_by(|a, b| (pts[*a] - at).norm().total_cmp(&(pts[*b] - at).norm()))
                    .expect("an inner point");
                keep.insert(i + 1, k);
            }
            r => return r,
        }
    }
    build(
        map,
        &keep,
        &line_of,
        s0,
        goal,
        half_length_m,
        stop_margin_m,
        robot_width_m,
    )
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
            if pass == 0 && i > 0 {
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
        let width = legs[i].width_m;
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
                        "the route leaves the start heading at once, towards ({:.2}, {:.2}): the robot cannot turn on the spot; give a heading along the route",
                        pts[i + 1].x,
                        pts[i + 1].y
                    )
                } else {
                    format!(
                        "leg {i} runs backwards between its corners: the route doubles back at ({:.2}, {:.2})",
                        pts[i].x, pts[i].y
                    )
                },
                leg: (i > 0).then_some(i),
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
    /// less the stated margins (the walls' 0.454 cells and the rays' quarter cell, each
    /// side).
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
        let c = chain(&map, &cl, needed, &path, start, goal, 0.575, 0.6, 0.146).expect("a chain");
        assert_eq!(c.legs.len(), 2, "{c:?}");
        let corner = c.legs[0].to;
        assert!((corner - Vector2::new(5.7, 1.4)).norm() < 0.1, "{corner:?}");
        let margin = 2.0 * (WALL_ERROR_CELLS + 0.25) * 0.05;
        assert!(
            (c.legs[0].width_m - (0.8 - margin)).abs() < 0.03,
            "{}",
            c.legs[0].width_m
        );
        assert!(
            (c.legs[1].width_m - (0.6 - margin)).abs() < 0.03,
            "{}",
            c.legs[1].width_m
        );
        let turn = c.segments[1].turn.expect("a turn").rad;
        assert!((turn - 0.5 * PI).abs() < 0.02, "{turn}");
    }
}
