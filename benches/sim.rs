//! Benchmarks of the simulation step. Run alone with `cargo bench --bench sim`.
//!
//! - `steady_turn_1s`: one simulated second of the prototype's steady turn at beta =
//!   pi/2 (1 ms step, model A with a 20 x 4 patch per track): 1000 steps, including
//!   building the world.
//! - `ground_patch_eval` / `ground_lumped_eval`: one evaluation of a track's ground
//!   forces.

use std::hint::black_box;

use ameoba::ground::{BodyState, GroundModel, GroundParams, LumpedModel, PatchModel};
use ameoba::model::from_str;
use ameoba::sim::{NoObserver, Simulation};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;

const SCENE: &str = include_str!("../scenes/prototype-turn-half-pi.toml");

fn steady_turn(c: &mut Criterion) {
    for ground in ["patch", "lumped"] {
        let model = from_str(
            "prototype-turn-half-pi.toml",
            SCENE,
            &[
                "sim.duration_s=1".into(),
                format!("ground.model={ground}"),
                "expect.radius_m.rel_tol=10".into(),
                "measure.fit_from_s=0.5".into(),
            ],
        )
        .expect("bench scene compiles");
        c.bench_function(&format!("steady_turn_1s_{ground}"), |b| {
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

/// Ten simulated seconds of the steady turn, without and with a 50 Hz recording to a
/// file: the recording's overhead.
fn recording_overhead(c: &mut Criterion) {
    let model =
        from_str("prototype-turn-half-pi.toml", SCENE, &["sim.duration_s=10".into()]).expect("bench scene compiles");
    let mut g = c.benchmark_group("steady_turn_10s");
    g.sample_size(20);
    g.bench_function("no_recording", |b| {
        b.iter(|| black_box(ameoba::cli::run_model(model.clone()).summary.energy.track_work_j))
    });
    let path = std::env::temp_dir().join(format!("ameoba-bench-{}.rrd", std::process::id()));
    g.bench_function("rrd_50hz", |b| {
        b.iter(|| {
            let mut rec = ameoba::record::Recorder::start(&model, &ameoba::record::RecordOptions::file(&path))
                .expect("recording starts");
            let o = ameoba::cli::run_model_with(model.clone(), &mut rec);
            rec.finish(o.fault.as_ref()).expect("recording finishes");
            black_box(o.summary.energy.track_work_j)
        })
    });
    g.finish();
    let _ = std::fs::remove_file(&path);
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
    c.bench_function("ground_patch_eval_20x4", |b| {
        b.iter(|| black_box(patch.track(black_box(&state), 1.0)))
    });
    let lumped = LumpedModel::new(params, 0.352, 0.146, 3.5 * 9.81, 3.0 * 9.81);
    c.bench_function("ground_lumped_eval", |b| {
        b.iter(|| black_box(lumped.track(black_box(&state), 1.0)))
    });
}

criterion_group!(benches, steady_turn, recording_overhead, ground_eval);
criterion_main!(benches);
