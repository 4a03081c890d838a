//! Corridors, wall contacts, clearances, the turn manoeuvre and the safety checks.

use ameoba::sim::{Observer, Simulation, StepInfo};

use crate::common::{ameoba, temp_dir};

const STRAIGHT_INTO_CAP: &str = r#"
name = "into-the-cap"
[robot]
preset = "prototype"
[control]
type = "constant"
beta = "pi"
v_t_m_s = 1.0
[sim]
duration_s = 4.0
[corridor]
start = [-1.0, 0.0]
ends = "closed"
[[corridor.segment]]
length_m = 3.0
width_m = 0.4
"#;

#[test]
fn regression_scenes_all_pass() {
    let out = ameoba(&["check", "scenes/regression"]);
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains(" passed, 0 failed"));
}

#[test]
fn check_reports_a_failed_expectation_and_exits_1() {
    let dir = temp_dir("check");
    let text = std::fs::read_to_string("scenes/regression/narrow-corridor-collides.toml")
        .unwrap()
        .replace("collision = true", "collision = false");
    std::fs::write(dir.join("flipped.toml"), text).unwrap();
    let out = ameoba(&["check", dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("FAIL") && stdout.contains("expect.collision"),
        "{stdout}"
    );
}

#[test]
fn walls_stop_the_robot() {
    // Driving straight into the end cap at x = 2: the front track stops against it.
    let m = ameoba::model::from_str("cap.toml", STRAIGHT_INTO_CAP, &[]).unwrap();
    let o = ameoba::run::run_model(m);
    let last = o.run.samples.last().unwrap();
    let front = last.bodies[1].pos.x + 0.5 * 0.352;
    assert!(
        (front - 2.0).abs() < 0.01,
        "front track end at {front} m, the cap is at 2 m"
    );
    assert!(last.bodies[2].vel.norm() < 0.01, "stopped");
    let first = &o.summary.collisions[0];
    assert_eq!(
        (first.body, first.part, first.wall.as_str()),
        ("module2", "track", "end cap")
    );
    assert!(first.time_s > 1.5 && first.time_s < 3.0, "{first:?}");
    let ongoing_pen = o.summary.collisions.iter().map(|c| c.penetration_m).fold(0.0, f64::max);
    assert!(ongoing_pen < 0.01, "penetration {ongoing_pen} m");
    assert_eq!(o.summary.min_clearance_m.unwrap().module2, 0.0);
}

/// Every body's least clearance over the run, measuring every part against every wall
/// after every step.
struct BruteClearance([f64; 3]);

impl Observer for BruteClearance {
    fn step(&mut self, sim: &Simulation, _info: &StepInfo) {
        let c = sim.clearance_now().unwrap();
        for i in 0..3 {
            self.0[i] = self.0[i].min(c[i]);
        }
    }
}

#[test]
fn lazy_clearance_minimum_equals_the_brute_force_one() {
    // The monitor skips distance queries while motion bounds allow (a body's, then each
    // part-wall pair's); every body's minimum must be the one from querying every pair
    // after every step, to the bit.
    for (scene, clear) in [
        ("scenes/regression/wide-right-turn-clean.toml", true),
        ("scenes/regression/analytic-unsafe-but-passes.toml", true),
        ("scenes/regression/paper-safe-but-collides.toml", false),
        ("scenes/corridor-file-straight.toml", true),
    ] {
        let text = std::fs::read_to_string(scene).unwrap();
        let m = ameoba::model::from_str(scene, &text, &[]).unwrap();
        let mut brute = BruteClearance([f64::INFINITY; 3]);
        let o = ameoba::run::run_model_with(m, &mut brute);
        let lazy = o.summary.min_clearance_m.unwrap();
        eprintln!("{scene}: min clearance lazy {lazy:?}, brute force {:?} m", brute.0);
        assert_eq!([lazy.module1, lazy.module2, lazy.link], brute.0, "{scene}");
        assert_eq!(lazy.overall > 0.02, clear, "{scene}: {lazy:?}");
    }
}

fn rejects(tag: &str, corridor: &str, want: &[&str]) {
    let dir = temp_dir(tag);
    let path = dir.join(format!("{tag}.toml"));
    let text = format!(
        "[robot]\npreset = \"prototype\"\n[control]\ntype = \"constant\"\nbeta = \"pi\"\nv_t_m_s = 1.0\n[corridor]\n{corridor}"
    );
    std::fs::write(&path, text).unwrap();
    let out = ameoba(&["run", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{tag}: {err}");
    for w in want {
        assert!(err.contains(w), "{tag}: stderr lacks `{w}`: {err}");
    }
}

#[test]
fn bad_corridors_are_rejected_naming_the_segment() {
    rejects(
        "narrow",
        "start = [-1.0, 0.0]\n[[corridor.segment]]\nlength_m = 3.0\nwidth_m = 0.5\n[[corridor.segment]]\nturn = \"pi/2\"\nlength_m = 2.0\nwidth_m = 0.1\n",
        &["corridor.segment[1].width_m", "narrower than the robot"],
    );
    rejects(
        "alpha",
        "start = [-1.0, 0.0]\n[[corridor.segment]]\nlength_m = 3.0\nwidth_m = 0.5\n[[corridor.segment]]\nturn = \"1.2pi\"\nlength_m = 2.0\nwidth_m = 0.5\n",
        &["corridor.segment[1].turn", "(-pi, pi)"],
    );
    rejects(
        "crossing",
        "[[corridor.wall]]\nname = \"a\"\npoints = [[-1.0, -1.0], [2.0, 2.0]]\n[[corridor.wall]]\nname = \"b\"\npoints = [[-1.0, 2.0], [2.0, -1.0]]\n",
        &["self-intersecting", "`a`"],
    );
    rejects(
        "short",
        "start = [-1.0, 0.0]\n[[corridor.segment]]\nlength_m = 3.0\nwidth_m = 0.6\n[[corridor.segment]]\nturn = \"0.8pi\"\nlength_m = 0.1\nwidth_m = 0.6\n[[corridor.segment]]\nturn = \"0.8pi\"\nlength_m = 2.0\nwidth_m = 0.6\n",
        &["corridor.segment[1].length_m", "too short"],
    );
}

#[test]
fn corridor_from_a_wall_file() {
    let out = ameoba(&["run", "scenes/corridor-file-straight.toml"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("walls   min clearance"), "{stdout}");
}

#[test]
fn safety_command_prints_both_methods() {
    let out = ameoba(&["safety", "--b1", "0.75", "--alpha", "pi/2", "--beta", "0.5pi", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // docs/MODEL.md section 7: eq. 23's l + p/2 is too short. At beta = pi/2, centred in
    // 0.75 m, the paper's fold test passes and the exact footprint's fails.
    assert_eq!(
        v.pointer("/paper/fold/margin_m").unwrap().as_f64().map(|m| m > 0.0),
        Some(true)
    );
    assert_eq!(
        v.pointer("/exact/fold/margin_m").unwrap().as_f64().map(|m| m < 0.0),
        Some(true)
    );
    let r0 = v.pointer("/r0_m").unwrap().as_f64().unwrap();
    assert!((r0 - 0.5298).abs() < 1e-3);
    let out = ameoba(&["safety", "--b1", "0.1", "--alpha", "pi/2", "--beta", "0.5pi"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--b1"));
}

#[test]
fn validate_writes_one_row_per_case_and_matrices() {
    let dir = temp_dir("validate");
    let csv = dir.join("v.csv");
    let out = ameoba(&[
        "validate",
        "--widths",
        "0.3,0.75",
        "--alphas",
        "pi/2",
        "--betas",
        "0.5pi,0.7pi",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("paper") && stdout.contains("exact") && stdout.contains("agreement"));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 5, "{text}");
    // 0.3 m is too narrow for both betas: every method and the simulation say unsafe.
    for l in &lines[1..3] {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!((f[6], f[10], f[14], f[16]), ("false", "false", "false", "false"), "{l}");
    }
    // 0.75 m at 0.7 pi (the clean regression turn): safe by the exact analysis and in
    // the simulation.
    let f: Vec<&str> = lines[4].split(',').collect();
    assert_eq!((f[10], f[16]), ("true", "true"), "{}", lines[4]);
}

#[test]
fn calibrated_radius_model_plans_the_turn() {
    let dir = temp_dir("calib");
    let cal = dir.join("cal.toml");
    let out = ameoba(&[
        "calibrate",
        "--betas",
        "0.6pi,0.7pi,0.8pi",
        "--out",
        cal.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let c: ameoba::data::plan::Calibration = toml::from_str(&std::fs::read_to_string(&cal).unwrap()).unwrap();
    assert_eq!(c.radius_m.len(), 3);
    // The measured radii exceed the kinematic ones (slip), by under 15%.
    let robot = ameoba::analysis::scenes::robot_of(&ameoba::spec::scene::RobotSpec::preset("prototype"), &[]).unwrap();
    for (b, r) in c.beta_rad.iter().zip(&c.radius_m) {
        let r0 = robot.kinematic_radius_m(*b);
        assert!(*r > r0 && *r < 1.15 * r0, "beta {b}: {r} vs r0 {r0}");
    }
    let scene = std::fs::read_to_string("scenes/regression/wide-right-turn-clean.toml")
        .unwrap()
        .replace("abs_tol = 0.01, fixed = true }", "abs_tol = 0.03, fixed = true }")
        .replace(
            "v_t_m_s = 1.0",
            &format!(
                "v_t_m_s = 1.0\nradius_model = \"calibrated\"\ncalibration = \"{}\"",
                cal.display()
            ),
        );
    let path = dir.join("turn.toml");
    std::fs::write(&path, scene).unwrap();
    let out = ameoba(&["run", path.to_str().unwrap(), "--json"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
