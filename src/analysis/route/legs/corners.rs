//! Stage 4 of the legs (docs/MODEL.md section 12.3, step 6): the measured legs as the
//! segment chain the drive controller follows, each segment as wide as its strip and
//! its length leaves room for.

use super::measure::Legs;
use super::path::{GridPath, RobotSize};
use super::{Chain, Narrow, ROOM_SLACK_M, heading, wrap};
use crate::spec::angle::Angle;
use crate::spec::corridor::SegmentSpec;

/// The width (m) leg `i` of `n` legs, `length_m` long, has room for: the turns take
/// about half a leg's width before and after each corner (the optimiser centres its
/// turns), so a leg between corners is given at most its length, and the first and the
/// last (one corner each) twice their length, less [`ROOM_SLACK_M`]; a single leg has
/// no corner to make room for.
pub fn room_m(i: usize, n: usize, length_m: f64) -> f64 {
    match (i, n) {
        (_, 1) => f64::INFINITY,
        (0, _) => 2.0 * length_m - ROOM_SLACK_M,
        (i, n) if i == n - 1 => 2.0 * length_m - ROOM_SLACK_M,
        _ => length_m - ROOM_SLACK_M,
    }
}

/// The segment chain of `legs`: it begins behind the start (the robot's half length and
/// 5 cm), its last segment runs past the goal by the drive's stop margin, each segment
/// is as wide as its strip and its room (a narrower strip than the map's is safe, the
/// walls only nearer), and the segments must make a corridor, every leg long enough for
/// its corners' mitres.
pub fn corner_chain(path: &GridPath, legs: &Legs, robot: &RobotSize) -> Result<Chain, Narrow> {
    let n_legs = legs.lines.len();
    let first = legs.lines[0];
    let chain_start = first.project(path.start) - (robot.half_length_m + 0.05) * first.d;
    let ends = &legs.ends;
    let mut segments = Vec::with_capacity(n_legs);
    let mut prev_heading = heading(first.d);
    for (i, l) in legs.lines.iter().enumerate() {
        let (mut a, mut b) = ends[i];
        if i == 0 {
            a = chain_start;
        }
        if i == n_legs - 1 {
            b += robot.stop_margin_m * l.d;
        }
        let h = heading(l.d);
        let length = (ends[i].1 - ends[i].0).norm();
        let room = room_m(i, n_legs, length);
        if room < robot.width_m {
            return Err(Narrow {
                at: 0.5 * (ends[i].0 + ends[i].1),
                why: format!(
                    "leg {i} is {length:.3} m long: too short for the turns at its ends, which take about half its width each"
                ),
                leg: Some(i),
                split: None,
            });
        }
        let width = legs.legs[i].width_m.min(room);
        segments.push(SegmentSpec {
            turn: (i > 0).then(|| Angle::from_rad(wrap(h - prev_heading))),
            length_m: ((b - a).dot(&l.d) * 1000.0).round() / 1000.0,
            width_m: (width * 1000.0).floor() / 1000.0,
        });
        prev_heading = h;
    }
    if let Err((f, m)) = crate::data::corridor::Corridor::chain(
        chain_start,
        heading(first.d),
        &segments,
        crate::spec::corridor::Ends::Open,
        robot.width_m,
    ) {
        let k = f
            .strip_prefix("corridor.segment[")
            .and_then(|r| r.split(']').next())
            .and_then(|k| k.parse::<usize>().ok())
            .unwrap_or(0);
        let at = legs.legs.get(k).map_or(path.start, |l| 0.5 * (l.from + l.to));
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
        legs: legs.legs.clone(),
    })
}
