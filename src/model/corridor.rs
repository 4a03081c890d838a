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
    if let Some(m) = &spec.map {
        return compile_map(cx, spec, m, robot, scene_dir);
    }
    if spec.unknown.is_some() {
        return Err(cx.err("corridor.unknown", "only used with corridor.map"));
    }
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

/// `[corridor] map = ...`: the map's walls, and a segment chain given with it as the
/// route over the map.
fn compile_map(
    cx: &Ctx,
    spec: &crate::spec::corridor::CorridorSpec,
    map: &str,
    robot: &Robot,
    scene_dir: &Path,
) -> Result<crate::data::corridor::Corridor, InputError> {
    use crate::data::corridor::Corridor;
    use crate::data::map::MapCorridor;
    use crate::spec::corridor::UnknownCells;
    if !spec.wall.is_empty() || spec.file.is_some() {
        return Err(cx.err(
            "corridor.map",
            "a map gives the walls: drop [[corridor.wall]] and corridor.file",
        ));
    }
    if spec.ends.is_some() {
        return Err(cx.err(
            "corridor.ends",
            "a map's walls close the corridor; ends apply to segment chains without a map",
        ));
    }
    let path = lexically_tidy(&scene_dir.join(map));
    let grid = crate::spec::occupancy::load(&path)?;
    let map = MapCorridor::new(grid, path, spec.unknown == Some(UnknownCells::Free));
    if map.blocked.iter().all(|b| *b) {
        return Err(cx.err(
            "corridor.map",
            format!("{}: no free cell: nothing to drive through", map.path.display()),
        ));
    }
    let walls = map.walls();
    let mut corridor = if spec.segment.is_empty() {
        if spec.start.is_some() || spec.heading.is_some() {
            return Err(cx.err(
                "corridor.start",
                "start and heading place a route's segments; give [[corridor.segment]] or drop them",
            ));
        }
        Corridor::default()
    } else {
        let start = spec.start.unwrap_or([0.0, 0.0]);
        if !(start[0].is_finite() && start[1].is_finite()) {
            return Err(cx.err("corridor.start", "must be two finite numbers [x, y] in metres"));
        }
        Corridor::chain(
            nalgebra::Vector2::new(start[0], start[1]),
            spec.heading.map_or(0.0, |a| a.rad),
            &spec.segment,
            crate::spec::corridor::Ends::Open,
            robot.track_width_m.max(robot.link_width_m),
        )
        .map_err(|(field, msg)| cx.err(&field, msg))?
    };
    corridor.walls = walls;
    corridor.map = Some(std::sync::Arc::new(map));
    Ok(corridor)
}

/// `p` with `.` dropped and each `..` cancelling the name before it, where there is one
/// (`scenes/maps/../../assets/x.yaml` is `assets/x.yaml`): the path as messages show it.
fn lexically_tidy(p: &Path) -> std::path::PathBuf {
    use std::path::Component;
    let mut out: Vec<Component> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.last(), Some(Component::Normal(_))) => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    if out.is_empty() {
        return std::path::PathBuf::from(".");
    }
    out.iter().collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn paths_are_tidied_lexically() {
        use std::path::Path;
        assert_eq!(
            super::lexically_tidy(Path::new("scenes/maps/../../assets/maps/x.yaml")),
            Path::new("assets/maps/x.yaml")
        );
        assert_eq!(super::lexically_tidy(Path::new("../a/./b")), Path::new("../a/b"));
        assert_eq!(super::lexically_tidy(Path::new("/x/../y")), Path::new("/y"));
    }
}
