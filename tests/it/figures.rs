//! Figures from data: a number in the documents written as
//! `<!-- fig FILE KEY -->0.883<!-- /fig -->` is entry KEY (dotted) of docs/data/FILE, to
//! the decimals shown, and a string (the machine, the date, the command) is it exactly.
//! Every entry a document quotes carries its command, machine and date. With
//! `AMEOBA_FIGURES=overwrite` the test writes the data's values into the documents
//! instead, keeping each figure's decimals.

use std::path::Path;

use crate::common::documents;

use serde_json::Value;

fn marker() -> regex::Regex {
    regex::Regex::new(r"<!-- fig (\S+) (\S+) -->(.*?)<!-- /fig -->").unwrap()
}

/// The value at a dotted key of a JSON document.
fn lookup<'a>(v: &'a Value, key: &str) -> Option<&'a Value> {
    key.split('.').try_fold(v, |v, k| v.get(k))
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

/// Each marked figure of `text` that its data does not give: `(offset, why)`; and the
/// text with the data's values in place of the shown ones.
fn check(text: &str, read: &dyn Fn(&str) -> Option<Value>) -> (Vec<String>, String, usize) {
    let mut problems = Vec::new();
    let mut fixed = String::new();
    let mut last = 0;
    let mut n = 0;
    for c in marker().captures_iter(text) {
        n += 1;
        let (file, key, shown) = (&c[1], &c[2], &c[3]);
        let line = text[..c.get(0).unwrap().start()].matches('\n').count() + 1;
        let Some(doc) = read(file) else {
            problems.push(format!("line {line}: docs/data/{file} does not exist or is not JSON"));
            continue;
        };
        let entry = key.split('.').next().unwrap();
        for p in ["command", "machine", "date"] {
            if lookup(&doc, &format!("{entry}.{p}")).and_then(Value::as_str).is_none() {
                problems.push(format!("line {line}: {file} `{entry}` does not say its {p}"));
            }
        }
        let Some(want) = lookup(&doc, key).and_then(|v| render(v, decimals(shown))) else {
            problems.push(format!("line {line}: {file} has no `{key}`"));
            continue;
        };
        if want != shown {
            problems.push(format!("line {line}: shows {shown}, {file} `{key}` gives {want}"));
        }
        let whole = c.get(3).unwrap();
        fixed.push_str(&text[last..whole.start()]);
        fixed.push_str(&want);
        last = whole.end();
    }
    fixed.push_str(&text[last..]);
    (problems, fixed, n)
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
        let (p, fixed, n) = check(&text, &read_data);
        figures += n;
        if overwrite && fixed != text {
            std::fs::write(&doc, fixed).unwrap();
        } else {
            problems.extend(p.into_iter().map(|p| format!("{}: {p}", doc.display())));
        }
    }
    println!("{figures} figures marked");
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
}
