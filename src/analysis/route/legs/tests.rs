//! Tests of the legs: an L corridor drawn into its chain, and properties over random
//! speckled corridors.

mod chains {
    use super::super::*;
    use crate::analysis::route::clearance::Clearance;
    use crate::analysis::route::search::Grid;
    use crate::data::map::WALL_ERROR_CELLS;

    /// The prototype's width, half length and stopping margin.
    pub(super) const PROTOTYPE: RobotSize = RobotSize {
        width_m: 0.146,
        half_length_m: 0.575,
        stop_margin_m: 0.6,
    };

    /// An L of corridors, 0.8 m east then 0.6 m north, at 5 cm: the chain has two legs
    /// meeting at the junction's middle, turning pi/2 left, each as wide as its corridor
    /// less the walls' tracing error (0.454 cells) each side.
    #[test]
    fn an_l_corridor_gives_one_corner_and_its_widths() {
        let (w, h) = (130usize, 160usize);
        let rows: Vec<String> = (0..h)
            .rev()
            .map(|r| {
                (0..w)
                    .map(|c| {
                        let (x, y) = ((c as f64 + 0.5) * 0.05, (r as f64 + 0.5) * 0.05);
                        let east = (0.5..=6.0).contains(&x) && (1.0..=1.8).contains(&y);
                        let north = (5.4..=6.0).contains(&x) && (1.0..=7.5).contains(&y);
                        if east || north { '.' } else { '#' }
                    })
                    .collect()
            })
            .collect();
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        let map = MapCorridor::new(crate::data::map::tests::grid(&rows, 0.05), "m.yaml".into(), false);
        let cl = Clearance::new(&map);
        let needed = 0.073 + 0.025;
        let g = Grid {
            clearance: &cl,
            needed_m: needed,
            comfortable_m: needed + 0.5,
            avoid: Vec::new(),
        };
        let (start, goal) = ([1.2, 1.4, 0.0], Vector2::new(5.7, 6.5));
        let cells = g
            .path(map.cell_of(Vector2::new(1.2, 1.4)), map.cell_of(goal))
            .expect("a path");
        let path: Vec<Vector2<f64>> = cells.iter().map(|c| map.center(c.0, c.1)).collect();
        let site = Site {
            map: &map,
            clearance: &cl,
            needed_m: needed,
        };
        let robot = PROTOTYPE;
        let c = chain(
            &site,
            &GridPath::new(&path, Vector2::new(start[0], start[1]), Some(start[2]), goal),
            &robot,
        )
        .expect("a chain");
        assert_eq!(c.legs.len(), 2, "{c:?}");
        let corner = c.legs[0].to;
        assert!((corner - Vector2::new(5.7, 1.4)).norm() < 0.1, "{corner:?}");
        let margin = 2.0 * WALL_ERROR_CELLS * 0.05;
        assert!(
            (c.legs[0].width_m - (0.8 - margin)).abs() < 0.005,
            "{}",
            c.legs[0].width_m
        );
        assert!(
            (c.legs[1].width_m - (0.6 - margin)).abs() < 0.005,
            "{}",
            c.legs[1].width_m
        );
        let turn = c.segments[1].turn.expect("a turn").rad;
        assert!((turn - 0.5 * PI).abs() < 0.02, "{turn}");
    }
}

mod properties {
    use super::super::*;
    use super::chains::PROTOTYPE;
    use crate::analysis::route::clearance::Clearance;
    use crate::analysis::route::search::Grid;
    use proptest::prelude::*;

    /// A corridor 10 m long at 5 cm cells: straight for `bend_x_m`, then turned by
    /// `bend_rad`, `width_m` wide, with speckles (squares of one or two cells) at the
    /// given places along and across it, each on one side of the middle so a way stays.
    pub(super) fn speckled(width_m: f64, bend_x_m: f64, bend_rad: f64, speckles: &[(f64, f64, bool)]) -> MapCorridor {
        let (w, h) = (220usize, 160usize);
        let res = 0.05;
        let y0 = 4.0;
        let (sin, cos) = bend_rad.sin_cos();
        // Distance of a point from the corridor's centreline and how far along it.
        let centre = |x: f64, y: f64| -> (f64, f64) {
            if x <= bend_x_m {
                ((y - y0).abs(), x)
            } else {
                let (dx, dy) = (x - bend_x_m, y - y0);
                let along = dx * cos + dy * sin;
                let across = -dx * sin + dy * cos;
                if along < 0.0 {
                    ((x - bend_x_m).hypot(y - y0), x)
                } else {
                    (across.abs(), bend_x_m + along)
                }
            }
        };
        let mut cells = vec![crate::spec::occupancy::Cell::Occupied; w * h];
        for r in 0..h {
            for c in 0..w {
                let (x, y) = ((c as f64 + 0.5) * res, (r as f64 + 0.5) * res);
                let (across, along) = centre(x, y);
                if across <= 0.5 * width_m && (0.4..=10.4).contains(&along) {
                    cells[r * w + c] = crate::spec::occupancy::Cell::Free;
                }
            }
        }
        // A speckle at `along` m down the corridor, `side` of the middle.
        let point = |along: f64, across: f64| -> (f64, f64) {
            if along <= bend_x_m {
                (along, y0 + across)
            } else {
                let t = along - bend_x_m;
                (bend_x_m + t * cos - across * sin, y0 + t * sin + across * cos)
            }
        };
        for (along, share, two) in speckles {
            let (x, y) = point(*along, share * 0.45 * width_m);
            let (c, r) = ((x / res) as usize, (y / res) as usize);
            for (dc, dr) in [(0, 0), (1, 0), (0, 1), (1, 1)]
                .into_iter()
                .take(if *two { 4 } else { 1 })
            {
                if r + dr < h && c + dc < w {
                    cells[(r + dr) * w + c + dc] = crate::spec::occupancy::Cell::Occupied;
                }
            }
        }
        let grid = crate::spec::occupancy::OccupancyGrid {
            meta: crate::spec::occupancy::MapMeta::saved("m.pgm", res, [0.0, 0.0]),
            width: w,
            height: h,
            cells,
        };
        MapCorridor::new(grid, "m.yaml".into(), false)
    }

    /// A corridor 0.85 m wide bent by 0.14 rad at x = 3 m, a speckle just past the bend,
    /// the start heading along the first stretch. The goal is 0.36 m off the heading's
    /// line, so one leg along the heading cannot hold it; split where the path leaves the
    /// line, the second leg's fit runs along one row of cells round the speckle, parallel
    /// to the first, and once turned to its widest strip meets the first behind the
    /// start. Drawn along its chord instead, it meets the first where the path leaves it:
    /// two legs, the corner on the first leg past the start, the second leg through the
    /// goal, turning left by more than 0.05 rad. (Found by the property below.)
    #[test]
    fn a_second_leg_that_meets_a_held_first_leg_behind_the_start_runs_along_its_chord() {
        let bend = 0.13964560854991023f64;
        let map = speckled(
            0.8511171337536619,
            3.0,
            bend,
            &[(1.5 + 0.8712384667426629 * 3.1, -0.4, false)],
        );
        let cl = Clearance::new(&map);
        let needed = 0.5 * 0.146 + 0.025;
        let g = Grid {
            clearance: &cl,
            needed_m: needed,
            comfortable_m: needed + 0.6,
            avoid: Vec::new(),
        };
        let start = Vector2::new(1.0, 4.0);
        let goal = Vector2::new(3.0 + 2.6 * bend.cos(), 4.0 + 2.6 * bend.sin());
        let cells = g.path(map.cell_of(start), map.cell_of(goal)).expect("a path");
        let path: Vec<Vector2<f64>> = cells.iter().map(|c| map.center(c.0, c.1)).collect();
        let site = Site {
            map: &map,
            clearance: &cl,
            needed_m: needed,
        };
        let robot = PROTOTYPE;
        let c = chain(&site, &GridPath::new(&path, start, Some(0.0), goal), &robot).expect("a chain");
        assert_eq!(c.legs.len(), 2, "{c:?}");
        let corner = c.legs[0].to;
        assert!(corner.x > start.x && corner.x < goal.x, "{corner:?}");
        let last = &c.legs[1];
        let d = (last.to - last.from).normalize();
        assert!((goal - last.from).perp(&d).abs() < 1e-6, "{c:?}");
        assert!(c.segments[1].turn.expect("a turn").rad > 0.05, "{c:?}");
    }

    /// Over random speckled corridors (a fixed seed: the same cases every run), whatever
    /// the legs: every leg's centreline and the whole of its strip lie on free cells of
    /// the map (none crosses a blocked cell, none reaches past the map), a chain has at
    /// least one leg, a segment per leg and each segment no wider than its leg's strip;
    /// and where the grid path has the robot's room all along, a chain is drawn. Half
    /// the cases start with no heading, half with the heading along the first stretch
    /// (0 rad), the goal off its line past the bend. The speckles lie at least 1 m before
    /// the goal: one nearer the goal can still leave the
    /// last leg askew (docs/MODEL.md section 12.3, stated limits).
    #[test]
    fn legs_over_speckled_corridors_keep_to_free_cells() {
        let config = proptest::test_runner::Config {
            cases: 200,
            failure_persistence: None,
            ..proptest::test_runner::Config::default()
        };
        let rng = proptest::test_runner::TestRng::deterministic_rng(config.rng_algorithm);
        let mut runner = proptest::test_runner::TestRunner::new_with_rng(config, rng);
        let cases = (
            0.6f64..1.4,
            3.0f64..7.0,
            -0.9f64..0.9,
            any::<bool>(),
            proptest::collection::vec(
                (0.0f64..1.0, prop_oneof![-1.0f64..-0.4, 0.4f64..1.0], any::<bool>()),
                0..8,
            ),
        );
        let r = runner.run(&cases, |(width_m, bend_x_m, bend_rad, heading_free, speckles)| {
            let speckles: Vec<(f64, f64, bool)> = speckles
                .iter()
                .map(|(u, side, two)| (1.5 + u * (bend_x_m + 1.6 - 1.5), *side, *two))
                .collect();
            let map = speckled(width_m, bend_x_m, bend_rad, &speckles);
            let cl = Clearance::new(&map);
            let robot_width = 0.146;
            let needed = 0.5 * robot_width + 0.025;
            let g = Grid {
                clearance: &cl,
                needed_m: needed,
                comfortable_m: needed + 0.6,
                avoid: Vec::new(),
            };
            let start = Vector2::new(1.0, 4.0);
            let (s, c) = bend_rad.sin_cos();
            let goal = Vector2::new(bend_x_m + 2.6 * c, 4.0 + 2.6 * s);
            let Some(cells) = g.path(map.cell_of(start), map.cell_of(goal)) else {
                // The speckles closed the corridor for the robot: nothing to draw.
                return Ok(());
            };
            let path: Vec<Vector2<f64>> = cells.iter().map(|c| map.center(c.0, c.1)).collect();
            let heading = (!heading_free).then_some(0.0);
            match chain(
                &Site {
                    map: &map,
                    clearance: &cl,
                    needed_m: needed,
                },
                &GridPath::new(&path, start, heading, goal),
                &RobotSize {
                    width_m: robot_width,
                    half_length_m: 0.575,
                    stop_margin_m: 0.6,
                },
            ) {
                Ok(ch) => {
                    prop_assert!(!ch.legs.is_empty());
                    prop_assert_eq!(ch.legs.len(), ch.segments.len());
                    for (i, leg) in ch.legs.iter().enumerate() {
                        prop_assert!(
                            ch.segments[i].width_m <= leg.width_m + 1e-9,
                            "segment {} wider than its strip",
                            i
                        );
                        let d = (leg.to - leg.from).normalize();
                        let n = Vector2::new(-d.y, d.x);
                        let len = (leg.to - leg.from).norm();
                        let steps = (len / 0.0125).ceil() as usize;
                        for k in 0..=steps {
                            let p = leg.from + (len * k as f64 / steps as f64) * d;
                            // The strip, a hair inside its edges (the walls' tracing
                            // error is its margin, so the cells there are free).
                            for off in [-0.5, -0.25, 0.0, 0.25, 0.5] {
                                let q = p + off * (leg.width_m - 0.002) * n;
                                let (c, r) = map.cell_of(q);
                                prop_assert!(map.inside(c, r), "leg {} leaves the map at {:?}", i, q);
                                prop_assert!(
                                    !map.is_blocked(c, r),
                                    "leg {}'s strip ({:.3} m) holds a blocked cell at {:?}",
                                    i,
                                    leg.width_m,
                                    q
                                );
                            }
                        }
                    }
                }
                Err(n) => {
                    // A chain may be refused only where the robot has no room: the goal
                    // too near the corridor's end ahead, or the path's own clearance
                    // short of the robot's width.
                    let path_min = path
                        .iter()
                        .map(|p| {
                            let (c, r) = map.cell_of(*p);
                            cl.at(c, r)
                        })
                        .fold(f64::INFINITY, f64::min);
                    prop_assert!(
                        n.why.contains("from the obstacle ahead") || 2.0 * path_min < robot_width + 0.1,
                        "no chain although the path has {:.3} m of clearance: {}",
                        path_min,
                        n.why
                    );
                }
            }
            Ok(())
        });
        if let Err(e) = r {
            panic!("{e}");
        }
    }
}
