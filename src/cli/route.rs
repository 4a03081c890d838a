//! `ameoba route`: a route through an occupancy map planned, its corners' turns chosen by
//! the optimiser, and the whole route driven in simulation against the map's walls.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::cli::bad;
use crate::cli::run::{RecordArgs, run_with_record};
use crate::error::Error;

/// `ameoba route`.
#[derive(Debug, clap::Args)]
pub struct RouteArgs {
    /// Drive scene over a map: `[control] type = "drive"` with `v_t_m_s` and no plans,
    /// `[corridor] map = "MAP.yaml"`.
    pub scene: PathBuf,
    /// Start `X,Y` (m), the robot heading along the route, or start pose `X,Y,HEADING`
    /// (m, m, and radians or a pi multiple: `1.5,0.8,pi/2`), near the route's first leg.
    #[arg(long, value_name = "X,Y[,HEADING]", allow_hyphen_values = true)]
    pub start: String,
    /// Goal position `X,Y` (m).
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub goal: String,
    /// Where the planned route is written, as a scene `ameoba run` replays.
    #[arg(long, default_value = "route.toml", value_name = "FILE")]
    pub out: PathBuf,
    /// A picture of the map with the routes tried, their corners and the driven path (PNG).
    #[arg(long, value_name = "FILE.png")]
    pub png: Option<PathBuf>,
    /// Override a scene field by its dotted path.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// The optimiser's coarser, quicker search (beta by 0.1pi, centred, no refinement).
    #[arg(long)]
    pub quick: bool,
    /// Print the routes tried, their corners, the drive and the verdict as one JSON object
    /// instead of text.
    #[arg(long)]
    pub json: bool,
    /// Recording options.
    #[command(flatten)]
    pub record: RecordArgs,
}

pub(crate) fn numbers(flag: &str, text: &str, n: usize) -> Result<Vec<f64>, crate::error::InputError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != n {
        return Err(bad(flag, format!("`{text}`: expected {n} comma-separated values")));
    }
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if i == 2 {
                crate::spec::angle::parse_angle(p).map_err(|m| bad(flag, m))
            } else {
                p.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(flag, format!("`{p}` is not a finite number of metres")))
            }
        })
        .collect()
}

/// `target` as a path relative to the directory `base` (both made absolute), or
/// absolute where they share no root.
pub(crate) fn relative_to(target: &Path, base: &Path) -> PathBuf {
    let abs =
        |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| std::env::current_dir().unwrap_or_default().join(p));
    let (t, b) = (abs(target), abs(base));
    let (tc, bc): (Vec<_>, Vec<_>) = (t.components().collect(), b.components().collect());
    let common = tc.iter().zip(&bc).take_while(|(x, y)| x == y).count();
    // Sharing only the root: the absolute path reads better than a climb to it.
    if common <= 1 {
        return t;
    }
    let mut out = PathBuf::new();
    for _ in common..bc.len() {
        out.push("..");
    }
    for c in &tc[common..] {
        out.push(c);
    }
    out
}

/// The route planned from the flags, checked as the command checks them.
fn plan_of(args: &RouteArgs) -> Result<(crate::analysis::route::RoutePlan, crate::analysis::route::Request), Error> {
    let n = args.start.split(',').count();
    if !(2..=3).contains(&n) {
        return Err(bad("--start", format!("`{}`: expected X,Y or X,Y,HEADING", args.start)).into());
    }
    let start = numbers("--start", &args.start, n)?;
    let goal = numbers("--goal", &args.goal, 2)?;
    let (spec, source) = crate::spec::source::load(&args.scene, &args.set)?;
    let req = crate::analysis::route::Request {
        start: [start[0], start[1]],
        heading_rad: start.get(2).copied(),
        goal: [goal[0], goal[1]],
        quick: args.quick,
    };
    let plan = crate::analysis::route::plan_route(&spec, &source, req)?;
    Ok((plan, req))
}

/// The planned route written to `--out` as a scene, read back and driven (recorded when
/// asked), if any route has a chain.
fn drive_of(
    args: &RouteArgs,
    plan: &crate::analysis::route::RoutePlan,
    req: &crate::analysis::route::Request,
) -> Result<Option<crate::run::Outcome>, Error> {
    Ok(match &plan.spec {
        None => None,
        Some(s) => {
            // The written scene names the map relative to itself; it is read back and
            // driven, so that what `ameoba run` replays is what was driven.
            let mut s = s.clone();
            let dir = args
                .out
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            if let Some(c) = s.corridor.as_mut() {
                c.map = Some(relative_to(&plan.map.path, dir).display().to_string());
            }
            let text = crate::spec::source::to_toml(&s).map_err(|e| bad("--out", e))?;
            let header = format!(
                "# A route planned by `ameoba route` from ({}, {}, heading {:.4} rad) to ({}, {}); `ameoba run` replays it.\n",
                req.start[0],
                req.start[1],
                s.initial.heading.map_or(0.0, |h| h.rad),
                req.goal[0],
                req.goal[1]
            );
            crate::output::files::write_atomic(&args.out, |w| w.write_all(format!("{header}{text}").as_bytes()))?;
            let model = crate::model::load(&args.out, &[])?;
            Some(run_with_record(model, &args.record)?)
        }
    })
}

/// What `route --json` prints: the map, the start's turn, every route tried with its
/// corners' turns, the drive and the verdict.
pub fn route_json(args: &RouteArgs) -> Result<serde_json::Value, Error> {
    let (plan, req) = plan_of(args)?;
    let outcome = drive_of(args, &plan, &req)?;
    let v = crate::analysis::route::judge(&plan, outcome.as_ref());
    Ok(json_value(args, &plan, outcome.as_ref(), &v))
}

fn json_value(
    args: &RouteArgs,
    plan: &crate::analysis::route::RoutePlan,
    outcome: Option<&crate::run::Outcome>,
    v: &crate::analysis::route::Verdict,
) -> serde_json::Value {
    use serde_json::json;
    let m = &plan.map;
    let [free, occupied, unknown] = m.grid.counts();
    let xy = |p: nalgebra::Vector2<f64>| json!([p.x, p.y]);
    let attempts: Vec<serde_json::Value> = plan
        .attempts
        .iter()
        .map(|a| {
            let length: f64 = a.path.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
            json!({
                "grid_path_m": length,
                "legs": a.chain.as_ref().map(|c| c.legs.len()),
                "corners": a.corners.iter().map(|c| json!({
                    "at_m": xy(c.at),
                    "alpha_rad": c.alpha_rad,
                    "widths_m": c.widths_m,
                    "turn": c.plan.as_ref().map(|p| json!({
                        "beta_rad": p.beta.rad,
                        "d1_m": p.d1_m,
                        "d2_m": p.d2_m,
                        "fold": p.fold.as_deref().unwrap_or("stopped"),
                    })),
                    "manoeuvre_j": c.energy_j,
                    "why_none": c.why_none,
                })).collect::<Vec<_>>(),
                "blocked": a.blocked.as_ref().map(|(at, why)| json!({"at_m": xy(*at), "why": why})),
            })
        })
        .collect();
    json!({
        "map": {
            "path": m.path.display().to_string(),
            "cells": [m.grid.width, m.grid.height],
            "resolution_m": m.resolution_m(),
            "free": free,
            "occupied": occupied,
            "unknown": unknown,
            "unknown_free": m.unknown_free,
        },
        "start_heading_rad": plan.start_heading_rad,
        "start_turn": plan.start_turn.as_ref().map(|t| json!({"at_m": xy(t.at), "route_rad": t.route_rad})),
        "attempts": attempts,
        "driven": plan.driven,
        "drive": outcome.map(|o| json!({
            "scene": args.out.display().to_string(),
            "electrical_j": o.summary.energy.electrical_j,
            "time_s": o.summary.phases.last().map_or(0.0, |p| p.0),
            "last_phase": o.summary.phases.last().map(|p| p.1.clone()),
            "min_clearance_m": o.summary.min_clearance_m.as_ref().map(|c| c.overall),
        })),
        "reached": v.reached,
        "why": v.why,
        "end_m": xy(v.end),
        "miss_m": v.miss_m,
        "goal_tolerance_m": crate::analysis::route::GOAL_TOLERANCE_M,
    })
}

pub(crate) fn cmd_route(args: &RouteArgs) -> Result<ExitCode, Error> {
    use std::f64::consts::PI;
    let t0 = std::time::Instant::now();
    let (plan, req) = plan_of(args)?;
    if args.json {
        crate::cli::warn_map(&plan.map);
        let outcome = drive_of(args, &plan, &req)?;
        let v = crate::analysis::route::judge(&plan, outcome.as_ref());
        if let Some(png) = &args.png {
            picture(&plan, outcome.as_ref(), png)?;
        }
        println!("{}", json_value(args, &plan, outcome.as_ref(), &v));
        return Ok(if v.reached {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        });
    }
    let plan_s = t0.elapsed().as_secs_f64();
    crate::cli::warn_map(&plan.map);
    let mut stdout = std::io::stdout().lock();
    let m = &plan.map;
    let [free, occupied, unknown] = m.grid.counts();
    let _ = writeln!(
        stdout,
        "map     {} ({} x {} cells of {} m; {free} free, {occupied} occupied, {unknown} unknown, unknown {})",
        m.path.display(),
        m.grid.width,
        m.grid.height,
        m.resolution_m(),
        if m.unknown_free { "free" } else { "blocks" }
    );
    if let Some(t) = &plan.start_turn {
        let _ = writeln!(
            stdout,
            "start   heading {:.3} rad, away from the route, which leaves the start along {:.3} rad: the robot drives {:.2} m straight ahead to ({:.2}, {:.2}) and turns there onto it",
            plan.start_heading_rad,
            t.route_rad,
            (t.at - nalgebra::Vector2::new(req.start[0], req.start[1])).norm(),
            t.at.x,
            t.at.y
        );
    }
    for (i, a) in plan.attempts.iter().enumerate() {
        let length: f64 = a.path.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        let next = if i > 0 { " (the next-best route)" } else { "" };
        let _ = match &a.chain {
            Some(c) => writeln!(
                stdout,
                "route {i} {length:.2} m of grid path, {} legs, {} corners, starting at heading {}{next}",
                c.legs.len(),
                a.corners.len(),
                format!("{:.3} rad", plan.start_heading_rad),
            ),
            None => writeln!(
                stdout,
                "grid path {i} {length:.2} m{next}: no legs could be drawn along it"
            ),
        };
        for (k, c) in a.corners.iter().enumerate() {
            let turn = match (&c.plan, c.energy_j) {
                (Some(p), Some(e)) => format!(
                    "beta {:.4}pi, d1 {:.3} m, d2 {:.3} m, fold {}, manoeuvre {e:.1} J",
                    p.beta.as_pi(),
                    p.d1_m,
                    p.d2_m,
                    p.fold.as_deref().unwrap_or("stopped")
                ),
                _ => format!("no safe turn: {}", c.why_none.as_deref().unwrap_or("")),
            };
            let _ = writeln!(
                stdout,
                "  corner {k} at ({:.2}, {:.2}): {:+.3}pi, {:.3} m -> {:.3} m; {turn}",
                c.at.x,
                c.at.y,
                c.alpha_rad / PI,
                c.widths_m[0],
                c.widths_m[1]
            );
        }
        if let Some((at, why)) = &a.blocked {
            let _ = writeln!(stdout, "  blocked at ({:.2}, {:.2}): {why}", at.x, at.y);
        }
    }
    let _ = writeln!(stdout, "planned in {plan_s:.1} s");
    let outcome = drive_of(args, &plan, &req)?;
    let v = crate::analysis::route::judge(&plan, outcome.as_ref());
    if let Some(png) = &args.png {
        picture(&plan, outcome.as_ref(), png)?;
        let _ = writeln!(stdout, "picture {}", png.display());
    }
    if let Some(o) = &outcome {
        let cl = o.summary.min_clearance_m.as_ref().map_or(f64::NAN, |c| c.overall);
        let _ = writeln!(
            stdout,
            "drive   {} written; motor energy {:.2} J, {:.2} s to `{}`, smallest clearance {:.3} m, stopped {:.3} m from the goal",
            args.out.display(),
            o.summary.energy.electrical_j,
            o.summary.phases.last().map_or(0.0, |p| p.0),
            o.summary.phases.last().map_or("", |p| p.1.as_str()),
            cl,
            v.miss_m
        );
    }
    match &v.why {
        None => {
            let _ = writeln!(
                stdout,
                "reached (no wall contact, within {} m of the goal)",
                crate::analysis::route::GOAL_TOLERANCE_M
            );
            Ok(ExitCode::SUCCESS)
        }
        Some(why) => {
            let _ = writeln!(stdout, "blocked: {why}");
            Ok(ExitCode::from(1))
        }
    }
}

/// The map with every route tried (grey: the grid path; blue: the legs), the corners
/// (green: a turn chosen; red: none safe), blocked places (red crosses), the start and
/// goal, and the driven path of the link's centre (orange).
fn picture(
    plan: &crate::analysis::route::RoutePlan,
    outcome: Option<&crate::run::Outcome>,
    path: &Path,
) -> Result<(), crate::error::InputError> {
    use nalgebra::Vector2;
    let mut p = crate::output::map_picture::Picture::new(&plan.map, 4);
    for a in &plan.attempts {
        p.polyline(&a.path, 2.0, [150, 150, 220]);
        if let Some(c) = &a.chain {
            let mut pts: Vec<Vector2<f64>> = c.legs.iter().map(|l| l.from).collect();
            if let Some(l) = c.legs.last() {
                pts.push(l.to);
            }
            p.polyline(&pts, 3.0, [40, 90, 220]);
        }
        for c in &a.corners {
            let colour = if c.plan.is_some() { [30, 160, 60] } else { [220, 30, 30] };
            p.dot(c.at, 6.0, colour);
        }
        if let Some((at, _)) = &a.blocked {
            p.cross(*at, 9.0, 3.0, [220, 30, 30]);
        }
    }
    if let Some(o) = outcome {
        let pts: Vec<Vector2<f64>> = o.run.samples.iter().map(|s| s.bodies[2].pos).collect();
        p.polyline(&pts, 2.5, [240, 140, 20]);
    }
    let r = plan.request;
    p.dot(Vector2::new(r.start[0], r.start[1]), 7.0, [20, 20, 200]);
    p.dot(Vector2::new(r.goal[0], r.goal[1]), 7.0, [200, 20, 200]);
    use crate::output::map_picture::{Key, Mark, cell_keys};
    let mut keys = cell_keys().to_vec();
    keys.extend([
        Key::new(Mark::Line, [150, 150, 220], "grid path"),
        Key::new(Mark::Line, [40, 90, 220], "legs"),
        Key::new(Mark::Dot, [30, 160, 60], "corner, turn chosen"),
        Key::new(Mark::Dot, [220, 30, 30], "corner, no safe turn"),
        Key::new(Mark::Cross, [220, 30, 30], "blocked"),
    ]);
    if outcome.is_some() {
        keys.push(Key::new(Mark::Line, [240, 140, 20], "driven (link centre)"));
    }
    keys.push(Key::new(Mark::Dot, [20, 20, 200], "start"));
    keys.push(Key::new(Mark::Dot, [200, 20, 200], "goal"));
    p.save(path, &keys)
}
