//! Measured steady turns, the input of `ameoba calibrate --measured`: a CSV file with a
//! header naming its columns, `beta` (radians or a pi multiple, `0.5pi`) and `radius_m`
//! (the steady radius of the link centre), and optionally `v_t_m_s` (both belts) or
//! `v1t_m_s` and `v2t_m_s`. Lines starting with `#` and blank lines are skipped.

use std::path::Path;

use crate::error::InputError;

/// One measured steady turn.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredTurn {
    /// The configuration angle (rad).
    pub beta_rad: f64,
    /// Track 1's belt speed (m/s), if the file gives one.
    pub v1t_m_s: Option<f64>,
    /// Track 2's belt speed (m/s), if the file gives one.
    pub v2t_m_s: Option<f64>,
    /// The measured steady radius of the link centre (m).
    pub radius_m: f64,
    /// The line of the file it was read from (1-based).
    pub line: usize,
}

/// Reads a measured-turns CSV (`path` names it in errors).
pub fn parse(path: &Path, text: &str) -> Result<Vec<MeasuredTurn>, InputError> {
    let err = |line: usize, message: String| InputError::Syntax {
        path: path.to_owned(),
        line,
        col: 0,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((hline, header)) = lines.next() else {
        return Err(err(
            0,
            "no header: the columns are beta, radius_m and optionally v_t_m_s or v1t_m_s, v2t_m_s".into(),
        ));
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let allowed = ["beta", "radius_m", "v_t_m_s", "v1t_m_s", "v2t_m_s"];
    if let Some(bad) = names.iter().find(|n| !allowed.contains(n)) {
        return Err(err(
            hline,
            format!("unknown column `{bad}`: allowed {}", allowed.join(", ")),
        ));
    }
    let col = |name: &str| names.iter().position(|n| *n == name);
    let (Some(cb), Some(cr)) = (col("beta"), col("radius_m")) else {
        return Err(err(hline, "the header needs the columns `beta` and `radius_m`".into()));
    };
    let (cv, c1, c2) = (col("v_t_m_s"), col("v1t_m_s"), col("v2t_m_s"));
    if cv.is_some() && (c1.is_some() || c2.is_some()) || c1.is_some() != c2.is_some() {
        return Err(err(
            hline,
            "give `v_t_m_s`, or both `v1t_m_s` and `v2t_m_s`, or neither".into(),
        ));
    }
    let mut out = Vec::new();
    for (line, row) in lines {
        let cells: Vec<&str> = row.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            return Err(err(line, format!("{} values for {} columns", cells.len(), names.len())));
        }
        let number = |c: usize, range: (f64, f64), unit: &str| -> Result<f64, InputError> {
            let v: f64 = cells[c]
                .parse()
                .map_err(|_| err(line, format!("column `{}`: `{}` is not a number", names[c], cells[c])))?;
            if !(v.is_finite() && v > range.0 && v <= range.1) {
                return Err(err(
                    line,
                    format!("column `{}`: {v} {unit}: allowed ({}, {}]", names[c], range.0, range.1),
                ));
            }
            Ok(v)
        };
        let beta_rad =
            crate::spec::angle::parse_angle(cells[cb]).map_err(|e| err(line, format!("column `beta`: {e}")))?;
        if !(beta_rad > 0.0 && beta_rad < std::f64::consts::PI) {
            return Err(err(
                line,
                format!("column `beta`: {beta_rad} rad: allowed (0, pi), a V that turns"),
            ));
        }
        let radius_m = number(cr, (0.0, 1e3), "m")?;
        let (v1t_m_s, v2t_m_s) = match (cv, c1, c2) {
            (Some(c), _, _) => {
                let v = number(c, (0.0, 10.0), "m/s")?;
                (Some(v), Some(v))
            }
            (_, Some(a), Some(b)) => (
                Some(number(a, (0.0, 10.0), "m/s")?),
                Some(number(b, (0.0, 10.0), "m/s")?),
            ),
            _ => (None, None),
        };
        out.push(MeasuredTurn {
            beta_rad,
            v1t_m_s,
            v2t_m_s,
            radius_m,
            line,
        });
    }
    if out.is_empty() {
        return Err(err(hline, "no measured turn below the header".into()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_reads_to_its_turns_and_a_bad_one_names_its_line_and_column() {
        let p = Path::new("m.csv");
        let t = parse(p, "# prototype on carpet\nbeta,radius_m\n0.5pi,0.58\n2.0,0.70\n").unwrap();
        assert_eq!(t.len(), 2);
        assert!((t[0].beta_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-15 && t[0].line == 3);
        assert_eq!((t[1].radius_m, t[1].v1t_m_s), (0.70, None));
        let both = parse(p, "beta,v1t_m_s,v2t_m_s,radius_m\n0.6pi,1.0,0.8,0.5\n").unwrap();
        assert_eq!((both[0].v1t_m_s, both[0].v2t_m_s), (Some(1.0), Some(0.8)));
        for (text, want) in [
            ("beta,radius\n0.5pi,0.5\n", "unknown column `radius`"),
            ("beta\n0.5pi\n", "needs the columns"),
            ("beta,radius_m\n0.5pi,-1\n", "m.csv:2:0: column `radius_m`: -1 m"),
            ("beta,radius_m\n0.5pi,x\n", "`x` is not a number"),
            ("beta,radius_m\npi,0.5\n", "allowed (0, pi)"),
            ("beta,radius_m\n0.5pi\n", "1 values for 2 columns"),
            ("beta,radius_m\n", "no measured turn"),
            ("beta,radius_m,v_t_m_s,v1t_m_s\n", "give `v_t_m_s`"),
        ] {
            let e = parse(p, text).unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }
}
