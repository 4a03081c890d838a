use std::f64::consts::PI;

use super::vector::VecEnv;
use super::*;

fn straight_ahead(env: &mut Env, steps: usize) -> Vec<Step> {
    (0..steps).map(|_| env.step([1.0, 1.0, 0.0]).expect("step")).collect()
}

/// A pseudo-random action sequence independent of the environment.
fn actions(seed: u64, n: usize) -> Vec<[f32; 3]> {
    let mut r = Rng::new(seed);
    (0..n)
        .map(|_| [0, 1, 2].map(|_| (2.0 * r.uniform() - 1.0) as f32))
        .collect()
}

#[test]
fn corridors_stay_in_their_ranges_and_follow_the_seed() {
    let d = CorridorDistribution::default();
    let mut seen_corners = std::collections::BTreeSet::new();
    for seed in 0..200 {
        let segs = d.draw(&mut Rng::new(seed));
        assert_eq!(segs, d.draw(&mut Rng::new(seed)));
        seen_corners.insert(segs.len() - 1);
        assert!((d.corners.0..=d.corners.1).contains(&(segs.len() - 1)));
        for (i, s) in segs.iter().enumerate() {
            assert!(d.width_m.0 <= s.width_m && s.width_m <= d.width_m.1);
            match s.turn {
                None => assert_eq!(i, 0),
                Some(a) => assert!(d.turn_rad.0 - 1e-4 <= a.rad.abs() && a.rad.abs() <= d.turn_rad.1 + 1e-4),
            }
        }
    }
    assert_eq!(seen_corners.len(), 3, "1, 2 and 3 corners all occur");
}

#[test]
fn rays_read_the_analytic_distance_to_a_straight_corridors_walls() {
    // At the start the robot stands on the centreline of the first segment, heading along
    // it: a ray from the link at angle theta meets a side wall at (w / 2) / |sin theta|.
    let mut env = Env::new(EnvConfig::default()).unwrap();
    let (obs, _) = env.reset(Some(3)).unwrap();
    let w = f64::from(obs[5]);
    assert!((f64::from(obs[0])).abs() < 1e-6, "starts on the centreline");
    for (j, ray) in observe::ray_layout(16).iter().enumerate() {
        if ray.origin != observe::RayOrigin::Link {
            continue;
        }
        let expected = 0.5 * w / ray.angle_rad.sin().abs();
        let got = f64::from(obs[OBS_NAMES.len() + j]);
        assert!((got - expected).abs() < 1e-4, "ray {j}: {got} vs {expected}");
    }
}

#[test]
fn the_centreline_is_measured_by_arc_length() {
    let mut env = Env::new(EnvConfig::default()).unwrap();
    env.reset(Some(1)).unwrap();
    let c = env.corridor_now().unwrap().clone();
    let line = Centreline::new(&c);
    let lengths: Vec<f64> = c.segments.iter().map(|s| (s.end - s.start).norm()).collect();
    assert!((line.length_m - lengths.iter().sum::<f64>()).abs() < 1e-9);
    // A point 0.1 m left of the middle of segment 1.
    let s1 = c.segments[1];
    let p = 0.5 * (s1.start + s1.end) + 0.1 * s1.left();
    let place = line.locate(p);
    assert_eq!(place.piece, 1);
    assert!((place.s_m - (lengths[0] + 0.5 * lengths[1])).abs() < 1e-9);
    assert!((place.lateral_m - 0.1).abs() < 1e-9);
}

#[test]
fn the_same_seed_and_actions_give_the_same_bits() {
    let run = || {
        let mut env = Env::new(EnvConfig::default()).unwrap();
        let (mut all, _) = env.reset(Some(11)).unwrap();
        for a in actions(5, 120) {
            let s = env.step(a).unwrap();
            all.extend_from_slice(&s.obs);
            all.push(s.reward as f32);
            if s.terminated || s.truncated {
                all.extend_from_slice(&env.reset(None).unwrap().0);
            }
        }
        all.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

#[test]
fn the_vector_env_equals_single_envs_whatever_the_threads() {
    let cfg = EnvConfig {
        time_limit_s: 1.0,
        ..EnvConfig::default()
    };
    let (n, steps) = (3, 60);
    let acts: Vec<Vec<[f32; 3]>> = (0..n).map(|i| actions(100 + i as u64, steps)).collect();
    // Single envs with next-step autoreset done by hand.
    let mut single = Vec::new();
    for (i, a) in acts.iter().enumerate() {
        let mut env = Env::new(cfg.clone()).unwrap();
        let mut rows = vec![env.reset(Some(40 + i as u64)).unwrap().0];
        let mut again = false;
        for &x in a {
            if again {
                rows.push(env.reset(None).unwrap().0);
                again = false;
                continue;
            }
            let s = env.step(x).unwrap();
            again = s.terminated || s.truncated;
            rows.push(s.obs);
        }
        single.push(rows);
    }
    for threads in [1, 2] {
        let mut v = VecEnv::new(cfg.clone(), n, threads).unwrap();
        let first = v.reset(Some(40)).unwrap();
        let len = v.obs_len();
        let mut got: Vec<Vec<Vec<f32>>> = (0..n)
            .map(|i| vec![first.obs[i * len..(i + 1) * len].to_vec()])
            .collect();
        for t in 0..steps {
            let flat: Vec<f32> = (0..n).flat_map(|i| acts[i][t]).collect();
            let b = v.step(&flat).unwrap();
            for (i, g) in got.iter_mut().enumerate() {
                g.push(b.obs[i * len..(i + 1) * len].to_vec());
            }
        }
        assert_eq!(got, single, "{threads} threads");
    }
}

#[test]
fn rewards_add_up_to_progress_energy_and_contacts() {
    let cfg = EnvConfig::default();
    let mut env = Env::new(cfg.clone()).unwrap();
    let (_, start) = env.reset(Some(2)).unwrap();
    let mut total = 0.0;
    let mut touching_steps = 0;
    let mut last = start.clone();
    for a in actions(9, 200) {
        let s = env.step(a).unwrap();
        total += s.reward;
        touching_steps += usize::from(s.report.contact);
        last = s.report;
        if s.terminated || s.truncated {
            break;
        }
    }
    let expected = (last.progress_m - start.progress_m)
        - cfg.energy_weight_per_j * last.electrical_j
        - cfg.contact_penalty * touching_steps as f64;
    assert!(
        (total - expected).abs() < 1e-9 * (1.0 + expected.abs()),
        "{total} vs {expected}"
    );
    // The ledger's own motor energy, independently summed from its positive works.
    let l = last.ledger;
    let eta = crate::analysis::scenes::robot_of(&cfg.robot, &[])
        .unwrap()
        .drive
        .efficiency;
    let direct = (l.motor_positive_work_j.iter().sum::<f64>() + l.internal_loss_j) / eta;
    assert!((direct - last.electrical_j).abs() < 1e-12);
}

#[test]
fn an_action_drives_as_the_same_command_from_a_scene_controller() {
    // Both belts at 1 m/s in line configuration, from the agent, against the same command
    // from a constant controller in a scene of the same corridor: the same rapier world
    // stepped the same way gives the same bits. The robot goes straight: no sideways
    // drift, and less than the belts' 0.8 m in its first 0.8 s (it starts from rest).
    let cfg = EnvConfig::default();
    let mut env = Env::new(cfg.clone()).unwrap();
    let (_, r0) = env.reset(Some(4)).unwrap();
    let steps = straight_ahead(&mut env, 40);
    let last = steps.last().unwrap();
    let progress = last.report.progress_m - r0.progress_m;
    assert!((0.3..0.8).contains(&progress), "{progress}");
    assert!(f64::from(last.obs[0]).abs() < 0.01, "lateral {}", last.obs[0]);

    let segments = CorridorDistribution::default().draw(&mut Rng::new(4));
    let mut spec = corridors::episode_scene(&cfg.robot, segments, 2.0);
    spec.control.v_t_m_s = Some(1.0);
    let robot = crate::analysis::scenes::robot_of(&cfg.robot, &[]).unwrap();
    spec.initial = corridors::start_pose(Env::half_length_m(&robot));
    let model = crate::model::compile(&spec, &Source::generated("straight", &[]).unwrap()).unwrap();
    let mut sim = Simulation::new(&model);
    for _ in 0..40 * env.substeps() {
        sim.step(&mut crate::sim::NoObserver).unwrap();
    }
    assert_eq!(sim.states(), env.states().unwrap());
}

#[test]
fn backing_into_the_closed_start_wedges_and_the_expert_reaches_the_exit() {
    let mut env = Env::new(EnvConfig::default()).unwrap();
    env.reset(Some(6)).unwrap();
    let mut end = None;
    for _ in 0..400 {
        let s = env.step([-1.0, -1.0, 0.0]).unwrap();
        if s.terminated || s.truncated {
            end = Some(s);
            break;
        }
    }
    let end = end.expect("the episode ends");
    assert!(
        end.terminated && end.report.wedged && !end.report.success,
        "{:?}",
        end.report
    );
    assert!(env.step([0.0; 3]).is_err(), "stepping an ended episode is an error");

    let mut expert = Env::new(EnvConfig {
        expert: true,
        ..EnvConfig::default()
    })
    .unwrap();
    expert.reset(Some(6)).unwrap();
    let mut end = None;
    for _ in 0..2000 {
        let s = expert.step([0.0; 3]).unwrap();
        if s.terminated || s.truncated {
            end = Some(s);
            break;
        }
    }
    let end = end.expect("the expert's episode ends");
    assert!(end.terminated && end.report.success, "{:?}", end.report);
    assert_eq!(end.report.contacts, 0);
}

#[test]
fn bad_settings_and_actions_are_refused_with_the_field() {
    let e = Env::new(EnvConfig {
        rays: 0,
        ..EnvConfig::default()
    })
    .err()
    .unwrap();
    assert!(
        e.to_string().contains("`rays`") && e.to_string().contains("allowed 1 to 256"),
        "{e}"
    );
    let e = Env::new(EnvConfig {
        control_period_s: 0.0123,
        ..EnvConfig::default()
    })
    .err()
    .unwrap();
    assert!(e.to_string().contains("whole number of simulation steps"), "{e}");
    let mut env = Env::new(EnvConfig::default()).unwrap();
    env.reset(Some(0)).unwrap();
    let e = env.step([f32::NAN, 0.0, 0.0]).err().unwrap();
    assert!(e.to_string().contains("action[0]"), "{e}");
    // The fold: action 0 is the line configuration, +-1 the ends of the range.
    assert_eq!(env.command_of([0.0, 0.0, 0.0]).beta_rad, PI);
    assert!(env.command_of([0.0, 0.0, -1.0]).beta_rad < PI);
}
