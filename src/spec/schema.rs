//! JSON Schemas of the four file formats people write (scene, robot, sweep, design
//! study), generated
//! from the spec types the parser reads them into, for editors with a TOML language
//! server (taplo, Even Better TOML): completion and checking as people type. The angle
//! grammar is a `pattern`; the ranges the compile step checks without context are
//! `minimum`/`maximum`. What depends on other fields (a step against the robot's
//! stiffness, a corridor against the robot's width) only the compile step can check.

use serde_json::Value;

/// The file formats with a schema.
pub const KINDS: [&str; 4] = ["scene", "robot", "sweep", "design"];

/// The schema of `kind` (`scene`, `robot`, `sweep`, `design`), or `None` for another name.
pub fn schema(kind: &str) -> Option<Value> {
    let (mut s, title) = match kind {
        "scene" => (
            schemars::schema_for!(crate::spec::scene::SceneSpec),
            "ameoba scene file",
        ),
        "robot" => (
            schemars::schema_for!(crate::spec::scene::RobotSpec),
            "ameoba robot file",
        ),
        "sweep" => (
            schemars::schema_for!(crate::spec::sweep::SweepSpec),
            "ameoba sweep file",
        ),
        "design" => (
            schemars::schema_for!(crate::spec::design::DesignSpec),
            "ameoba design study file",
        ),
        _ => return None,
    };
    s.insert("title".into(), title.into());
    s.insert(
        "$id".into(),
        format!("https://ameoba.invalid/schemas/{kind}.schema.json").into(),
    );
    Some(s.to_value())
}

/// The schema as the text `ameoba schema` writes (pretty JSON, a final newline).
pub fn schema_text(kind: &str) -> Option<String> {
    schema(kind).map(|v| format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()))
}
