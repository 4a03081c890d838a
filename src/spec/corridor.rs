//! `[corridor]` as written in a scene: a segment chain, explicit walls, or a wall file.
//! [`crate::data::corridor::Corridor`] is what the compile step builds from it.

use serde::{Deserialize, Serialize};

use crate::spec::angle::Angle;

/// `[corridor]` in a scene: a segment chain, explicit walls, or a wall file.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CorridorSpec {
    /// Centreline start of a segment chain, `[x, y]` (m; default `[0, 0]`).
    pub start: Option<[f64; 2]>,
    /// Heading of the first segment (rad or pi multiple; default 0).
    pub heading: Option<Angle>,
    /// `open` (default), `closed`, `closed_start` or `closed_end`.
    pub ends: Option<Ends>,
    /// Segments of the chain, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub segment: Vec<SegmentSpec>,
    /// Walls given directly as polylines.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wall: Vec<WallSpec>,
    /// A wall file, relative to the scene file.
    pub file: Option<String>,
}

/// Which ends of a segment chain are closed by a cap.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Ends {
    /// Both ends open.
    #[default]
    Open,
    /// Both ends capped.
    Closed,
    /// Only the start capped.
    ClosedStart,
    /// Only the end capped.
    ClosedEnd,
}

/// One straight segment of a chain.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    /// Heading change at the corner before this segment (alpha; + = left). Not allowed
    /// on the first segment.
    pub turn: Option<Angle>,
    /// Centreline length (m), corner to corner.
    pub length_m: f64,
    /// Width between the walls (m).
    pub width_m: f64,
}

/// A wall given directly.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// Name used in collision reports.
    pub name: Option<String>,
    /// Polyline vertices `[[x, y], ...]` (m).
    pub points: Vec<[f64; 2]>,
}
