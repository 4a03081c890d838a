//! `ameoba reach`: every cell of a map the robot reaches from a start, for a fixed
//! footprint that turns on the spot and for Ameoba-II turning by folding.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::route::numbers;
use crate::error::Error;

/// `ameoba reach`.
#[derive(Debug, clap::Args)]
pub struct ReachArgs {
    /// Scene with a map (`[corridor] map = "MAP.yaml"`); its robot is the one that moves.
    pub scene: PathBuf,
    /// Start pose `X,Y,HEADING` (m, m, and radians or a pi multiple).
    #[arg(long, value_name = "X,Y,HEADING", allow_hyphen_values = true)]
    pub start: String,
    /// The overlay on the map (PNG): green where both reach, orange where only folding
    /// does, blue where only the fixed footprint does.
    #[arg(long, value_name = "FILE.png")]
    pub png: Option<PathBuf>,
    /// Override a scene field by its dotted path.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Print the counts as one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Colours of the overlay.
pub(crate) const BOTH: [u8; 3] = [60, 180, 75];
pub(crate) const ONLY_FOLDING: [u8; 3] = [245, 130, 48];
pub(crate) const ONLY_FIXED: [u8; 3] = [0, 130, 200];

/// What `reach --json` prints: the map, and how many of its passable cells the fixed
/// footprint and the folding robot reach from the start.
pub fn reach_json(args: &ReachArgs) -> Result<serde_json::Value, Error> {
    let s = numbers("--start", &args.start, 3)?;
    let start = [s[0], s[1], s[2]];
    let (spec, source) = crate::spec::source::load(&args.scene, &args.set)?;
    let (map, model) = crate::analysis::route::standing_at(&spec, &source, start)?;
    let r = crate::analysis::reach::reach(&map, &model.robot, start);
    Ok(json_value(&map, &r, start))
}

fn json_value(
    map: &crate::data::map::MapCorridor,
    r: &crate::analysis::reach::Reach,
    start: [f64; 3],
) -> serde_json::Value {
    let [fixed, folding, only_folding, only_fixed] = r.counts();
    let frac = |n: usize| n as f64 / r.free_cells.max(1) as f64;
    serde_json::json!({
        "map": {
            "path": map.path.display().to_string(),
            "cells": [map.grid.width, map.grid.height],
            "resolution_m": map.resolution_m(),
        },
        "start": start,
        "passable_cells": r.free_cells,
        "fixed_cells": fixed,
        "folding_cells": folding,
        "only_folding_cells": only_folding,
        "only_fixed_cells": only_fixed,
        "fixed_fraction": frac(fixed),
        "folding_fraction": frac(folding),
        "headings": crate::analysis::reach::HEADINGS,
    })
}

pub(crate) fn cmd_reach(args: &ReachArgs) -> Result<ExitCode, Error> {
    let s = numbers("--start", &args.start, 3)?;
    let start = [s[0], s[1], s[2]];
    let (spec, source) = crate::spec::source::load(&args.scene, &args.set)?;
    let (map, model) = crate::analysis::route::standing_at(&spec, &source, start)?;
    crate::cli::warn_map(&map);
    let t0 = std::time::Instant::now();
    let r = crate::analysis::reach::reach(&map, &model.robot, start);
    let secs = t0.elapsed().as_secs_f64();
    if args.json {
        if let Some(png) = &args.png {
            picture(&map, &r, start, png)?;
        }
        println!("{}", json_value(&map, &r, start));
        return Ok(ExitCode::SUCCESS);
    }
    let [fixed, folding, only_folding, only_fixed] = r.counts();
    let pct = |n: usize| 100.0 * n as f64 / r.free_cells.max(1) as f64;
    let mut stdout = std::io::stdout().lock();
    let _ = writeln!(
        stdout,
        "map     {} ({} x {} cells of {} m, {} passable)",
        map.path.display(),
        map.grid.width,
        map.grid.height,
        map.resolution_m(),
        r.free_cells
    );
    let _ = writeln!(
        stdout,
        "reach   fixed footprint (straight, turning on the spot): {fixed} cells ({:.1}%)",
        pct(fixed)
    );
    let _ = writeln!(
        stdout,
        "reach   folding (straight, turning by folding):          {folding} cells ({:.1}%)",
        pct(folding)
    );
    let _ = writeln!(
        stdout,
        "reach   only by folding: {only_folding} cells ({:.1}%); only with the fixed footprint: {only_fixed} cells ({:.1}%)",
        pct(only_folding),
        pct(only_fixed)
    );
    let _ = writeln!(
        stdout,
        "searched {} headings in {secs:.2} s",
        crate::analysis::reach::HEADINGS
    );
    if let Some(png) = &args.png {
        picture(&map, &r, start, png)?;
        let _ = writeln!(stdout, "picture {}", png.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn picture(
    map: &crate::data::map::MapCorridor,
    r: &crate::analysis::reach::Reach,
    start: [f64; 3],
    png: &std::path::Path,
) -> Result<(), crate::error::InputError> {
    let mut p = crate::output::map_picture::Picture::new(map, 3);
    for row in 0..map.grid.height {
        for col in 0..map.grid.width {
            let i = row * map.grid.width + col;
            let c = match (r.fixed[i], r.folding[i]) {
                (true, true) => BOTH,
                (false, true) => ONLY_FOLDING,
                (true, false) => ONLY_FIXED,
                (false, false) => continue,
            };
            p.tint(col, row, c);
        }
    }
    p.dot(nalgebra::Vector2::new(start[0], start[1]), 6.0, [20, 20, 200]);
    use crate::output::map_picture::{Key, Mark, cell_keys, tinted};
    let mut keys = cell_keys().to_vec();
    keys.extend([
        Key::new(Mark::Swatch, tinted(BOTH), "reached by both"),
        Key::new(Mark::Swatch, tinted(ONLY_FOLDING), "only by folding"),
        Key::new(Mark::Swatch, tinted(ONLY_FIXED), "only with the fixed footprint"),
        Key::new(Mark::Dot, [20, 20, 200], "start"),
    ]);
    p.save(png, &keys)
}
