//! `ameoba schema` kept in step with the parser: the committed schemas are the command's
//! output, every bundled file validates against its schema and names it in a `#:schema`
//! line, and what the parser rejects for its structure (an unknown key, a wrong type, a
//! malformed angle, a static range) the schema rejects too. Validation is the `jsonschema`
//! crate (Draft 2020-12), independent of the code that generates the schema.

use std::path::PathBuf;

use crate::common::{ameoba, temp_dir};

/// Validates each `(instance, schema)` pair of JSON files; the error message per pair
/// (`None`: valid). Draft 2020-12, by the `jsonschema` crate: a validator written apart
/// from schemars, which generates the schemas.
fn validate(pairs: &[(PathBuf, PathBuf)]) -> Vec<Option<String>> {
    let read =
        |p: &PathBuf| -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
    pairs
        .iter()
        .map(|(inst, schema)| {
            let s = read(schema);
            let v = jsonschema::draft202012::new(&s)
                .unwrap_or_else(|e| panic!("{} is not a valid Draft 2020-12 schema: {e}", schema.display()));
            let instance = read(inst);
            let mut errs: Vec<String> = v
                .iter_errors(&instance)
                .map(|e| format!("{}: {e}", e.instance_path()))
                .collect();
            errs.sort();
            (!errs.is_empty()).then(|| errs.join("; "))
        })
        .collect()
}

/// A TOML file as JSON, written next to nothing else in a temporary directory.
fn as_json(toml_text: &str, tag: &str) -> PathBuf {
    let v: toml::Value = toml::from_str(toml_text).unwrap();
    let p = temp_dir(tag).join("instance.json");
    std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
    p
}

fn schema_path(kind: &str) -> PathBuf {
    std::fs::canonicalize(format!("assets/schemas/{kind}.schema.json")).unwrap()
}

#[test]
fn the_committed_schemas_are_the_commands_output() {
    let d = temp_dir("schema-out");
    let out = ameoba(&["schema", "--out", d.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0));
    for kind in ["scene", "robot", "sweep", "design"] {
        let fresh = std::fs::read_to_string(d.join(format!("{kind}.schema.json"))).unwrap();
        let committed = std::fs::read_to_string(format!("assets/schemas/{kind}.schema.json")).unwrap();
        assert_eq!(
            fresh, committed,
            "assets/schemas/{kind}.schema.json is stale: run `ameoba schema --out assets/schemas`"
        );
    }
    let out = ameoba(&["schema", "nope"]);
    assert_eq!(out.status.code(), Some(2));
}

fn bundled() -> Vec<(PathBuf, &'static str)> {
    let mut out = Vec::new();
    for (dir, kind) in [
        ("scenes", "scene"),
        ("scenes/regression", "scene"),
        ("scenes/sweeps", ""),
        ("assets/robots", "robot"),
        ("scenes/design", "design"),
    ] {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                let text = std::fs::read_to_string(&p).unwrap();
                let kind = if kind.is_empty() {
                    if text.contains("[[axis]]") { "sweep" } else { "scene" }
                } else {
                    kind
                };
                out.push((p, kind));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn every_bundled_file_validates_and_names_its_schema() {
    let files = bundled();
    assert!(files.len() >= 19, "{}", files.len());
    let mut pairs = Vec::new();
    for (p, kind) in &files {
        let text = std::fs::read_to_string(p).unwrap();
        // The first line points editors at the schema, relative to the file.
        let first = text.lines().next().unwrap();
        let rel = first
            .strip_prefix("#:schema ")
            .unwrap_or_else(|| panic!("{}: no #:schema line", p.display()));
        let target = std::fs::canonicalize(p.parent().unwrap().join(rel)).unwrap();
        assert_eq!(target, schema_path(kind), "{}", p.display());
        pairs.push((as_json(&text, "schema-bundled"), schema_path(kind)));
    }
    for ((p, _), r) in files.iter().zip(validate(&pairs)) {
        assert_eq!(r, None, "{} does not validate", p.display());
    }
}

#[test]
fn what_the_parser_rejects_for_its_structure_the_schema_rejects() {
    let base = std::fs::read_to_string("scenes/prototype-turn-half-pi.toml").unwrap();
    let cases: Vec<(&str, String)> = vec![
        ("an unknown top-level key", format!("wheels = 4\n{base}")),
        (
            "an unknown key in [sim]",
            base.replace("duration_s = 10.0", "duration_s = 10.0\nsubsteps = 2"),
        ),
        (
            "an unknown key in [robot]",
            base.replace("preset = \"prototype\"", "preset = \"prototype\"\nmass_kg = 3.0"),
        ),
        (
            "a string for a number",
            base.replace("duration_s = 10.0", "duration_s = \"ten\""),
        ),
        ("a boolean for an angle", base.replace("beta = \"pi/2\"", "beta = true")),
        ("a malformed angle", base.replace("beta = \"pi/2\"", "beta = \"pie/2\"")),
        (
            "an unknown controller type",
            base.replace("type = \"constant\"", "type = \"hover\""),
        ),
        (
            "an unknown ground model",
            base.replace("model = \"patch\"", "model = \"sand\""),
        ),
        (
            "substeps beyond the static range",
            base.replace("duration_s = 10.0", "duration_s = 10.0\nsolver_iterations = 65"),
        ),
        (
            "a duration beyond the static range",
            base.replace("duration_s = 10.0", "duration_s = 200000.0"),
        ),
        (
            "a table where a number goes",
            base.replace("fit_from_s = 4.0", "fit_from_s = { s = 4 }"),
        ),
    ];
    let d = temp_dir("schema-reject");
    let mut pairs = Vec::new();
    for (what, text) in &cases {
        assert_ne!(text, &base, "{what}: the mutation did not apply");
        let p = d.join("scene.toml");
        std::fs::write(&p, text).unwrap();
        let out = ameoba(&["run", p.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{what}: the parser accepted it");
        pairs.push((as_json(text, "schema-mut"), schema_path("scene")));
    }
    for ((what, _), r) in cases.iter().zip(validate(&pairs)) {
        assert!(r.is_some(), "{what}: the schema accepted what the parser rejects");
        eprintln!("{what}: {}", r.unwrap());
    }
    // And the angle grammar's pattern accepts what the parser reads.
    let mut pairs = Vec::new();
    for a in [
        "pi", "-pi/6", "0.5pi", "9pi/10", "2*pi/3", "0.7 pi", "π/2", "1.5708", "+pi",
    ] {
        assert!(ameoba::spec::angle::parse_angle(a).is_ok(), "{a}");
        pairs.push((
            as_json(
                &base.replace("beta = \"pi/2\"", &format!("beta = \"{a}\"")),
                "schema-angle",
            ),
            schema_path("scene"),
        ));
    }
    assert!(
        validate(&pairs).iter().all(Option::is_none),
        "the pattern refuses an angle the parser reads"
    );
}

/// The generated part of docs/SCENES.md.
fn scenes_reference_section() -> String {
    let doc = std::fs::read_to_string("docs/SCENES.md").unwrap();
    let b = "<!-- generated by `ameoba schema --reference`: do not edit by hand -->\n";
    let e = "<!-- end of generated reference -->\n";
    let s = doc.find(b).expect("docs/SCENES.md has its generated section") + b.len();
    let t = doc.find(e).expect("docs/SCENES.md ends its generated section");
    doc[s..t].trim_start_matches('\n').to_string()
}

#[test]
fn the_scene_reference_is_the_schemas_and_every_unit_agrees_with_its_name() {
    let fresh = String::from_utf8(ameoba(&["schema", "--reference"]).stdout).unwrap();
    assert_eq!(
        scenes_reference_section(),
        fresh,
        "docs/SCENES.md's field reference is stale: paste `ameoba schema --reference` between its markers"
    );
    // Every field is there, with a unit where its name states one, the same unit.
    let mut fields = 0;
    for kind in ameoba::spec::schema::KINDS {
        for t in ameoba::spec::reference::tables(kind).unwrap() {
            for f in &t.fields {
                fields += 1;
                let name = f.path.rsplit('.').next().unwrap();
                let from_name = ameoba::spec::reference::unit_from_name(name);
                if !from_name.is_empty() && !f.kind.starts_with("table") {
                    assert_eq!(
                        f.unit, from_name,
                        "{}: the description's unit is not the name's",
                        f.path
                    );
                }
                assert!(!f.meaning.is_empty(), "{}: no description", f.path);
                assert!(
                    fresh.contains(&format!("| `{name}` |")),
                    "{} is not in the reference",
                    f.path
                );
            }
        }
    }
    assert!(fields >= 150, "only {fields} fields documented");
    // A field with a list of allowed values describes every one of them.
    let mut undescribed = Vec::new();
    for kind in ameoba::spec::schema::KINDS {
        for t in ameoba::spec::reference::tables(kind).unwrap() {
            undescribed.extend(values_not_described(&t.fields));
        }
    }
    assert!(
        undescribed.is_empty(),
        "allowed values the meaning leaves out: {undescribed:?}"
    );
    // Doctored: the control type's description as it once was, naming two of four.
    let mut doctored = ameoba::spec::reference::tables("scene")
        .unwrap()
        .into_iter()
        .flat_map(|t| t.fields)
        .collect::<Vec<_>>();
    let ty = doctored.iter_mut().find(|f| f.path == "control.type").unwrap();
    ty.meaning = "`constant` or `schedule`.".into();
    assert_eq!(
        values_not_described(&doctored),
        ["control.type: `turn`", "control.type: `drive`"]
    );
}

/// `path: value` for each allowed value (a backticked name in the range column) that the
/// field's meaning does not mention.
fn values_not_described(fields: &[ameoba::spec::reference::FieldDoc]) -> Vec<String> {
    let mut out = Vec::new();
    for f in fields {
        let values: Vec<&str> = f.range.split(", ").map(str::trim).collect();
        if values.len() < 2
            || !values
                .iter()
                .all(|v| v.starts_with('`') && v.ends_with('`') && !v.contains(' '))
        {
            continue;
        }
        for v in values {
            if !f.meaning.contains(v) {
                out.push(format!("{}: {v}", f.path));
            }
        }
    }
    out
}

/// The schema's static range of every number field under `def` (its `$defs` name), as
/// `(field, lo, lo excluded, hi)`.
fn ranged_fields(def: &str) -> Vec<(String, Option<f64>, bool, Option<f64>)> {
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(schema_path("scene")).unwrap()).unwrap();
    let props = s["$defs"][def]["properties"].as_object().unwrap();
    let mut out = Vec::new();
    for (name, p) in props {
        let lo_x = p.get("exclusiveMinimum").and_then(|v| v.as_f64());
        let lo = lo_x.or(p.get("minimum").and_then(|v| v.as_f64()));
        let hi = p.get("maximum").and_then(|v| v.as_f64());
        if lo.is_some() || hi.is_some() {
            out.push((name.clone(), lo, lo_x.is_some(), hi));
        }
    }
    out
}

#[test]
fn the_compile_step_enforces_every_range_the_schema_states() {
    // For each ranged field: a value just outside its range is an error naming the field;
    // the bound itself (or just inside an excluded one) is no error about that field. The
    // schema's ranges are then the compile step's, as the reference says.
    let turn = std::fs::read_to_string("scenes/regression/wide-right-turn-clean.toml").unwrap();
    let base = crate::common::BASE;
    let mut checked = 0;
    for (def, prefix, scene) in [
        ("RobotSpec", "robot", base),
        ("JointSpec", "robot.joint", base),
        ("DriveSpec", "robot.drive", base),
        ("GroundSpec", "ground", base),
        ("SimSpec", "sim", base),
        ("InitialSpec", "initial", base),
        ("TuningSpec", "control.tuning", turn.as_str()),
        ("ControlSpec", "control", turn.as_str()),
    ] {
        for (name, lo, lo_excluded, hi) in ranged_fields(def) {
            let field = format!("{prefix}.{name}");
            // An inertia is also bounded by its module's mass and size (the whole mass at
            // the footprint's farthest point): probed on a module large enough for the
            // schema's bound to be the one that binds.
            let context: &[&str] = match field.as_str() {
                "robot.drive_inertia_kg_m2" => &["robot.drive_mass_kg=500", "robot.track_length_m=3"],
                "robot.link_inertia_kg_m2" => &["robot.link_mass_kg=500", "robot.joint_spacing_m=3"],
                _ => &[],
            };
            let compile = |v: f64| {
                let int = name.starts_with("n_") || name.ends_with("iterations") || name == "record_every";
                let value = if int { format!("{}", v as i64) } else { format!("{v:e}") };
                let mut set: Vec<String> = context.iter().map(|s| s.to_string()).collect();
                set.push(format!("{field}={value}"));
                ameoba::model::from_str("range.toml", scene, &set)
            };
            let names_field = |r: Result<ameoba::model::Model, ameoba::error::InputError>| match r {
                Ok(_) => false,
                Err(e) => e.to_string().contains(&field),
            };
            let int = name.starts_with("n_") || name.ends_with("iterations") || name == "record_every";
            let step = |x: f64| if int { 1.0 } else { (x.abs() * 1e-6).max(1e-9) };
            if let Some(h) = hi {
                assert!(
                    names_field(compile(h + step(h))),
                    "{field} = just above {h} is accepted"
                );
                assert!(!names_field(compile(h)), "{field} = {h} (the bound) is refused");
            }
            if let Some(l) = lo {
                assert!(
                    names_field(compile(l - step(l))),
                    "{field} = just below {l} is accepted"
                );
                // Inside an excluded bound: a thousandth of the range up (a duration of
                // 1e-9 s would be refused for being shorter than one step).
                let at = if lo_excluded {
                    hi.map_or(l + step(l), |h| l + 1e-3 * (h - l))
                } else {
                    l
                };
                assert!(!names_field(compile(at)), "{field} = {at} is refused");
                if lo_excluded {
                    assert!(names_field(compile(l)), "{field} = {l} (excluded) is accepted");
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 40, "only {checked} ranged fields");
}

#[test]
fn an_inertia_larger_than_the_whole_mass_at_the_footprints_edge_is_refused() {
    // The prototype's drive module: 3.5 kg, its footprint's farthest point 0.3253 m from
    // its centre (l/2 + p along, b/2 across): at most 0.3704 kg m^2.
    let set = |v: &str| vec![format!("robot.drive_inertia_kg_m2={v}")];
    let base = crate::common::BASE;
    assert!(ameoba::model::from_str("i.toml", base, &set("0.37")).is_ok());
    let e = ameoba::model::from_str("i.toml", base, &set("0.371"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("robot.drive_inertia_kg_m2") && e.contains("0.3704 kg m^2"),
        "{e}"
    );
}
