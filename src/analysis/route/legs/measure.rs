//! Stage 3 of the legs (docs/MODEL.md section 12.3, steps 4 and 5): each piece's line
//! measured across on the map, turned to its widest strip, moved to the strip's middle,
//! and the corners where consecutive lines meet.

use nalgebra::{Rotation2, Vector2};

use super::lines::line_of;
use super::path::{GridPath, RobotSize, Site};
use super::pieces::Pieces;
use super::strip::{Line, Strip, free_distance, strip};
use super::{Leg, Narrow, heading, intersect};

/// A leg's direction is searched this far either side of its fit (rad) ...
const ROTATE_RAD: f64 = 0.12;
/// ... in this many steps each way.
const ROTATE_STEPS: usize = 12;

/// The legs of a route, measured: a line per piece, where each begins and ends (the
/// start's projection, the corners, the goal's projection), and its strip.
#[derive(Clone, Debug)]
pub struct Legs {
    /// Each leg's line, moved to its strip's middle (the last one through the goal).
    pub(super) lines: Vec<Line>,
    /// Each leg's ends (m).
    pub ends: Vec<(Vector2<f64>, Vector2<f64>)>,
    /// Each leg's strip: its width and where it is narrowest.
    pub legs: Vec<Leg>,
}

impl Legs {
    /// The first leg's direction (unit).
    pub fn first_direction(&self) -> Vector2<f64> {
        self.lines[0].d
    }
}

/// Leg `i`'s measured stretch: its ends, the first reaching back and the last on past
/// the goal by the robot's half length (the robot's ends sweep them).
fn stretch(
    ends: &[(Vector2<f64>, Vector2<f64>)],
    l: &Line,
    i: usize,
    half_length_m: f64,
) -> (Vector2<f64>, Vector2<f64>) {
    let (mut a, mut b) = ends[i];
    if i == 0 {
        a -= half_length_m * l.d;
    }
    if i == ends.len() - 1 {
        b += half_length_m * l.d;
    }
    (a, b)
}

/// The legs of `pieces` of `path`, measured on the site; the robot must fit every
/// strip. Leg lines after the first turn to their widest strip (the fit follows the
/// path, which wanders within a cell or two; the last about the goal, for its widest
/// strip centred there) and move to its middle, twice, the corners moving with them;
/// then each is measured again between its own corners, its width the strip centred
/// on it.
pub fn measure(site: &Site, path: &GridPath, pieces: &Pieces, robot: &RobotSize) -> Result<Legs, Narrow> {
    let (s0, goal, map) = (path.start, path.goal, site.map);
    let n_legs = pieces.len();
    let mut lines: Vec<Line> = (0..n_legs).map(|i| line_of(site, path, pieces, i)).collect();
    let mut legs = Vec::new();
    for pass in 0..2 {
        let ends = leg_ends(&lines, s0, goal)?;
        legs.clear();
        for (i, l) in lines.iter_mut().enumerate() {
            let last = i == n_legs - 1;
            if last {
                let ahead = free_distance(map, goal, l.d);
                if ahead < robot.half_length_m {
                    return Err(Narrow {
                        at: goal,
                        why: format!(
                            "the goal is {ahead:.3} m from the obstacle ahead of it along the last leg (heading {:.3} rad); the robot reaches {:.3} m ahead of its middle: put the goal farther from it",
                            heading(l.d),
                            robot.half_length_m
                        ),
                        leg: None,
                        split: None,
                    });
                }
            }
            let (a, b) = stretch(&ends, l, i, robot.half_length_m);
            // The last leg keeps the goal on it, centred: the robot stops there.
            let measure = |s: &Strip| if last { 2.0 * s.left.0.min(s.right.0) } else { s.width() };
            // (A single leg holds both the start and the goal: it does not turn.)
            // (A chorded second leg keeps its chord, which meets the first where the
            // path leaves it.)
            if pass == 0 && i > 0 && n_legs > 1 && !(i == 1 && pieces.chorded) {
                let mut best = (measure(&strip(map, l, a, b)), 0.0);
                for k in 1..=ROTATE_STEPS {
                    for sign in [1.0, -1.0] {
                        let da = sign * ROTATE_RAD * k as f64 / ROTATE_STEPS as f64;
                        let r = Rotation2::new(da) * l.d;
                        let w = measure(&strip(map, &Line { p: l.p, d: r }, a, b));
                        if w > best.0 + 1e-9 {
                            best = (w, da);
                        }
                    }
                }
                l.d = Rotation2::new(best.1) * l.d;
            }
            let s = strip(map, l, a, b);
            let width = measure(&s);
            let narrowest = if s.left.0 < s.right.0 { s.left.1 } else { s.right.1 };
            if width < robot.width_m {
                // Every point named lies on the map: an end past its edge is named where
                // the leg leaves the map, a narrow place past it by the nearest path point.
                let (from, to) = (
                    on_map_towards(site, path, ends[i].0, ends[i].1),
                    on_map_towards(site, path, ends[i].1, ends[i].0),
                );
                let past = if (from, to) != ends[i] {
                    " (running on past the map's edge)"
                } else {
                    ""
                };
                let at = named_at(site, path, narrowest, s0);
                return Err(Narrow {
                    at,
                    why: format!(
                        "leg {i} ({:.2}, {:.2}) -> ({:.2}, {:.2}){past} is {width:.3} m wide in a straight line at ({:.2}, {:.2}){}; the robot is {:.3} m wide",
                        from.x,
                        from.y,
                        to.x,
                        to.y,
                        at.x,
                        at.y,
                        if last { " centred on the goal" } else { "" },
                        robot.width_m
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
    for (i, l) in lines.iter().enumerate() {
        let (a, b) = stretch(&ends, l, i, robot.half_length_m);
        let s = strip(map, l, a, b);
        let width = 2.0 * s.left.0.min(s.right.0).max(0.0);
        let narrowest = if s.left.0 < s.right.0 { s.left.1 } else { s.right.1 };
        if width < robot.width_m {
            let at = named_at(site, path, narrowest, s0);
            return Err(Narrow {
                at,
                why: format!(
                    "leg {i} is {width:.3} m wide in a straight line at ({:.2}, {:.2}); the robot is {:.3} m wide",
                    at.x, at.y, robot.width_m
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
    Ok(Legs { lines, ends, legs })
}

/// `p` if it lies on the map; else, if `q` does, the point nearest `p` on the way from
/// `p` to `q` that does; else the path point nearest `p`.
fn on_map_towards(site: &Site, path: &GridPath, p: Vector2<f64>, q: Vector2<f64>) -> Vector2<f64> {
    if site.on_map(p) {
        return p;
    }
    if !site.on_map(q) {
        return path.nearest(p).unwrap_or(path.start);
    }
    // Bisect between an off-map end and an on-map one.
    let (mut off, mut on) = (p, q);
    for _ in 0..40 {
        let m = 0.5 * (off + on);
        if site.on_map(m) {
            on = m;
        } else {
            off = m;
        }
    }
    on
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

/// Where a message names a narrow place: the place itself on the map, else the path
/// point nearest it (the start `s0` for an empty path), so every point printed is on it.
fn named_at(site: &Site, path: &GridPath, p: Vector2<f64>, s0: Vector2<f64>) -> Vector2<f64> {
    if site.on_map(p) {
        p
    } else {
        path.nearest(p).unwrap_or(s0)
    }
}
