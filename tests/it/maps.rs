//! Occupancy maps as corridors: a segment corridor drawn into a map image drives the
//! same as the corridor itself.

use std::path::Path;

use ameoba::data::corridor::Corridor;
use ameoba::spec::occupancy::OccupancyGrid;

use crate::common::temp_dir;

/// The corridor drawn into a map at `resolution_m` with a 0.3 m margin, shifted by
/// `shift` cells in x.
fn draw(corridor: &Corridor, resolution_m: f64, shift: f64) -> OccupancyGrid {
    let mut g = ameoba::data::map::rasterize(corridor, resolution_m, 0.3).expect("a segment chain");
    g.meta.origin[0] += shift * resolution_m;
    g.meta.image = "drawn.pgm".into();
    g
}

/// The drive through three corners (right pi/2, left pi/3, left pi/2; widths 0.7, 0.6
/// and 0.7 m) in its segment corridor and in that corridor drawn into a 1 cm map: the
/// same contacts (none), the same path and energy (the controller follows the segments in
/// both), and each body's smallest clearance within one cell. The same map shifted by 3
/// cells sideways is told apart: its clearance differs by more than a cell.
#[test]
fn a_segment_corridor_drawn_into_a_map_drives_the_same() {
    let scene = Path::new("scenes/regression/drive-three-corners.toml");
    let (spec, source) = ameoba::spec::source::load(scene, &[]).unwrap();
    let segments = ameoba::run::run_model(ameoba::model::compile(&spec, &source).unwrap());
    assert!(segments.fault.is_none());
    // The corridor is open at its end: drawn 1 m longer there, so that the map has no
    // wall across it either.
    let mut longer = spec.clone();
    longer.corridor.as_mut().unwrap().segment.last_mut().unwrap().length_m += 1.0;
    let corridor = ameoba::model::compile(&longer, &source).unwrap().corridor.unwrap();
    let resolution_m = 0.01;
    let on_map = |shift: f64| {
        let d = temp_dir("map-equivalence");
        let grid = draw(&corridor, resolution_m, shift);
        std::fs::write(d.join("drawn.pgm"), grid.to_pgm()).unwrap();
        std::fs::write(d.join("drawn.yaml"), grid.meta.to_yaml("drawn.pgm")).unwrap();
        let mut s = spec.clone();
        let c = s.corridor.as_mut().unwrap();
        c.map = Some(d.join("drawn.yaml").display().to_string());
        c.ends = None;
        let model = ameoba::model::compile(&s, &source).unwrap();
        let walls = model.corridor.as_ref().unwrap().walls.len();
        let o = ameoba::run::run_model(model);
        assert!(o.fault.is_none());
        let _ = std::fs::remove_dir_all(&d);
        (o, walls)
    };
    let (map, walls) = on_map(0.0);
    let contacts = |o: &ameoba::run::Outcome| o.summary.collisions.len();
    let a = segments.summary.min_clearance_m.clone().unwrap();
    let b = map.summary.min_clearance_m.clone().unwrap();
    println!(
        "segments: {} contacts, clearance module1 {:.4} module2 {:.4} link {:.4} m, {:.2} J; \
         map ({walls} walls): {} contacts, clearance {:.4} {:.4} {:.4} m, {:.2} J",
        contacts(&segments),
        a.module1,
        a.module2,
        a.link,
        segments.summary.energy.electrical_j,
        contacts(&map),
        b.module1,
        b.module2,
        b.link,
        map.summary.energy.electrical_j
    );
    assert_eq!((contacts(&segments), contacts(&map)), (0, 0));
    assert_eq!(
        segments.summary.energy.electrical_j, map.summary.energy.electrical_j,
        "without contact the walls do not touch the motion"
    );
    for (x, y) in [(a.module1, b.module1), (a.module2, b.module2), (a.link, b.link)] {
        assert!((x - y).abs() <= resolution_m, "{x} vs {y}");
    }
    let (shifted, _) = on_map(3.0);
    let c = shifted.summary.min_clearance_m.clone().unwrap();
    println!(
        "shifted 3 cells: clearance {:.4} {:.4} {:.4} m",
        c.module1, c.module2, c.link
    );
    assert!(
        [(a.module1, c.module1), (a.module2, c.module2), (a.link, c.link)]
            .iter()
            .any(|(x, y)| (x - y).abs() > resolution_m),
        "a map off by 3 cells must fail the criterion"
    );
}

/// `ameoba route` on a bundled map scene, writing the plan into `dir`.
fn route(scene: &str, start: &str, goal: &str, dir: &Path) -> (i32, String, String) {
    route_with(scene, start, goal, dir, &[])
}

/// [`route`] with `extra` flags: exit code, standard output, standard error.
pub(crate) fn route_with(scene: &str, start: &str, goal: &str, dir: &Path, extra: &[&str]) -> (i32, String, String) {
    let out = dir.join("route.toml");
    let mut args = vec![
        "route",
        scene,
        "--start",
        start,
        "--goal",
        goal,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = crate::common::ameoba(&args);
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The written plan against the bundled regression scene recorded from it: the same
/// route (segments, start, heading) and the same turns. A snapshot: it guards the
/// planner's answer on these maps against unintended change, nothing more; the
/// regression scenes' [expect] tables judge the drives (`ameoba check`).
pub(crate) fn same_plan(written: &Path, bundled: &str) {
    let (a, _) = ameoba::spec::source::load(written, &[]).unwrap();
    let (b, _) = ameoba::spec::source::load(Path::new(bundled), &[]).unwrap();
    let (ca, cb) = (a.corridor.unwrap(), b.corridor.unwrap());
    assert_eq!(
        (ca.start, ca.heading, &ca.segment),
        (cb.start, cb.heading, &cb.segment),
        "{bundled}"
    );
    assert_eq!(a.control, b.control, "{bundled}");
    assert_eq!(a.initial, b.initial, "{bundled}");
}

/// The bundled maps: the office route is reached; on the rubble field the
/// shortcut's corner has no safe turn and the next-best route is reached; between the
/// two rooms no route gets through, and the reason names the corner and how much room
/// it lacks; the lab as a laser SLAM mapped it is crossed. Each written plan is the
/// bundled regression scene's.
#[test]
fn routes_through_the_bundled_maps() {
    let d = temp_dir("routes");
    let (code, out, err) = route("scenes/maps/office.toml", "2.4,1.0,pi/2", "17.65,9.0", &d);
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("route 0 ") && !out.contains("route 1 ") && out.contains("\nreached"),
        "{out}"
    );
    same_plan(&d.join("route.toml"), "scenes/regression/route-office.toml");

    let (code, out, err) = route("scenes/maps/rubble.toml", "1.3,1.25,0", "2.0,6.35", &d);
    assert_eq!(code, 0, "{out}{err}");
    let blocked = out
        .lines()
        .find(|l| l.trim_start().starts_with("blocked at"))
        .unwrap_or_default();
    assert!(
        blocked.contains("corner 0") && blocked.contains("no safe turn"),
        "{out}"
    );
    assert!(
        out.contains("(the next-best route)") && out.contains("\nreached"),
        "{out}"
    );
    same_plan(&d.join("route.toml"), "scenes/regression/route-rubble.toml");

    let (code, out, err) = route("scenes/maps/no-route.toml", "1.5,1.5,0", "6.0,3.0", &d);
    assert_eq!(code, 1, "{out}{err}");
    let last = out.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("blocked: corner 0")
            && last.contains("m more than the narrower side")
            && last.contains("No other route"),
        "{out}"
    );
    same_plan(&d.join("route.toml"), "scenes/regression/route-no-route.toml");

    // A map as a SLAM tool saves it (unknown space, ragged walls, spurious hits).
    let (code, out, err) = route("scenes/maps/lab-slam.toml", "0.45,-0.4,pi/2", "9.0,4.5", &d);
    assert_eq!(code, 0, "{out}{err}");
    let unknown: usize = out
        .split(" occupied, ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("the map line counts unknown cells");
    assert!(unknown > 10_000 && out.contains("\nreached"), "{out}");
    same_plan(&d.join("route.toml"), "scenes/regression/route-lab-slam.toml");
    // The plan replays: `ameoba run` of the written scene draws the energy the route's
    // drive reported.
    let printed = |text: &str, key: &str| -> f64 {
        let i = text.find(key).unwrap_or_else(|| panic!("`{key}` in {text}")) + key.len();
        text[i..].split_whitespace().next().unwrap().parse().unwrap()
    };
    let o = crate::common::ameoba(&["run", d.join("route.toml").to_str().unwrap(), "--json"]);
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let replayed = s["energy"]["electrical_j"].as_f64().unwrap();
    assert!(
        (replayed - printed(&out, "motor energy ")).abs() < 0.01,
        "{replayed} vs {out}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A start or goal off the map, in an obstacle, with the robot's footprint across a wall,
/// or with a heading away from the route is refused with exit 2, naming the flag.
#[test]
fn bad_starts_and_goals_are_refused() {
    let d = temp_dir("route-bad");
    for (start, goal, want) in [
        ("50,1.0,pi/2", "17.65,9.0", ["--start", "outside the map"]),
        ("2.4,1.0,pi/2", "17.65,-3", ["--goal", "outside the map"]),
        ("2.4,1.0,pi/2", "1.0,0.6", ["--goal", "occupied cell"]),
        ("2.4,1.0,pi/2", "0.0,10.5", ["--goal", "unknown cell"]),
        ("2.4,0.3,pi/2", "17.65,9.0", ["--start", "blocked cell"]),
        ("3.65,2.5,0", "17.65,9.0", ["--start", "overlaps `map wall"]),
        ("2.4", "17.65,9.0", ["--start", "X,Y or X,Y,HEADING"]),
        ("2.4,1.0,0,1", "17.65,9.0", ["--start", "X,Y or X,Y,HEADING"]),
        // Facing west, 0.7 m from the box in room A, while the route leaves the room
        // northwards through its door: the robot cannot turn on the spot nor drive ahead
        // to turn, and the message says which headings to give.
        (
            "2.4,1.0,pi",
            "17.65,9.0",
            [
                "only 0.60 m is clear, where a turn needs 0.5 m",
                "--start 2.400,1.000,1.494",
            ],
        ),
    ] {
        let (code, out, err) = route("scenes/maps/office.toml", start, goal, &d);
        assert_eq!(code, 2, "{start} {goal}: {out}{err}");
        assert!(want.iter().all(|w| err.contains(w)), "{want:?} not in {err}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Every point `(x, y)` a text names.
fn points_named(text: &str) -> Vec<(f64, f64)> {
    text.split('(')
        .skip(1)
        .filter_map(|t| {
            let (x, rest) = t.split_once(", ")?;
            let y = rest.split(')').next()?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect()
}

/// A start heading away from the route. Facing east in room A, while the route leaves it
/// northwards through its door, the robot drives ahead to the room's widest place straight
/// ahead and turns there onto the route: a left turn first, and the route reached from
/// the heading given. On a real map, facing a way that would take a U-turn, the heading
/// is refused naming the headings along the route; every point either names lies on its
/// map. (Against the drawn room: along y = 1 the clearance peaks midway between the
/// box's east edge at x = 1.70 m and the east wall at x = 3.90 m, at x = 2.80, before the
/// nearest place allowed, 0.5 m ahead; so the robot turns at x = 2.90, the nearest.)
#[test]
fn a_start_heading_away_from_the_route_begins_with_a_turn_or_names_the_headings() {
    let d = temp_dir("route-turn-first");
    let (code, out, err) = route_with("scenes/maps/office.toml", "2.4,1.0,0", "17.65,9.0", &d, &["--quick"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("\nreached"), "{out}");
    let line = out.lines().find(|l| l.starts_with("start ")).expect("the start line");
    assert!(
        line.contains("away from the route, which leaves the start along 1.494 rad"),
        "{line}"
    );
    let (x, y) = points_named(line)[0];
    assert!((x - 2.9).abs() < 0.026 && (y - 1.0).abs() < 1e-9, "{line}");
    let driven = out.lines().filter(|l| l.starts_with("route ")).last().expect("a route");
    assert!(driven.contains("starting at heading 0.000 rad"), "{driven}");
    let first_turn = out
        .lines()
        .skip_while(|l| *l != driven)
        .find(|l| l.trim_start().starts_with("corner 0 "))
        .expect("a first corner");
    assert!(first_turn.contains(": +0."), "{first_turn}");
    let written = std::fs::read_to_string(d.join("route.toml")).unwrap();
    assert!(written.contains("heading 0.0000 rad"), "{written}");
    // A U-turn on a real map: refused, naming the headings; every point on the map
    // (579 x 581 cells of 0.1 m from the origin).
    let (code, out, err) = route_with(
        "scenes/maps/real/intel_lab.toml",
        "56.05,2.15,-1.0",
        "1.55,1.85",
        &d,
        &["--quick"],
    );
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("within 0.35 rad of 2.191"), "{err}");
    let named = points_named(&err);
    assert!(named.len() >= 4, "{err}");
    for (x, y) in named {
        assert!(
            (0.0..=57.9).contains(&x) && (0.0..=58.1).contains(&y),
            "({x}, {y}) in {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A scene whose map is bad fails with exit 2, naming the map file and its field.
#[test]
fn a_scene_with_a_bad_map_names_the_map_and_the_field() {
    let d = temp_dir("bad-map");
    let scene = d.join("s.toml");
    std::fs::write(
        &scene,
        "[robot]\npreset = \"prototype\"\n[control]\ntype = \"constant\"\nbeta = \"pi\"\nv_t_m_s = 0.0\n[corridor]\nmap = \"m.yaml\"\n",
    )
    .unwrap();
    std::fs::copy("assets/maps/no-route.pgm", d.join("m.pgm")).unwrap();
    let good = "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    for (from, to, want) in [
        ("resolution: 0.05", "resolution: 0", "field `resolution`"),
        ("free_thresh: 0.196", "free_thresh: 0.7", "field `free_thresh`"),
        (
            "occupied_thresh: 0.65",
            "occupied_thresh: 1.2",
            "field `occupied_thresh`",
        ),
        ("image: m.pgm", "image: gone.pgm", "field `image`"),
    ] {
        std::fs::write(d.join("m.yaml"), good.replace(from, to)).unwrap();
        let o = crate::common::ameoba(&["run", scene.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("m.yaml") && err.contains(want), "`{want}` not in {err}");
    }
    std::fs::write(d.join("m.yaml"), good).unwrap();
    let o = crate::common::ameoba(&["run", scene.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    // The robot at the origin reaches past the map's corner, and the message gives the
    // map's extent: no-route.pgm's 160 x 120 cells of 0.05 m from the origin (0, 0).
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("field `initial`")
            && err.contains("reaches off the map (which spans (0.000, 0.000) to (8.000, 6.000))"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A recording of a drive over a map holds the map's image under the top view, the
/// route and its corners, and for a blocked route the corner it stops before, marked and
/// logged as an event.
#[test]
fn a_recorded_route_shows_the_map_the_route_and_where_it_is_blocked() {
    let d = temp_dir("route-rrd");
    let rrd = d.join("r.rrd");
    let o = crate::common::ameoba(&[
        "run",
        "scenes/regression/route-no-route.toml",
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = crate::record::decode(&rrd);
    for want in [
        "/world/map",
        "/world/map/image",
        "/world/route",
        "/world/route/corners",
        "/world/route/blocked",
    ] {
        assert!(r.statics.iter().any(|s| s == want), "{want} not among {:?}", r.statics);
    }
    assert!(r.rows.get("/events").copied().unwrap_or(0) >= 3, "{:?}", r.rows);
    // The image is the map: a PNG whose pixels, top row first, are the cells read from
    // the map's own files, free white (255), occupied dark (40), unknown grey (170).
    let component = ameoba::output::rr::EncodedImage::descriptor_blob().component;
    let blob: Vec<u8> = crate::common::recording_chunks(&rrd)
        .iter()
        .filter(|c| c.entity_path().to_string() == "/world/map/image")
        .flat_map(|c| {
            c.iter_component::<ameoba::output::rr::components::Blob>(component)
                .collect::<Vec<_>>()
        })
        .flat_map(|batch| batch.iter().map(|b| b.0.to_vec()).collect::<Vec<_>>())
        .next_back()
        .expect("the map image's blob");
    assert_eq!(&blob[1..4], b"PNG");
    let img = image::load_from_memory(&blob).unwrap().to_luma8();
    let grid = ameoba::spec::occupancy::load(std::path::Path::new("assets/maps/no-route.yaml")).unwrap();
    assert_eq!((img.width() as usize, img.height() as usize), (grid.width, grid.height));
    for (k, cell) in grid.cells.iter().enumerate() {
        let (col, row) = (k % grid.width, k / grid.width);
        let want = match cell {
            ameoba::spec::occupancy::Cell::Free => 255,
            ameoba::spec::occupancy::Cell::Occupied => 40,
            ameoba::spec::occupancy::Cell::Unknown => 170,
        };
        assert_eq!(
            img.get_pixel(col as u32, (grid.height - 1 - row) as u32).0[0],
            want,
            "cell {col},{row}"
        );
    }
    // A segment corridor's drive has a route but neither a map nor a blocked corner.
    let o = crate::common::ameoba(&[
        "run",
        "scenes/regression/drive-three-corners.toml",
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let r = crate::record::decode(&rrd);
    let has = |p: &str| r.statics.iter().any(|s| s == p);
    assert!(
        has("/world/route") && !has("/world/map/image") && !has("/world/route/blocked"),
        "{:?}",
        r.statics
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Two rooms with no way between them: the route is blocked before any corner, the
/// reason saying the passable cells do not join the start and the goal (exit 1), and
/// nothing is driven.
#[test]
fn two_rooms_with_no_way_between_them_have_no_route() {
    use ameoba::spec::occupancy::{Cell, MapMeta};
    let d = temp_dir("no-way");
    let (w, h) = (120usize, 60usize);
    let mut cells = vec![Cell::Occupied; w * h];
    for r in 4..h - 4 {
        for c in (4..56).chain(64..w - 4) {
            cells[r * w + c] = Cell::Free;
        }
    }
    let g = OccupancyGrid {
        meta: MapMeta::saved("m.pgm", 0.05, [0.0, 0.0]),
        width: w,
        height: h,
        cells,
    };
    std::fs::write(d.join("m.pgm"), g.to_pgm()).unwrap();
    std::fs::write(d.join("m.yaml"), g.meta.to_yaml("m.pgm")).unwrap();
    std::fs::write(
        d.join("s.toml"),
        "[robot]\npreset = \"prototype\"\n[control]\ntype = \"drive\"\nv_t_m_s = 1.0\n[corridor]\nmap = \"m.yaml\"\n",
    )
    .unwrap();
    let (code, out, err) = route(d.join("s.toml").to_str().unwrap(), "1.0,1.5,0", "4.5,1.5", &d);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        out.contains("blocked: no route: the cells with") && out.contains("do not join"),
        "{out}"
    );
    assert!(!out.contains("\ndrive ") && !d.join("route.toml").exists(), "{out}");
    let _ = std::fs::remove_dir_all(&d);
}
