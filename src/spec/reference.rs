//! The field reference of the file formats (docs/SCENES.md), generated from their JSON
//! Schemas: one table per TOML table, every field with its type, unit, allowed range,
//! default and meaning. The unit and default come from the field's description (`(m;
//! default 0.05)`), the range from the schema (`minimum`, `maximum`, `exclusiveMinimum`,
//! the enum's values, the angle grammar); `ameoba schema --reference` prints it and a
//! test holds docs/SCENES.md to it, so the reference cannot drift from the parser.

use serde_json::Value;

use crate::spec::schema::schema;

/// One documented field.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldDoc {
    /// Dotted path as `--set` takes it (`robot.joint.kp_nm_rad`; `[]` marks an array).
    pub path: String,
    /// `number`, `integer`, `string`, `boolean`, `angle`, `table`, `array of tables`, ...
    pub kind: String,
    /// Unit (`m`, `N m/rad`), or empty for a dimensionless or non-numeric field.
    pub unit: String,
    /// Allowed range or values, as a reader writes them (`(0, 10]`, `patch, lumped`).
    pub range: String,
    /// Default, or `required` / `-` (none: the field is optional and absent means absent).
    pub default: String,
    /// The description, with the unit and default taken out.
    pub meaning: String,
}

/// A table of fields under one TOML table header.
#[derive(Clone, Debug, PartialEq)]
pub struct TableDoc {
    /// The header (`[robot]`, `[[control.phase]]`, `top level`).
    pub header: String,
    /// The $defs name it comes from.
    pub def: String,
    /// Its fields.
    pub fields: Vec<FieldDoc>,
}

fn resolve<'a>(root: &'a Value, v: &'a Value) -> &'a Value {
    match v.get("$ref").and_then(Value::as_str) {
        Some(r) => {
            let name = r.trim_start_matches("#/$defs/");
            root.get("$defs").and_then(|d| d.get(name)).unwrap_or(v)
        }
        None => v,
    }
}

/// The non-null alternative of an `Option<T>` field (`anyOf: [T, null]`, or `type: [T,
/// "null"]`), resolved.
fn non_null<'a>(root: &'a Value, v: &'a Value) -> &'a Value {
    if let Some(alts) = v.get("anyOf").and_then(Value::as_array) {
        if alts.len() == 2 && alts.iter().any(|a| a.get("type") == Some(&Value::from("null"))) {
            if let Some(a) = alts.iter().find(|a| a.get("type") != Some(&Value::from("null"))) {
                return resolve(root, a);
            }
        }
    }
    resolve(root, v)
}

fn def_name(v: &Value) -> Option<String> {
    let r = v
        .get("$ref")
        .or_else(|| {
            v.get("anyOf")
                .and_then(Value::as_array)
                .and_then(|a| a.iter().find_map(|x| x.get("$ref")))
        })?
        .as_str()?;
    Some(r.trim_start_matches("#/$defs/").to_string())
}

fn types_of(v: &Value) -> Vec<String> {
    match v.get("type") {
        Some(Value::String(s)) => vec![s.clone()],
        Some(Value::Array(a)) => a.iter().filter_map(|x| x.as_str().map(str::to_owned)).collect(),
        _ => Vec::new(),
    }
}

fn number(v: &Value) -> String {
    // Multiples of pi/4 as people write them.
    if let Some(x) = v.as_f64() {
        let q = x / std::f64::consts::PI * 4.0;
        if x != 0.0 && (q - q.round()).abs() < 1e-9 && q.round().abs() <= 16.0 {
            let k = q.round() as i64;
            let g = gcd(k.unsigned_abs(), 4) as i64;
            let (n, d) = (k / g, 4 / g);
            let num = match n {
                1 => "pi".to_string(),
                -1 => "-pi".to_string(),
                n => format!("{n}pi"),
            };
            return if d == 1 { num } else { format!("{num}/{d}") };
        }
    }
    match v.as_f64() {
        Some(x) if x.abs() >= 1e4 && x.fract() == 0.0 => format!("{x:e}"),
        Some(x) => format!("{x}"),
        None => v.to_string(),
    }
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// The range of a resolved field schema, or empty.
fn range_of(v: &Value) -> String {
    if let Some(alts) = v.get("oneOf").and_then(Value::as_array) {
        let names: Vec<String> = alts
            .iter()
            .filter_map(|a| a.get("const").and_then(Value::as_str).map(|s| format!("`{s}`")))
            .collect();
        if !names.is_empty() {
            return names.join(", ");
        }
    }
    if let Some(e) = v.get("enum").and_then(Value::as_array) {
        return e
            .iter()
            .filter_map(Value::as_str)
            .map(|s| format!("`{s}`"))
            .collect::<Vec<_>>()
            .join(", ");
    }
    let lo = v
        .get("exclusiveMinimum")
        .map(|x| format!("({}", number(x)))
        .or_else(|| v.get("minimum").map(|x| format!("[{}", number(x))));
    let hi = v.get("maximum").map(|x| format!("{}]", number(x)));
    match (lo, hi) {
        (Some(l), Some(h)) => format!("{l}, {h}"),
        (Some(l), None) => format!("{l}, inf)"),
        (None, Some(h)) => format!("(-inf, {h}"),
        (None, None) => String::new(),
    }
}

/// Units a description may name in its first parenthesis.
const UNITS: [&str; 20] = [
    "m",
    "s",
    "kg",
    "kg m^2",
    "m/s",
    "m/s^2",
    "rad",
    "rad/s",
    "N m",
    "N m/rad",
    "N m s/rad",
    "N m/(rad s)",
    "J",
    "Hz",
    "1/m",
    "1/m^2",
    "rad or pi multiple",
    "N",
    "W",
    "relative",
];

/// The unit a field's name states (`width_m`, `speed_m_s`, `gain_per_m2`), or empty.
pub fn unit_from_name(name: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 15] = [
        ("_kg_m2", "kg m^2"),
        ("_nm_s_rad", "N m s/rad"),
        ("_nm_rad_s", "N m/(rad s)"),
        ("_nm_rad", "N m/rad"),
        ("_nm", "N m"),
        ("_m_s2", "m/s^2"),
        ("_m_s", "m/s"),
        ("_rad_s", "rad/s"),
        ("_per_m2", "1/m^2"),
        ("_per_m", "1/m"),
        ("_rad", "rad"),
        ("_kg", "kg"),
        ("_m", "m"),
        ("_s", "s"),
        ("_j", "J"),
    ];
    SUFFIXES.iter().find(|(s, _)| name.ends_with(s)).map_or("", |(_, u)| u)
}

/// Splits a description into (meaning, unit, default). The unit is the first item of the
/// first parenthesis when it is a unit (`(m; default 0.05)`, `(m/s, default 0.01)`); the
/// default follows `default` in that parenthesis, or is the value marked `(default)` in
/// a list of choices (`` `patch` (model A, default) or `lumped` ``).
fn split_description(d: &str) -> (String, String, String) {
    let d = d.replace('\n', " ");
    let mut unit = String::new();
    let mut default = String::new();
    let mut meaning = d.clone();
    if let Some(a) = d.find(" (") {
        // The matching parenthesis.
        let mut depth = 0;
        let mut b = None;
        for (k, ch) in d[a + 1..].char_indices() {
            match ch {
                '(' | '[' => depth += 1,
                ')' | ']' => {
                    depth -= 1;
                    if depth == 0 && ch == ')' {
                        b = Some(a + 1 + k);
                        break;
                    }
                }
                _ => {}
            }
        }
        if let Some(b) = b {
            let inner = &d[a + 2..b];
            let mut parts: Vec<String> = inner.split("; ").map(str::to_owned).collect();
            // `m/s, default 0.01`: a unit, then a comma.
            if let Some((u, rest)) = parts[0].split_once(", ") {
                if UNITS.contains(&u) {
                    let rest = rest.to_string();
                    parts[0] = u.to_string();
                    parts.insert(1, rest);
                }
            }
            let mut used = false;
            if UNITS.contains(&parts[0].as_str()) {
                unit = parts.remove(0).replace(" / ", "/");
                used = true;
            }
            if let Some(k) = parts.iter().position(|p| p.starts_with("default")) {
                let p = parts.remove(k);
                default = p["default".len()..].trim_start_matches(':').trim().to_string();
                if default.is_empty() {
                    // `` `kinematic` (default) ``: the choice just before.
                    let head = &d[..a];
                    if let Some(q) = head.strip_suffix('`').and_then(|h| h.rfind('`')) {
                        default = head[q..].to_string();
                    }
                }
                used = true;
            }
            if used {
                let rest = parts.join("; ");
                meaning = if rest.is_empty() {
                    format!("{}{}", &d[..a], &d[b + 1..])
                } else {
                    format!("{} ({rest}){}", &d[..a], &d[b + 1..])
                };
            }
        }
    }
    if default.is_empty() {
        // `` `x` (default) `` or `` `x` (..., default) ``, or `(...; the default)`.
        for marker in [" (default)", ", default)", "; the default)"] {
            if let Some(k) = meaning.find(marker) {
                let before = &meaning[..k];
                let open = before.rfind(" (").map_or(k, |o| o);
                let head = &meaning[..open];
                if let Some(q) = head.strip_suffix('`').and_then(|h| h.rfind('`')) {
                    default = head[q..].to_string();
                }
                break;
            }
        }
    }
    (meaning.trim().to_string(), unit, default)
}

fn walk(root: &Value, def: &str, obj: &Value, header: &str, prefix: &str, out: &mut Vec<TableDoc>) {
    if out.iter().any(|t| t.def == def) {
        return;
    }
    let mut table = TableDoc {
        header: header.to_string(),
        def: def.to_string(),
        fields: Vec::new(),
    };
    let required: Vec<&str> = obj
        .get("required")
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    let mut nested = Vec::new();
    let Some(props) = obj.get("properties").and_then(Value::as_object) else {
        return;
    };
    for (name, raw) in props {
        let path = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        let v = non_null(root, raw);
        let desc = raw
            .get("description")
            .or_else(|| v.get("description"))
            .and_then(Value::as_str)
            .unwrap_or("");
        let (meaning, mut unit, mut default) = split_description(desc);
        if unit.is_empty() {
            unit = unit_from_name(name).to_string();
        }
        let sub = def_name(raw);
        let types = types_of(v);
        let kind;
        let mut range = range_of(v);
        if sub.as_deref() == Some("Angle") {
            kind = "angle".to_string();
            if unit.is_empty() || unit == "rad or pi multiple" {
                unit = "rad".into();
            }
            if range.is_empty() {
                range = "radians, or a pi multiple (`\"0.5pi\"`)".into();
            }
        } else if v.get("oneOf").is_some() || v.get("enum").is_some() {
            kind = "string".into();
        } else if types.iter().any(|t| t == "object") || v.get("properties").is_some() {
            let s = sub.clone().unwrap_or_default();
            kind = "table".into();
            nested.push((s, v.clone(), format!("[{path}]"), path.clone()));
        } else if types.iter().any(|t| t == "array") {
            let items = v.get("items").cloned().unwrap_or(Value::Null);
            match def_name(&items) {
                Some(s) if s == "Num" || s == "Angle" => kind = "array of numbers".into(),
                Some(s) => {
                    kind = "array of tables".into();
                    let it = resolve(root, &items).clone();
                    nested.push((s, it, format!("[[{path}]]"), path.clone()));
                }
                None => kind = "array".into(),
            }
        } else {
            let t: Vec<&String> = types.iter().filter(|t| *t != "null").collect();
            let mut k = t.first().map_or("value".to_string(), |s| s.to_string());
            if k == "value" {
                // An untagged choice (a number or a table, ...): the alternatives' types.
                if let Some(alts) = v.get("anyOf").and_then(Value::as_array) {
                    let names: Vec<String> = alts
                        .iter()
                        .flat_map(|a| types_of(resolve(root, a)))
                        .filter(|t| t != "null")
                        .collect();
                    if !names.is_empty() {
                        k = names.join(" or ");
                    }
                }
            }
            kind = k;
        }
        if required.contains(&name.as_str()) {
            default = "required".into();
        } else if default.is_empty() {
            default = "-".into();
        }
        table.fields.push(FieldDoc {
            path,
            kind,
            unit,
            range,
            default,
            meaning,
        });
    }
    out.push(table);
    for (s, v, h, p) in nested {
        if !s.is_empty() {
            walk(root, &s, &v, &h, &p, out);
        }
    }
}

/// The tables of the format `kind` (`scene`, `robot`, `sweep`, `design`), the top level first.
pub fn tables(kind: &str) -> Option<Vec<TableDoc>> {
    let root = schema(kind)?;
    let mut out = Vec::new();
    let prefix = if kind == "robot" { "robot" } else { "" };
    let header = if kind == "robot" {
        "a robot file (or `[robot]`)"
    } else {
        "top level"
    };
    walk(&root, "(root)", &root, header, prefix, &mut out);
    Some(out)
}

fn cell(s: &str) -> String {
    if s.is_empty() {
        "-".into()
    } else {
        s.replace('|', "\\|")
    }
}

/// The reference as Markdown: per format, one table per TOML table.
pub fn markdown() -> String {
    let mut o = String::new();
    for (kind, title) in [
        ("scene", "Scene files"),
        ("robot", "Robot files"),
        ("sweep", "Sweep files"),
        ("design", "Design study files"),
    ] {
        o.push_str(&format!("### {title}\n\n"));
        for t in tables(kind).unwrap_or_default() {
            if kind == "robot" && t.header != "a robot file (or `[robot]`)" {
                // The robot's nested tables are the scene's [robot.joint] and [robot.drive].
                continue;
            }
            if kind == "design" && t.header.contains("robot") {
                // A study's [robot] is a scene's (above).
                continue;
            }
            o.push_str(&format!("#### {}\n\n", t.header));
            o.push_str("| field | type | unit | range | default | meaning |\n|---|---|---|---|---|---|\n");
            for f in &t.fields {
                let name = f.path.rsplit('.').next().unwrap_or(&f.path);
                o.push_str(&format!(
                    "| `{}` | {} | {} | {} | {} | {} |\n",
                    name,
                    f.kind,
                    cell(&f.unit),
                    cell(&f.range),
                    cell(&f.default),
                    cell(&f.meaning)
                ));
            }
            o.push('\n');
        }
    }
    o
}
