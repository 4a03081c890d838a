//! `[corridor]` as written in a scene: a segment chain, explicit walls, or a wall file.
//! [`crate::data::corridor::Corridor`] is what the compile step builds from it.
//!
//! Wall file format (`assets/corridors/*.txt`): `#` starts a comment; a line `wall NAME`
//! starts a polyline; every other non-empty line is `x y` in metres.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::spec::angle::Angle;

/// `[corridor]` in a scene: a segment chain, explicit walls, or a wall file.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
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
    /// An occupancy map (the map_server YAML, relative to the scene file): its occupied
    /// cells are the walls. Segments given with it are the route the controller follows
    /// over the map; their walls are not built.
    pub map: Option<String>,
    /// With `map`: whether never-observed cells are `occupied` (default) or `free`.
    pub unknown: Option<UnknownCells>,
}

/// How a map's unknown cells are treated.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum UnknownCells {
    /// Unknown space blocks the robot, as an obstacle would.
    #[default]
    Occupied,
    /// Unknown space is driven through.
    Free,
}

/// Which ends of a segment chain are closed by a cap.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq, schemars::JsonSchema)]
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
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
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
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// Name used in collision reports.
    pub name: Option<String>,
    /// Polyline vertices `[[x, y], ...]` (m).
    pub points: Vec<[f64; 2]>,
}

/// Parses a wall file (see the module docs).
pub fn parse_wall_file(text: &str, path: &Path) -> Result<Vec<WallSpec>, String> {
    let mut walls: Vec<WallSpec> = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if let Some(name) = line.strip_prefix("wall") {
            walls.push(WallSpec {
                name: Some(name.trim().to_owned()).filter(|n| !n.is_empty()),
                points: Vec::new(),
            });
            continue;
        }
        let nums: Vec<f64> = line
            .split_whitespace()
            .map(str::parse)
            .collect::<Result<_, _>>()
            .map_err(|_| {
                format!(
                    "{}:{}: expected `x y` in metres or `wall NAME`, got `{line}`",
                    path.display(),
                    n + 1
                )
            })?;
        if nums.len() != 2 {
            return Err(format!(
                "{}:{}: expected two numbers `x y`, got `{line}`",
                path.display(),
                n + 1
            ));
        }
        let Some(w) = walls.last_mut() else {
            return Err(format!(
                "{}:{}: a point before the first `wall NAME` line",
                path.display(),
                n + 1
            ));
        };
        w.points.push([nums[0], nums[1]]);
    }
    if walls.is_empty() {
        return Err(format!(
            "{}: no walls (a wall starts with a line `wall NAME`)",
            path.display()
        ));
    }
    for (i, w) in walls.iter_mut().enumerate() {
        w.name.get_or_insert_with(|| format!("wall {i}"));
    }
    Ok(walls)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_file_parses() {
        let walls = parse_wall_file(
            "# test\nwall north\n0 1\n5 1\n\nwall south # s\n0 -1\n5 -1\n",
            Path::new("x.txt"),
        )
        .unwrap();
        assert_eq!(walls.len(), 2);
        assert_eq!(walls[1].name.as_deref(), Some("south"));
        assert_eq!(walls[1].points[1], [5.0, -1.0]);
        assert!(
            parse_wall_file("0 1\n", Path::new("x.txt"))
                .unwrap_err()
                .contains("x.txt:1")
        );
    }
}
