//! Stage 2 of the legs (docs/MODEL.md section 12.3, steps 2 and 3): the grid path cut
//! into straight pieces, and the pieces mended where the legs drawn from them fail.

use nalgebra::Vector2;

use super::path::{GridPath, Site};
use super::strip::chord_width;
use super::{
    CHORD_WIDTH_SHARE, JOG_WIDTH_SHARE, MAX_DEVIATION_M, MAX_SIDE_M, MERGE_LEG_M, MIN_TURN_RAD, Narrow, SPLIT_DEPART_M,
    heading, wrap,
};
use crate::data::corridor::{intersect, point_segment_distance};

/// The straight pieces of a grid path: the indices of the path points kept, the start
/// first and the goal last. Piece `i` runs from point `keep[i]` to point `keep[i + 1]`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Pieces {
    /// The path points kept (indices into [`GridPath::points`]).
    pub keep: Vec<usize>,
    /// The second leg runs along its chord, not its fit: after a first leg held to the
    /// start heading, where the fitted line met the first leg's behind the start or not
    /// at all (a gentle bend soon after the start).
    pub chorded: bool,
}

/// Indices of the points kept on the open chain `pts` by Douglas-Peucker with a chord
/// accepted when `accept(a, b)` holds for it: split at the point farthest from the
/// chord until every chord is accepted.
pub(super) fn simplify_open(pts: &[Vector2<f64>], accept: impl Fn(usize, usize) -> bool) -> Vec<usize> {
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

/// Whether every point of `pts` from `a` to `b` lies within [`MAX_DEVIATION_M`] of the
/// chord between them.
fn near_chord(pts: &[Vector2<f64>], a: usize, b: usize) -> bool {
    (a + 1..b).all(|k| point_segment_distance(pts[k], pts[a], pts[b]) <= MAX_DEVIATION_M)
}

/// Whether the straight leg from `pa` to `pb` is as good as the path points `range` it
/// stands for: clear, and at least `share` as wide as twice the path's least clearance
/// there ([`CHORD_WIDTH_SHARE`] for a chord; [`JOG_WIDTH_SHARE`] over a jog, whose step
/// comes off the width). A diagonal through a doorway, clear but grazing its jambs, is
/// not as good as the path through the door.
fn good_by(
    site: &Site,
    path: &GridPath,
    share: f64,
    pa: Vector2<f64>,
    pb: Vector2<f64>,
    range: std::ops::RangeInclusive<usize>,
) -> bool {
    if !site.clear(pa, pb) {
        return false;
    }
    let Some(width) = chord_width(site.map, pa, pb) else {
        return true;
    };
    width >= share * (2.0 * path.least_clearance(site, range)).min(2.0 * MAX_SIDE_M)
}

impl Pieces {
    /// The pieces of `path`: Douglas-Peucker with a chord kept while it strays at most
    /// [`MAX_DEVIATION_M`] from the path and is as good as the path there; turns under
    /// [`MIN_TURN_RAD`] straightened, the smallest first, where the straightened chord
    /// is as good as the two it replaces; jogs (a piece under [`MERGE_LEG_M`] between
    /// opposite turns) removed where the chord over them is good by
    /// [`JOG_WIDTH_SHARE`]; and short pieces between turns the same way (a junction cut
    /// across) made one corner where the lines of the pieces around them meet.
    pub fn of(site: &Site, path: &GridPath) -> Pieces {
        let pts = &path.points;
        let good = |pa, pb, range| good_by(site, path, CHORD_WIDTH_SHARE, pa, pb, range);
        let mut keep = simplify_open(pts, |a, b| near_chord(pts, a, b) && good(pts[a], pts[b], a..=b));
        // Straighten small turns, the smallest first, where the straightened chord is as
        // good as the two it replaces: a jog round a speckle or a small obstacle stays.
        loop {
            let turn = |k: usize| {
                let (a, b, c) = (pts[keep[k - 1]], pts[keep[k]], pts[keep[k + 1]]);
                wrap(heading(c - b) - heading(b - a)).abs()
            };
            let Some((k, _)) = (1..keep.len().saturating_sub(1))
                .map(|k| (k, turn(k)))
                .filter(|(k, t)| {
                    *t < MIN_TURN_RAD && good(pts[keep[k - 1]], pts[keep[k + 1]], keep[k - 1]..=keep[k + 1])
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))
            else {
                break;
            };
            keep.remove(k);
        }
        let mut pieces = Pieces { keep, chorded: false };
        // A jog: a short leg between opposite turns (the path stepping sideways round a
        // speckle or a wall's offset), removed with both its corners where the straight
        // chord over it is as good as the legs it replaces.
        loop {
            let keep = &pieces.keep;
            let jog = (1..keep.len().saturating_sub(2)).find(|&i| {
                pieces.length(path, i) < MERGE_LEG_M
                    && pieces.turn(path, i) * pieces.turn(path, i + 1) < 0.0
                    && good_by(
                        site,
                        path,
                        JOG_WIDTH_SHARE,
                        pts[keep[i - 1]],
                        pts[keep[i + 2]],
                        keep[i - 1]..=keep[i + 2],
                    )
            });
            let Some(i) = jog else { break };
            pieces.keep.drain(i..=i + 1);
        }
        pieces.merge_junctions(site, path);
        pieces
    }

    /// How many pieces.
    pub fn len(&self) -> usize {
        self.keep.len() - 1
    }

    /// Whether there are none (a path of one point).
    pub fn is_empty(&self) -> bool {
        self.keep.len() < 2
    }

    /// The length of piece `i`'s chord (m).
    fn length(&self, path: &GridPath, i: usize) -> f64 {
        (path.points[self.keep[i + 1]] - path.points[self.keep[i]]).norm()
    }

    /// The turn at kept point `k` (rad, + = left), between the chords either side.
    fn turn(&self, path: &GridPath, k: usize) -> f64 {
        let (pts, keep) = (&path.points, &self.keep);
        wrap(heading(pts[keep[k + 1]] - pts[keep[k]]) - heading(pts[keep[k]] - pts[keep[k - 1]]))
    }

    /// A short piece between two corners turning the same way (a junction cut across by
    /// the grid path) becomes one corner where its neighbours' lines meet, if the robot's
    /// middle can go straight there and on and the route stays about as wide.
    fn merge_junctions(&mut self, site: &Site, path: &GridPath) {
        let pts = &path.points;
        loop {
            let keep = &self.keep;
            let merge = (1..keep.len().saturating_sub(2)).find_map(|i| {
                if self.length(path, i) >= MERGE_LEG_M || self.turn(path, i) * self.turn(path, i + 1) <= 0.0 {
                    return None;
                }
                let (l0, l2) = (
                    super::lines::line_of(site, path, self, i - 1),
                    super::lines::line_of(site, path, self, i + 1),
                );
                let x = intersect(l0.p, l0.d, l2.p, l2.d)?;
                let width = |a: Vector2<f64>, b: Vector2<f64>| chord_width(site.map, a, b).unwrap_or(2.0 * MAX_SIDE_M);
                let (p1, p2) = (pts[keep[i]], pts[keep[i + 1]]);
                let before = width(l0.p, p1).min(width(p1, p2)).min(width(p2, l2.p));
                let after = width(l0.p, x).min(width(x, l2.p));
                (site.clear(l0.p, x) && site.clear(x, l2.p) && after >= CHORD_WIDTH_SHARE * before).then_some(i)
            });
            let Some(i) = merge else { break };
            let mid = (keep[i] + keep[i + 1]) / 2;
            self.keep.splice(i..=i + 1, [mid]);
        }
    }

    /// The pieces with the last corner gone, the piece before running on to the goal:
    /// the first thing tried where the last leg is narrower than the robot (a short piece
    /// near the goal fits askew); `None` where the failure is another.
    pub(super) fn without_last_corner(&self, narrow: &Narrow) -> Option<Pieces> {
        let keep = &self.keep;
        let i = narrow.split?;
        (keep[i + 1] > keep[i] + 1 && i + 2 == keep.len() && i >= 1).then(|| {
            let mut merged = self.clone();
            merged.keep.remove(i);
            merged
        })
    }

    /// The pieces mended for the failure `narrow` of the legs drawn from them: a leg
    /// whose geometry fails is merged into its neighbours (its two corners become one; a
    /// first leg's corner behind the start goes, the first leg running on), and a leg
    /// narrower than the robot where its path has room is split where the path passes
    /// the narrow place (the first leg held to the start heading: where the path leaves
    /// its line for good). `None`: no mend for this failure.
    pub(super) fn mended(&self, path: &GridPath, narrow: &Narrow) -> Option<Pieces> {
        let mut keep = self.keep.clone();
        let pts = &path.points;
        // After a first leg held to the start heading, the second leg's line that meets
        // it behind the start (or is parallel to it) is first drawn along its chord,
        // which meets it where the path leaves it.
        let held = path.heading_rad.is_some() && keep.len() > 2;
        if held && !self.chorded && matches!(narrow.leg, Some(0) | Some(1)) {
            return Some(Pieces { keep, chorded: true });
        }
        match (narrow.leg, narrow.split) {
            (Some(0), _) if keep.len() > 2 => {
                keep.remove(1);
            }
            (Some(i), _) if keep.len() > 2 && i >= 1 && i < keep.len() - 1 => {
                if i + 1 < keep.len() - 1 {
                    let mid = (keep[i] + keep[i + 1]) / 2;
                    keep.splice(i..=i + 1, [mid]);
                } else {
                    keep.remove(i);
                }
            }
            (_, Some(i)) if keep[i + 1] > keep[i] + 1 => {
                // The first leg held to the start heading: split where the path leaves
                // its line for good (a bend the heading does not follow: the last point
                // within reach of the line), else at the path point nearest the narrow
                // place.
                let held = (i == 0).then_some(path.heading_rad).flatten().and_then(|h| {
                    let n = Vector2::new(-h.sin(), h.cos());
                    (keep[0] + 1..keep[1])
                        .rev()
                        .find(|k| ((pts[*k] - path.start).dot(&n)).abs() <= SPLIT_DEPART_M)
                });
                let k = held.unwrap_or_else(|| {
                    (keep[i] + 1..keep[i + 1])
                        .min_by(|a, b| (pts[*a] - narrow.at).norm().total_cmp(&(pts[*b] - narrow.at).norm()))
                        .expect("an inner point")
                });
                keep.insert(i + 1, k);
            }
            _ => return None,
        }
        // The second leg stays chorded while its piece stays.
        let chorded = self.chorded && keep.get(1..3) == self.keep.get(1..3);
        Some(Pieces { keep, chorded })
    }
}

/// The heading (rad) from `start` to the first point the search's path `centres` keeps
/// when it is cut into straight chords that keep the site's clearance (the
/// simplification the pieces begin with): the direction the route leaves the start in,
/// which a [`GridPath`] with no heading given starts along.
pub fn first_heading(site: &Site, centres: &[Vector2<f64>], start: Vector2<f64>) -> Option<f64> {
    let mut pts = centres.to_vec();
    *pts.first_mut()? = start;
    let keep = simplify_open(&pts, |a, b| near_chord(&pts, a, b) && site.clear(pts[a], pts[b]));
    // The first kept point at least a robot's half length away sets the direction.
    let far = keep.iter().map(|k| pts[*k]).find(|p| (p - start).norm() >= 0.5)?;
    Some(heading(far - start))
}
