//! Properties on random valid robots, betas, speeds and corridors (proptest, bounded so
//! that `cargo test` stays quick; each block states its case count).

use std::f64::consts::PI;

use std::sync::atomic::{AtomicUsize, Ordering};

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

use ameoba::model::Model;
use ameoba::run::{Outcome, run_model};

use crate::common::model;

/// A runner with a fixed seed (the same cases every run, so a failure reproduces) and
/// no failure files.
fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let rng = proptest::test_runner::TestRng::deterministic_rng(config.rng_algorithm);
    TestRunner::new_with_rng(config, rng)
}

/// A random valid robot and inputs: the prototype with its track length, pitch arm,
/// track width and module mass scaled by a factor in [0.8, 1.25], its joint spacing and
/// link mass in [1, 1.25] (smaller links have too little inertia for the default 1 ms
/// step with the default joint damping, which the compile step rejects), a beta, a belt
/// speed and a direction.
#[derive(Clone, Debug)]
struct Case {
    scale: [f64; 6],
    beta_pi: f64,
    v_t_m_s: f64,
}

fn case() -> impl Strategy<Value = Case> {
    (
        prop::array::uniform6(0.8f64..1.25),
        1.0f64..1.25,
        1.0f64..1.25,
        0.1f64..0.9,
        prop_oneof![0.3f64..2.0, -2.0f64..-0.3],
    )
        .prop_map(|(mut scale, d, m3, beta_pi, v_t_m_s)| {
            scale[2] = d;
            scale[5] = m3;
            (scale, beta_pi, v_t_m_s)
        })
        .prop_map(|(scale, beta_pi, v_t_m_s)| Case {
            scale,
            beta_pi,
            v_t_m_s,
        })
}

fn compile(c: &Case, beta_pi: f64, extra: &[&str]) -> Model {
    let s = c.scale;
    let fields = [
        format!("robot.track_length_m={}", 0.352 * s[0]),
        format!("robot.pitch_length_m={}", 0.141 * s[1]),
        format!("robot.joint_spacing_m={}", 0.163 * s[2]),
        format!("robot.track_width_m={}", 0.146 * s[3]),
        format!("robot.drive_mass_kg={}", 3.5 * s[4]),
        format!("robot.link_mass_kg={}", 3.0 * s[5]),
        format!("control.beta={beta_pi}pi"),
        format!("initial.beta={beta_pi}pi"),
        format!("control.v_t_m_s={}", c.v_t_m_s),
    ];
    let mut all: Vec<&str> = fields.iter().map(String::as_str).collect();
    all.extend_from_slice(extra);
    model(&all)
}

fn run(c: &Case, beta_pi: f64, extra: &[&str]) -> Outcome {
    let o = run_model(compile(c, beta_pi, extra));
    assert!(o.fault.is_none(), "{c:?}: {:?}", o.fault);
    o
}

/// Every number in a JSON value, with its path.
fn numbers(v: &serde_json::Value, path: String, out: &mut Vec<(String, f64)>) {
    match v {
        serde_json::Value::Number(n) => out.push((path, n.as_f64().unwrap_or(f64::NAN))),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| numbers(x, format!("{path}/{i}"), out)),
        serde_json::Value::Object(o) => o.iter().for_each(|(k, x)| numbers(x, format!("{path}/{k}"), out)),
        _ => {}
    }
}

#[test]
fn random_runs_stay_finite_and_close_the_energy_identity() {
    // 24 cases of 2 s: every state finite, every summary number finite, and a
    // non-finite f64 in the summary would serialise as `null` where the schema of the
    // default run has a number.
    let reference = serde_json::to_value(
        &run(
            &Case {
                scale: [1.0; 6],
                beta_pi: 0.5,
                v_t_m_s: 1.0,
            },
            0.5,
            &["sim.duration_s=2", "measure.fit_from_s=1"],
        )
        .summary,
    )
    .unwrap();
    let mut ref_numbers = Vec::new();
    numbers(&reference, String::new(), &mut ref_numbers);
    let mut runner = runner(24);
    runner
        .run(&case(), |c| {
            let o = run(&c, c.beta_pi, &["sim.duration_s=2", "measure.fit_from_s=1"]);
            for s in &o.run.samples {
                for b in &s.bodies {
                    for x in [b.pos.x, b.pos.y, b.angle_rad, b.vel.x, b.vel.y, b.omega_rad_s] {
                        prop_assert!(x.is_finite(), "{c:?}: state {x} at {} s", s.time_s);
                    }
                }
            }
            let v = serde_json::to_value(&o.summary).unwrap();
            let mut nums = Vec::new();
            numbers(&v, String::new(), &mut nums);
            for (p, x) in &nums {
                prop_assert!(x.is_finite(), "{c:?}: summary {p} = {x}");
            }
            // A run without a steady turn (it turns less than pi/4 in its 1 s window) withholds
            // its radius and r0, and says why; every other number stays a number.
            let withheld = [
                "/turn/radius_m",
                "/turn/center_m",
                "/turn/radius_v_over_omega_m",
                "/turn/kinematic_r0_m",
            ];
            let not_steady = v.pointer("/turn/not_steady").is_some_and(|w| w.is_string());
            for (p, _) in &ref_numbers {
                if let Some(w) = withheld.iter().find(|w| p.starts_with(*w)).filter(|_| not_steady) {
                    prop_assert!(
                        v.pointer(w).is_some_and(|x| x.is_null()),
                        "{c:?}: {w} reported without a steady turn"
                    );
                    continue;
                }
                if p.starts_with("/turn") || p.starts_with("/energy") || p.starts_with("/final_pose") {
                    let here = v.pointer(p);
                    prop_assert!(
                        here.is_some_and(|h| h.is_number()),
                        "{c:?}: {p} is {here:?}, a number in the default run"
                    );
                }
            }
            // The energy identity: work in = dissipation + kinetic energy change.
            // With rapier's constraint impulses booked it closes to f32 round-off.
            let r = o.summary.energy.identity_residual;
            prop_assert!(r.abs() < 1e-5, "{c:?}: relative identity residual {r}");
            Ok(())
        })
        .unwrap();
}

#[test]
fn the_mirror_scene_gives_the_mirror_path() {
    // 16 cases of 2 s: beta -> 2pi - beta turns the other way, y -> -y.
    let mut runner = runner(16);
    runner
        .run(&case(), |c| {
            let a = run(&c, c.beta_pi, &["sim.duration_s=2", "measure.fit_from_s=1"]);
            let b = run(&c, 2.0 - c.beta_pi, &["sim.duration_s=2", "measure.fit_from_s=1"]);
            prop_assert_eq!(a.run.samples.len(), b.run.samples.len());
            for (sa, sb) in a.run.samples.iter().zip(&b.run.samples) {
                for (pa, pb) in sa.bodies.iter().zip(&sb.bodies) {
                    prop_assert!(
                        (pa.pos.x - pb.pos.x).abs() < 2e-3,
                        "{c:?}: x {} vs {}",
                        pa.pos.x,
                        pb.pos.x
                    );
                    prop_assert!(
                        (pa.pos.y + pb.pos.y).abs() < 2e-3,
                        "{c:?}: y {} vs {}",
                        pa.pos.y,
                        pb.pos.y
                    );
                }
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn radius_rises_with_beta_at_equal_speeds() {
    // 10 cases, two 6 s runs each: beta and beta + at least 0.1pi, same robot and speed.
    let strat = (case(), 0.1f64..0.3);
    let mut runner = runner(10);
    runner
        .run(&strat, |(c, gap)| {
            let lo = c.beta_pi.min(0.9 - gap);
            let hi = lo + gap;
            let extra = ["sim.duration_s=6", "measure.fit_from_s=3"];
            let r = |b: f64| {
                run(&c, b, &extra)
                    .summary
                    .turn
                    .and_then(|t| t.metrics.radius_m)
                    .unwrap_or(f64::NAN)
            };
            let (r_lo, r_hi) = (r(lo), r(hi));
            prop_assert!(
                r_lo < r_hi,
                "{c:?}: r({lo:.3}pi) = {r_lo} not below r({hi:.3}pi) = {r_hi}"
            );
            Ok(())
        })
        .unwrap();
}

#[test]
fn a_wider_corridor_is_never_less_safe() {
    // 2000 cases of the analytic verdicts (paper, exact, swept): whatever is safe in a
    // corridor stays safe with either width increased, the offsets from the inner walls
    // and the manoeuvre the same.
    let robot = model(&[]).robot;
    let strat = (
        0.3f64..1.5,
        0.3f64..1.5,
        0.15f64..0.85,
        0.1f64..0.9,
        0.05f64..0.8,
        0.05f64..0.8,
        0.0f64..0.6,
        0.0f64..0.6,
    );
    let mut runner = runner(2000);
    let analysed = AtomicUsize::new(0);
    runner
        .run(&strat, |(b1, b2, alpha_pi, beta_pi, f1, f2, w1, w2)| {
            let beta = beta_pi * PI;
            let case = ameoba::analysis::safety::TurnCase {
                b1_m: b1,
                b2_m: b2,
                alpha_rad: alpha_pi * PI,
                beta_rad: beta,
                d1_m: f1 * b1,
                d2_m: f2 * b2,
                radius_m: robot.kinematic_radius_m(beta),
            };
            let wide = ameoba::analysis::safety::TurnCase {
                b1_m: b1 + w1,
                b2_m: b2 + w2,
                ..case
            };
            let (Ok(n), Ok(w)) = (
                ameoba::analysis::safety::analyse(&robot, &case),
                ameoba::analysis::safety::analyse(&robot, &wide),
            ) else {
                return Ok(());
            };
            analysed.fetch_add(1, Ordering::Relaxed);
            prop_assert!(!n.paper.safe || w.paper.safe, "paper: {case:?} -> {wide:?}");
            prop_assert!(!n.exact.safe || w.exact.safe, "exact: {case:?} -> {wide:?}");
            prop_assert!(!n.swept.safe || w.swept.safe, "swept: {case:?} -> {wide:?}");
            prop_assert!(
                w.swept.clearance_m >= n.swept.clearance_m - 1e-9,
                "clearance shrank: {case:?} -> {wide:?}"
            );
            Ok(())
        })
        .unwrap();
    // Cases whose corner the analysis rejects (a robot that cannot fit) prove nothing:
    // count those that were compared, and require most of them.
    let n = analysed.load(Ordering::Relaxed);
    println!("{n} of 2000 cases analysed in both corridors");
    assert!(n >= 1500, "only {n} of 2000 cases were analysed");
}

/// A random scene as TOML text: a robot (preset and some overridden fields), a
/// controller (constant, turn or schedule), sim and initial settings, and maybe a
/// two-segment corridor.
fn scene_text() -> impl Strategy<Value = String> {
    let robot = (
        prop_oneof![Just("prototype"), Just("paper-sim")],
        prop::option::of(0.3f64..0.5),
        prop::option::of(2.5f64..5.0),
        prop::option::of(0.5f64..1.0),
    );
    let control = prop_oneof![
        (0.05f64..0.95, -2.0f64..2.0).prop_map(|(b, v)| format!("type = \"constant\"\nbeta = \"{b}pi\"\nv_t_m_s = {v}\n")),
        (0.3f64..0.9, 0.3f64..1.5).prop_map(|(b, v)| format!("type = \"turn\"\nbeta = \"{b}pi\"\nv_t_m_s = {v}\n")),
        (0.2f64..3.0, 0.3f64..0.9, -1.5f64..1.5).prop_map(|(d, b, v)| format!(
            "type = \"schedule\"\n[[control.phase]]\nname = \"a\"\nduration_s = {d}\nbeta = \"{b}pi\"\nv_t_m_s = {v}\n[[control.phase]]\nduration_s = 1.0\nbeta = \"pi\"\n"
        )),
    ];
    let corridor = prop::option::of((0.6f64..1.5, 0.6f64..1.5, 0.2f64..0.8, 1.0f64..4.0));
    (robot, control, 1.0f64..5.0, -1.0f64..1.0, 0.0f64..2.0, corridor).prop_map(|((preset, l, m, eff), control, dur, x, heading, corridor)| {
        let mut t = format!("name = \"random\"\n[robot]\npreset = \"{preset}\"\n");
        if let Some(l) = l {
            t.push_str(&format!("track_length_m = {l}\n"));
        }
        if let Some(m) = m {
            t.push_str(&format!("drive_mass_kg = {m}\n"));
        }
        if let Some(e) = eff {
            t.push_str(&format!("[robot.drive]\nefficiency = {e}\n"));
        }
        t.push_str(&format!("[control]\n{control}"));
        t.push_str(&format!("[sim]\nduration_s = {dur}\n[initial]\nx_m = {x}\nheading = \"{heading}pi\"\n"));
        if let Some((b1, b2, turn, len)) = corridor {
            t.push_str(&format!(
                "[corridor]\n[[corridor.segment]]\nlength_m = {len}\nwidth_m = {b1}\n[[corridor.segment]]\nturn = \"-{turn}pi\"\nlength_m = {len}\nwidth_m = {b2}\n"
            ));
        }
        t
    })
}

#[test]
fn parse_serialise_parse_gives_the_same_model() {
    // 300 random scenes: the spec read back from its own serialisation is the same, and
    // so is the compiled model (or the same error).
    let mut runner = runner(300);
    runner
        .run(&scene_text(), |text| {
            let source = ameoba::spec::source::Source::inline("random.toml", &text);
            let spec = ameoba::spec::source::parse(&source).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
            let again_text = toml::to_string(&spec).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let again_source = ameoba::spec::source::Source::inline("random.toml", &again_text);
            let again = ameoba::spec::source::parse(&again_source)
                .map_err(|e| TestCaseError::fail(format!("{e}\n{again_text}")))?;
            prop_assert_eq!(&spec, &again, "{}\n---\n{}", text, again_text);
            let (m1, m2) = (
                ameoba::model::compile(&spec, &source),
                ameoba::model::compile(&again, &again_source),
            );
            match (m1, m2) {
                (Ok(a), Ok(b)) => prop_assert_eq!(a, b),
                (Err(a), Err(b)) => {
                    // The same error; only its line and column differ between the layouts.
                    let what = |e: ameoba::error::InputError| {
                        let m = e.to_string();
                        m.find(" field ").map_or(m.clone(), |k| m[k..].to_owned())
                    };
                    prop_assert_eq!(what(a), what(b))
                }
                (a, b) => prop_assert!(false, "one compiled, one did not: {:?} / {:?}", a.err(), b.err()),
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn random_scenes_with_corridors_run_finite() {
    // 24 random scenes, of which at least 12 compile (the rest fail to compile, which
    // the mutation test covers), run for up to 5 s: finite states and summaries, or a
    // guard error naming its step (no panic, no NaN).
    let mut runner = runner(24);
    let ran = AtomicUsize::new(0);
    runner
        .run(&scene_text(), |text| {
            let Ok(m) = ameoba::model::from_str("random.toml", &text, &[]) else {
                return Ok(());
            };
            ran.fetch_add(1, Ordering::Relaxed);
            let o = run_model(m);
            for s in &o.run.samples {
                for b in &s.bodies {
                    prop_assert!(
                        b.pos.x.is_finite() && b.pos.y.is_finite() && b.vel.norm().is_finite(),
                        "{text}"
                    );
                }
            }
            let mut nums = Vec::new();
            numbers(&serde_json::to_value(&o.summary).unwrap(), String::new(), &mut nums);
            prop_assert!(nums.iter().all(|(_, x)| x.is_finite()), "{text}");
            Ok(())
        })
        .unwrap();
    // A scene that does not compile is not a run: count the runs, and require some.
    let n = ran.load(Ordering::Relaxed);
    println!("{n} of 24 random scenes compiled and ran");
    assert!(n >= 12, "only {n} of 24 random scenes compiled");
}

/// Bundled scenes with random edits: deleted spans and inserted tokens.
fn mutated_scene() -> impl Strategy<Value = String> {
    let scenes: Vec<String> = [
        "prototype-fold-turn-unfold",
        "corridor-file-straight",
        "regression/drive-three-corners",
        "paper-sim-turn-2pi3",
    ]
    .iter()
    .map(|s| std::fs::read_to_string(format!("{}/scenes/{s}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap())
    .collect();
    let token = prop_oneof![
        Just("nan"),
        Just("inf"),
        Just("-1e308"),
        Just("1e400"),
        Just("\""),
        Just("["),
        Just("]]"),
        Just("="),
        Just("pi"),
        Just("-"),
        Just("0"),
        Just("\n"),
        Just("{"),
        Just("'"),
        Just("\\u0000"),
        Just("1/0pi"),
        Just("999999999999999999999"),
        Just("[corridor]\n"),
        Just("[[control.phase]]\n"),
    ];
    (
        0..scenes.len(),
        prop::collection::vec((0.0f64..1.0, 0usize..40, token), 1..6),
    )
        .prop_map(move |(k, edits)| {
            let mut t = scenes[k].clone().into_bytes();
            for (at, del, tok) in edits {
                let i = ((at * t.len() as f64) as usize).min(t.len());
                let j = (i + del).min(t.len());
                t.splice(i..j, tok.bytes());
            }
            String::from_utf8_lossy(&t).into_owned()
        })
}

#[test]
fn mutated_scenes_compile_or_fail_cleanly() {
    // 400 mutated scenes through parse and compile: never a panic; an error names the
    // file.
    let mut runner = runner(400);
    runner
        .run(&mutated_scene(), |text| {
            let r = std::panic::catch_unwind(|| ameoba::model::from_str("mutant.toml", &text, &[]));
            match r {
                Err(_) => prop_assert!(false, "panicked on:\n{text}"),
                Ok(Err(e)) => {
                    let msg = e.to_string();
                    prop_assert!(
                        msg.contains("mutant.toml") || msg.contains("--set") || msg.contains(".txt"),
                        "{msg}"
                    );
                }
                Ok(Ok(m)) => prop_assert!(m.sim.dt_s.is_finite() && m.sim.dt_s > 0.0),
            }
            Ok(())
        })
        .unwrap();
}
