//! A route through an occupancy map (docs/MODEL.md section 12): a grid search over the
//! clearance map for the line configuration, the path reduced to legs and corners
//! measured on the map, each corner's turn chosen by the optimiser, and, where a corner
//! or a leg does not let the robot through, the next-best route around that place. The
//! result is a drive scene over the map, which the caller runs and [`judge`]s.

pub mod clearance;
pub mod legs;
pub mod search;
mod verdict;

pub use verdict::{Verdict, judge};

use std::f64::consts::PI;

use nalgebra::Vector2;

use crate::analysis::drive::plan_corners;
use crate::data::corridor::Corridor;
use crate::data::map::MapCorridor;
use crate::error::InputError;
use crate::spec::angle::Angle;
use crate::spec::scene::{ControlKind, ControlSpec, CornerPlanSpec, InitialSpec, RobotSpec, SceneSpec};
use crate::spec::source::Source;

/// Routes tried before giving up: the first and the next-best ones around each place
/// that blocked.
pub const MAX_ROUTES: usize = 4;

/// A drive reaches its goal when the link's centre stops this close to it (m).
pub const GOAL_TOLERANCE_M: f64 = 0.25;

/// A start heading given with the start may differ this much from the direction the
/// route leaves the start in (rad): the robot cannot turn on the spot.
pub const START_HEADING_TOLERANCE_RAD: f64 = 0.35;

/// A robot whose start heading points away from the route turns onto it no nearer than
/// this straight ahead of the start (m).
pub const TURN_AHEAD_MIN_M: f64 = 0.5;

/// How the route begins when the start heading points away from it: the robot drives
/// straight ahead to `at` and turns there onto the route, its first corner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartTurn {
    /// The place straight ahead where it turns (m).
    pub at: Vector2<f64>,
    /// The direction the route leaves the start in (rad), which a heading within
    /// [`START_HEADING_TOLERANCE_RAD`] of would start along with no turn.
    pub route_rad: f64,
}

/// Where the route starts and ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Request {
    /// Start position: x, y (m).
    pub start: [f64; 2],
    /// Start heading (rad); `None`: along the route.
    pub heading_rad: Option<f64>,
    /// Goal position (m).
    pub goal: [f64; 2],
    /// The optimiser's coarser search.
    pub quick: bool,
}

/// One corner of a route, measured and planned.
#[derive(Clone, Debug, PartialEq)]
pub struct CornerReport {
    /// Where the legs meet (m).
    pub at: Vector2<f64>,
    /// Heading change (rad, + = left).
    pub alpha_rad: f64,
    /// Width before and after (m).
    pub widths_m: [f64; 2],
    /// The turn chosen, if the optimiser found a safe one.
    pub plan: Option<CornerPlanSpec>,
    /// Its manoeuvre energy (J), as the optimiser simulated it.
    pub energy_j: Option<f64>,
    /// Why no turn is safe.
    pub why_none: Option<String>,
}

/// One route tried.
#[derive(Clone, Debug, PartialEq)]
pub struct Attempt {
    /// The grid path (cell centres, m).
    pub path: Vec<Vector2<f64>>,
    /// The segment chain, if the path gave one.
    pub chain: Option<legs::Chain>,
    /// Its corners.
    pub corners: Vec<CornerReport>,
    /// Where and why this route is blocked.
    pub blocked: Option<(Vector2<f64>, String)>,
}

/// The routes tried and the drive scene of the one to drive.
#[derive(Clone, Debug)]
pub struct RoutePlan {
    /// Every route tried, in order; the last is the one driven, unless none was planned
    /// through, when the first with a chain is driven up to its blocked corner.
    pub attempts: Vec<Attempt>,
    /// The attempt driven, if any has a chain.
    pub driven: Option<usize>,
    /// The drive scene (map path as the input scene gave it), if any attempt has a chain.
    pub spec: Option<SceneSpec>,
    /// Why no route gets through, if none does.
    pub blocked: Option<(Vector2<f64>, String)>,
    /// The map.
    pub map: std::sync::Arc<MapCorridor>,
    /// The request.
    pub request: Request,
    /// The heading the robot starts in (rad): the request's, or the route's.
    pub start_heading_rad: f64,
    /// With a start heading away from the route, the turn it begins with.
    pub start_turn: Option<StartTurn>,
}

fn field(source: &Source, name: &str, message: String) -> InputError {
    InputError::Field {
        location: source.locate(name),
        field: name.into(),
        message,
    }
}

fn flag(name: &str, message: String) -> InputError {
    InputError::Cli {
        flag: name.into(),
        message,
    }
}

/// Checks that a point lies on the map and in a free cell.
fn check_point(map: &MapCorridor, name: &str, p: Vector2<f64>) -> Result<(i64, i64), InputError> {
    let (c, r) = map.cell_of(p);
    if !map.inside(c, r) {
        let (lo, hi) = map.extent();
        let rotated = if map.grid.meta.origin[2] == 0.0 {
            ""
        } else {
            " (its corners; the map is turned by its origin's yaw)"
        };
        return Err(flag(
            name,
            format!(
                "({:.3}, {:.3}) lies outside the map, which spans x {:.3} to {:.3} m and y {:.3} to {:.3} m{rotated}",
                p.x, p.y, lo.x, hi.x, lo.y, hi.y
            ),
        ));
    }
    if map.is_blocked(c, r) {
        let what = match map.grid.at(c as usize, r as usize) {
            crate::spec::occupancy::Cell::Occupied => "an occupied cell",
            _ => "an unknown cell (unknown space blocks; the scene's corridor.unknown = \"free\" drives through it)",
        };
        return Err(flag(
            name,
            format!("({:.3}, {:.3}) lies in {what} of the map", p.x, p.y),
        ));
    }
    Ok((c, r))
}

/// The scene's map, and the scene compiled as the robot standing at `start` (x, y,
/// heading) in line configuration: the map read and checked, the start on a free cell
/// of it, and the robot's footprint there clear of its walls (errors name `--start`).
pub fn standing_at(
    spec: &SceneSpec,
    source: &Source,
    start: [f64; 3],
) -> Result<(std::sync::Arc<MapCorridor>, crate::model::Model), InputError> {
    if spec.corridor.as_ref().and_then(|c| c.map.as_ref()).is_none() {
        return Err(field(
            source,
            "corridor.map",
            "needs a map: [corridor] map = \"MAP.yaml\"".into(),
        ));
    }
    for v in start {
        if !v.is_finite() {
            return Err(flag("--start", format!("{v} is not a finite number")));
        }
    }
    let mut probe = crate::analysis::drive::standing(spec);
    probe.initial = InitialSpec {
        x_m: Some(start[0]),
        y_m: Some(start[1]),
        heading: Some(Angle::from_rad(start[2])),
        beta: Some(Angle::from_rad(PI)),
    };
    if let Some(c) = probe.corridor.as_mut() {
        c.segment.clear();
        c.start = None;
        c.heading = None;
    }
    let (_, corridor) = crate::model::compile_robot_and_corridor(&probe, source)?;
    let map = corridor.and_then(|c| c.map).expect("a map corridor");
    check_point(&map, "--start", Vector2::new(start[0], start[1]))?;
    let model = crate::model::compile(&probe, source).map_err(|e| match e {
        InputError::Field { field, message, .. } if field == "initial" => flag(
            "--start",
            format!(
                "{}; start it elsewhere or with another heading",
                message.split("; move the robot").next().unwrap_or(&message)
            ),
        ),
        e => e,
    })?;
    Ok((map, model))
}

/// The request checked against the scene: a drive scene over a map without segments,
/// and finite numbers.
fn check_request(spec: &SceneSpec, source: &Source, req: &Request) -> Result<(), InputError> {
    if spec.corridor.as_ref().filter(|c| c.map.is_some()).is_none() {
        return Err(field(
            source,
            "corridor.map",
            "ameoba route needs a map: [corridor] map = \"MAP.yaml\"".into(),
        ));
    }
    if spec.corridor.as_ref().is_some_and(|c| !c.segment.is_empty()) {
        return Err(field(
            source,
            "corridor.segment",
            "a route is planned over the map; drop the [[corridor.segment]] tables (ameoba run replays a planned route)".into(),
        ));
    }
    if spec.control.kind != ControlKind::Drive || !spec.control.plan.is_empty() {
        return Err(field(
            source,
            "control.type",
            "ameoba route takes a scene with [control] type = \"drive\", v_t_m_s and no plans".into(),
        ));
    }
    if let Some(v) = req.goal.iter().find(|v| !v.is_finite()) {
        return Err(flag("--goal", format!("{v} is not a finite number")));
    }
    if let Some(v) = req.start.iter().chain(&req.heading_rad).find(|v| !v.is_finite()) {
        return Err(flag("--start", format!("{v} is not a finite number")));
    }
    Ok(())
}

/// What every route tried shares: the map and its clearance, the robot and how it
/// drives, and the request.
struct Planner<'a> {
    map: &'a MapCorridor,
    clearance: &'a clearance::Clearance,
    robot: crate::data::robot::Robot,
    /// The robot as the optimiser's scenes give it.
    robot_table: RobotSpec,
    ground: crate::spec::scene::GroundKind,
    v_m_s: f64,
    size: legs::RobotSize,
    req: Request,
    /// The widths the robot needs at a corner's angle, found once each.
    width_cache: Option<crate::analysis::design::evaluate::Cache>,
}

impl Planner<'_> {
    fn start(&self) -> Vector2<f64> {
        Vector2::new(self.req.start[0], self.req.start[1])
    }

    fn site<'g>(&'g self, grid: &search::Grid<'g>) -> legs::Site<'g> {
        legs::Site {
            map: self.map,
            clearance: self.clearance,
            needed_m: grid.needed_m,
        }
    }

    /// The grid search's disc round `p`, `radius_m` across (at least two cells).
    fn avoid_at(&self, p: Vector2<f64>, radius_m: f64) -> ((i64, i64), f64) {
        (self.map.cell_of(p), (radius_m / self.map.resolution_m()).max(2.0))
    }

    /// The direction the route `path` leaves the start in, where a start `heading`
    /// given is more than [`START_HEADING_TOLERANCE_RAD`] from it.
    fn heading_away(&self, grid: &search::Grid, path: &[Vector2<f64>], heading: f64) -> Option<f64> {
        let h = legs::first_heading(&self.site(grid), path, self.start())?;
        (legs::angle_between(h, heading) > START_HEADING_TOLERANCE_RAD).then_some(h)
    }

    /// The headings the route can start from, as the message's tail names them.
    fn headings_hint(&self, route_rad: f64) -> String {
        let s0 = self.start();
        format!(
            "start with a heading within {START_HEADING_TOLERANCE_RAD} rad of {route_rad:.3} (--start {:.3},{:.3},{route_rad:.3}), or give no heading and it starts along the route",
            s0.x, s0.y
        )
    }

    /// Where a robot standing at the start along `heading`, away from the route, turns
    /// onto it: the place with the most clearance straight ahead (the nearest of equals),
    /// at least [`TURN_AHEAD_MIN_M`] ahead, with the robot's half length clear beyond it
    /// (the way ahead keeps the clearance the search needs, on the map). The points from
    /// the start to it, a cell apart; if there is none, how far ahead is clear (m).
    fn turning_place(&self, grid: &search::Grid, heading: f64) -> Result<Vec<Vector2<f64>>, f64> {
        let (s0, site) = (self.start(), self.site(grid));
        let d = Vector2::new(heading.cos(), heading.sin());
        let step = self.map.resolution_m();
        let mut ray: Vec<(Vector2<f64>, f64)> = Vec::new();
        loop {
            let p = s0 + (ray.len() as f64 * step) * d;
            let (col, row) = self.map.cell_of(p);
            let c = site.clearance_at(p);
            if c < grid.needed_m || !self.map.inside(col, row) {
                break;
            }
            ray.push((p, c));
        }
        let clear_m = ray.len() as f64 * step;
        let mut best: Option<(usize, f64)> = None;
        for (i, (_, c)) in ray.iter().enumerate() {
            let ahead = i as f64 * step;
            if ahead >= TURN_AHEAD_MIN_M
                && ahead + self.size.half_length_m <= clear_m
                && best.is_none_or(|(_, b)| *c > b)
            {
                best = Some((i, *c));
            }
        }
        let (i, _) = best.ok_or(clear_m)?;
        Ok(ray[..=i].iter().map(|(p, _)| *p).collect())
    }

    /// The route along the grid path `path`: its legs, its corridor and each corner's
    /// turn; where it is blocked, the place the next search avoids is added to `grid`.
    fn attempt(&mut self, grid: &mut search::Grid, path: Vec<Vector2<f64>>) -> Result<Attempt, InputError> {
        let (s0, g) = (self.start(), Vector2::new(self.req.goal[0], self.req.goal[1]));
        let mut attempt = Attempt {
            path,
            chain: None,
            corners: Vec::new(),
            blocked: None,
        };
        let grid_path = legs::GridPath::new(&attempt.path, s0, self.req.heading_rad, g);
        let chain = match legs::chain(&self.site(grid), &grid_path, &self.size) {
            Err(n) => {
                grid.avoid.push(self.avoid_at(n.at, 0.5 * self.size.width_m + 0.1));
                attempt.blocked = Some((n.at, n.why));
                return Ok(attempt);
            }
            Ok(chain) => chain,
        };
        let corridor = Corridor::chain(
            chain.start,
            chain.heading_rad,
            &chain.segments,
            crate::spec::corridor::Ends::Open,
            self.size.width_m,
        );
        let corr = match corridor {
            Err((f, m)) => {
                attempt.blocked = Some((s0, format!("the route's legs do not make a corridor ({f}: {m})")));
                return Ok(attempt);
            }
            Ok(corr) => corr,
        };
        let planned = plan_corners(&corr, &self.robot_table, self.ground, self.v_m_s, self.req.quick)?;
        for (k, o) in planned.optima.iter().enumerate() {
            attempt.corners.push(CornerReport {
                at: chain.legs[k].to,
                alpha_rad: corr.corners[k].alpha_rad,
                widths_m: [corr.segments[k].width_m, corr.segments[k + 1].width_m],
                plan: o.best.as_ref().map(crate::analysis::drive::plan_of),
                energy_j: o.best.as_ref().map(|b| b.total_j),
                why_none: o.best.is_none().then(|| o.why_none.clone().unwrap_or_default()),
            });
        }
        if let Some((k, why)) = &planned.stop {
            let c = &attempt.corners[*k];
            attempt.blocked = Some((c.at, self.no_safe_turn(*k, c, why)?));
            // Avoid the way out of the corner, not the way in: a disc across the start of
            // the leg after it.
            let after = &chain.legs[*k + 1];
            let dir = (after.to - after.from).normalize();
            let reach = (0.5 * c.widths_m[1] + 0.15).min(0.5 * (after.to - after.from).norm());
            grid.avoid
                .push(self.avoid_at(c.at + reach * dir, 0.5 * c.widths_m[1] + 0.1));
        }
        attempt.chain = Some(chain);
        Ok(attempt)
    }

    /// Why corner `k` blocks: the optimiser's reason, and the width the robot needs at
    /// the corner's angle beside the widths it has.
    fn no_safe_turn(&mut self, k: usize, c: &CornerReport, why: &str) -> Result<String, InputError> {
        let cache = self
            .width_cache
            .get_or_insert_with(crate::analysis::design::evaluate::Cache::memory);
        let need =
            crate::analysis::design::evaluate::min_width_m(cache, &self.robot_table, &self.robot, c.alpha_rad.abs())?;
        let short = match need {
            Some(w) => format!(
                "; at this angle the robot needs about {w:.3} m on both sides (as the optimiser judges it), {:.3} m more than the narrower side here",
                (w - c.widths_m[0].min(c.widths_m[1])).max(0.0)
            ),
            None => "; no width up to 3 m lets it turn this angle".into(),
        };
        Ok(format!(
            "corner {k} at ({:.2}, {:.2}) turns {:.3}pi from {:.3} m into {:.3} m: no safe turn ({why}){short}",
            c.at.x,
            c.at.y,
            c.alpha_rad / PI,
            c.widths_m[0],
            c.widths_m[1]
        ))
    }
}

/// Why no route gets through, if none of `attempts` does: the first route's reason and
/// how many others were tried, or no grid path at all.
fn blocked_of(
    attempts: &[Attempt],
    s0: Vector2<f64>,
    needed_m: f64,
    robot_width_m: f64,
) -> Option<(Vector2<f64>, String)> {
    if attempts.iter().any(|a| a.blocked.is_none() && a.chain.is_some()) {
        return None;
    }
    Some(match attempts.first() {
        None => (
            s0,
            format!(
                "no route: the cells with {needed_m:.3} m clearance (half the robot's {robot_width_m:.3} m width and half a cell) do not join the start and the goal"
            ),
        ),
        Some(a) => {
            let (at, why) = a.blocked.clone().expect("blocked");
            let others = attempts.len() - 1;
            let tail = if others == 0 {
                " No other route avoids that place.".to_string()
            } else {
                format!(" {others} next-best route(s) tried, each blocked too.")
            };
            (at, format!("{why}.{tail}"))
        }
    })
}

/// Plans a route for `spec` (a drive scene whose corridor is a map without segments):
/// the grid path, its legs and corners, and where one is blocked, the next-best routes
/// around that place, up to [`MAX_ROUTES`].
pub fn plan_route(spec: &SceneSpec, source: &Source, req: Request) -> Result<RoutePlan, InputError> {
    check_request(spec, source, &req)?;
    let s0 = Vector2::new(req.start[0], req.start[1]);
    let g = Vector2::new(req.goal[0], req.goal[1]);
    // With a heading, the robot is stood at the start first (start checks, then its
    // footprint); without one, once the first grid path gives the heading.
    if let Some(h) = req.heading_rad {
        standing_at(spec, source, [s0.x, s0.y, h])?;
    }
    let probe = crate::analysis::drive::standing(spec);
    let (robot, corridor) = crate::model::compile_robot_and_corridor(&probe, source)?;
    let ground = crate::model::compile_ground_params(&probe, source)?;
    let map = corridor.and_then(|c| c.map).expect("a map corridor");
    let from = check_point(&map, "--start", s0)?;
    let to = check_point(&map, "--goal", g)?;
    let robot_width = robot.track_width_m.max(robot.link_width_m);
    let half_length = 0.5 * robot.joint_spacing_m + robot.track_length_m + robot.pitch_length_m;
    let robot_table = match &spec.robot.preset {
        Some(p) if spec.robot == RobotSpec::preset(p) => spec.robot.clone(),
        _ => crate::model::robot_spec_of(&robot),
    };
    let v = spec.control.v_t_m_s.unwrap_or(1.0);
    let cl = clearance::Clearance::new(&map);
    let res = map.resolution_m();
    let mut planner = Planner {
        map: &map,
        clearance: &cl,
        robot,
        robot_table,
        ground: ground.kind,
        v_m_s: v,
        size: legs::RobotSize {
            width_m: robot_width,
            half_length_m: half_length,
            stop_margin_m: crate::data::plan::TurnTuning::default().stop_margin_m,
        },
        req,
        width_cache: None,
    };
    let mut grid = search::Grid {
        clearance: &cl,
        needed_m: 0.5 * robot_width + 0.5 * res,
        comfortable_m: 0.5 * robot_width + 0.6,
        avoid: Vec::new(),
    };
    let centres =
        |cells: Vec<(i64, i64)>| -> Vec<Vector2<f64>> { cells.iter().map(|c| map.center(c.0, c.1)).collect() };
    let mut first_path = grid.path(from, to).map(centres);
    // A heading given away from the route: the robot drives straight ahead to a place
    // with room and turns there onto the route, searched from that place; with no such
    // place, the heading is refused naming the headings the route starts from.
    let (mut origin, mut lead, mut start_turn) = (from, Vec::new(), None);
    if let (Some(h), Some(path)) = (req.heading_rad, &first_path) {
        if let Some(route_rad) = planner.heading_away(&grid, path, h) {
            let refused = |why: &str| {
                flag(
                    "--start",
                    format!(
                        "the route leaves the start along {route_rad:.3} rad ({:.3}pi); the robot stands at {h:.3} rad and cannot turn on the spot, {why}: {}",
                        route_rad / PI,
                        planner.headings_hint(route_rad)
                    ),
                )
            };
            let ray = planner.turning_place(&grid, h).map_err(|clear_m| {
                refused(&format!(
                    "and straight ahead only {clear_m:.2} m is clear, where a turn needs {TURN_AHEAD_MIN_M} m and the robot's half length {:.3} m beyond",
                    planner.size.half_length_m
                ))
            })?;
            let at = *ray.last().expect("a turning place");
            origin = map.cell_of(at);
            lead = ray[..ray.len() - 1].to_vec();
            first_path = grid.path(origin, to).map(centres).map(|p| [lead.clone(), p].concat());
            if first_path.is_none() {
                return Err(refused(&format!(
                    "and no route leads on from ({:.2}, {:.2}) straight ahead",
                    at.x, at.y
                )));
            }
            start_turn = Some(StartTurn { at, route_rad });
        }
    }
    // The heading: the one given (checked against the route's below), or the direction
    // the first route leaves the start in.
    let heading = match req.heading_rad {
        Some(h) => h,
        None => {
            let h = first_path
                .as_ref()
                .and_then(|p| legs::first_heading(&planner.site(&grid), p, s0))
                .unwrap_or_else(|| {
                    let d = g - s0;
                    d.y.atan2(d.x)
                });
            standing_at(spec, source, [s0.x, s0.y, h])?;
            h
        }
    };
    let mut attempts: Vec<Attempt> = Vec::new();
    for _ in 0..MAX_ROUTES {
        let found = if attempts.is_empty() {
            first_path.clone()
        } else {
            grid.path(origin, to).map(centres).map(|p| [lead.clone(), p].concat())
        };
        let Some(path) = found else {
            break;
        };
        // Avoiding the place that blocked did not change the route: no other route.
        if attempts.iter().any(|a| a.path == path) {
            break;
        }
        let attempt = planner.attempt(&mut grid, path)?;
        let done = attempt.blocked.is_none();
        attempts.push(attempt);
        if done {
            break;
        }
    }
    let blocked = blocked_of(&attempts, s0, grid.needed_m, robot_width);
    // A route begun with a turn that does not get through refuses the heading: the
    // headings along the route start with no turn.
    if let (Some((_, why)), Some(t)) = (&blocked, &start_turn) {
        return Err(flag(
            "--start",
            format!(
                "the route leaves the start along {:.3} rad ({:.3}pi); the robot stands at {heading:.3} rad and cannot turn on the spot, and the route begun with a turn at ({:.2}, {:.2}) straight ahead does not get through ({}): {}",
                t.route_rad,
                t.route_rad / PI,
                t.at.x,
                t.at.y,
                why.trim_end_matches('.'),
                planner.headings_hint(t.route_rad)
            ),
        ));
    }
    let through = attempts.iter().position(|a| a.blocked.is_none() && a.chain.is_some());
    let driven = through.or_else(|| attempts.iter().position(|a| a.chain.is_some()));
    // With no heading given, the robot starts along the driven route's first leg.
    let heading = match (req.heading_rad, driven) {
        (None, Some(i)) => {
            let h = attempts[i].chain.as_ref().expect("a chain").heading_rad;
            standing_at(spec, source, [s0.x, s0.y, h])?;
            h
        }
        _ => heading,
    };
    let out_spec = driven.map(|i| drive_scene(spec, &attempts[i], [s0.x, s0.y, heading], v));
    Ok(RoutePlan {
        attempts,
        driven,
        spec: out_spec,
        blocked,
        map,
        request: req,
        start_heading_rad: heading,
        start_turn,
    })
}

/// The drive scene of an attempt: the chain over the map, the corner plans, stopping
/// before a blocked corner.
fn drive_scene(spec: &SceneSpec, a: &Attempt, start: [f64; 3], v: f64) -> SceneSpec {
    let chain = a.chain.as_ref().expect("a chain");
    let mut out = spec.clone();
    let c = out.corridor.as_mut().expect("a corridor");
    c.start = Some([round6(chain.start.x), round6(chain.start.y)]);
    c.heading = Some(Angle::from_rad(chain.heading_rad));
    c.segment = chain.segments.clone();
    let plans: Vec<CornerPlanSpec> = a.corners.iter().map_while(|k| k.plan.clone()).collect();
    let stop = (plans.len() < a.corners.len()).then_some(plans.len() as i64);
    out.control = ControlSpec {
        v_t_m_s: Some(v),
        plan: plans,
        stop_before_corner: stop,
        tuning: spec.control.tuning.clone(),
        ..ControlSpec::empty(ControlKind::Drive)
    };
    out.initial = InitialSpec {
        x_m: Some(start[0]),
        y_m: Some(start[1]),
        heading: Some(Angle::from_rad(start[2])),
        beta: Some(Angle::from_rad(PI)),
    };
    if out.sim.duration_s.is_none() {
        let length: f64 = chain.segments.iter().map(|s| s.length_m).sum();
        out.sim.duration_s = Some((length / (0.5 * v) + 8.0 * a.corners.len() as f64).ceil());
    }
    out
}

fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}
