//! Reading a scene: the file's text, `--set path=value` overrides applied to it, and the
//! [`Source`] kept beside the parsed [`SceneSpec`] so that errors name the file, line and
//! column of a field, or the `--set` that set it. Syntax, unknown keys and types are
//! reported here; ranges and geometry in [`crate::model`].

use std::path::{Path, PathBuf};

use crate::error::InputError;
use crate::spec::scene::SceneSpec;

/// Where a scene came from: its path, its text and the overrides applied to it, so that
/// errors can name the file, line and column of a field (or the `--set` that set it).
#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    /// Path of the scene file as given.
    pub path: PathBuf,
    /// The file's text.
    pub text: String,
    /// `--set` overrides, as `(path, value)` in the order given.
    pub overrides: Vec<(String, String)>,
}

/// A location in a scene: where a field was written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    /// In the file, at 1-based line and column.
    File {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
    },
    /// Set on the command line by `--set path=value`.
    Override(String),
    /// Not written anywhere: a default or a preset value.
    Default,
}

impl Source {
    /// A source for text that did not come from a file (tests, generated scenes).
    pub fn inline(name: &str, text: &str) -> Self {
        Self {
            path: PathBuf::from(name),
            text: text.to_owned(),
            overrides: Vec::new(),
        }
    }

    /// The source of a scene built in code: a name for error messages (and the default
    /// scene name, its stem), no text, and the `--set` overrides applied to it.
    pub fn generated(name: &str, overrides: &[String]) -> Result<Self, InputError> {
        Ok(Self {
            path: PathBuf::from(name),
            text: String::new(),
            overrides: parse_overrides(overrides)?,
        })
    }

    /// Where the field at dotted `path` (e.g. `control.phase[1].beta`) was written.
    /// Looks for the longest written prefix, so a missing field points at its table.
    pub fn origin(&self, path: &str) -> Origin {
        if let Some((p, v)) = self.overrides.iter().rev().find(|(p, _)| path_covers(p, path)) {
            return Origin::Override(format!("{p}={v}"));
        }
        let Ok(root) = toml::de::DeTable::parse(&self.text) else {
            return Origin::Default;
        };
        let segments = split_path(path);
        let mut span: Option<std::ops::Range<usize>> = None;
        let mut table = root.get_ref();
        let mut value: Option<&toml::de::DeValue<'_>> = None;
        for (key, index) in &segments {
            let current = match value {
                None => Some(table),
                Some(toml::de::DeValue::Table(t)) => Some(t),
                _ => None,
            };
            let Some(t) = current else { break };
            let Some((k, v)) = t.get_key_value(key.as_str()) else {
                break;
            };
            span = Some(k.span());
            table = t;
            let mut v = v;
            if let Some(i) = index {
                match v.get_ref() {
                    toml::de::DeValue::Array(items) if *i < items.len() => {
                        v = &items[*i];
                        span = Some(v.span());
                    }
                    _ => break,
                }
            }
            value = Some(v.get_ref());
        }
        match span {
            Some(s) => {
                let (line, col) = line_col(&self.text, s.start);
                Origin::File { line, col }
            }
            None => Origin::Default,
        }
    }

    /// `file:line:col` (or `file (--set ..)`) for messages.
    pub fn locate(&self, path: &str) -> String {
        match self.origin(path) {
            Origin::File { line, col } => format!("{}:{line}:{col}", self.path.display()),
            Origin::Override(o) => format!("{} (--set {o})", self.path.display()),
            Origin::Default => self.path.display().to_string(),
        }
    }
}

fn path_covers(set_path: &str, field: &str) -> bool {
    field == set_path
        || field
            .strip_prefix(set_path)
            .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
}

/// Splits `a.b[2].c` into `[("a", None), ("b", Some(2)), ("c", None)]`.
fn split_path(path: &str) -> Vec<(String, Option<usize>)> {
    path.split('.')
        .map(|seg| match seg.split_once('[') {
            Some((k, rest)) => (k.to_owned(), rest.trim_end_matches(']').parse().ok()),
            None => (seg.to_owned(), None),
        })
        .collect()
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The largest input file ameoba reads (scene, robot, corridor, calibration, sweep,
/// golden trajectory, CSV, sweep journal): 64 MiB.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// Reads an input file as text: it must be a regular file (a FIFO, a device such as
/// `/dev/zero` or a directory is refused before it is opened, so nothing blocks or reads
/// without end) of at most [`MAX_INPUT_BYTES`].
pub fn read_input(path: &Path) -> std::io::Result<String> {
    use std::io::{Error, ErrorKind, Read};
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a FIFO, socket or device)"
        };
        return Err(Error::new(
            ErrorKind::InvalidInput,
            format!("{what}; input files must be regular files"),
        ));
    }
    let too_big = || {
        Error::new(
            ErrorKind::InvalidData,
            format!("larger than the {} MiB limit for input files", MAX_INPUT_BYTES >> 20),
        )
    };
    if meta.len() > MAX_INPUT_BYTES {
        return Err(too_big());
    }
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(MAX_INPUT_BYTES + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_big());
    }
    Ok(text)
}

/// Reads and parses a scene file, then applies `--set` overrides (`path=value`).
pub fn load(path: &Path, overrides: &[String]) -> Result<(SceneSpec, Source), InputError> {
    let text = read_input(path).map_err(|e| InputError::Io {
        path: path.to_owned(),
        message: format!("cannot read scene file: {e}"),
    })?;
    let source = Source {
        path: path.to_owned(),
        text,
        overrides: parse_overrides(overrides)?,
    };
    let spec = parse(&source)?;
    Ok((spec, source))
}

/// Splits `--set` arguments `path=value` into `(path, value)` pairs.
pub fn parse_overrides(overrides: &[String]) -> Result<Vec<(String, String)>, InputError> {
    let mut out = Vec::with_capacity(overrides.len());
    for o in overrides {
        let (p, v) = o.split_once('=').ok_or_else(|| InputError::Cli {
            flag: "--set".into(),
            message: format!("`{o}` is not of the form path=value (e.g. control.beta=0.5pi)"),
        })?;
        let p = p.trim();
        if p.is_empty() || split_path(p).iter().any(|(k, _)| k.is_empty()) {
            return Err(InputError::Cli {
                flag: "--set".into(),
                message: format!("`{o}`: `{p}` is not a dotted field path"),
            });
        }
        out.push((p.to_owned(), v.trim().to_owned()));
    }
    Ok(out)
}

/// Parses the source's text and applies its overrides.
pub fn parse(source: &Source) -> Result<SceneSpec, InputError> {
    let spec: SceneSpec = toml::from_str(&source.text).map_err(|e| toml_error(source, &e))?;
    if source.overrides.is_empty() {
        return Ok(spec);
    }
    let mut table: toml::Table = toml::from_str(&source.text).map_err(|e| toml_error(source, &e))?;
    apply_to_table(&mut table, source)
}

/// Sets each of `source`'s overrides in `table`, then reads the table as a scene.
fn apply_to_table(table: &mut toml::Table, source: &Source) -> Result<SceneSpec, InputError> {
    for (p, v) in &source.overrides {
        set_path(table, p, parse_value(v)).map_err(|message| InputError::Cli {
            flag: "--set".into(),
            message: format!("`{p}={v}`: {message}"),
        })?;
    }
    toml::Value::Table(std::mem::take(table))
        .try_into()
        .map_err(|e: toml::de::Error| InputError::Cli {
            flag: "--set".into(),
            message: format!(
                "{}: after applying {}: {}",
                source.path.display(),
                source
                    .overrides
                    .iter()
                    .map(|(p, v)| format!("{p}={v}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                e.message()
            ),
        })
}

/// A scene built in code with `source`'s `--set` overrides applied, as [`parse`] applies
/// them to a file's text: through the same TOML table, so the same paths and values work
/// and fail the same way.
pub fn apply_overrides(spec: &SceneSpec, source: &Source) -> Result<SceneSpec, InputError> {
    if source.overrides.is_empty() {
        return Ok(spec.clone());
    }
    let mut table = toml::Table::try_from(spec).map_err(|e| InputError::Cli {
        flag: "--set".into(),
        message: format!("{}: {e}", source.path.display()),
    })?;
    apply_to_table(&mut table, source)
}

/// A scene as TOML text, for a person to read and run (`optimize --write-scene`): the
/// typed value serialised, so that what is written is what was simulated (angles in
/// radians, unset fields left out).
pub fn to_toml(spec: &SceneSpec) -> Result<String, String> {
    toml::to_string(spec).map_err(|e| e.to_string())
}

/// A robot table as a robot file's TOML text (`robot.file` or `--robot FILE` loads it).
pub fn robot_to_toml(robot: &crate::spec::scene::RobotSpec) -> Result<String, String> {
    toml::to_string(robot).map_err(|e| e.to_string())
}

/// A `--set` value: TOML if it parses as a TOML value (`0.3`, `true`, `"x"`, `[1, 2]`),
/// otherwise the bare text as a string (`prototype`, `0.5pi`).
fn parse_value(text: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(text.to_owned())),
        Err(_) => toml::Value::String(text.to_owned()),
    }
}

fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let segments = split_path(path);
    let mut current = table;
    for (n, (key, index)) in segments.iter().enumerate() {
        let last = n + 1 == segments.len();
        match index {
            None if last => {
                current.insert(key.clone(), value);
                return Ok(());
            }
            None => {
                let entry = current
                    .entry(key.clone())
                    .or_insert_with(|| toml::Value::Table(Default::default()));
                current = entry.as_table_mut().ok_or_else(|| format!("`{key}` is not a table"))?;
            }
            Some(i) => {
                let arr = current
                    .get_mut(key)
                    .and_then(|v| v.as_array_mut())
                    .ok_or_else(|| format!("`{key}` is not an array in the scene"))?;
                let len = arr.len();
                let item = arr
                    .get_mut(*i)
                    .ok_or_else(|| format!("`{key}[{i}]` does not exist ({len} entries)"))?;
                if last {
                    *item = value;
                    return Ok(());
                }
                current = item
                    .as_table_mut()
                    .ok_or_else(|| format!("`{key}[{i}]` is not a table"))?;
            }
        }
    }
    Ok(())
}

fn toml_error(source: &Source, e: &toml::de::Error) -> InputError {
    syntax_error(&source.path, &source.text, e)
}

/// A TOML parse error of the file `path` (text `text`) as the error a person reads: its
/// line and column, and the field the error sits in when the message does not name it.
pub fn syntax_error(path: &Path, text: &str, e: &toml::de::Error) -> InputError {
    let (line, col) = e.span().map_or((0, 0), |s| line_col(text, s.start));
    let message = e.message().trim().to_owned();
    let message = match e.span().and_then(|s| field_at(text, s.start)) {
        Some(field) if !message.contains(&format!("`{field}`")) => {
            format!("field `{field}`: {message}")
        }
        _ => message,
    };
    InputError::Syntax {
        path: path.to_owned(),
        line,
        col,
        message,
    }
}

/// Dotted path of the innermost key whose value spans byte `offset` of `text`.
pub fn field_at(text: &str, offset: usize) -> Option<String> {
    fn contains(span: &std::ops::Range<usize>, offset: usize) -> bool {
        span.start <= offset && offset < span.end.max(span.start + 1)
    }
    fn walk(t: &toml::de::DeTable<'_>, offset: usize, prefix: &str, best: &mut Option<String>) {
        for (k, v) in t.iter() {
            let path = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            match v.get_ref() {
                toml::de::DeValue::Table(sub) => walk(sub, offset, &path, best),
                toml::de::DeValue::Array(items) => {
                    for (i, item) in items.iter().enumerate() {
                        let ipath = format!("{path}[{i}]");
                        if contains(&item.span(), offset) {
                            *best = Some(ipath.clone());
                        }
                        if let toml::de::DeValue::Table(sub) = item.get_ref() {
                            walk(sub, offset, &ipath, best);
                        }
                    }
                }
                _ if contains(&v.span(), offset) => *best = Some(path),
                _ => {}
            }
        }
    }
    let root = toml::de::DeTable::parse(text).ok()?;
    let mut best = None;
    walk(root.get_ref(), offset, "", &mut best);
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::angle::Angle;

    const TEXT: &str = "name = \"t\"\n[robot]\npreset = \"prototype\"\n\n[control]\ntype = \"schedule\"\n[[control.phase]]\nduration_s = 1\n[[control.phase]]\nduration_s = 2\nbeta = \"pi/2\"\n";

    #[test]
    fn origin_points_at_key() {
        let s = Source::inline("t.toml", TEXT);
        assert_eq!(s.origin("robot.preset"), Origin::File { line: 3, col: 1 });
        assert_eq!(s.origin("control.phase[1].beta"), Origin::File { line: 11, col: 1 });
        // A missing field points at the closest written parent.
        assert_eq!(s.origin("control.phase[1].v1t_m_s"), Origin::File { line: 9, col: 1 });
        assert_eq!(s.origin("sim.dt_s"), Origin::Default);
    }

    #[test]
    fn overrides_apply_and_are_located() {
        let mut s = Source::inline("t.toml", TEXT);
        s.overrides.push(("control.phase[0].beta".into(), "0.5pi".into()));
        s.overrides.push(("sim.dt_s".into(), "0.002".into()));
        let spec = parse(&s).unwrap();
        assert_eq!(spec.control.phase[0].beta, Some(Angle::from_pi(0.5)));
        assert_eq!(spec.sim.dt_s, Some(0.002));
        assert_eq!(s.origin("sim.dt_s"), Origin::Override("sim.dt_s=0.002".into()));
    }

    #[test]
    fn unknown_key_is_located() {
        let s = Source::inline(
            "t.toml",
            "[robot]\npreset = \"prototype\"\nmass = 3\n[control]\ntype=\"constant\"\n",
        );
        match parse(&s) {
            Err(InputError::Syntax { line, message, .. }) => {
                assert_eq!(line, 3);
                assert!(message.contains("mass"), "{message}");
            }
            other => panic!("expected a syntax error, got {other:?}"),
        }
    }
}
