//! Occupancy maps as corridors: a segment corridor drawn into a map image drives the
//! same as the corridor itself.

use std::path::Path;

use ameoba::data::corridor::Corridor;
use ameoba::spec::occupancy::{Cell, MapMeta, Mode, OccupancyGrid};

use crate::common::temp_dir;

/// The corridor drawn into a map at `resolution_m`: a cell is free when its centre lies
/// inside the corridor, with a margin of blocked cells around it; shifted by `shift`
/// cells in x.
fn draw(corridor: &Corridor, resolution_m: f64, shift: f64) -> OccupancyGrid {
    let pts = corridor.walls.iter().flat_map(|w| w.points.iter());
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts {
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
    }
    let origin = [lo[0] - 0.3 + shift * resolution_m, lo[1] - 0.3];
    let width = ((hi[0] - lo[0] + 0.6) / resolution_m).ceil() as usize;
    let height = ((hi[1] - lo[1] + 0.6) / resolution_m).ceil() as usize;
    let mut cells = vec![Cell::Occupied; width * height];
    for row in 0..height {
        for col in 0..width {
            let c = nalgebra::Vector2::new(
                origin[0] + (col as f64 + 0.5) * resolution_m - shift * resolution_m,
                origin[1] + (row as f64 + 0.5) * resolution_m,
            );
            if corridor.contains(c) == Some(true) {
                cells[row * width + col] = Cell::Free;
            }
        }
    }
    OccupancyGrid {
        meta: MapMeta {
            image: "drawn.pgm".into(),
            resolution_m,
            origin: [origin[0], origin[1], 0.0],
            negate: false,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode: Mode::Trinary,
        },
        width,
        height,
        cells,
    }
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
