//! Every class of bad input exits with code 2 and a message naming the field (and, for
//! scene files, the file, line and column).

use crate::common::{BASE, ameoba, temp_dir};

/// Writes `text` as a scene file, runs `ameoba run` on it with `extra` arguments, and
/// checks exit code 2 and that stderr contains every string of `want`.
fn rejects(tag: &str, text: &str, extra: &[&str], want: &[&str]) {
    let dir = temp_dir(tag);
    let path = dir.join(format!("{tag}.toml"));
    std::fs::write(&path, text).unwrap();
    let p = path.to_string_lossy().into_owned();
    let mut args = vec!["run", p.as_str()];
    args.extend_from_slice(extra);
    let out = ameoba(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{tag}: exit code {:?}, stderr: {err}",
        out.status.code()
    );
    for w in want {
        assert!(err.contains(w), "{tag}: stderr lacks `{w}`:\n{err}");
    }
    assert!(!err.contains("panicked"), "{tag}: panicked:\n{err}");
    assert!(out.stdout.is_empty(), "{tag}: no summary for bad input");
}

/// `BASE` with `line` appended to the `[robot]` table.
fn with_robot(line: &str) -> String {
    BASE.replace("preset = \"prototype\"", &format!("preset = \"prototype\"\n{line}"))
}

#[test]
fn syntax_error_names_line_and_column() {
    rejects(
        "syntax",
        "[robot\npreset = 1\n",
        &[],
        &["syntax.toml:1:", "unclosed table"],
    );
}

#[test]
fn unknown_key_is_rejected() {
    // BASE starts with a blank line, so [robot] is line 3 and the new key line 5.
    rejects(
        "unknown",
        &with_robot("mass_kg = 3.0"),
        &[],
        &["unknown.toml:5:", "mass_kg"],
    );
}

#[test]
fn wrong_type_is_rejected() {
    let text = BASE.replace("duration_s = 10.0", "duration_s = \"ten\"");
    rejects("type", &text, &[], &["type.toml:11:", "sim.duration_s", "expected f64"]);
}

#[test]
fn negative_mass_names_field_and_range() {
    rejects(
        "mass",
        &with_robot("drive_mass_kg = -3.5"),
        &[],
        &["mass.toml:5:", "robot.drive_mass_kg", "(0, 1000]", "-3.5"],
    );
}

#[test]
fn non_finite_values_are_rejected() {
    rejects(
        "nan",
        &with_robot("track_length_m = nan"),
        &[],
        &["nan.toml:5:", "robot.track_length_m", "finite"],
    );
    rejects(
        "inf",
        &with_robot("joint_spacing_m = inf"),
        &[],
        &["robot.joint_spacing_m", "finite"],
    );
}

#[test]
fn beta_out_of_range_is_rejected() {
    let text = BASE.replace("beta = \"pi/2\"", "beta = \"2.5pi\"");
    rejects("beta", &text, &[], &["beta.toml:7:", "control.beta", "outside"]);
    // A narrower joint limit narrows the allowed betas.
    let text = with_robot("joint = { limit = \"0.2pi\" }");
    rejects("limit", &text, &[], &["control.beta", "robot.joint.limit"]);
}

#[test]
fn bad_angle_text_is_rejected() {
    let text = BASE.replace("beta = \"pi/2\"", "beta = \"half pi\"");
    rejects("angle", &text, &[], &["angle.toml:", "not an angle"]);
}

#[test]
fn time_step_too_large_for_the_patch() {
    let text = format!("{BASE}\n[ground]\nv_floor_m_s = 0.005\n");
    rejects(
        "dt",
        &text,
        &[],
        &["sim.dt_s", "ground.v_floor_m_s", "explicit stability"],
    );
    let text = BASE.replace("dt_s = 0.001", "dt_s = 0.05");
    rejects("dt-range", &text, &[], &["sim.dt_s", "(0, 0.01]"]);
}

#[test]
fn unknown_preset_lists_the_allowed_ones() {
    let text = BASE.replace("preset = \"prototype\"", "preset = \"prototyp\"");
    rejects("preset", &text, &[], &["robot.preset", "prototype, paper-sim"]);
}

#[test]
fn bad_overrides_are_rejected() {
    rejects("set1", BASE, &["--set", "control.beta"], &["--set", "path=value"]);
    rejects("set2", BASE, &["--set", "sim.dt_s=abc"], &["--set", "sim.dt_s=abc"]);
    // A value that parses but is out of range is located at the --set.
    rejects(
        "set3",
        BASE,
        &["--set", "control.beta=3pi"],
        &["--set control.beta=3pi", "control.beta"],
    );
}

#[test]
fn missing_scene_file_names_the_path() {
    let out = ameoba(&["run", "scenes/does-not-exist.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("scenes/does-not-exist.toml"));
}

#[test]
fn bad_cli_flag_exits_2() {
    let out = ameoba(&["run", "scenes/prototype-straight.toml", "--frobnicate"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--frobnicate"));
}
