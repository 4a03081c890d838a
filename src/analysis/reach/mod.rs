//! Where the robot can go on a map (docs/MODEL.md section 12.4): every pose reachable
//! from the start, searched over a lattice of cell centres and 16 headings, for two
//! robots with the same line-configuration footprint:
//!
//! - a **fixed footprint** that drives straight and turns on the spot (a skid-steered
//!   tracked robot of that outline, what a footprint-aware planner checks);
//! - **Ameoba-II**, which drives straight in line configuration and turns only by
//!   folding: it folds to beta with its tracks stopped (each module turning about its
//!   track, the link moving sideways, as simulated), turns in heading steps about the
//!   V's turning centre (the kinematic radius of docs/MODEL.md section 3) and unfolds
//!   the same way.
//!
//! A move is allowed when every footprint it sweeps (sampled) keeps its rectangles'
//! axes at least their half width and their corners clear of every blocked cell, each
//! with 0.71 cells to spare for where a point lies in its cell, by the clearance map. Each heading
//! step moves along the lattice vector nearest the heading (within 4.1 degrees); a fold
//! turn ends on the cell centre nearest its exact end.

use std::collections::VecDeque;
use std::f64::consts::PI;

use nalgebra::Vector2;

use crate::analysis::route::clearance::Clearance;
use crate::data::footprint::{Rect, footprint_at};
use crate::data::map::MapCorridor;
use crate::data::robot::Robot;

/// Headings of the lattice.
pub const HEADINGS: usize = 16;

/// The fold angles a fold turn may use (rad).
pub const FOLD_BETAS_RAD: [f64; 5] = [0.45 * PI, 0.55 * PI, 0.65 * PI, 0.75 * PI, 0.85 * PI];

/// Samples of each swept motion (fold, turn, unfold, rotation on the spot).
const SWEEP_SAMPLES: usize = 4;

/// One cell's requirement: a cell offset and the clearance it needs (m).
type Need = (i64, i64, f64);

/// A lattice move: its end (cell offset and heading step) and what it sweeps.
#[derive(Clone, Debug)]
struct Move {
    dcol: i64,
    drow: i64,
    dk: i64,
    /// The fold state after the move.
    fold: usize,
    /// The sweep: distinct cell offsets, each with the most clearance any sample needs.
    needs: Vec<Need>,
    /// The farthest any needed point lies from the start cell's centre, plus its need
    /// (m): a start cell with this much clearance passes at once.
    reach_m: f64,
}

/// Which robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mover {
    /// Drives straight, turns on the spot.
    Fixed,
    /// Drives straight, turns by folding.
    Folding,
}

/// The reach of both robots.
#[derive(Clone, Debug, PartialEq)]
pub struct Reach {
    /// Per cell (bottom row first): reached by the fixed footprint.
    pub fixed: Vec<bool>,
    /// Per cell: reached by the folding robot.
    pub folding: Vec<bool>,
    /// Free cells of the map (passable).
    pub free_cells: usize,
    /// The start cell.
    pub start: (i64, i64),
}

impl Reach {
    /// Cells reached by the fixed footprint, by folding, only by folding, only by the
    /// fixed footprint.
    pub fn counts(&self) -> [usize; 4] {
        let mut n = [0; 4];
        for (a, b) in self.fixed.iter().zip(&self.folding) {
            n[0] += *a as usize;
            n[1] += *b as usize;
            n[2] += (*b && !*a) as usize;
            n[3] += (*a && !*b) as usize;
        }
        n
    }
}

fn heading(k: usize) -> f64 {
    2.0 * PI * k as f64 / HEADINGS as f64
}

/// The lattice step nearest heading `k`: (1,0), (2,1), (1,1), (1,2), ... turned.
fn step(k: usize) -> (i64, i64) {
    let th = heading(k);
    let (c, s) = (th.cos(), th.sin());
    // The smallest integer vector within 5 degrees of the heading.
    for n in 1..=3i64 {
        for a in -n..=n {
            for b in -n..=n {
                if a.abs().max(b.abs()) != n {
                    continue;
                }
                let v = Vector2::new(a as f64, b as f64);
                let ang = (v.x * s - v.y * c).atan2(v.x * c + v.y * s).abs();
                if ang < 5f64.to_radians() {
                    return (a, b);
                }
            }
        }
    }
    unreachable!("every 22.5-degree heading has a lattice vector within 5 degrees")
}

/// Points along a rectangle's long axis every half cell, each needing its half width,
/// and its corners, needing only to be free.
fn rect_needs(r: &Rect, res: f64, out: &mut Vec<(Vector2<f64>, f64)>) {
    let (long, half_w, dir) = if r.half.x >= r.half.y {
        (r.half.x, r.half.y, r.axis)
    } else {
        (r.half.y, r.half.x, Vector2::new(-r.axis.y, r.axis.x))
    };
    let n = ((2.0 * long / (0.5 * res)).ceil() as usize).max(1);
    for k in 0..=n {
        let t = -long + 2.0 * long * k as f64 / n as f64;
        out.push((r.center + t * dir, half_w));
    }
    out.extend(r.corners().iter().map(|c| (*c, 0.0)));
}

impl Move {
    fn new(dcol: i64, drow: i64, dk: i64, fold: usize, samples: &[(Vector2<f64>, f64)], res: f64) -> Self {
        let slack = std::f64::consts::FRAC_1_SQRT_2 * res;
        let mut needs: Vec<Need> = Vec::new();
        let mut reach: f64 = 0.0;
        for (p, need) in samples {
            let (c, r) = ((p.x / res).round() as i64, (p.y / res).round() as i64);
            let need = need + slack;
            reach = reach.max(p.norm() + need);
            match needs.iter_mut().find(|n| n.0 == c && n.1 == r) {
                Some(n) => n.2 = n.2.max(need),
                None => needs.push((c, r, need)),
            }
        }
        Self {
            dcol,
            drow,
            dk,
            fold,
            needs,
            reach_m: reach + slack,
        }
    }
}

/// Fold states: 0 is the line configuration; `1 + 2 * i + side` is folded to
/// `FOLD_BETAS_RAD[i]`, turning right (side 0) or left (side 1).
const FOLDS: usize = 1 + 2 * FOLD_BETAS_RAD.len();

/// The V of fold state `f` (its configuration angle) and the turn's sign (+1 left).
fn fold_of(f: usize) -> (f64, f64) {
    let (i, side) = ((f - 1) / 2, (f - 1) % 2);
    let beta = FOLD_BETAS_RAD[i];
    // A right turn folds to beta, about a centre on the right; a left turn to the mirror
    // V, about a centre on the left.
    if side == 0 {
        (beta, -1.0)
    } else {
        (2.0 * PI - beta, 1.0)
    }
}

/// The moves from heading `k` in fold state `f`, in a frame with the start cell's
/// centre at the origin and the map's axes.
fn moves(robot: &Robot, k: usize, f: usize, mover: Mover, res: f64) -> Vec<Move> {
    let th = heading(k);
    let dth = 2.0 * PI / HEADINGS as f64;
    // A fold with the tracks stopped turns each module about its own track and moves
    // the link sideways (what the simulation does): the V is placed with the midpoint of
    // its two tracks where the line configuration's was.
    let mid = |beta: f64, th: f64| {
        let l = robot.layout(beta);
        nalgebra::Rotation2::new(th) * (0.5 * (l.c1 + l.c2))
    };
    let sweep = |beta_from: f64, beta_to: f64, p: Vector2<f64>, th: f64, s: &mut Vec<(Vector2<f64>, f64)>| {
        for j in 0..=SWEEP_SAMPLES {
            let t = j as f64 / SWEEP_SAMPLES as f64;
            let beta = beta_from + t * (beta_to - beta_from);
            for r in footprint_at(robot, beta, p - mid(beta, th), th) {
                rect_needs(&r, res, s);
            }
        }
    };
    let mut out = Vec::new();
    if f == 0 {
        for sign in [1i64, -1] {
            let (a, b) = step(k);
            let end = Vector2::new((sign * a) as f64 * res, (sign * b) as f64 * res);
            let mut s = Vec::new();
            sweep(PI, PI, end, th, &mut s);
            out.push(Move::new(sign * a, sign * b, 0, 0, &s, res));
        }
        match mover {
            Mover::Fixed => {
                for sign in [1i64, -1] {
                    let mut s = Vec::new();
                    for j in 0..=SWEEP_SAMPLES {
                        let a = th + sign as f64 * dth * j as f64 / SWEEP_SAMPLES as f64;
                        sweep(PI, PI, Vector2::zeros(), a, &mut s);
                    }
                    out.push(Move::new(0, 0, sign, 0, &s, res));
                }
            }
            Mover::Folding => {
                for nf in 1..FOLDS {
                    let (beta, _) = fold_of(nf);
                    let mut s = Vec::new();
                    sweep(PI, beta, Vector2::zeros(), th, &mut s);
                    out.push(Move::new(0, 0, 0, nf, &s, res));
                }
            }
        }
        return out;
    }
    // Folded: unfold where it stands, or turn a heading step about the V's centre.
    let (beta, sign) = fold_of(f);
    let mut s = Vec::new();
    sweep(beta, PI, Vector2::zeros(), th, &mut s);
    out.push(Move::new(0, 0, 0, 0, &s, res));
    // The turn: the V about its centre, a kinematic radius beside the link.
    let left = Vector2::new(-th.sin(), th.cos());
    let link = -mid(beta, th);
    let o = link + sign * robot.kinematic_radius_m(beta) * left;
    let mut s = Vec::new();
    for j in 0..=SWEEP_SAMPLES {
        let a = sign * dth * j as f64 / SWEEP_SAMPLES as f64;
        for rect in footprint_at(robot, beta, link, th) {
            rect_needs(&rect.rotated_about(o, a), res, &mut s);
        }
    }
    let link_end = o + nalgebra::Rotation2::new(sign * dth) * (link - o);
    let end = link_end + mid(beta, th + sign * dth);
    let (dc, dr) = ((end.x / res).round() as i64, (end.y / res).round() as i64);
    out.push(Move::new(dc, dr, sign as i64, f, &s, res));
    out
}

/// The cells `mover` reaches from `start` (x, y, heading) on `map`.
fn search(map: &MapCorridor, cl: &Clearance, robot: &Robot, start: [f64; 3], mover: Mover) -> Vec<bool> {
    let res = map.resolution_m();
    let (w, h) = (map.grid.width as i64, map.grid.height as i64);
    // The map's yaw turns the lattice with it: headings count from the map's x axis.
    let yaw = map.grid.meta.origin[2];
    let folds = if mover == Mover::Folding { FOLDS } else { 1 };
    let table: Vec<Vec<Move>> = (0..HEADINGS * folds)
        .map(|i| moves(robot, i / folds, i % folds, mover, res))
        .collect();
    let k0 = (((start[2] - yaw) / (2.0 * PI / HEADINGS as f64)).round() as i64).rem_euclid(HEADINGS as i64) as usize;
    let (c0, r0) = map.cell_of(Vector2::new(start[0], start[1]));
    let idx = |c: i64, r: i64, k: usize, f: usize| (((r * w + c) as usize) * HEADINGS + k) * folds + f;
    let mut seen = vec![false; (w * h) as usize * HEADINGS * folds];
    let mut reached = vec![false; (w * h) as usize];
    let ok = |c: i64, r: i64, m: &Move| {
        if cl.at(c, r) >= m.reach_m {
            return true;
        }
        m.needs.iter().all(|(dc, dr, need)| cl.at(c + dc, r + dr) >= *need)
    };
    let mut queue = VecDeque::new();
    if map.inside(c0, r0) {
        seen[idx(c0, r0, k0, 0)] = true;
        queue.push_back((c0, r0, k0, 0usize));
    }
    while let Some((c, r, k, f)) = queue.pop_front() {
        reached[(r * w + c) as usize] = true;
        for m in &table[k * folds + f] {
            let (nc, nr) = (c + m.dcol, r + m.drow);
            if !map.inside(nc, nr) {
                continue;
            }
            let nk = (k as i64 + m.dk).rem_euclid(HEADINGS as i64) as usize;
            if seen[idx(nc, nr, nk, m.fold)] || !ok(c, r, m) {
                continue;
            }
            seen[idx(nc, nr, nk, m.fold)] = true;
            queue.push_back((nc, nr, nk, m.fold));
        }
    }
    reached
}

/// Where the fixed footprint and the folding robot reach from `start` on `map`. The
/// start pose itself must be free for the line configuration (the caller checks).
pub fn reach(map: &MapCorridor, robot: &Robot, start: [f64; 3]) -> Reach {
    let cl = Clearance::new(map);
    let (fixed, folding) = rayon::join(
        || search(map, &cl, robot, start, Mover::Fixed),
        || search(map, &cl, robot, start, Mover::Folding),
    );
    Reach {
        fixed,
        folding,
        free_cells: map.blocked.iter().filter(|b| !**b).count(),
        start: map.cell_of(Vector2::new(start[0], start[1])),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_steps_follow_their_headings() {
        for k in 0..HEADINGS {
            let (a, b) = step(k);
            let ang = (b as f64).atan2(a as f64);
            let d = (ang - heading(k) + PI).rem_euclid(2.0 * PI) - PI;
            assert!(d.abs() < 4.2f64.to_radians(), "heading {k}: ({a}, {b})");
        }
    }
}
