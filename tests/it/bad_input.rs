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
        &["mass.toml:5:", "robot.drive_mass_kg", "[0.1, 500] kg", "-3.5"],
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
    // The explicit integrator's stability limit; the implicit one has none there.
    let text = format!("{BASE}\n[ground]\nv_floor_m_s = 0.005\n");
    rejects(
        "dt",
        &text,
        &["--set", "sim.integrator=explicit"],
        &["sim.dt_s", "ground.v_floor_m_s", "explicit stability"],
    );
    let dir = temp_dir("dt-implicit");
    let path = dir.join("dt.toml");
    std::fs::write(&path, &text).unwrap();
    let out = ameoba(&[
        "run",
        path.to_str().unwrap(),
        "--set",
        "sim.duration_s=1",
        "--set",
        "measure.fit_from_s=0.5",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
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

/// One bad input: a class, files to write into a fresh directory (`{dir}` in their text
/// and in the arguments is replaced by it), the command line, and what stderr must name.
struct Bad {
    class: &'static str,
    files: &'static [(&'static str, &'static str)],
    args: &'static [&'static str],
    want: &'static [&'static str],
}

const SCENE: &str = "[robot]\npreset = \"prototype\"\n[control]\ntype = \"constant\"\nbeta = \"pi/2\"\nv_t_m_s = 1.0\n[sim]\nduration_s = 2.0\n[measure]\nfit_from_s = 1.0\n";

#[test]
fn every_bad_input_class_exits_2_naming_the_field() {
    let cases = [
        Bad {
            class: "syntax",
            files: &[("s.toml", "[robot\n")],
            args: &["run", "{dir}/s.toml"],
            want: &["s.toml:1:"],
        },
        Bad {
            class: "unknown key",
            files: &[(
                "s.toml",
                "[robot]\npreset = \"prototype\"\nwheels = 4\n[control]\ntype = \"constant\"\n",
            )],
            args: &["run", "{dir}/s.toml"],
            want: &["s.toml:3:", "wheels"],
        },
        Bad {
            class: "unknown table",
            files: &[("s.toml", "[robto]\n")],
            args: &["run", "{dir}/s.toml"],
            want: &["s.toml:1:", "robto"],
        },
        Bad {
            class: "units: a string where seconds go",
            files: &[(
                "s.toml",
                "[robot]\npreset = \"prototype\"\n[control]\ntype = \"constant\"\n[sim]\nduration_s = \"10 s\"\n",
            )],
            args: &["run", "{dir}/s.toml"],
            want: &["s.toml:6:", "sim.duration_s"],
        },
        Bad {
            class: "units: degrees for an angle",
            files: &[(
                "s.toml",
                "[robot]\npreset = \"prototype\"\n[control]\ntype = \"constant\"\nbeta = \"90deg\"\n",
            )],
            args: &["run", "{dir}/s.toml"],
            want: &["s.toml:", "control.beta", "not an angle"],
        },
        Bad {
            class: "range: negative mass",
            files: &[("s.toml", SCENE)],
            args: &["run", "{dir}/s.toml", "--set", "robot.link_mass_kg=-1"],
            want: &["robot.link_mass_kg", "[0.05, 500] kg"],
        },
        Bad {
            // Once a guard fault (exit 3) after the run began; now the field and its range.
            class: "range: a track a nanometre long",
            files: &[("s.toml", SCENE)],
            args: &["run", "{dir}/s.toml", "--set", "robot.track_length_m=1e-9"],
            want: &["robot.track_length_m", "[0.05, 3] m"],
        },
        Bad {
            class: "range: an inertia no module of that mass and size can have",
            files: &[("s.toml", SCENE)],
            args: &["run", "{dir}/s.toml", "--set", "robot.link_inertia_kg_m2=2"],
            want: &["robot.link_inertia_kg_m2", "farthest point"],
        },
        Bad {
            class: "range: efficiency above 1",
            files: &[("s.toml", SCENE)],
            args: &["run", "{dir}/s.toml", "--set", "robot.drive.efficiency=1.5"],
            want: &["robot.drive.efficiency"],
        },
        Bad {
            class: "range: zero duration",
            files: &[("s.toml", SCENE)],
            args: &["run", "{dir}/s.toml", "--set", "sim.duration_s=0"],
            want: &["sim.duration_s"],
        },
        Bad {
            class: "non-finite: nan",
            files: &[("s.toml", SCENE)],
            args: &["run", "{dir}/s.toml", "--set", "control.v_t_m_s=nan"],
            want: &["control.v_t_m_s", "finite"],
        },
        Bad {
            class: "non-finite: inf",
            files: &[("s.toml", SCENE)],
            args: &["run", "{dir}/s.toml", "--set", "ground.mu_d=inf"],
            want: &["ground.mu_d", "finite"],
        },
        Bad {
            class: "geometry: corridor narrower than the robot",
            files: &[(
                "s.toml",
                "[robot]\npreset = \"prototype\"\n[control]\ntype = \"constant\"\nbeta = \"pi\"\n[corridor]\n[[corridor.segment]]\nlength_m = 3.0\nwidth_m = 0.1\n",
            )],
            args: &["run", "{dir}/s.toml"],
            want: &["s.toml:", "corridor", "0.1"],
        },
        Bad {
            class: "geometry: robot starts inside a wall",
            files: &[(
                "s.toml",
                "[robot]\npreset = \"prototype\"\n[control]\ntype = \"constant\"\nbeta = \"pi\"\nv_t_m_s = 1.0\n[initial]\ny_m = 0.3\n[corridor]\n[[corridor.segment]]\nlength_m = 3.0\nwidth_m = 0.5\n",
            )],
            args: &["run", "{dir}/s.toml"],
            want: &["s.toml:", "initial", "overlaps"],
        },
        Bad {
            class: "geometry: a corner too tight to build",
            files: &[(
                "s.toml",
                "[robot]\npreset = \"prototype\"\n[control]\ntype = \"constant\"\nbeta = \"pi\"\n[corridor]\n[[corridor.segment]]\nlength_m = 3.0\nwidth_m = 0.5\n[[corridor.segment]]\nturn = \"-1.5pi\"\nlength_m = 3.0\nwidth_m = 0.5\n",
            )],
            args: &["run", "{dir}/s.toml"],
            want: &["s.toml:", "corridor.segment"],
        },
        Bad {
            class: "missing asset: corridor file",
            files: &[(
                "s.toml",
                "[robot]\npreset = \"prototype\"\n[control]\ntype = \"constant\"\n[corridor]\nfile = \"nowhere.txt\"\n",
            )],
            args: &["run", "{dir}/s.toml"],
            want: &["nowhere.txt"],
        },
        Bad {
            class: "missing asset: robot file",
            files: &[(
                "s.toml",
                "[robot]\nfile = \"robot-nowhere.toml\"\n[control]\ntype = \"constant\"\n",
            )],
            args: &["run", "{dir}/s.toml"],
            want: &["robot-nowhere.toml"],
        },
        Bad {
            class: "bad asset: corridor file with a bad line",
            files: &[
                (
                    "s.toml",
                    "[robot]\npreset = \"prototype\"\n[control]\ntype = \"constant\"\n[corridor]\nfile = \"c.txt\"\n",
                ),
                ("c.txt", "wall a\n0 1\nzero two\n"),
            ],
            args: &["run", "{dir}/s.toml"],
            want: &["c.txt:3"],
        },
        Bad {
            class: "missing scene",
            files: &[],
            args: &["run", "{dir}/absent.toml"],
            want: &["absent.toml"],
        },
        Bad {
            class: "sweep: missing base",
            files: &[(
                "w.toml",
                "name = \"w\"\nbase = \"nope.toml\"\nmetrics = [\"turn.radius_m\"]\n[[axis]]\nfield = \"control.beta\"\nvalues = [\"pi/2\"]\n",
            )],
            args: &["sweep", "{dir}/w.toml"],
            want: &["w.toml", "base", "nope.toml"],
        },
        Bad {
            class: "sweep: unknown metric",
            files: &[
                ("s.toml", SCENE),
                (
                    "w.toml",
                    "name = \"w\"\nbase = \"s.toml\"\nmetrics = [\"turn.radius\"]\n[[axis]]\nfield = \"control.beta\"\nvalues = [\"pi/2\"]\n",
                ),
            ],
            args: &["sweep", "{dir}/w.toml"],
            want: &["w.toml", "metrics[0]", "turn.radius"],
        },
        Bad {
            class: "sweep: empty range",
            files: &[
                ("s.toml", SCENE),
                (
                    "w.toml",
                    "name = \"w\"\nbase = \"s.toml\"\nmetrics = [\"turn.radius_m\"]\n[[axis]]\nfield = \"control.beta\"\nrange = { from = 1.0, to = 0.5, step = 0.1 }\n",
                ),
            ],
            args: &["sweep", "{dir}/w.toml"],
            want: &["w.toml", "axis"],
        },
        Bad {
            class: "cli: negative log rate",
            files: &[("s.toml", SCENE)],
            args: &["run", "{dir}/s.toml", "--rrd", "{dir}/x.rrd", "--log-hz=-5"],
            want: &["--log-hz"],
        },
        Bad {
            class: "cli: shard out of range",
            files: &[],
            args: &["sweep", "scenes/sweeps/fig10.toml", "--shard", "3/2"],
            want: &["--shard", "3/2"],
        },
        Bad {
            class: "cli: zero threads",
            files: &[],
            args: &[
                "sweep",
                "scenes/sweeps/fig10.toml",
                "--threads",
                "0",
                "--out",
                "{dir}/o.csv",
            ],
            want: &["--threads"],
        },
        Bad {
            class: "cli: speed list that is not numbers",
            files: &[],
            args: &["optimize", "--b1", "0.8", "--alpha", "pi/2", "--v-t", "fast"],
            want: &["--v-t", "fast"],
        },
        Bad {
            class: "cli: unknown plot column",
            files: &[("t.csv", "a,b\n1,2\n")],
            args: &["plot", "{dir}/t.csv", "--x", "a", "--y", "zz", "--out", "{dir}/p.png"],
            want: &["zz", "a, b"],
        },
        Bad {
            class: "cli: malformed --set",
            files: &[("s.toml", SCENE)],
            args: &["run", "{dir}/s.toml", "--set", "beta"],
            want: &["--set", "path=value"],
        },
        Bad {
            class: "cli: unknown flag",
            files: &[],
            args: &["run", "scenes/prototype-straight.toml", "--frobnicate"],
            want: &["--frobnicate"],
        },
    ];
    let mut failures = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        let dir = temp_dir(&format!("bad-{k}"));
        let d = dir.to_string_lossy().into_owned();
        for (name, text) in c.files {
            std::fs::write(dir.join(name), text.replace("{dir}", &d)).unwrap();
        }
        let args: Vec<String> = c.args.iter().map(|a| a.replace("{dir}", &d)).collect();
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = ameoba(&argv);
        let err = String::from_utf8_lossy(&out.stderr);
        let missing: Vec<&&str> = c.want.iter().filter(|w| !err.contains(**w)).collect();
        if out.status.code() != Some(2) || !missing.is_empty() || err.contains("panicked") {
            failures.push(format!(
                "{}: exit {:?}, missing {missing:?}:\n{err}",
                c.class,
                out.status.code()
            ));
        }
        // Nothing is written for bad input.
        let written: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| !c.files.iter().any(|(f, _)| f == n))
            .collect();
        if !written.is_empty() {
            failures.push(format!("{}: wrote {written:?}", c.class));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} classes:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}
