//! Benchmarks of the simulation step. Run alone with `cargo bench --bench sim`.
//!
//! - `steady_turn_1s`: one simulated second of the prototype's steady turn at beta =
//!   pi/2 (the default integrator, implicit at 5 ms; model A with a 20 x 4 patch per
//!   track): 200 steps, including building the world.
//! - `steady_turn_1s_{patch,lumped}_explicit_1ms`: the same with the explicit
//!   integrator at 1 ms (1000 steps), the default before the implicit integrator.
//! - `steady_turn_1s_corridor`: the same inside a 3 m wide corridor ring of walls (contact
//!   monitoring and clearance queries every step).
//! - `ground_patch_eval_20x4` / `ground_lumped_eval`: one evaluation of a track's ground
//!   forces (throughput in patch elements).
//! - `sweep_20_runs/{1,2}_threads`: a 20-run sweep (Fig. 7 points, 4 s each).
//! - `optimizer_cell`: one Table 2 cell (B = 0.6 m, alpha = pi/2), the default search.
//! - `table2`: the whole Table 2 (48 cells); slow, run it alone with
//!   `cargo bench --bench sim -- table2`.
//! - `design/prototype_base`: one design of the bundled design study judged from
//!   nothing (an empty cache): the prototype's three corners optimised and its narrowest
//!   right-angle corridor bisected, as the study does for every new design.
//! - `design/min_width_pi2`: that bisection alone.
//! - `map/load_2000x2000`: a 2000 x 2000-cell map (100 m square at 5 cm, a grid of rooms
//!   with doors) read from its PGM and YAML, its cells classified and its walls traced.
//! - `map/route_office`: `ameoba route` on the bundled office map without the printing:
//!   the route planned, both corners optimised (the default search), the drive simulated.
//! - `map/step_{segments,map}`: a simulated second of the drive through three corners in
//!   its segment corridor and in that corridor drawn into a 1 cm map (the same motion;
//!   the map's walls are 34 colliders against the segments' 3).
//! - `real_map/{map}/{load,plan,drive,record}`: each real building's SLAM map
//!   (`assets/maps/real`) and the first of its regression routes
//!   (`scenes/regression/route-real-*-1.toml`): the map read, classified and its walls
//!   traced; the route planned with no start heading (`--quick`: grid search, legs, the
//!   corners optimised); the planned drive simulated; the same drive recorded to a
//!   temporary `.rrd`. Run alone with `cargo bench --bench sim -- real_map`.

use std::hint::black_box;

use ameoba::data::ground::GroundParams;
use ameoba::data::state::BodyState;
use ameoba::model::from_str;
use ameoba::sim::ground::{GroundModel, LumpedModel, PatchModel};
use ameoba::sim::{NoObserver, Simulation};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Vector2;

const SCENE: &str = include_str!("../scenes/prototype-turn-half-pi.toml");

fn steady_turn(c: &mut Criterion) {
    for (ground, integrator) in [
        ("patch", None),
        ("lumped", None),
        ("patch", Some("explicit_1ms")),
        ("lumped", Some("explicit_1ms")),
    ] {
        let mut set = vec![
            "sim.duration_s=1".into(),
            format!("ground.model={ground}"),
            "expect.radius_m.rel_tol=10".into(),
            "measure.fit_from_s=0.5".into(),
        ];
        if integrator.is_some() {
            set.extend(["sim.integrator=explicit".into(), "sim.dt_s=0.001".into()]);
        }
        let model = from_str("prototype-turn-half-pi.toml", SCENE, &set).expect("bench scene compiles");
        let name = match integrator {
            Some(i) => format!("steady_turn_1s_{ground}_{i}"),
            None => format!("steady_turn_1s_{ground}"),
        };
        c.bench_function(&name, |b| {
            b.iter(|| {
                let mut sim = Simulation::new(&model);
                for _ in 0..model.sim.steps {
                    sim.step(&mut NoObserver).expect("no fault");
                }
                black_box(sim.ledger().track_work_j)
            })
        });
    }
}

/// One simulated second of the steady turn in a corridor: a closed box of walls 1.5 m
/// either side of the centre, far enough that the robot never touches.
fn steady_turn_corridor(c: &mut Criterion) {
    let text = format!(
        "{SCENE}\n[corridor]\nends = \"closed\"\nstart = [-2.0, -0.5]\n[[corridor.segment]]\nlength_m = 4.0\nwidth_m = 3.0\n"
    );
    let model = from_str(
        "corridor.toml",
        &text,
        &[
            "sim.duration_s=1".into(),
            "expect.radius_m.rel_tol=10".into(),
            "measure.fit_from_s=0.5".into(),
        ],
    )
    .expect("bench corridor scene compiles");
    c.bench_function("steady_turn_1s_corridor", |b| {
        b.iter(|| {
            let mut sim = Simulation::new(&model);
            for _ in 0..model.sim.steps {
                sim.step(&mut NoObserver).expect("no fault");
            }
            black_box(sim.ledger().track_work_j)
        })
    });
}

/// A 20-run sweep on one and on two threads: the speed-up is the scaling.
fn sweep_scaling(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("ameoba-bench-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let base = std::fs::canonicalize("scenes/sweeps/base-steady-turn.toml").expect("bundled base scene");
    let path = dir.join("bench.toml");
    std::fs::write(
        &path,
        format!(
            "base = \"{}\"\nmetrics = [\"turn.radius_m\"]\n[set]\n\"sim.duration_s\" = 4.0\n\"measure.fit_from_s\" = 2.0\n\
             [[axis]]\nfield = \"ground.model\"\nvalues = [\"patch\", \"lumped\"]\n\
             [[axis]]\nfield = \"control.beta\"\nrange = {{ from = 0, to = \"9pi/10\", step = \"pi/10\" }}\n",
            base.display()
        ),
    )
    .expect("write sweep");
    let sweep = ameoba::spec::sweep::Sweep::load(&path).expect("bench sweep loads");
    assert_eq!(sweep.len(), 20);
    let mut g = c.benchmark_group("sweep_20_runs");
    g.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        g.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| pool.install(|| black_box(sweep.run((0, 1), &|| ()).len())))
        });
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

/// One Table 2 cell with the default search, and the whole table.
fn optimizer(c: &mut Criterion) {
    use ameoba::analysis::optimize::table2::table2;
    use ameoba::analysis::optimize::{Corner, Search, optimize};
    let corner = Corner {
        robot: ameoba::spec::scene::RobotSpec::preset("prototype"),
        ground: ameoba::spec::scene::GroundKind::Patch,
        b1_m: 0.6,
        b2_m: 0.6,
        alpha_rad: std::f64::consts::FRAC_PI_2,
        v_t_m_s: 1.0,
        tuning: None,
        sim: None,
    };
    let mut g = c.benchmark_group("optimizer");
    g.sample_size(10);
    g.bench_function("cell_b0.6_pi2", |b| {
        b.iter(|| {
            black_box(
                optimize(&corner, &Search::default())
                    .expect("optimises")
                    .evaluated
                    .len(),
            )
        })
    });
    g.finish();
    let mut g = c.benchmark_group("table2");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(240));
    g.bench_function("whole", |b| {
        b.iter(|| {
            black_box(
                table2(
                    &ameoba::spec::scene::RobotSpec::preset("prototype"),
                    ameoba::spec::scene::GroundKind::Patch,
                    1.0,
                    None,
                    &Search::default(),
                )
                .expect("table")
                .len(),
            )
        })
    });
    g.finish();
}

/// Ten simulated seconds of the steady turn, without and with a 50 Hz recording to a
/// file: the recording's overhead.
fn recording_overhead(c: &mut Criterion) {
    // 10 s: the recording's fixed start-up (stream, blueprint, footer) weighs in; 60 s:
    // mostly its cost per simulated second.
    for duration_s in [10, 60] {
        let model = from_str(
            "prototype-turn-half-pi.toml",
            SCENE,
            &[format!("sim.duration_s={duration_s}")],
        )
        .expect("bench scene compiles");
        let mut g = c.benchmark_group(format!("steady_turn_{duration_s}s"));
        g.sample_size(if duration_s > 10 { 10 } else { 20 });
        g.bench_function("no_recording", |b| {
            b.iter(|| black_box(ameoba::run::run_model(model.clone()).summary.energy.track_work_j))
        });
        let path = std::env::temp_dir().join(format!("ameoba-bench-{}.rrd", std::process::id()));
        g.bench_function("rrd_50hz", |b| {
            b.iter(|| {
                let mut rec = ameoba::output::record::Recorder::start(
                    &model,
                    &ameoba::output::record::RecordOptions::file(&path),
                )
                .expect("recording starts");
                let o = ameoba::run::run_model_with(model.clone(), &mut rec);
                rec.finish(o.fault.as_ref()).expect("recording finishes");
                black_box(o.summary.energy.track_work_j)
            })
        });
        g.finish();
        let _ = std::fs::remove_file(&path);
    }
}

fn ground_eval(c: &mut Criterion) {
    let params = GroundParams::default();
    let state = BodyState {
        pos: Vector2::new(0.3, -0.2),
        angle_rad: 0.4,
        vel: Vector2::new(0.8, 0.3),
        omega_rad_s: -1.6,
    };
    let patch = PatchModel::new(params.clone(), 0.352, 0.146, 3.5 * 9.81, 3.0 * 9.81);
    let mut g = c.benchmark_group("ground");
    g.throughput(Throughput::Elements(80));
    g.bench_function("patch_eval_20x4", |b| {
        b.iter(|| black_box(patch.track(black_box(&state), 1.0)))
    });
    g.finish();
    let lumped = LumpedModel::new(params, 0.352, 0.146, 3.5 * 9.81, 3.0 * 9.81);
    c.bench_function("ground_lumped_eval", |b| {
        b.iter(|| black_box(lumped.track(black_box(&state), 1.0)))
    });
}

fn design(c: &mut Criterion) {
    use ameoba::analysis::design::evaluate::{Cache, measure, min_width_m};
    use ameoba::analysis::design::study::load;
    let study = load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/design/prototype-corridors.toml"
    )))
    .expect("the bundled study loads");
    let x = study.base_x();
    let mut g = c.benchmark_group("design");
    g.sample_size(10);
    g.bench_function("prototype_base", |b| {
        b.iter(|| black_box(measure(&study, &Cache::memory(), &x).expect("measures").values.len()))
    });
    let (table, robot) = study.robot(&x).expect("the base robot");
    g.bench_function("min_width_pi2", |b| {
        b.iter(|| {
            black_box(min_width_m(&Cache::memory(), &table, &robot, std::f64::consts::FRAC_PI_2).expect("bisects"))
        })
    });
    g.finish();
}

fn maps(c: &mut Criterion) {
    use ameoba::spec::occupancy::{Cell, MapMeta, OccupancyGrid};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("ameoba-bench-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    // Rooms of 4 m (80 cells) with 0.1 m walls and a 1 m door in each wall.
    let n = 2000usize;
    let mut cells = vec![Cell::Free; n * n];
    for r in 0..n {
        for col in 0..n {
            let (a, b) = (r % 80, col % 80);
            let wall = a < 2 || b < 2;
            let door = (a < 2 && (30..50).contains(&b)) || (b < 2 && (30..50).contains(&a));
            if r < 2 || col < 2 || r >= n - 2 || col >= n - 2 || (wall && !door) {
                cells[r * n + col] = Cell::Occupied;
            }
        }
    }
    let grid = OccupancyGrid {
        meta: MapMeta::saved("big.pgm", 0.05, [0.0, 0.0]),
        width: n,
        height: n,
        cells,
    };
    std::fs::write(dir.join("big.pgm"), grid.to_pgm()).expect("the image");
    std::fs::write(dir.join("big.yaml"), grid.meta.to_yaml("big.pgm")).expect("the YAML");
    let mut g = c.benchmark_group("map");
    g.sample_size(10);
    g.bench_function("load_2000x2000", |b| {
        b.iter(|| {
            let grid = ameoba::spec::occupancy::load(&dir.join("big.yaml")).expect("loads");
            let m = ameoba::data::map::MapCorridor::new(grid, dir.join("big.yaml"), false);
            black_box(m.walls().len())
        })
    });
    let scene = root.join("scenes/maps/office.toml");
    let (spec, source) = ameoba::spec::source::load(&scene, &[]).expect("the office scene");
    let req = ameoba::analysis::route::Request {
        start: [2.4, 1.0],
        heading_rad: Some(std::f64::consts::FRAC_PI_2),
        goal: [17.65, 9.0],
        quick: false,
    };
    g.bench_function("route_office", |b| {
        b.iter(|| {
            let plan = ameoba::analysis::route::plan_route(&spec, &source, req).expect("plans");
            let model = ameoba::model::compile(plan.spec.as_ref().expect("a drive"), &source).expect("compiles");
            black_box(ameoba::run::run_model(model).summary.energy.electrical_j)
        })
    });
    // The three corners, in their segments and drawn into a map.
    let three = root.join("scenes/regression/drive-three-corners.toml");
    let (spec3, source3) = ameoba::spec::source::load(&three, &[]).expect("the drive scene");
    let mut longer = spec3.clone();
    longer
        .corridor
        .as_mut()
        .expect("a corridor")
        .segment
        .last_mut()
        .expect("segments")
        .length_m += 1.0;
    let corridor = ameoba::model::compile(&longer, &source3)
        .expect("compiles")
        .corridor
        .expect("a corridor");
    let drawn = ameoba::data::map::rasterize(&corridor, 0.01, 0.3).expect("a chain");
    std::fs::write(dir.join("drawn.pgm"), drawn.to_pgm()).expect("the image");
    std::fs::write(dir.join("drawn.yaml"), drawn.meta.to_yaml("drawn.pgm")).expect("the YAML");
    let mut on_map = spec3.clone();
    let cm = on_map.corridor.as_mut().expect("a corridor");
    cm.map = Some(dir.join("drawn.yaml").display().to_string());
    cm.ends = None;
    for (name, s) in [("step_segments", &spec3), ("step_map", &on_map)] {
        let mut s = s.clone();
        s.sim.duration_s = Some(1.0);
        s.sim.stop_when_done = Some(false);
        let model = ameoba::model::compile(&s, &source3).expect("compiles");
        g.throughput(Throughput::Elements(model.sim.steps));
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut sim = Simulation::new(&model);
                for _ in 0..model.sim.steps {
                    sim.step(&mut NoObserver).expect("no fault");
                }
                black_box(sim.ledger().track_work_j)
            })
        });
    }
    g.finish();
}

/// The real maps and the first regression route across each: scene, start, goal.
const REAL_ROUTES: [(&str, [f64; 2], [f64; 2]); 7] = [
    ("intel_lab", [56.05, 2.15], [1.55, 1.85]),
    ("gdc_3ne", [27.23, -0.67], [-57.08, -11.27]),
    ("yujin_rnd", [32.08, 3.83], [0.53, -0.02]),
    ("uos_avz5floor", [1.08, 20.38], [43.68, 9.13]),
    ("uos_cic", [0.68, 0.68], [48.33, 0.68]),
    ("iai_apartment", [0.96, 4.40], [1.74, 0.70]),
    ("rail_ilab", [6.83, 13.78], [4.13, 1.48]),
];

fn real_maps(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let rrd = std::env::temp_dir().join(format!("ameoba-bench-real-{}.rrd", std::process::id()));
    for (name, start, goal) in REAL_ROUTES {
        let scene = root.join(format!("scenes/maps/real/{name}.toml"));
        let (spec, source) = ameoba::spec::source::load(&scene, &[]).expect("the real map's scene");
        let yaml = scene
            .parent()
            .expect("a directory")
            .join(spec.corridor.as_ref().and_then(|c| c.map.clone()).expect("a map"));
        let mut g = c.benchmark_group(format!("real_map/{name}"));
        g.sample_size(10);
        g.bench_function("load", |b| {
            b.iter(|| {
                let grid = ameoba::spec::occupancy::load(&yaml).expect("loads");
                let m = ameoba::data::map::MapCorridor::new(grid, yaml.clone(), false);
                black_box(m.walls().len())
            })
        });
        let req = ameoba::analysis::route::Request {
            start,
            heading_rad: None,
            goal,
            quick: true,
        };
        g.bench_function("plan", |b| {
            b.iter(|| {
                black_box(
                    ameoba::analysis::route::plan_route(&spec, &source, req)
                        .expect("plans")
                        .driven,
                )
            })
        });
        let plan = ameoba::analysis::route::plan_route(&spec, &source, req).expect("plans");
        let model = ameoba::model::compile(plan.spec.as_ref().expect("a drive"), &source).expect("compiles");
        g.bench_function("drive", |b| {
            b.iter(|| black_box(ameoba::run::run_model(model.clone()).summary.energy.electrical_j))
        });
        g.bench_function("record", |b| {
            b.iter(|| {
                let mut rec =
                    ameoba::output::record::Recorder::start(&model, &ameoba::output::record::RecordOptions::file(&rrd))
                        .expect("recording starts");
                let o = ameoba::run::run_model_with(model.clone(), &mut rec);
                rec.finish(o.fault.as_ref()).expect("recording finishes");
                black_box(o.summary.energy.electrical_j)
            })
        });
        g.finish();
    }
    let _ = std::fs::remove_file(&rrd);
}

criterion_group!(
    benches,
    steady_turn,
    steady_turn_corridor,
    recording_overhead,
    ground_eval,
    sweep_scaling,
    optimizer,
    design,
    maps,
    real_maps
);
criterion_main!(benches);
