//! `[corridor]`, compiled: a segment chain, explicit walls or a wall file turned into
//! wall polylines, with the robot's start checked against them.

use std::path::Path;

use crate::data::robot::Robot;

use crate::error::InputError;
use crate::model::Ctx;

pub(super) fn compile_corridor(
    cx: &Ctx,
    spec: &crate::spec::corridor::CorridorSpec,
    robot: &Robot,
    scene_dir: &Path,
) -> Result<crate::data::corridor::Corridor, InputError> {
    use crate::data::corridor::{Corridor, Wall};
    use nalgebra::Vector2;
    let kinds = [!spec.segment.is_empty(), !spec.wall.is_empty(), spec.file.is_some()];
    if kinds.iter().filter(|k| **k).count() != 1 {
        return Err(cx.err(
            "corridor",
            "give exactly one of: [[corridor.segment]] tables (a segment chain), [[corridor.wall]] polylines, or corridor.file",
        ));
    }
    let fail = |(field, msg): (String, String)| cx.err(&field, msg);
    if !spec.segment.is_empty() {
        let start = spec.start.unwrap_or([0.0, 0.0]);
        if !(start[0].is_finite() && start[1].is_finite()) {
            return Err(cx.err("corridor.start", "must be two finite numbers [x, y] in metres"));
        }
        let min_width = robot.track_width_m.max(robot.link_width_m);
        return Corridor::chain(
            Vector2::new(start[0], start[1]),
            spec.heading.map_or(0.0, |a| a.rad),
            &spec.segment,
            spec.ends.unwrap_or_default(),
            min_width,
        )
        .map_err(fail);
    }
    if spec.ends.is_some() || spec.start.is_some() || spec.heading.is_some() {
        return Err(cx.err("corridor.ends", "start, heading and ends apply to segment chains only"));
    }
    if let Some(f) = &spec.file {
        let path = scene_dir.join(f);
        let text = crate::spec::source::read_input(&path).map_err(|e| {
            cx.err(
                "corridor.file",
                format!("cannot read corridor file {}: {e}", path.display()),
            )
        })?;
        let walls = crate::spec::corridor::parse_wall_file(&text, &path).map_err(|m| cx.err("corridor.file", m))?;
        let walls = walls.iter().enumerate().map(|(i, w)| Wall::from_spec(w, i)).collect();
        return Corridor::from_walls(walls, "corridor.file").map_err(fail);
    }
    let walls = spec
        .wall
        .iter()
        .enumerate()
        .map(|(i, w)| Wall::from_spec(w, i))
        .collect();
    Corridor::from_walls(walls, "corridor.wall").map_err(fail)
}
