//! A map's YAML read as yaml-cpp reads it for the map_servers, checked into a
//! [`MapMeta`].

use std::path::Path;

use yaml_rust2::{Yaml, YamlLoader};

use super::{MapMeta, Mode, field_err};
use crate::error::InputError;

/// The keys of the map_server format; any other key is ignored with a warning, as both
/// map_servers ignore it.
pub const KEYS: [&str; 7] = [
    "image",
    "resolution",
    "origin",
    "negate",
    "occupied_thresh",
    "free_thresh",
    "mode",
];

/// A scalar's text as yaml-cpp hands it to `as<T>()`: quoted or not, a number's digits as
/// written; `None` for a list, a mapping or null.
fn scalar_text(v: &Yaml) -> Option<String> {
    match v {
        Yaml::Real(s) | Yaml::String(s) => Some(s.clone()),
        Yaml::Integer(i) => Some(i.to_string()),
        Yaml::Boolean(b) => Some(b.to_string()),
        _ => None,
    }
}

/// A number as yaml-cpp's `as<double>()` reads it: an integer, a real, or either quoted;
/// YAML's `.inf` and `.nan` included (they are refused by the range checks after).
fn number_of(v: &Yaml) -> Option<f64> {
    if let Yaml::Integer(i) = v {
        return Some(*i as f64);
    }
    let t = scalar_text(v)?;
    let t = t.trim();
    match t {
        ".inf" | ".Inf" | ".INF" | "+.inf" | "+.Inf" | "+.INF" => Some(f64::INFINITY),
        "-.inf" | "-.Inf" | "-.INF" => Some(f64::NEG_INFINITY),
        ".nan" | ".NaN" | ".NAN" => Some(f64::NAN),
        _ => t.parse::<f64>().ok(),
    }
}

/// What a YAML value is, for a message.
fn kind_of(v: &Yaml) -> &'static str {
    match v {
        Yaml::Array(_) => "a list",
        Yaml::Hash(_) => "a mapping",
        Yaml::Null => "empty",
        Yaml::Alias(_) => "an alias",
        Yaml::BadValue => "not a value",
        _ => "a single value",
    }
}

/// The 1-based line where `key:` starts a line of `text`, if it does (a key in a flow
/// mapping has none).
fn line_of_key(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            let t = l.trim_start().trim_start_matches(['"', '\'']);
            t.strip_prefix(key)
                .is_some_and(|r| r.trim_start_matches(['"', '\'']).trim_start().starts_with(':'))
        })
        .map(|k| k + 1)
}

/// Reads and checks a map's YAML (not its image) as the map_servers do: the file is YAML
/// (yaml-cpp there, yaml-rust2 here), its first document a mapping; `image`,
/// `resolution`, `origin`, `negate`, `occupied_thresh` and `free_thresh` are required,
/// `mode` optional; values may be quoted; `negate` is 0, 1, true or false; other keys
/// are ignored and listed in [`MapMeta::ignored`].
pub fn read_meta(path: &Path) -> Result<MapMeta, InputError> {
    let text = crate::spec::source::read_input(path).map_err(|e| InputError::Io {
        path: path.to_owned(),
        message: format!("cannot read the map: {e}"),
    })?;
    parse_meta(path, &text)
}

/// [`read_meta`] of the YAML `text` read from `path`.
pub fn parse_meta(path: &Path, text: &str) -> Result<MapMeta, InputError> {
    let docs = YamlLoader::load_from_str(text).map_err(|e| InputError::Syntax {
        path: path.to_owned(),
        line: e.marker().line(),
        col: e.marker().col() + 1,
        message: format!("not valid YAML: {}", e.info()),
    })?;
    let doc = docs.into_iter().next().unwrap_or(Yaml::Null);
    let Yaml::Hash(hash) = doc else {
        return Err(InputError::Io {
            path: path.to_owned(),
            message: format!(
                "a map's YAML must be a mapping of {}, found {}",
                KEYS.join(", "),
                kind_of(&doc)
            ),
        });
    };
    let mut ignored = Vec::new();
    let mut values: Vec<(&str, &Yaml)> = Vec::new();
    for (k, v) in &hash {
        let key = scalar_text(k).unwrap_or_else(|| format!("({})", kind_of(k)));
        match KEYS.iter().find(|known| **known == key) {
            Some(known) => values.push((known, v)),
            None => ignored.push(match line_of_key(text, &key) {
                Some(line) => format!("unknown key `{key}` (line {line}) ignored, as map_server ignores it"),
                None => format!("unknown key `{key}` ignored, as map_server ignores it"),
            }),
        }
    }
    let get = |key: &str| values.iter().find(|(k, _)| *k == key).map(|(_, v)| *v);
    let need =
        |key: &str| get(key).ok_or_else(|| field_err(path, key, "missing: the map_server format requires it".into()));
    let number = |key: &str| -> Result<f64, InputError> {
        let v = need(key)?;
        number_of(v).ok_or_else(|| {
            field_err(
                path,
                key,
                match scalar_text(v) {
                    Some(t) => format!("`{t}` is not a number"),
                    None => format!("expected a number, found {}", kind_of(v)),
                },
            )
        })
    };
    let image = need("image")?;
    let image = scalar_text(image)
        .ok_or_else(|| field_err(path, "image", format!("expected a file name, found {}", kind_of(image))))?;
    if image.trim().is_empty() {
        return Err(field_err(path, "image", "empty: name the map's image file".into()));
    }
    let image = path.parent().unwrap_or(Path::new("")).join(image);
    let resolution_m = number("resolution")?;
    if !(resolution_m.is_finite() && resolution_m > 0.0 && resolution_m <= 10.0) {
        return Err(field_err(
            path,
            "resolution",
            format!("{resolution_m} m per cell: allowed (0, 10]"),
        ));
    }
    let origin = need("origin")?;
    let shown = |v: &Yaml| scalar_text(v).unwrap_or_else(|| kind_of(v).into());
    let parts: Vec<f64> = match origin {
        Yaml::Array(items) => items
            .iter()
            .map(|v| {
                number_of(v).ok_or_else(|| {
                    field_err(
                        path,
                        "origin",
                        format!("`{}` is not a number: expected [x, y, yaw]", shown(v)),
                    )
                })
            })
            .collect::<Result<_, _>>()?,
        v => {
            return Err(field_err(
                path,
                "origin",
                format!(
                    "expected a list [x, y, yaw], found {}",
                    match scalar_text(v) {
                        Some(t) => format!("`{t}`"),
                        None => kind_of(v).into(),
                    }
                ),
            ));
        }
    };
    if parts.len() != 3 {
        return Err(field_err(
            path,
            "origin",
            format!("{} numbers: expected three, [x, y, yaw]", parts.len()),
        ));
    }
    if parts.iter().any(|v| !v.is_finite()) {
        return Err(field_err(
            path,
            "origin",
            format!(
                "[{}, {}, {}]: expected three finite numbers [x, y, yaw]",
                parts[0], parts[1], parts[2]
            ),
        ));
    }
    let negate = need("negate")?;
    let negate = match scalar_text(negate).as_deref().map(str::trim) {
        Some("0" | "false" | "False" | "FALSE" | "no" | "No" | "NO" | "off" | "Off" | "OFF") => false,
        Some("1" | "true" | "True" | "TRUE" | "yes" | "Yes" | "YES" | "on" | "On" | "ON") => true,
        Some(o) => return Err(field_err(path, "negate", format!("`{o}`: allowed 0, 1, true or false"))),
        None => {
            return Err(field_err(
                path,
                "negate",
                format!("expected 0, 1, true or false, found {}", kind_of(negate)),
            ));
        }
    };
    let occupied_thresh = number("occupied_thresh")?;
    let free_thresh = number("free_thresh")?;
    for (key, v) in [("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)] {
        if !(0.0..=1.0).contains(&v) {
            return Err(field_err(path, key, format!("{v}: allowed [0, 1]")));
        }
    }
    if free_thresh >= occupied_thresh {
        return Err(field_err(
            path,
            "free_thresh",
            format!("{free_thresh}: must be below occupied_thresh ({occupied_thresh})"),
        ));
    }
    let mode = match get("mode") {
        None => Mode::Trinary,
        Some(v) => match scalar_text(v).as_deref().map(str::trim) {
            Some("trinary") => Mode::Trinary,
            Some("scale") => Mode::Scale,
            Some("raw") => Mode::Raw,
            Some(o) => return Err(field_err(path, "mode", format!("`{o}`: allowed trinary, scale, raw"))),
            None => {
                return Err(field_err(
                    path,
                    "mode",
                    format!("expected trinary, scale or raw, found {}", kind_of(v)),
                ));
            }
        },
    };
    Ok(MapMeta {
        image,
        resolution_m,
        origin: [parts[0], parts[1], parts[2]],
        negate,
        occupied_thresh,
        free_thresh,
        mode,
        ignored,
    })
}
