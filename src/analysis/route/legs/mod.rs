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

mod strip;

pub use strip::free_distance;
use strip::{Line, Strip, chord_width, clear_line, fit, strip};

use crate::data::corridor::{intersect, point_segment_distance};
use crate::data::map::MapCorridor;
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

/// A leg's direction is searched this far either side of its fit (rad) ...
const ROTATE_RAD: f64 = 0.12;
/// ... in this many steps each way.
const ROTATE_STEPS: usize = 12;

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
    // Whether the straight leg from `pa` to `pb` is as good as the path points `range`
    // it stands for: clear, and at least `share` as wide as twice the path's least
    // clearance there (CHORD_WIDTH_SHARE for a chord; JOG_WIDTH_SHARE over a jog, whose
    // step comes off the width).
    let good_by = |share: f64, pa: Vector2<f64>, pb: Vector2<f64>, range: std::ops::RangeInclusive<usize>| {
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
        width >= share * (2.0 * path_min).min(2.0 * MAX_SIDE_M)
    };
    let good = |pa, pb, range| good_by(CHORD_WIDTH_SHARE, pa, pb, range);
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
                && good_by(
                    JOG_WIDTH_SHARE,
                    pts[keep[i - 1]],
                    pts[keep[i + 2]],
                    keep[i - 1]..=keep[i + 2],
                )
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
mod tests;
