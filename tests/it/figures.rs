//! Figures from data: a number in the documents written as
//! `<!-- fig FILE KEY -->0.883<!-- /fig -->` is entry KEY (dotted) of docs/data/FILE, to
//! the decimals shown, and a string (the machine, the date, the command) is it exactly.
//! Every entry a document quotes carries its command, machine and date. With
//! `AMEOBA_FIGURES=overwrite` the test writes the data's values into the documents
//! instead, keeping each figure's decimals.
//!
//! A whole table is `<!-- table FILE KEY:DECIMALS ... -->`, the table, `<!-- /table -->`:
//! one row per entry of docs/data/FILE (in name order), its name and then each KEY with
//! its DECIMALS, rendered by this test and held to the committed text in the same way.

use std::path::Path;

use crate::common::documents;

use serde_json::Value;

fn marker() -> regex::Regex {
    regex::Regex::new(r"<!-- fig (\S+) (\S+) -->(.*?)<!-- /fig -->").unwrap()
}

/// The value at a dotted key of a JSON document; a key ending in `%` is a fraction shown
/// as a percentage (the value times 100).
fn lookup(v: &Value, key: &str) -> Option<Value> {
    if let Some(fraction) = key.strip_suffix('%') {
        return lookup(v, fraction)?.as_f64().map(|x| Value::from(100.0 * x));
    }
    key.split('.').try_fold(v, |v, k| v.get(k)).cloned()
}

/// The text a data value shows as, with `decimals` (for a number).
fn render(v: &Value, decimals: usize) -> Option<String> {
    match v {
        Value::String(s) => Some(s.clone()),
        Value::Number(n) => n.as_f64().map(|x| format!("{x:.decimals$}")),
        _ => None,
    }
}

fn decimals(shown: &str) -> usize {
    shown.split_once('.').map_or(0, |(_, f)| f.len())
}

/// Each entry field a quoted figure must carry that `entry` lacks: `(field)`.
fn unsourced(entry: Option<&Value>) -> Vec<&'static str> {
    ["command", "machine", "date"]
        .into_iter()
        .filter(|p| entry.and_then(|e| e.get(*p)).and_then(Value::as_str).is_none())
        .collect()
}

/// Every match of `re` in `text` judged by `judge`, which gives the problems of a match and
/// the text its group 3 should hold (`None`: left as shown); the problems, each with its
/// line, the text with every group 3 replaced, and the number of matches.
fn splice(
    text: &str,
    re: &regex::Regex,
    mut judge: impl FnMut(&regex::Captures) -> (Vec<String>, Option<String>),
) -> (Vec<String>, String, usize) {
    let mut problems = Vec::new();
    let mut fixed = String::new();
    let mut last = 0;
    let mut n = 0;
    for c in re.captures_iter(text) {
        n += 1;
        let line = text[..c.get(0).unwrap().start()].matches('\n').count() + 1;
        let (p, want) = judge(&c);
        problems.extend(p.into_iter().map(|p| format!("line {line}: {p}")));
        if let Some(want) = want {
            let whole = c.get(3).unwrap();
            fixed.push_str(&text[last..whole.start()]);
            fixed.push_str(&want);
            last = whole.end();
        }
    }
    fixed.push_str(&text[last..]);
    (problems, fixed, n)
}

/// Each marked figure of `text` that its data does not give; and the text with the
/// data's values in place of the shown ones.
fn check(text: &str, read: &dyn Fn(&str) -> Option<Value>) -> (Vec<String>, String, usize) {
    splice(text, &marker(), |c| {
        let (file, key, shown) = (&c[1], &c[2], &c[3]);
        let Some(doc) = read(file) else {
            return (vec![format!("docs/data/{file} does not exist or is not JSON")], None);
        };
        let entry = key.split('.').next().unwrap();
        let mut problems: Vec<String> = unsourced(doc.get(entry))
            .into_iter()
            .map(|p| format!("{file} `{entry}` does not say its {p}"))
            .collect();
        let Some(want) = lookup(&doc, key).and_then(|v| render(&v, decimals(shown))) else {
            problems.push(format!("{file} has no `{key}`"));
            return (problems, None);
        };
        if want != shown {
            problems.push(format!("shows {shown}, {file} `{key}` gives {want}"));
        }
        (problems, Some(want))
    })
}

fn table_marker() -> regex::Regex {
    regex::Regex::new(r"(?s)<!-- table (\S+) ([^>]+?) -->\n(.*?)<!-- /table -->").unwrap()
}

/// The markdown table of `file`'s entries with `columns` (`key:decimals`), or why not.
fn render_table(file: &str, columns: &str, doc: &Value) -> Result<String, String> {
    let cols: Vec<(&str, usize)> = columns
        .split_whitespace()
        .map(|c| {
            let (k, d) = c.split_once(':').ok_or(format!("column `{c}` is not KEY:DECIMALS"))?;
            Ok((
                k,
                d.parse()
                    .map_err(|_| format!("column `{c}`: decimals `{d}` is not a count"))?,
            ))
        })
        .collect::<Result<_, String>>()?;
    let entries = doc.as_object().ok_or(format!("{file} is not an object of entries"))?;
    let mut t = format!(
        "| entry | {} |\n|---|{}\n",
        cols.iter().map(|c| c.0).collect::<Vec<_>>().join(" | "),
        "---|".repeat(cols.len())
    );
    for (name, e) in entries {
        if let Some(p) = unsourced(Some(e)).first() {
            return Err(format!("{file} `{name}` does not say its {p}"));
        }
        let cells = cols
            .iter()
            .map(|(k, d)| {
                lookup(e, k)
                    .and_then(|v| render(&v, *d))
                    .ok_or(format!("{file} `{name}` has no `{k}`"))
            })
            .collect::<Result<Vec<_>, String>>()?;
        t.push_str(&format!("| {name} | {} |\n", cells.join(" | ")));
    }
    Ok(t)
}

/// Each marked table of `text` that its data does not give, and the text with the
/// data's tables in place.
fn check_tables(text: &str, read: &dyn Fn(&str) -> Option<Value>) -> (Vec<String>, String, usize) {
    splice(text, &table_marker(), |c| {
        let (file, columns, shown) = (&c[1], &c[2], &c[3]);
        let want = match read(file)
            .ok_or(format!("docs/data/{file} does not exist or is not JSON"))
            .and_then(|d| render_table(file, columns, &d))
        {
            Ok(t) => t,
            Err(why) => return (vec![why], None),
        };
        let mut problems = Vec::new();
        if want != shown {
            let first = want.lines().zip(shown.lines()).find(|(a, b)| a != b).map_or_else(
                || format!("{} rows, {file} gives {}", shown.lines().count(), want.lines().count()),
                |(a, b)| format!("`{b}`, {file} gives `{a}`"),
            );
            problems.push(format!("the table from {file} differs: shows {first}"));
        }
        (problems, Some(want))
    })
}

fn read_data(file: &str) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(Path::new("docs/data").join(file)).ok()?).ok()
}

#[test]
fn every_marked_figure_is_its_data() {
    let overwrite = std::env::var("AMEOBA_FIGURES").is_ok_and(|v| v == "overwrite");
    let mut problems = Vec::new();
    let mut figures = 0;
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        let (mut p, fixed, n) = check(&text, &read_data);
        let (pt, fixed, nt) = check_tables(&fixed, &read_data);
        p.extend(pt);
        figures += n + nt;
        if overwrite && fixed != text {
            std::fs::write(&doc, fixed).unwrap();
        } else {
            problems.extend(p.into_iter().map(|p| format!("{}: {p}", doc.display())));
        }
    }
    println!("{figures} figures and tables marked");
    assert!(figures >= 8, "{figures} marked figures: the markers are not read");
    assert!(
        problems.is_empty(),
        "{}\n(AMEOBA_FIGURES=overwrite cargo test --release figures writes the data's values)",
        problems.join("\n")
    );
}

#[test]
fn a_doctored_figure_a_missing_key_and_an_unsourced_entry_fail() {
    let data: Value = serde_json::json!({
        "t": {"command": "ameoba timing", "machine": "m", "date": "2026-12-22", "wall_s": 5.43},
        "bare": {"wall_s": 1.0}
    });
    let read = |_: &str| Some(data.clone());
    let good =
        "Table 2 takes <!-- fig x.json t.wall_s -->5.4<!-- /fig --> s on <!-- fig x.json t.machine -->m<!-- /fig -->.";
    let (p, _, n) = check(good, &read);
    assert!(p.is_empty() && n == 2, "{p:?}");
    for (doctored, why) in [
        (good.replace(">5.4<", ">5.5<"), "shows 5.5, x.json `t.wall_s` gives 5.4"),
        (good.replace("t.wall_s", "t.wall_ms"), "has no `t.wall_ms`"),
        (
            good.replace("t.wall_s", "bare.wall_s"),
            "`bare` does not say its command",
        ),
    ] {
        let (p, fixed, _) = check(&doctored, &read);
        assert!(p.iter().any(|p| p.contains(why)), "{doctored}: {p:?}");
        if why.starts_with("shows") {
            assert_eq!(fixed, good, "overwrite puts the data's value back");
        }
    }
    // A fraction shown as a percentage.
    let share = serde_json::json!({"r": {"command": "c", "machine": "m", "date": "d", "output": {"f": 0.10398}}});
    let read = |_: &str| Some(share.clone());
    let (p, _, _) = check("<!-- fig x.json r.output.f% -->10.4<!-- /fig -->%", &read);
    assert!(p.is_empty(), "{p:?}");
    let (p, _, _) = check("<!-- fig x.json r.output.f% -->10.5<!-- /fig -->%", &read);
    assert!(
        p.iter()
            .any(|p| p.contains("shows 10.5, x.json `r.output.f%` gives 10.4")),
        "{p:?}"
    );
}

#[test]
fn a_doctored_table_row_fails_and_overwrite_restores_it() {
    let data: Value = serde_json::json!({
        "a": {"command": "ameoba bench a", "machine": "m", "date": "2026-12-24", "us_per_step": 4.4132, "n": 2},
        "b": {"command": "ameoba bench b", "machine": "m", "date": "2026-12-24", "us_per_step": 12.0, "n": 0}
    });
    let read = |_: &str| Some(data.clone());
    let good = "<!-- table x.json us_per_step:2 n:0 -->\n| entry | us_per_step | n |\n|---|---|---|\n\
                | a | 4.41 | 2 |\n| b | 12.00 | 0 |\n<!-- /table -->\n";
    let (p, _, n) = check_tables(good, &read);
    assert!(p.is_empty() && n == 1, "{p:?}");
    let doctored = good.replace("| 4.41 |", "| 4.40 |");
    let (p, fixed, _) = check_tables(&doctored, &read);
    assert!(
        p.iter()
            .any(|p| p.contains("shows `| a | 4.40 | 2 |`, x.json gives `| a | 4.41 | 2 |`")),
        "{p:?}"
    );
    assert_eq!(fixed, good, "overwrite puts the data's table back");
    let (p, _, _) = check_tables(&good.replace("n:0", "m:0"), &read);
    assert!(p.iter().any(|p| p.contains("`a` has no `m`")), "{p:?}");
    let unsourced = serde_json::json!({"a": {"us_per_step": 1.0, "n": 1}});
    let (p, _, _) = check_tables(good, &|_| Some(unsourced.clone()));
    assert!(p.iter().any(|p| p.contains("`a` does not say its command")), "{p:?}");
}

/// Times the documents may give outside markers: settings and bounds, not measurements,
/// each with its reason.
const TIMES_NOT_MEASURED: &[(&str, &str)] = &[
    ("0.1 s", "the span every default step divides, a setting"),
    ("0.02 s", "the Gymnasium environment's control period, a setting"),
    ("0.25 ms", "the accuracy reference's step, a setting"),
    (
        "0.004 s",
        "a step the accuracy table rejects, as its error message says",
    ),
    ("1.0 ms", "the steady turn's target, a bound"),
    (
        "8.5 ms",
        "the widened table's largest step within bounds, which implicit.rs recomputes from the table",
    ),
];

/// The measured-looking times of a hand-written document's prose that no marker holds:
/// a decimal number of ms, us, s or min, a whole number of minutes, or a count of
/// instructions, outside fenced and indented blocks, inline code, markers and the widened
/// accuracy table (whose rows implicit.rs checks). `(line, text)`.
fn unmarked_times(text: &str) -> Vec<(usize, String)> {
    let time = regex::Regex::new(r"(?:^|[^\w.=/-])((\d+(\.\d+)?) ?(ms|us|s|min|M instructions))\b").unwrap();
    let skip = regex::Regex::new(r"`[^`]*`|<!-- fig .*?<!-- /fig -->").unwrap();
    let mut out = Vec::new();
    let mut fenced = false;
    let mut table = false;
    for (i, line) in text.lines().enumerate() {
        if line.starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if line.starts_with("<!-- table ") || line.starts_with("<!-- bench -->") {
            table = true;
        }
        if line.starts_with("<!-- /table -->") || line.starts_with("<!-- /bench -->") {
            table = false;
        }
        if fenced
            || table
            || line.starts_with("    ")
            || line.starts_with("| implicit |")
            || line.starts_with("| explicit |")
        {
            continue;
        }
        let prose = skip.replace_all(line, " ");
        for c in time.captures_iter(&prose) {
            let measured_looking = c.get(3).is_some() || matches!(&c[4], "min" | "M instructions");
            if measured_looking && !TIMES_NOT_MEASURED.iter().any(|(t, _)| *t == &c[1]) {
                out.push((i + 1, c[1].to_owned()));
            }
        }
    }
    out
}

#[test]
fn no_hand_written_document_quotes_a_time_without_its_data() {
    // The generated reports (their commands write them whole, the time with its machine
    // and date) and the changelog (history, dated by its releases) are not hand-written.
    let generated = |p: &Path| {
        let s = p.to_string_lossy();
        s == "CHANGELOG.md"
            || s.starts_with("docs/reproduction/")
            || s.ends_with("/table2.md")
            || s == "docs/design/design.md"
    };
    let mut problems = Vec::new();
    let mut read = 0;
    for doc in documents().into_iter().filter(|d| !generated(d)) {
        read += 1;
        let text = std::fs::read_to_string(&doc).unwrap();
        for (line, t) in unmarked_times(&text) {
            problems.push(format!(
                "{}:{line}: `{t}` is quoted without a marker to its data",
                doc.display()
            ));
        }
    }
    assert!(read >= 20, "{read} documents read");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // Doctored: a timing typed into prose, and one inside a marker.
    assert_eq!(
        unmarked_times("Table 2 takes 8.1 s here."),
        vec![(1, "8.1 s".to_owned())]
    );
    assert!(unmarked_times("Table 2 takes <!-- fig t.json table2.wall_s -->8.1<!-- /fig --> s.").is_empty());
    assert_eq!(
        unmarked_times("a build of 11 min on two cores"),
        vec![(1, "11 min".to_owned())]
    );
}
