//! Tests of each stage of the legs on its own: the grid path, the pieces and their
//! mends, the measured legs, and the corner chain. The expected values come from the
//! drawn maps' geometry (cell edges, wall offsets) and the rules as docs/MODEL.md
//! section 12.3 states them, not from the stages' code.

use std::f64::consts::PI;

use nalgebra::Vector2;

use super::strip::Line;
use super::*;
use crate::analysis::route::clearance::Clearance;
use crate::analysis::route::search::Grid;
use crate::data::map::WALL_ERROR_CELLS;
use crate::spec::occupancy::{Cell, MapMeta, OccupancyGrid};

const RES: f64 = 0.05;

/// A map of `w` x `h` cells at 5 cm whose cell is free where `free(x, y)` holds for its
/// centre (m).
fn drawn(w: usize, h: usize, free: impl Fn(f64, f64) -> bool) -> MapCorridor {
    let mut cells = vec![Cell::Occupied; w * h];
    for r in 0..h {
        for c in 0..w {
            if free((c as f64 + 0.5) * RES, (r as f64 + 0.5) * RES) {
                cells[r * w + c] = Cell::Free;
            }
        }
    }
    let grid = OccupancyGrid {
        meta: MapMeta::saved("m.pgm", RES, [0.0, 0.0]),
        width: w,
        height: h,
        cells,
    };
    MapCorridor::new(grid, "m.yaml".into(), false)
}

/// An L of corridors at 5 cm: 0.8 m wide along x from 0.5 to 6.0 m (y 1.0 to 1.8), then
/// 0.6 m wide up to y = 7.5 (x 5.4 to 6.0); the junction's middle is (5.7, 1.4). `extra`
/// blocks more cells.
fn l_corridor(extra: impl Fn(f64, f64) -> bool) -> MapCorridor {
    drawn(130, 160, |x, y| {
        let east = (0.5..=6.0).contains(&x) && (1.0..=1.8).contains(&y);
        let north = (5.4..=6.0).contains(&x) && (1.0..=7.5).contains(&y);
        (east || north) && !extra(x, y)
    })
}

const ROBOT: RobotSize = RobotSize {
    width_m: 0.146,
    half_length_m: 0.575,
    stop_margin_m: 0.6,
};

/// The walls' tracing error each side (m).
const MARGIN_M: f64 = WALL_ERROR_CELLS * RES;

/// The grid search's path on `map` from `start` to `goal`, as the route searches it.
fn searched(map: &MapCorridor, cl: &Clearance, start: Vector2<f64>, goal: Vector2<f64>) -> Vec<Vector2<f64>> {
    let needed = 0.5 * ROBOT.width_m + 0.5 * RES;
    let g = Grid {
        clearance: cl,
        needed_m: needed,
        comfortable_m: needed + 0.6,
        avoid: Vec::new(),
    };
    let cells = g.path(map.cell_of(start), map.cell_of(goal)).expect("a path");
    cells.iter().map(|c| map.center(c.0, c.1)).collect()
}

fn site<'a>(map: &'a MapCorridor, cl: &'a Clearance) -> Site<'a> {
    Site {
        map,
        clearance: cl,
        needed_m: 0.5 * ROBOT.width_m + 0.5 * RES,
    }
}

/// Points every 5 cm along the polyline through `corners`.
fn polyline(corners: &[[f64; 2]]) -> Vec<Vector2<f64>> {
    let mut pts = vec![Vector2::new(corners[0][0], corners[0][1])];
    for w in corners.windows(2) {
        let (a, b) = (Vector2::new(w[0][0], w[0][1]), Vector2::new(w[1][0], w[1][1]));
        let n = ((b - a).norm() / RES).round().max(1.0) as usize;
        pts.extend((1..=n).map(|k| a + (b - a) * (k as f64 / n as f64)));
    }
    pts
}

mod path_stage {
    use super::*;

    /// The path's ends are the start and the goal, its inner points the search's cell
    /// centres; its least clearance is the distance from the nearest point's cell centre
    /// to the nearest blocked cell's square (its centre's distance less half a cell): in
    /// the 0.8 m corridor (free rows 20 to 35), a point on row 27 is 8 rows from row 19's
    /// centre, 0.375 m from its square, and one on row 22 is 3 rows, 0.125 m.
    #[test]
    fn a_grid_path_runs_from_the_start_to_the_goal_and_knows_its_least_clearance() {
        let map = l_corridor(|_, _| false);
        let cl = Clearance::new(&map);
        let row = |r: f64| (r + 0.5) * RES;
        let centres: Vec<Vector2<f64>> = (30..60)
            .map(|c| Vector2::new((c as f64 + 0.5) * RES, row(27.0)))
            .collect();
        let (start, goal) = (Vector2::new(1.51, 1.37), Vector2::new(2.98, 1.39));
        let p = GridPath::new(&centres, start, Some(0.1), goal);
        assert_eq!((p.points[0], *p.points.last().unwrap()), (start, goal));
        assert_eq!(&p.points[1..29], &centres[1..29]);
        assert_eq!(p.heading_rad, Some(0.1));
        let s = site(&map, &cl);
        assert!((p.least_clearance(&s, 1..=28) - 0.375).abs() < 1e-9);
        let mut low = centres.clone();
        low[10].y = row(22.0);
        let q = GridPath::new(&low, start, None, goal);
        assert!((q.least_clearance(&s, 0..=29) - 0.125).abs() < 1e-9);
        assert!((q.least_clearance(&s, 11..=29) - 0.375).abs() < 1e-9);
        assert_eq!(q.nearest(Vector2::new(2.03, 1.0)), Some(low[10]));
    }
}

mod pieces_stage {
    use super::*;

    fn open() -> MapCorridor {
        drawn(200, 200, |x, y| (0.5..9.5).contains(&x) && (0.5..9.5).contains(&y))
    }

    /// On open ground, a path that strays from its chord by a cell is one piece, and a
    /// path bent by pi/2 keeps its bend point and nothing else.
    #[test]
    fn a_path_is_cut_at_its_bends_and_only_there() {
        let map = open();
        let cl = Clearance::new(&map);
        let s = site(&map, &cl);
        let mut wobbly = polyline(&[[1.0, 5.0], [8.0, 5.0]]);
        for p in wobbly.iter_mut().skip(60).take(20) {
            p.y += RES;
        }
        let p = GridPath::new(&wobbly, wobbly[0], None, *wobbly.last().unwrap());
        assert_eq!(Pieces::of(&s, &p).keep, vec![0, wobbly.len() - 1]);
        let bent = polyline(&[[1.0, 2.0], [5.0, 2.0], [5.0, 8.0]]);
        let p = GridPath::new(&bent, bent[0], None, *bent.last().unwrap());
        let bend = bent
            .iter()
            .position(|q| (q - Vector2::new(5.0, 2.0)).norm() < 1e-9)
            .unwrap();
        assert_eq!(Pieces::of(&s, &p).keep, vec![0, bend, bent.len() - 1]);
    }

    /// A jog (the path stepping 0.6 m sideways for 1 m and back) is straightened where
    /// the straight chord over it is clear and wide: in a 2 m corridor with nothing in
    /// the way it is one piece. With a block on the centreline that the jog goes round,
    /// the chord is not clear and the jog stays: at least two corners.
    #[test]
    fn a_jog_goes_where_the_straight_way_is_clear_and_stays_round_an_obstacle() {
        let jog = polyline(&[[1.0, 5.0], [3.0, 5.0], [3.3, 5.6], [4.3, 5.6], [4.6, 5.0], [8.0, 5.0]]);
        let corridor = |block: bool| {
            drawn(200, 200, move |x, y| {
                (0.5..9.5).contains(&x)
                    && (4.0..6.0).contains(&y)
                    && !(block && (3.5..4.1).contains(&x) && (4.6..5.3).contains(&y))
            })
        };
        for (block, one_piece) in [(false, true), (true, false)] {
            let map = corridor(block);
            let cl = Clearance::new(&map);
            let s = site(&map, &cl);
            let p = GridPath::new(&jog, jog[0], None, *jog.last().unwrap());
            let pieces = Pieces::of(&s, &p);
            assert_eq!(pieces.len() == 1, one_piece, "block {block}: {:?}", pieces.keep);
            if !one_piece {
                assert!(pieces.len() >= 3, "{:?}", pieces.keep);
            }
        }
    }

    fn narrow(leg: Option<usize>, split: Option<usize>, at: Vector2<f64>) -> Narrow {
        Narrow {
            at,
            why: String::new(),
            leg,
            split,
        }
    }

    /// The mends, as docs/MODEL.md section 12.3 states them: a leg whose geometry fails
    /// is merged (an inner leg's two corners become their middle point; the last inner
    /// corner goes; a first leg's corner behind the start goes); a leg too narrow is
    /// split at the path point nearest the narrow place, or, for a first leg held to the
    /// start heading, at the last point within 0.1 m of the heading's line; a lack of
    /// room has no mend.
    #[test]
    fn the_pieces_mend_each_failure_as_stated() {
        let pts = polyline(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0], [2.0, 2.0]]);
        let keep = Pieces {
            keep: vec![0, 20, 40, 60, 80],
            chorded: false,
        };
        let p = GridPath::new(&pts, pts[0], None, pts[80]);
        let at = pts[33];
        assert_eq!(
            keep.mended(&p, &narrow(Some(1), None, at)).unwrap().keep,
            vec![0, 30, 60, 80]
        );
        assert_eq!(
            keep.mended(&p, &narrow(Some(3), None, at)).unwrap().keep,
            vec![0, 20, 40, 80]
        );
        assert_eq!(
            keep.mended(&p, &narrow(Some(0), None, at)).unwrap().keep,
            vec![0, 40, 60, 80]
        );
        assert_eq!(
            keep.mended(&p, &narrow(None, Some(1), at)).unwrap().keep,
            vec![0, 20, 33, 40, 60, 80]
        );
        assert_eq!(keep.mended(&p, &narrow(None, None, at)), None);
        // Held to heading 0, the path leaves the line y = 0 at point 20 (then rises 5 cm a
        // point): points 21 and 22 are within 0.1 m of it, 23 is not.
        let held = GridPath::new(&pts, pts[0], Some(0.0), pts[80]);
        let one = Pieces {
            keep: vec![0, 40, 80],
            chorded: false,
        };
        assert_eq!(
            one.mended(&held, &narrow(None, Some(0), pts[5])).unwrap().keep,
            vec![0, 22, 40, 80]
        );
        // The last leg narrow: first tried without its corner.
        assert_eq!(
            keep.without_last_corner(&narrow(None, Some(3), at)).unwrap().keep,
            vec![0, 20, 40, 80]
        );
        assert_eq!(keep.without_last_corner(&narrow(None, Some(2), at)), None);
    }
}

mod measure_stage {
    use super::*;

    /// In the L corridor with a speckle, 0.1 m high, along the east corridor's floor
    /// (x 2.9 to 3.1, y 1.0 to 1.1), the east leg moves to the middle of the strip above
    /// it: y from 1.1 to 1.8 less the tracing error each side, centred at 1.45, 0.7 m
    /// less twice the error wide. Without it the leg stays on the corridor's middle.
    #[test]
    fn a_leg_moves_to_the_middle_of_its_free_strip() {
        for (speckle, middle_y, width) in [(false, 1.4, 0.8), (true, 1.45, 0.7)] {
            let map = l_corridor(|x, y| speckle && (2.9..3.1).contains(&x) && y < 1.1);
            let cl = Clearance::new(&map);
            let s = site(&map, &cl);
            let (start, goal) = (Vector2::new(1.2, 1.4), Vector2::new(5.7, 6.5));
            let path = GridPath::new(&searched(&map, &cl, start, goal), start, Some(0.0), goal);
            let legs = measure(&s, &path, &Pieces::of(&s, &path), &ROBOT).expect("legs");
            assert_eq!(legs.legs.len(), 2);
            let (a, b) = legs.ends[0];
            assert!(
                (a.y - middle_y).abs() < 0.01 && (b.y - middle_y).abs() < 0.01,
                "{a:?} {b:?}"
            );
            let expected = width - 2.0 * MARGIN_M;
            assert!(
                (legs.legs[0].width_m - expected).abs() < 0.005,
                "{} vs {expected}",
                legs.legs[0].width_m
            );
        }
    }

    /// The goal 0.3 m below the north corridor's end: the robot reaches 0.575 m ahead of
    /// its middle, and the legs are refused at the goal, with no mend to try.
    #[test]
    fn a_goal_too_near_the_wall_ahead_is_refused_at_the_goal() {
        let map = l_corridor(|_, _| false);
        let cl = Clearance::new(&map);
        let s = site(&map, &cl);
        let (start, goal) = (Vector2::new(1.2, 1.4), Vector2::new(5.7, 7.2));
        let path = GridPath::new(&searched(&map, &cl, start, goal), start, Some(0.0), goal);
        let n = measure(&s, &path, &Pieces::of(&s, &path), &ROBOT).unwrap_err();
        assert!(n.why.contains("from the obstacle ahead"), "{}", n.why);
        assert_eq!((n.at, n.leg, n.split), (goal, None, None));
    }

    /// Standing at the junction facing south (-pi/2), with the goal up the north
    /// corridor, the single leg along the heading would run away from the goal: refused
    /// as leaving the start heading at once, the first leg to blame.
    #[test]
    fn a_heading_away_from_the_route_is_refused_at_once() {
        let map = l_corridor(|_, _| false);
        let cl = Clearance::new(&map);
        let s = site(&map, &cl);
        let (start, goal) = (Vector2::new(5.7, 1.4), Vector2::new(5.7, 6.5));
        let path = GridPath::new(&searched(&map, &cl, start, goal), start, Some(-0.5 * PI), goal);
        let n = measure(&s, &path, &Pieces::of(&s, &path), &ROBOT).unwrap_err();
        assert!(n.why.contains("leaves the start heading at once"), "{}", n.why);
        assert_eq!(n.leg, Some(0));
    }
}

mod corners_stage {
    use super::*;

    /// The room each leg leaves for the turns at its ends, as stated: its length less
    /// 0.1 m between corners, twice that for the first and the last, no bound alone.
    #[test]
    fn a_leg_has_the_room_its_length_leaves() {
        assert_eq!(room_m(0, 1, 0.2), f64::INFINITY);
        assert!((room_m(0, 3, 1.0) - 1.9).abs() < 1e-12);
        assert!((room_m(1, 3, 1.0) - 0.9).abs() < 1e-12);
        assert!((room_m(2, 3, 1.0) - 1.9).abs() < 1e-12);
    }

    /// Three legs drawn by hand: east 3 m, north `middle_m`, east 3 m, the strips 0.6 m
    /// wide and the middle one `middle_width_m`.
    fn zigzag(middle_m: f64, middle_width_m: f64) -> Legs {
        let c = [
            Vector2::new(0.0, 0.0),
            Vector2::new(3.0, 0.0),
            Vector2::new(3.0, middle_m),
            Vector2::new(6.0, middle_m),
        ];
        let d = [Vector2::x(), Vector2::y(), Vector2::x()];
        Legs {
            lines: (0..3).map(|i| Line { p: c[i], d: d[i] }).collect(),
            ends: (0..3).map(|i| (c[i], c[i + 1])).collect(),
            legs: (0..3)
                .map(|i| Leg {
                    from: c[i],
                    to: c[i + 1],
                    width_m: if i == 1 { middle_width_m } else { 0.6 },
                    narrowest: c[i],
                })
                .collect(),
        }
    }

    /// The chain of the zigzag: it begins the robot's half length and 5 cm behind the
    /// start, runs on past the goal by the stop margin, turns +pi/2 and -pi/2; the middle
    /// leg 1 m long has room for 0.9 m of its 1.2 m strip. At 0.2 m it has room for
    /// 0.1 m, less than the robot: refused, that leg to blame (a merge mends it).
    #[test]
    fn the_chain_begins_behind_the_start_and_caps_each_width_by_its_room() {
        let goal = Vector2::new(6.0, 1.0);
        let path = GridPath::new(&[Vector2::zeros(), goal], Vector2::zeros(), Some(0.0), goal);
        let c = corner_chain(&path, &zigzag(1.0, 1.2), &ROBOT).expect("a chain");
        assert!((c.start - Vector2::new(-0.625, 0.0)).norm() < 1e-12);
        let lengths: Vec<f64> = c.segments.iter().map(|s| s.length_m).collect();
        assert_eq!(lengths, vec![3.625, 1.0, 3.6]);
        let widths: Vec<f64> = c.segments.iter().map(|s| s.width_m).collect();
        assert_eq!(widths, vec![0.6, 0.9, 0.6]);
        let turns: Vec<f64> = c.segments.iter().filter_map(|s| s.turn.map(|t| t.rad)).collect();
        assert!((turns[0] - 0.5 * PI).abs() < 1e-12 && (turns[1] + 0.5 * PI).abs() < 1e-12);
        let n = corner_chain(&path, &zigzag(0.2, 1.2), &ROBOT).unwrap_err();
        assert!(n.why.contains("too short for the turns"), "{}", n.why);
        assert_eq!(n.leg, Some(1));
    }
}
