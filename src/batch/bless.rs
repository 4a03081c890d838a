//! `ameoba check --bless`: after an intended change to the physics, set each scene's
//! `[expect]` entries to what its run measured, in place, keeping the file's formatting
//! and comments (toml_edit), and say what changed as a diff.
//!
//! - A value entry (`radius_m = { value = .., rel_tol = .. }` and the like) gets the
//!   measured value at 6 significant digits; its tolerances are kept.
//! - `collision` and `first_contact` are set to what happened (`first_contact` is removed
//!   when nothing touched a wall).
//! - Bounds (`max_identity_residual`, `min_clearance_m = { min, max }`) are tolerances:
//!   kept when met; when not, the violated end moves to the measured value.
//!
//! With `only_failing`, entries that passed are left alone. A design value (`fixed =
//! true`: a radius from the independent solver, a heading the corridor's geometry fixes)
//! is never rewritten: blessing it would turn a check against something independent into
//! a snapshot of the code. When one fails it is reported, and the re-run after blessing
//! still fails on it.

use std::path::Path;

use toml_edit::{DocumentMut, Item, Value};

use crate::batch::check::{Case, Status};
use crate::error::InputError;
use crate::model::Quantity;

/// What blessing one scene changed.
#[derive(Clone, Debug, PartialEq)]
pub struct Blessed {
    /// The scene file.
    pub path: String,
    /// The entries changed (`expect.radius_m: 0.56 -> 0.565341`).
    pub changes: Vec<String>,
    /// A line diff of the file (`-` old, `+` new); empty when nothing was rewritten.
    pub diff: String,
    /// The design values (`fixed = true`) that failed and were left as they are.
    pub held: Vec<String>,
}

/// `v` rounded to 6 significant digits.
pub fn six_digits(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.5e}").parse().unwrap_or(v)
}

/// Replaces an entry's value, keeping the comments and spacing around it.
fn replace(item: &mut Item, v: impl Into<Value>) {
    let decor = item.as_value().map(|x| x.decor().clone());
    *item = Item::Value(v.into());
    if let (Some(d), Some(x)) = (decor, item.as_value_mut()) {
        *x.decor_mut() = d;
    }
}

/// Sets `key` of an entry that is an inline table or a table; false when it has none.
fn set_in(item: &mut Item, key: &str, v: f64) -> bool {
    match item {
        Item::Value(Value::InlineTable(t)) => match t.get_mut(key) {
            Some(x) => {
                let decor = x.decor().clone();
                *x = Value::from(v);
                *x.decor_mut() = decor;
                true
            }
            None => false,
        },
        Item::Table(t) => match t.get_mut(key) {
            Some(x) => {
                replace(x, v);
                true
            }
            None => false,
        },
        _ => false,
    }
}

fn get_in(item: &Item, key: &str) -> Option<f64> {
    let v = match item {
        Item::Value(Value::InlineTable(t)) => t.get(key)?.clone(),
        Item::Table(t) => t.get(key)?.as_value()?.clone(),
        _ => return None,
    };
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Blesses one scene's `[expect]` from its case; `None` when nothing changes and no design
/// value failed.
pub fn bless(path: &Path, case: &Case, only_failing: bool) -> Result<Option<Blessed>, InputError> {
    if matches!(case.status, Status::BadInput | Status::Skipped) {
        return Ok(None);
    }
    let text = crate::spec::source::read_input(path).map_err(|e| InputError::Io {
        path: path.to_owned(),
        message: format!("cannot read scene file: {e}"),
    })?;
    let mut doc: DocumentMut = text.parse().map_err(|e: toml_edit::TomlError| InputError::Io {
        path: path.to_owned(),
        message: format!("cannot parse for --bless: {}", e.message()),
    })?;
    let Some(expect) = doc.get_mut("expect").and_then(Item::as_table_like_mut) else {
        return Ok(None);
    };
    let mut changes = Vec::new();
    let mut held = Vec::new();
    for judged in &case.expectations {
        let r = &judged.result;
        if r.fixed {
            if !r.ok {
                held.push(format!(
                    "{} (a design value, fixed = true: not rewritten)",
                    r.describe()
                ));
            }
            continue;
        }
        if only_failing && r.ok {
            continue;
        }
        let key = r.field();
        match r.quantity {
            Quantity::Collisions => {
                let happened = r.measured_value.is_some_and(|n| n > 0.0);
                let was = expect.get(key).and_then(Item::as_bool);
                if was != Some(happened) {
                    if let Some(item) = expect.get_mut(key) {
                        replace(item, happened);
                    }
                    changes.push(format!(
                        "expect.collision: {} -> {happened}",
                        was.map_or("-".into(), |b| b.to_string())
                    ));
                }
            }
            Quantity::FirstContact => {
                let was = expect.get(key).and_then(Item::as_str).map(str::to_owned);
                match r.measured.as_deref() {
                    Some(body) if body != "no contact" => {
                        if was.as_deref() != Some(body) {
                            if let Some(item) = expect.get_mut(key) {
                                replace(item, body);
                            }
                            changes.push(format!("expect.first_contact: {} -> {body}", was.unwrap_or_default()));
                        }
                    }
                    _ => {
                        expect.remove(key);
                        changes.push(format!(
                            "expect.first_contact: {} -> removed (nothing touched a wall)",
                            was.unwrap_or_default()
                        ));
                    }
                }
            }
            Quantity::Trajectory => {
                let n = rewrite_golden(path)?;
                changes.push(format!(
                    "expect.trajectory: the golden file rewritten from this run ({n} rows, its times kept)"
                ));
            }
            Quantity::IdentityResidual => {
                if let (false, Some(m)) = (r.ok, r.measured_value) {
                    let new = six_digits(m * 1.000001);
                    if let Some(item) = expect.get_mut(key) {
                        let was = item.as_float().unwrap_or(f64::NAN);
                        replace(item, new);
                        changes.push(format!(
                            "expect.{key}: {was} -> {new} (a bound: moved to the measured value)"
                        ));
                    }
                }
            }
            Quantity::MinClearanceM => {
                if let (false, Some(m), Some(item)) = (r.ok, r.measured_value, expect.get_mut(key)) {
                    let m = six_digits(m);
                    for (end, violated) in [
                        ("min", get_in(item, "min").is_some_and(|lo| m < lo)),
                        ("max", get_in(item, "max").is_some_and(|hi| m > hi)),
                    ] {
                        if violated {
                            let was = get_in(item, end).unwrap_or(f64::NAN);
                            set_in(item, end, m);
                            changes.push(format!(
                                "expect.min_clearance_m.{end}: {was} -> {m} (a bound: moved to the measured value)"
                            ));
                        }
                    }
                }
            }
            Quantity::RadiusM
            | Quantity::OmegaRadS
            | Quantity::SpeedMS
            | Quantity::FinalXM
            | Quantity::FinalYM
            | Quantity::FinalHeadingRad
            | Quantity::HeadingChangeRad
            | Quantity::ElectricalJ => {
                let (Some(m), Some(item)) = (r.measured_value, expect.get_mut(key)) else {
                    continue;
                };
                let new = six_digits(m);
                let was = get_in(item, "value");
                if was != Some(new) && set_in(item, "value", new) {
                    changes.push(format!(
                        "expect.{key}.value: {} -> {new}",
                        was.map_or("-".into(), |w| w.to_string())
                    ));
                }
            }
        }
    }
    if changes.is_empty() {
        return Ok((!held.is_empty()).then(|| Blessed {
            path: path.display().to_string(),
            changes,
            diff: String::new(),
            held,
        }));
    }
    let new_text = doc.to_string();
    crate::output::files::write_atomic(path, |w| std::io::Write::write_all(w, new_text.as_bytes()))?;
    Ok(Some(Blessed {
        path: path.display().to_string(),
        changes,
        diff: line_diff(&text, &new_text),
        held,
    }))
}

/// Rewrites the golden trajectory of the scene at `path` from a fresh run (runs are
/// deterministic) at the golden's own times, for the bodies it has; returns its rows.
fn rewrite_golden(path: &Path) -> Result<usize, InputError> {
    use std::fmt::Write;
    let model = crate::model::load(path, &[])?;
    let Some(golden) = model.expect.iter().find_map(|e| match &e.criterion {
        crate::model::Criterion::Golden(g) => Some((**g).clone()),
        _ => None,
    }) else {
        return Ok(0);
    };
    let o = crate::run::run_model(model);
    let names = crate::data::robot::BODY_NAMES;
    let mut csv = String::from("time_s");
    for (b, _) in &golden.bodies {
        let _ = write!(csv, ",{0}_x_m,{0}_y_m,{0}_theta_rad", names[*b]);
    }
    csv.push('\n');
    let mut rows = 0;
    for &t in &golden.times_s {
        let poses: Option<Vec<[f64; 3]>> = golden
            .bodies
            .iter()
            .map(|(b, _)| crate::measure::golden::pose_at(&o.run.samples, *b, t))
            .collect();
        // Times the run no longer reaches are dropped: the golden is what the run does.
        let Some(poses) = poses else { continue };
        let _ = write!(csv, "{t}");
        for p in poses {
            let _ = write!(csv, ",{},{},{}", p[0], p[1], p[2]);
        }
        csv.push('\n');
        rows += 1;
    }
    crate::output::files::write_atomic(&golden.path, |w| std::io::Write::write_all(w, csv.as_bytes()))?;
    Ok(rows)
}

/// A minimal line diff: the lines only in `old` as `-`, only in `new` as `+`, in order
/// (longest common subsequence; scene files are small).
pub fn line_diff(old: &str, new: &str) -> String {
    let a: Vec<&str> = old.lines().collect();
    let b: Vec<&str> = new.lines().collect();
    let (n, m) = (a.len(), b.len());
    let mut lcs = vec![vec![0u32; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    let (mut i, mut j) = (0, 0);
    let mut out = String::new();
    while i < n || j < m {
        if i < n && j < m && a[i] == b[j] {
            i += 1;
            j += 1;
        } else if i < n && (j == m || lcs[i + 1][j] >= lcs[i][j + 1]) {
            out.push_str(&format!("-{}\n", a[i]));
            i += 1;
        } else {
            out.push_str(&format!("+{}\n", b[j]));
            j += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_significant_digits() {
        assert_eq!(six_digits(0.30886912345), 0.308869);
        assert_eq!(six_digits(1234567.89), 1234570.0);
        assert_eq!(six_digits(-2.4070004e-3), -0.002407);
        assert_eq!(six_digits(0.0), 0.0);
    }

    #[test]
    fn the_diff_shows_changed_lines_only() {
        let d = line_diff("a\nb = 1\nc\n", "a\nb = 2\nc\n");
        assert_eq!(d, "-b = 1\n+b = 2\n");
        assert_eq!(line_diff("x\n", "x\n"), "");
    }
}
