//! `ameoba schema` kept in step with the parser: the committed schemas are the command's
//! output, every bundled file validates against its schema and names it in a `#:schema`
//! line, and what the parser rejects for its structure (an unknown key, a wrong type, a
//! malformed angle, a static range) the schema rejects too. Validation is Python's
//! `jsonschema` (Draft 2020-12), independent of the Rust code that generates the schema.

use std::path::PathBuf;
use std::process::Command;

use crate::common::{ameoba, temp_dir};

/// Validates each `(instance, schema)` pair of JSON files; the error message per pair
/// (`None`: valid).
fn validate(pairs: &[(PathBuf, PathBuf)]) -> Vec<Option<String>> {
    let script = r#"
import json, sys
import jsonschema
pairs = json.load(open(sys.argv[1]))
out = []
for inst, schema in pairs:
    s = json.load(open(schema))
    v = jsonschema.Draft202012Validator(s)
    errs = sorted(v.iter_errors(json.load(open(inst))), key=lambda e: list(e.path))
    out.append(None if not errs else "; ".join(f"{list(e.path)}: {e.message}" for e in errs))
print(json.dumps(out))
"#;
    let d = temp_dir("schema-pairs");
    let list = d.join("pairs.json");
    let pairs_json: Vec<[String; 2]> = pairs
        .iter()
        .map(|(a, b)| [a.display().to_string(), b.display().to_string()])
        .collect();
    std::fs::write(&list, serde_json::to_string(&pairs_json).unwrap()).unwrap();
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(&list)
        .output()
        .expect("python3 is needed for the schema test (with the jsonschema package; .ci/run installs it)");
    assert!(
        out.status.success(),
        "python3 jsonschema: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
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
    for kind in ["scene", "robot", "sweep"] {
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
