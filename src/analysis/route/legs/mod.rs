//! A grid path reduced to straight legs and corners, measured on the map: the segment
//! chain the drive controller follows over the map (docs/MODEL.md section 12.3).
//!
//! Four stages, each with its own type and module:
//!
//! 1. [`GridPath`] (`path`): the search's cell centres from the start to the goal, with
//!    the start heading if one is given, and the [`Site`] they are measured on.
//! 2. [`Pieces`] (`pieces`): the path cut into straight pieces (Douglas-Peucker, a chord
//!    kept while it strays at most [`MAX_DEVIATION_M`] from the path and is as good as
//!    the path there), small turns straightened, jogs and junctions cut across mended.
//! 3. [`Legs`] (`measure`, with `lines` and `strip`): each piece's line measured across
//!    on the map: the blocked cells in its slab block the offsets they cover, and the
//!    free interval that holds the line (or, if the line cuts a blocked cell, the widest
//!    one next to it) is its strip; the leg moves to the strip's middle and takes its
//!    width; corners are where consecutive legs meet.
//! 4. [`Chain`] (`corners`): the legs as segments, each as wide as its strip and its
//!    length leaves room for the turns at its ends.
//!
//! Where stage 3 or 4 fails for the way the legs were drawn, not for a lack of room, the
//! pieces are mended ([`Narrow::leg`], [`Narrow::split`]) and the legs drawn again:
//! [`chain`] runs the stages and the mends.

use std::f64::consts::PI;

use nalgebra::Vector2;

mod corners;
mod lines;
mod measure;
mod path;
mod pieces;
mod strip;

pub use corners::{corner_chain, room_m};
pub use measure::{Legs, measure};
pub use path::{GridPath, RobotSize, Site};
pub use pieces::{Pieces, first_heading};
pub use strip::free_distance;

use crate::data::corridor::intersect;
use crate::data::map::MapCorridor;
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

pub(crate) fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

pub(crate) fn heading(v: Vector2<f64>) -> f64 {
    v.y.atan2(v.x)
}

/// The angle between two headings (rad, 0 to pi).
pub fn angle_between(a: f64, b: f64) -> f64 {
    wrap(a - b).abs()
}

/// Stages 3 and 4: the chain of the legs drawn from `pieces`.
pub fn build(site: &Site, path: &GridPath, pieces: &Pieces, robot: &RobotSize) -> Result<Chain, Narrow> {
    let legs = measure(site, path, pieces, robot)?;
    corner_chain(path, &legs, robot)
}

/// The chain of the grid path `path` measured on `site` for a robot of `robot`'s size:
/// the stages run, and where the legs fail for the way they were drawn, the pieces
/// mended and the legs drawn again. The last leg narrow is first tried without its
/// corner; a mend that brings back pieces already tried goes round in a circle, and the
/// reason then stands. A reason's place is on the map.
pub fn chain(site: &Site, path: &GridPath, robot: &RobotSize) -> Result<Chain, Narrow> {
    let mut pieces = Pieces::of(site, path);
    let mut tried = std::collections::HashSet::new();
    for _ in 0..path.points.len() {
        if !tried.insert(pieces.clone()) {
            break;
        }
        let narrow = match build(site, path, &pieces, robot) {
            Ok(c) => return Ok(c),
            Err(n) => n,
        };
        if let Some(merged) = pieces.without_last_corner(&narrow) {
            if let Ok(c) = build(site, path, &merged, robot) {
                return Ok(c);
            }
        }
        match pieces.mended(path, &narrow) {
            Some(p) => pieces = p,
            None => return Err(on_the_map(site.map, path, narrow)),
        }
    }
    build(site, path, &pieces, robot).map_err(|n| on_the_map(site.map, path, n))
}

/// A reason's place kept on the map: where it falls outside (two legs' lines meeting
/// beyond the map's edge), the path point nearest it.
fn on_the_map(map: &MapCorridor, path: &GridPath, mut n: Narrow) -> Narrow {
    let (c, row) = map.cell_of(n.at);
    if !map.inside(c, row) {
        if let Some(p) = path.nearest(n.at) {
            n.at = p;
        }
    }
    n
}

#[cfg(test)]
mod stage_tests;
#[cfg(test)]
mod tests;
