//! A golden trajectory: the poses an `[expect] trajectory` entry pins a run to, at the
//! golden file's own times. The file is a trajectory CSV as `ameoba run --out` writes it
//! (`time_s`, then `<body>_x_m`, `<body>_y_m`, `<body>_theta_rad` per body; other columns
//! are ignored; at least one body's three columns).

use std::path::PathBuf;

use crate::data::robot::BODY_NAMES;

/// A parsed golden trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct Golden {
    /// The file, as the scene names it resolved against the scene's directory.
    pub path: PathBuf,
    /// Sample times, strictly increasing (s).
    pub times_s: Vec<f64>,
    /// Per body present in the file: its index (module 1, module 2, link) and its pose
    /// `[x_m, y_m, theta_rad]` at each time.
    pub bodies: Vec<(usize, Vec<[f64; 3]>)>,
    /// Allowed position deviation (m).
    pub tol_m: f64,
    /// Allowed heading deviation (rad).
    pub tol_rad: f64,
}

impl Golden {
    /// Parses golden CSV text. Errors say which line and column.
    pub fn parse(path: PathBuf, text: &str, tol_m: f64, tol_rad: f64) -> Result<Golden, String> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
        let header: Vec<&str> = lines
            .next()
            .ok_or("empty file: expected a header line")?
            .split(',')
            .collect();
        if header.first().map(|h| h.trim()) != Some("time_s") {
            return Err("the first column must be `time_s`".into());
        }
        let col = |name: &str| header.iter().position(|h| h.trim() == name);
        let mut columns = Vec::new();
        for (b, name) in BODY_NAMES.iter().enumerate() {
            let c: Vec<Option<usize>> = ["x_m", "y_m", "theta_rad"]
                .iter()
                .map(|f| col(&format!("{name}_{f}")))
                .collect();
            match (c[0], c[1], c[2]) {
                (Some(x), Some(y), Some(t)) => columns.push((b, [x, y, t])),
                (None, None, None) => {}
                _ => {
                    return Err(format!(
                        "body `{name}` needs all of {name}_x_m, {name}_y_m, {name}_theta_rad"
                    ));
                }
            }
        }
        if columns.is_empty() {
            return Err("no body's pose columns (e.g. link_x_m, link_y_m, link_theta_rad)".into());
        }
        let mut times_s = Vec::new();
        let mut bodies: Vec<(usize, Vec<[f64; 3]>)> = columns.iter().map(|(b, _)| (*b, Vec::new())).collect();
        for (k, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            let num = |c: usize| -> Result<f64, String> {
                let s = cells
                    .get(c)
                    .ok_or_else(|| format!("data row {}: missing column {}", k + 1, header[c].trim()))?;
                s.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                    format!(
                        "data row {}, column {}: `{s}` is not a finite number",
                        k + 1,
                        header[c].trim()
                    )
                })
            };
            let t = num(0)?;
            if times_s.last().is_some_and(|&p: &f64| t <= p) {
                return Err(format!("data row {}: time_s = {t} does not increase", k + 1));
            }
            times_s.push(t);
            for ((_, cols), (_, poses)) in columns.iter().zip(bodies.iter_mut()) {
                poses.push([num(cols[0])?, num(cols[1])?, num(cols[2])?]);
            }
        }
        if times_s.is_empty() {
            return Err("no data rows".into());
        }
        Ok(Golden {
            path,
            times_s,
            bodies,
            tol_m,
            tol_rad,
        })
    }
}
