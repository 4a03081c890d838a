//! Stage 1 of the legs (docs/MODEL.md section 12.3, step 1): the grid path as the legs
//! start from it, and what they are measured on.

use nalgebra::Vector2;

use crate::analysis::route::clearance::Clearance;
use crate::data::map::MapCorridor;

/// Where the legs are drawn: the map, its clearance, and the clearance every leg keeps
/// (half the robot's width and half a cell, as the grid search keeps).
#[derive(Clone, Copy)]
pub struct Site<'a> {
    /// The map.
    pub map: &'a MapCorridor,
    /// Its clearance.
    pub clearance: &'a Clearance,
    /// The clearance a leg's centreline keeps (m).
    pub needed_m: f64,
}

impl Site<'_> {
    /// The clearance of the cell holding `p` (m).
    pub fn clearance_at(&self, p: Vector2<f64>) -> f64 {
        let (c, r) = self.map.cell_of(p);
        self.clearance.at(c, r)
    }

    /// Whether `p` lies on the map (in one of its cells).
    pub fn on_map(&self, p: Vector2<f64>) -> bool {
        let (c, r) = self.map.cell_of(p);
        self.map.inside(c, r)
    }

    /// Whether the line from `a` to `b` keeps the needed clearance all along.
    pub fn clear(&self, a: Vector2<f64>, b: Vector2<f64>) -> bool {
        super::strip::clear_line(self.map, self.clearance, self.needed_m, a, b)
    }
}

/// The robot's size, as the legs need it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotSize {
    /// The narrowest strip it fits (m).
    pub width_m: f64,
    /// How far it reaches ahead of and behind its middle (m).
    pub half_length_m: f64,
    /// How far before its last segment's end the drive stops (m).
    pub stop_margin_m: f64,
}

/// The grid path from the start to the goal: the cell centres the search found, the
/// first replaced by the start and the last by the goal, and the start heading if one
/// is given.
#[derive(Clone, Debug, PartialEq)]
pub struct GridPath {
    /// The points (m): the start, the cell centres between, the goal.
    pub points: Vec<Vector2<f64>>,
    /// The start (m).
    pub start: Vector2<f64>,
    /// The robot's heading there (rad); `None`: it starts along the first leg.
    pub heading_rad: Option<f64>,
    /// The goal (m).
    pub goal: Vector2<f64>,
}

impl GridPath {
    /// The path through `centres` (the search's cell centres, from the start's cell to
    /// the goal's) from `start`, heading `heading_rad`, to `goal`.
    pub fn new(
        centres: &[Vector2<f64>],
        start: Vector2<f64>,
        heading_rad: Option<f64>,
        goal: Vector2<f64>,
    ) -> GridPath {
        let mut points = centres.to_vec();
        if let Some(first) = points.first_mut() {
            *first = start;
        }
        if let Some(last) = points.last_mut() {
            *last = goal;
        }
        GridPath {
            points,
            start,
            heading_rad,
            goal,
        }
    }

    /// The least clearance of the points `range` (m).
    pub fn least_clearance(&self, site: &Site, range: std::ops::RangeInclusive<usize>) -> f64 {
        self.points[range]
            .iter()
            .map(|p| site.clearance_at(*p))
            .fold(f64::INFINITY, f64::min)
    }

    /// The path point nearest `p`.
    pub fn nearest(&self, p: Vector2<f64>) -> Option<Vector2<f64>> {
        self.points
            .iter()
            .min_by(|a, b| (*a - p).norm().total_cmp(&(*b - p).norm()))
            .copied()
    }
}
