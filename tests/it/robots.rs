//! Any robot, everywhere: every command that takes a robot takes a preset or a robot file
//! and `--set robot.FIELD=VALUE`, with the checks of a scene's `[robot]`.

use ameoba::analysis::scenes::{robot_choice, robot_of};
use ameoba::spec::scene::RobotSpec;

use crate::common::ameoba;

/// The bundled presets are robot files themselves: written out field by field and read
/// back, each gives the same robot.
#[test]
fn a_robot_written_field_by_field_compiles_to_the_same_robot() {
    for preset in ["prototype", "paper-sim"] {
        let r = robot_of(&RobotSpec::preset(preset), &[]).unwrap();
        let table = ameoba::model::robot_spec_of(&r);
        assert!(table.preset.is_none() && table.file.is_none());
        assert_eq!(robot_of(&table, &[]).unwrap(), r, "{preset}");
        // And through a file, as a design's robot files are loaded.
        let dir = std::env::temp_dir().join(format!("ameoba-robot-{preset}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("robot.toml");
        std::fs::write(&path, ameoba::spec::source::robot_to_toml(&table).unwrap()).unwrap();
        let (_, from_file) = robot_choice(path.to_str().unwrap(), &[]).unwrap();
        assert_eq!(from_file, r, "{preset} from {}", path.display());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// `--robot FILE` and `--set` reach the simulations: the preset's own file gives the
/// preset's numbers, a changed field other numbers, in `optimize` and `validate`.
#[test]
fn a_robot_file_and_set_fields_reach_every_command() {
    let json = |args: &[&str]| -> serde_json::Value {
        let out = ameoba(args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let corner = [
        "optimize", "--b1", "0.5", "--alpha", "pi/2", "--betas", "0.6pi", "--refine", "0", "--json",
    ];
    let best = |v: &serde_json::Value| v["best"]["total_j"].as_f64().unwrap();
    let preset = json(&corner);
    let file = json(&[&corner[..], &["--robot", "assets/robots/prototype.toml"]].concat());
    let longer = json(&[&corner[..], &["--set", "robot.track_length_m=0.45"]].concat());
    assert_eq!(best(&preset), best(&file));
    assert!(
        (best(&preset) - best(&longer)).abs() > 0.1,
        "{} vs {}",
        best(&preset),
        best(&longer)
    );
    // The JSON names a preset by name, any other robot by its fields.
    assert_eq!(preset["corner"]["robot"], "prototype");
    assert_eq!(longer["corner"]["robot"]["track_length_m"], 0.45);

    let validate = |extra: &[&str]| -> String {
        let out = ameoba(
            &[
                &[
                    "validate",
                    "--widths",
                    "0.45",
                    "--alphas",
                    "pi/2",
                    "--betas",
                    "0.5pi,0.8pi",
                ][..],
                extra,
            ]
            .concat(),
        );
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8(out.stdout).unwrap();
        text.lines().skip(1).collect::<Vec<_>>().join("\n")
    };
    assert_eq!(validate(&[]), validate(&["--robot", "assets/robots/prototype.toml"]));
    let calibration = std::env::temp_dir().join(format!("ameoba-calibration-{}.toml", std::process::id()));
    for cmd in [
        &["safety", "--b1", "0.5", "--alpha", "pi/2", "--beta", "0.5pi"][..],
        &["compare", "--b1", "1.0", "--alpha", "pi/2"][..],
        &["calibrate", "--betas", "0.5pi", "--out", calibration.to_str().unwrap()][..],
    ] {
        let out = ameoba(
            &[
                cmd,
                &[
                    "--robot",
                    "assets/robots/prototype.toml",
                    "--set",
                    "robot.pitch_length_m=0.1",
                ],
            ]
            .concat(),
        );
        assert!(
            out.status.success(),
            "{cmd:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// Bad robots: exit 2, naming the flag, the file or the field and what is allowed.
#[test]
fn bad_robots_are_exit_2_naming_the_file_and_the_field() {
    let dir = std::env::temp_dir().join(format!("ameoba-bad-robot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let negative = dir.join("negative.toml");
    std::fs::write(
        &negative,
        "track_length_m = 0.5\ntrack_width_m = 0.1\npitch_length_m = 0.1\njoint_spacing_m = 0.2\n\
         drive_mass_kg = -3\nlink_mass_kg = 1\n",
    )
    .unwrap();
    let typo = dir.join("typo.toml");
    std::fs::write(&typo, "track_length = 0.5\n").unwrap();
    let safety = ["safety", "--b1", "0.5", "--alpha", "pi/2", "--beta", "0.5pi"];
    for (extra, want) in [
        (
            vec!["--robot", "no-such-robot.toml"],
            vec!["--robot", "neither a preset", "no-such-robot.toml"],
        ),
        (
            vec!["--robot", negative.to_str().unwrap()],
            vec!["negative.toml", "robot.drive_mass_kg", "[0.1, 500] kg"],
        ),
        (
            vec!["--robot", typo.to_str().unwrap()],
            vec!["typo.toml:1:1", "unknown field `track_length`"],
        ),
        (
            vec!["--set", "robot.track_length_m=1e-9"],
            vec!["robot.track_length_m", "[0.05, 3] m"],
        ),
        (vec!["--set", "control.beta=1"], vec!["--set", "robot fields only"]),
    ] {
        let out = ameoba(&[&safety[..], &extra[..]].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        for w in want {
            assert!(err.contains(w), "{extra:?}: `{w}` not in {err}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
