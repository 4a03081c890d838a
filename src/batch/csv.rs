//! Sweep CSVs: quoting, splitting, the whole file of a set of rows, and reading one back.

use std::path::{Path, PathBuf};

use crate::batch::sweep::Row;
use crate::error::InputError;
use crate::spec::sweep::{Sweep, display_value};

/// A parsed CSV: header and records.
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
    /// Where it came from.
    pub path: PathBuf,
}

impl Table {
    /// Reads a CSV file.
    pub fn read(path: &Path) -> Result<Table, InputError> {
        let text = crate::spec::source::read_input(path).map_err(|e| InputError::Io {
            path: path.to_owned(),
            message: format!("cannot read CSV: {e}"),
        })?;
        let recs = csv_records(&text);
        let header = recs.first().map(|h| split_csv_line(h)).ok_or_else(|| InputError::Io {
            path: path.to_owned(),
            message: "empty CSV".into(),
        })?;
        let rows = recs[1..].iter().map(|r| split_csv_line(r)).collect();
        Ok(Table {
            header,
            rows,
            path: path.to_owned(),
        })
    }

    /// Index of a column, or an error listing the columns.
    pub fn col(&self, flag: &str, name: &str) -> Result<usize, InputError> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| InputError::Cli {
                flag: flag.into(),
                message: format!(
                    "no column `{name}` in {}; columns: {}",
                    self.path.display(),
                    self.header.join(", ")
                ),
            })
    }

    /// Rows whose `status` column is `ok` (all rows if there is none).
    pub fn ok_rows(&self) -> Vec<&Vec<String>> {
        match self.header.iter().position(|h| h == "status") {
            Some(s) => self
                .rows
                .iter()
                .filter(|r| r.get(s).is_some_and(|v| v == "ok"))
                .collect(),
            None => self.rows.iter().collect(),
        }
    }
}
/// A CSV field, quoted when it holds a comma, quote or newline.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// One row as a CSV line (with its newline).
pub fn row_line(r: &Row) -> String {
    let mut f = vec![r.index.to_string()];
    f.extend(r.values.iter().map(|v| display_value(v)));
    f.push(r.status.as_str().into());
    f.push(r.error.clone());
    f.extend(r.metrics.iter().cloned());
    let mut s = f.iter().map(|c| csv_field(c)).collect::<Vec<_>>().join(",");
    s.push('\n');
    s
}

/// Splits one CSV line into fields (quotes as [`csv_field`] writes them).
pub fn split_csv_line(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', true) => quoted = false,
            ('"', false) if cur.is_empty() => quoted = true,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Splits CSV text into records (a quoted field may hold a newline).
pub fn csv_records(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quotes = 0usize;
    for line in text.split_inclusive('\n') {
        cur.push_str(line);
        quotes += line.matches('"').count();
        if quotes % 2 == 0 {
            let rec = cur.trim_end_matches(['\n', '\r']).to_owned();
            if !rec.is_empty() {
                out.push(rec);
            }
            cur.clear();
            quotes = 0;
        }
    }
    if !cur.trim().is_empty() {
        out.push(cur.trim_end_matches(['\n', '\r']).to_owned());
    }
    out
}

/// The whole CSV of a set of rows.
pub fn csv_text(sweep: &Sweep, rows: &[Row]) -> String {
    let mut s = sweep.header();
    s.push('\n');
    for r in rows {
        s.push_str(&row_line(r));
    }
    s
}
