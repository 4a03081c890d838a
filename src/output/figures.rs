//! Measured figures the documents quote, kept in a JSON file (`docs/data/timings.json`):
//! one entry per figure, each with the command that measured it, the machine and the
//! date beside its values. `ameoba bench --json` and `ameoba timing` write entries; the
//! documents take their numbers from the file between `<!-- fig FILE KEY -->` markers,
//! and a test holds the two together (docs/PERFORMANCE.md, "Figures from data").

use std::path::Path;

use serde_json::{Map, Value};

use crate::error::InputError;

/// This machine, as a timing names it: `x86_64 Linux, 2 cores (AMD EPYC 7B13)`.
pub fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.split_whitespace().collect::<Vec<_>>().join(" "))
        })
        .map_or(String::new(), |m| format!(" ({m})"));
    let os = match std::env::consts::OS {
        "linux" => "Linux",
        "macos" => "macOS",
        "windows" => "Windows",
        other => other,
    };
    format!("{} {os}, {cores} cores{cpu}", std::env::consts::ARCH)
}

/// Today's date (UTC), `YYYY-MM-DD`.
pub fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    civil(secs.div_euclid(86_400))
}

/// The civil date of a day count since 1970-01-01 (Howard Hinnant's algorithm).
pub fn civil(days: i64) -> String {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Sets entry `name` of the figures file `path` (created if missing; other entries kept)
/// to `values` with the command, this machine and today beside them.
pub fn record(path: &Path, name: &str, command: &str, values: Map<String, Value>) -> Result<(), InputError> {
    let io = |message: String| InputError::Io {
        path: path.to_owned(),
        message,
    };
    let mut all: Map<String, Value> = match std::fs::read_to_string(path) {
        Ok(text) => serde_json::from_str(&text).map_err(|e| io(format!("not a figures file (a JSON object): {e}")))?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Map::new(),
        Err(e) => return Err(io(format!("cannot read: {e}"))),
    };
    let mut entry = Map::new();
    entry.insert("command".into(), Value::String(command.to_owned()));
    entry.insert("machine".into(), Value::String(machine()));
    entry.insert("date".into(), Value::String(today()));
    entry.extend(values);
    all.insert(name.to_owned(), Value::Object(entry));
    let text = serde_json::to_string_pretty(&Value::Object(all)).map_err(|e| io(e.to_string()))? + "\n";
    crate::output::files::write_atomic(path, |w| w.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    #[test]
    fn civil_dates_are_the_calendars() {
        // Independent anchors: the epoch, a leap day, the end of a century year.
        assert_eq!(super::civil(0), "1970-01-01");
        assert_eq!(super::civil(11_016), "2000-02-29");
        assert_eq!(super::civil(10_956), "1999-12-31");
        assert_eq!(super::civil(20_809), "2026-12-22");
    }
}
