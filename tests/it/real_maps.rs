//! The real buildings' SLAM maps bundled in `assets/maps/real/` (SOURCES.md there): read
//! as the map_servers read them, and routes over them.

use std::path::Path;

use ameoba::spec::occupancy;

/// Every real map reads to the size and the free, occupied and unknown cell counts its
/// source table gives (counted by an independent reader, by the map_server rule with the
/// colour channels' mean). `uos_cic` is an RGBA PNG: the map_servers average its alpha in
/// (trinary mode), which turns its 896,282 unknown cells (grey 205, opaque) free; its
/// counts here are the mean of all four channels, counted with numpy.
#[test]
fn the_real_maps_read_to_their_published_cell_counts() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/maps/real");
    for (yaml, size, counts) in [
        ("intel_lab/intel.yaml", (579, 581), [192_948, 29_942, 113_509]),
        ("gdc_3ne/3ne.yaml", (1857, 573), [456_354, 34_019, 573_688]),
        ("yujin_rnd/yujin_rnd_hokuyo.yaml", (732, 389), [60_955, 6_895, 216_898]),
        (
            "uos_avz5floor/avz5floor_open.yaml",
            (897, 481),
            [136_657, 10_564, 284_236],
        ),
        ("uos_cic/cic.yaml", (980, 1477), [1_421_455, 24_858, 1_147]),
        (
            "iai_apartment/map_25_08_2022.yaml",
            (918, 752),
            [110_463, 2_130, 577_743],
        ),
        ("rail_ilab/ilab.yaml", (200, 300), [34_520, 3_711, 21_769]),
        ("rail_ilab_turned/ilab_turned.yaml", (200, 300), [34_520, 3_711, 21_769]),
    ] {
        let g = occupancy::load(&root.join(yaml)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((g.width, g.height), size, "{yaml}");
        assert_eq!(g.counts(), counts, "{yaml}");
        assert!(g.meta.ignored.is_empty(), "{yaml}: {:?}", g.meta.ignored);
    }
}

/// `ameoba route --quick`, writing into `dir`: exit code, standard output and error.
fn route(scene: &str, start: &str, goal: &str, dir: &Path) -> (i32, String) {
    std::fs::create_dir_all(dir).unwrap();
    let (code, out, err) = crate::maps::route_with(scene, start, goal, dir, &["--quick"]);
    (code, format!("{out}{err}"))
}

fn number_after(text: &str, key: &str) -> f64 {
    let i = text.find(key).unwrap_or_else(|| panic!("`{key}` not in {text}")) + key.len();
    text[i..]
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .next()
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no number after `{key}` in {text}"))
}

/// The same lab placed with an origin yaw of 0.5 rad gives the same route, turned: the
/// start and goal are the same places in the map's own frame (turned by hand here), the
/// route starts at a heading 0.5 rad more, and drives the same energy and time.
#[test]
fn a_map_turned_by_its_origin_yaw_gives_the_same_route_turned() {
    let d = crate::common::temp_dir("real-turned");
    let (c0, plain) = route("scenes/maps/real/rail_ilab.toml", "4.28,4.08", "3.5,11.5", &d.join("a"));
    assert_eq!(c0, 0, "{plain}");
    // (x, y) = (2, -1) + R(0.5) (x', y'), to 4 decimals.
    let (c1, turned) = route(
        "scenes/maps/real/rail_ilab_turned.toml",
        "3.7999,4.6325",
        "-0.4419,10.7702",
        &d.join("b"),
    );
    assert_eq!(c1, 0, "{turned}");
    let h0 = number_after(&plain, "starting at heading ");
    let h1 = number_after(&turned, "starting at heading ");
    assert!((h1 - h0 - 0.5).abs() < 0.002, "{h0} -> {h1}");
    let e0 = number_after(&plain, "motor energy ");
    let e1 = number_after(&turned, "motor energy ");
    assert!((e1 - e0).abs() <= 0.01 * e0, "{e0} J vs {e1} J");
    let _ = std::fs::remove_dir_all(&d);
}

/// Through the Yujin office's corridor, whose scan left speckle in it: the grid path goes
/// round the speckle, and the legs keep to it (a small jog is straightened only where the
/// straight leg is clear, and a leg drawn across a speckle is split where the path passes
/// it). Before, the first leg was drawn straight through a speckle, "0.000 m wide in a
/// straight line", and the route ended there. Now every leg is drawn and the route is
/// judged at its corners.
#[test]
fn legs_through_a_speckled_corridor_keep_to_the_path() {
    let d = crate::common::temp_dir("real-speckle");
    let (_, out) = route("scenes/maps/real/yujin_rnd.toml", "7.78,4.23", "25.63,2.08", &d);
    assert!(!out.contains("wide in a straight line"), "{out}");
    let legs = number_after(&out, "m of grid path, ");
    assert!(legs >= 2.0, "{out}");
    assert!(out.contains("corner 0 at"), "{out}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Real-map pairs kept as regression scenes (`scenes/regression/route-*.toml`, judged
/// by their [expect] tables in `ameoba check`): both are reached, with no start heading
/// given, and each written plan is the bundled scene's. The plan comparison is a
/// snapshot: it guards the planner's answer against unintended change, nothing more.
#[test]
fn the_real_map_regression_routes_are_reached_and_planned_as_bundled() {
    for (scene, start, goal, bundled) in [
        (
            "scenes/maps/real/rail_ilab.toml",
            "2.5,7.5",
            "6.0,10.0",
            "scenes/regression/route-rail-ilab.toml",
        ),
        (
            "scenes/maps/real/intel_lab.toml",
            "18.35,29.85",
            "29.15,4.45",
            "scenes/regression/route-intel-lab.toml",
        ),
    ] {
        let d = crate::common::temp_dir("real-regression");
        let (code, out, err) = crate::maps::route_with(scene, start, goal, &d, &[]);
        assert_eq!(code, 0, "{out}{err}");
        assert!(out.contains("\nreached"), "{out}");
        crate::maps::same_plan(&d.join("route.toml"), bundled);
        let _ = std::fs::remove_dir_all(&d);
    }
}

/// The real maps, their scenes and map files.
pub(crate) const REAL: [(&str, &str); 7] = [
    ("intel_lab", "intel_lab/intel.yaml"),
    ("gdc_3ne", "gdc_3ne/3ne.yaml"),
    ("yujin_rnd", "yujin_rnd/yujin_rnd_hokuyo.yaml"),
    ("uos_avz5floor", "uos_avz5floor/avz5floor_open.yaml"),
    ("uos_cic", "uos_cic/cic.yaml"),
    ("iai_apartment", "iai_apartment/map_25_08_2022.yaml"),
    ("rail_ilab", "rail_ilab/ilab.yaml"),
];

/// Clearance a place for a route needs (m): the robot's half length (0.575 m) and a
/// margin, room to stand in any heading.
pub(crate) const OPEN_M: f64 = 0.7;

/// The pairs across each building: four places by farthest-point sampling
/// ([`crate::passage::Field::places`]), each joined to the next and the last to the
/// first; with each pair's narrowest passage on its widest path.
pub(crate) fn pairs() -> Vec<(&'static str, [f64; 2], [f64; 2], f64, usize, f64)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/maps/real");
    let mut out = Vec::new();
    for (name, yaml) in REAL {
        let g = occupancy::load(&root.join(yaml)).unwrap();
        let f = crate::passage::Field::new(&g);
        let places = f.places(OPEN_M, 0.146, 4);
        let at = |p: (usize, usize)| {
            let c = g.center(p.0, p.1);
            [(c[0] * 100.0).round() / 100.0, (c[1] * 100.0).round() / 100.0]
        };
        for k in 0..places.len() {
            let (a, b) = (places[k], places[(k + 1) % places.len()]);
            let (width, _) = f.narrowest(a, b).expect("joined");
            out.push((name, at(a), at(b), width, g.width * g.height, g.meta.resolution_m));
        }
    }
    out
}

/// Every real-map pair the robot fits through by the independent measure (its narrowest
/// passage at least the robot's 0.146 m) is reached by `ameoba route --quick` with no
/// start heading; a pair it does not fit through may only be blocked, and a blocked
/// route must be blocked by the robot: a corner with no safe turn. Prints the table
/// (map, cells, resolution, pair, passage, outcome, energy, wall time; `--nocapture`).
#[test]
fn every_real_map_pair_the_robot_fits_through_is_reached() {
    let mut wrong = Vec::new();
    println!("| map | cells | res (m) | start | goal | passage (m) | outcome |");
    println!("|---|---|---|---|---|---|---|");
    for (name, a, b, width, cells, res) in pairs() {
        let d = crate::common::temp_dir("real-pairs");
        let scene = format!("scenes/maps/real/{name}.toml");
        let t = std::time::Instant::now();
        let (code, out, err) = crate::maps::route_with(
            &scene,
            &format!("{},{}", a[0], a[1]),
            &format!("{},{}", b[0], b[1]),
            &d,
            &["--quick"],
        );
        let text = format!("{out}{err}");
        let outcome = text
            .lines()
            .rev()
            .find(|l| l.starts_with("reached") || l.starts_with("blocked") || l.contains("error"))
            .unwrap_or("?");
        let energy = text
            .find("motor energy ")
            .map(|_| number_after(&text, "motor energy "))
            .unwrap_or(f64::NAN);
        println!(
            "| {name} | {cells} | {res} | {:.2},{:.2} | {:.2},{:.2} | {width:.3} | {code} {outcome} ({energy:.1} J, {:.1} s) |",
            a[0],
            a[1],
            b[0],
            b[1],
            t.elapsed().as_secs_f64()
        );
        if code != 0 {
            for l in text
                .lines()
                .filter(|l| l.contains("blocked at") || l.starts_with("route "))
            {
                println!("|  |  |  |  |  |  | {l} |");
            }
        }
        let reached = code == 0 && outcome.starts_with("reached");
        let by_the_robot = outcome.starts_with("blocked") && outcome.contains("no safe turn");
        if !(reached || (width < 0.146 && code != 0) || (width >= 0.146 && by_the_robot)) {
            wrong.push(format!("{name} {a:?} -> {b:?} (passage {width:.3} m): {outcome}"));
        }
        let _ = std::fs::remove_dir_all(&d);
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
