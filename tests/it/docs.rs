//! The committed results agree with a fresh run: `docs/reproduction/` (`ameoba reproduce
//! --out docs/reproduction`) and `docs/table2/table2.csv` (`ameoba optimize --table --out
//! docs/table2`, the same optimiser run). Numbers agree within 1e-6 relative (results are
//! not bit-identical across machines), or within one unit of the last digit printed;
//! every word is equal, verdicts included; wall times are left out. A change to the
//! physics that forgets to regenerate the docs fails here.

use std::path::Path;

use crate::common::{ameoba, temp_dir};

/// A token of a document: a number, with the size of one unit in its last printed digit,
/// or anything else.
#[derive(Debug, PartialEq)]
enum Token {
    Num(f64, f64),
    Text(String),
}

fn tokens(text: &str) -> Vec<Token> {
    let mut out = Vec::new();
    let c: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < c.len() {
        let starts_number = c[i].is_ascii_digit()
            || ((c[i] == '-' || c[i] == '+')
                && c.get(i + 1).is_some_and(|d| d.is_ascii_digit())
                && (i == 0 || !c[i - 1].is_alphanumeric()));
        if starts_number && (i == 0 || !(c[i - 1].is_alphabetic() || c[i - 1] == '_')) {
            let mut j = i + 1;
            while j < c.len()
                && (c[j].is_ascii_digit() || (c[j] == '.' && c.get(j + 1).is_some_and(|d| d.is_ascii_digit())))
            {
                j += 1;
            }
            if j < c.len()
                && (c[j] == 'e' || c[j] == 'E')
                && c.get(j + 1).is_some_and(|d| d.is_ascii_digit() || *d == '-')
            {
                j += 2;
                while j < c.len() && c[j].is_ascii_digit() {
                    j += 1;
                }
            }
            let s: String = c[i..j].iter().collect();
            let decimals = s
                .split(['e', 'E'])
                .next()
                .and_then(|m| m.split_once('.'))
                .map_or(0, |(_, d)| d.len());
            match s.parse::<f64>() {
                Ok(v) => out.push(Token::Num(v, 10f64.powi(-(decimals as i32)))),
                Err(_) => out.push(Token::Text(s)),
            }
            i = j;
        } else {
            let mut j = i + 1;
            while j < c.len() && !(c[j].is_ascii_digit() || c[j] == '-' || c[j] == '+') {
                j += 1;
            }
            out.push(Token::Text(c[i..j].iter().collect()));
            i = j;
        }
    }
    out
}

/// Where `committed` and `fresh` differ, as messages (empty: they agree).
fn differences(name: &str, committed: &str, fresh: &str) -> Vec<String> {
    let mut out = Vec::new();
    let (a, b) = (committed.lines().collect::<Vec<_>>(), fresh.lines().collect::<Vec<_>>());
    if a.len() != b.len() {
        out.push(format!(
            "{name}: {} lines committed, {} in a fresh run",
            a.len(),
            b.len()
        ));
        return out;
    }
    for (k, (la, lb)) in a.iter().zip(&b).enumerate() {
        let (ta, tb) = (tokens(la), tokens(lb));
        let same = ta.len() == tb.len()
            && ta.iter().zip(&tb).all(|(x, y)| match (x, y) {
                (Token::Num(u, du), Token::Num(v, dv)) => {
                    let tol = (1e-6 * u.abs().max(v.abs())).max(du.max(*dv) * 1.000001);
                    (u - v).abs() <= tol
                }
                _ => x == y,
            });
        if !same {
            out.push(format!("{name}:{}:\n  committed: {la}\n  fresh:     {lb}", k + 1));
        }
        if out.len() >= 10 {
            break;
        }
    }
    out
}

/// The text without wall-clock content: the report's cost section, the Table 2 run time
/// and the strategy comparison's, the per-cell wall-time column.
fn without_timings(name: &str, text: &str) -> String {
    let text = match text.find("## Cost") {
        Some(k) if name.ends_with(".md") => &text[..k],
        _ => text,
    };
    text.lines()
        .map(|l| {
            let l = if name.ends_with("table2.csv") {
                l.rsplit_once(',').map_or(l, |(a, _)| a)
            } else {
                l
            };
            if l.starts_with("Measured on ") {
                return "Measured on <machine, date>".to_owned();
            }
            let mut l = l.to_owned();
            for marker in [
                "The optimiser over the 48 cells (",
                "(prototype, model A; ",
                "Whole table ",
            ] {
                if let Some(k) = l.find(marker) {
                    let start = k + marker.len();
                    let end = l[start..].find([';', ')', '(']).map_or(l.len(), |e| start + e);
                    l.replace_range(start..end, "<time>");
                }
            }
            l
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn compare_dirs(committed: &Path, fresh: &Path, files: &[&str]) -> Vec<String> {
    let mut out = Vec::new();
    for f in files {
        let read =
            |d: &Path| std::fs::read_to_string(d.join(f)).unwrap_or_else(|e| panic!("{}: {e}", d.join(f).display()));
        // The report names the directory it was written to.
        let fresh_text = read(fresh).replace(&fresh.display().to_string(), &committed.display().to_string());
        let (a, b) = (without_timings(f, &read(committed)), without_timings(f, &fresh_text));
        out.extend(differences(&committed.join(f).display().to_string(), &a, &b));
    }
    out
}

#[test]
fn the_comparison_sees_a_changed_number_and_a_changed_word() {
    let doc = "| 0.5pi | 0.560 | model A | 0.575 | +2.7% | agrees |\n";
    assert!(differences("d", doc, doc).is_empty());
    // The last printed digit may differ by one across machines; more may not.
    assert!(differences("d", doc, &doc.replace("0.575", "0.576")).is_empty());
    assert!(!differences("d", doc, &doc.replace("0.575", "0.578")).is_empty());
    assert!(!differences("d", doc, &doc.replace("agrees", "disagrees")).is_empty());
    let csv = "0.2,1.0471975511965976,stopped\n";
    assert!(!differences("c", csv, &csv.replace("1.0471975511965976", "1.0472075511965976")).is_empty());
    assert!(differences("c", csv, &csv.replace("1.0471975511965976", "1.0471975511965978")).is_empty());
}

#[test]
fn committed_reproduction_and_table2_agree_with_a_fresh_run() {
    let d = temp_dir("docs");
    let out = ameoba(&["reproduce", "--out", d.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut diffs = compare_dirs(
        Path::new("docs/reproduction"),
        &d,
        &[
            "REPORT.md",
            "fig7.csv",
            "fig8.csv",
            "fig9.csv",
            "fig10.csv",
            "table2.csv",
            "table2.md",
        ],
    );
    // docs/table2/ holds the same optimiser run (with its candidates beside it).
    diffs.extend(compare_dirs(Path::new("docs/table2"), &d, &["table2.csv"]));
    assert!(
        diffs.is_empty(),
        "committed results differ from a fresh run; regenerate them (`ameoba reproduce --out docs/reproduction`, \
         `ameoba optimize --table --out docs/table2`):\n{}",
        diffs.join("\n")
    );
}

/// The numbers in a Markdown table row, in order (`44 of 48` gives 44 and 48).
fn row_numbers(line: &str) -> Vec<f64> {
    tokens(line)
        .into_iter()
        .filter_map(|t| match t {
            Token::Num(v, _) => Some(v),
            Token::Text(_) => None,
        })
        .collect()
}

#[test]
fn the_table2_discussion_quotes_the_generated_table_and_a_fresh_run() {
    let readme = std::fs::read_to_string("docs/table2/README.md").unwrap();
    // The objective table: each row's feasibility match, feasible-in-both count, cells
    // within 0.05pi and mean difference, as table2.md (generated) has them.
    let generated = std::fs::read_to_string("docs/table2/table2.md").unwrap();
    let gen_rows: Vec<Vec<f64>> = generated
        .lines()
        .filter(|l| l.starts_with("| eq. 30") || l.starts_with("| turn energy") || l.starts_with("| smallest"))
        .map(row_numbers)
        .collect();
    let doc_rows: Vec<Vec<f64>> = readme
        .lines()
        .filter(|l| l.starts_with("| eq. 30") || l.starts_with("| turn energy") || l.starts_with("| smallest"))
        .map(row_numbers)
        .collect();
    assert_eq!(gen_rows.len(), 4, "{generated}");
    assert_eq!(doc_rows.len(), 4);
    for (d, g) in doc_rows.iter().zip(&gen_rows) {
        // README: [30?] match, 48, within, both, mean; table2.md: [30?] match, 48, both, within, mean.
        let (d, g) = (&d[d.len() - 5..], &g[g.len() - 5..]);
        assert_eq!(
            [d[0], d[1], d[2], d[3], d[4]],
            [g[0], g[1], g[3], g[2], g[4]],
            "README {d:?} vs table2.md {g:?}"
        );
    }
    // "What matches": the eq. 30 row's counts and mean difference, as table2.md has them,
    // and the cells the paragraph names, as table2.csv has them.
    let g = &gen_rows[0];
    let g = &g[g.len() - 5..];
    let flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    for sentence in [
        format!("**Feasibility: {} of {} cells**", g[0], g[1]),
        format!("**Optimal beta within 0.05pi: {} of the {} cells**", g[3], g[2]),
        format!("Mean |difference| {:.2}pi", g[4]),
    ] {
        assert!(flat.contains(&sentence), "README lacks `{sentence}` (table2.md: {g:?})");
    }
    let csv_text = std::fs::read_to_string("docs/table2/table2.csv").unwrap();
    let cell = |b: &str, alpha_pi: f64| -> (String, String) {
        let line = csv_text
            .lines()
            .find(|l| {
                let f: Vec<&str> = l.split(',').collect();
                f[0] == b
                    && f[1]
                        .parse::<f64>()
                        .is_ok_and(|a| (a / std::f64::consts::PI - alpha_pi).abs() < 1e-9)
            })
            .unwrap_or_else(|| panic!("no table2.csv row for B = {b}, alpha = {alpha_pi}pi"));
        let f: Vec<&str> = line.split(',').collect();
        let ours = f[3].parse::<f64>().map_or("-".into(), |v| format!("{v:.2}pi"));
        let paper = f[12].parse::<f64>().map_or("-".into(), |v| format!("{v:.2}pi"));
        (ours, paper)
    };
    let (a, _) = cell("0.30", 1.0 / 6.0);
    // The cells within 0.05pi of the paper's, each as the paragraph names it.
    let within: Vec<String> = csv_text
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let (ours, paper) = (f[3].parse::<f64>().ok()?, f[12].parse::<f64>().ok()?);
            let alpha_pi = f[1].parse::<f64>().ok()? / std::f64::consts::PI;
            let name = [
                (1.0 / 6.0, "pi/6"),
                (1.0 / 3.0, "pi/3"),
                (0.5, "pi/2"),
                (2.0 / 3.0, "2pi/3"),
            ]
            .iter()
            .find(|(a, _)| (a - alpha_pi).abs() < 1e-9)?
            .1;
            ((ours - paper).abs() <= 0.05 + 1e-9)
                .then(|| format!("B = {} m, {name}: {ours:.2}pi vs {paper:.2}pi", f[0]))
        })
        .collect();
    assert_eq!(within.len() as f64, g[3], "{within:?}");
    for sentence in [
        format!("B = 0.30 m, alpha = pi/6 ({a})"),
        format!("({})", within.join("; ")),
    ] {
        assert!(flat.contains(&sentence), "README lacks `{sentence}` (from table2.csv)");
    }
    // "Ours settles at ...": the B = 0.75 m row of table2.csv, to two decimals.
    let csv = std::fs::read_to_string("docs/table2/table2.csv").unwrap();
    let settles: Vec<String> = csv
        .lines()
        .filter(|l| l.starts_with("0.75,"))
        .map(|l| format!("{:.2}pi", l.split(',').nth(3).unwrap().parse::<f64>().unwrap()))
        .collect();
    let sentence = format!(
        "Ours settles at {} (pi/6), {} (pi/3), {} (pi/2) and {}",
        settles[0], settles[1], settles[2], settles[3]
    );
    assert!(
        readme.replace('\n', " ").contains(&sentence),
        "README lacks `{sentence}`"
    );
    // The B = 1.2 m energy split: the command the README gives, run now.
    let out = ameoba(&[
        "optimize",
        "--b1",
        "1.2",
        "--alpha",
        "pi/2",
        "--betas",
        "0.1pi:0.9pi:0.1pi",
        "--offsets",
        "0.5",
        "--fold",
        "stopped",
        "--refine",
        "0",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let o: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let robot = ameoba::analysis::scenes::robot_of(&ameoba::spec::scene::RobotSpec::preset("prototype"), &[]).unwrap();
    let mut checked = 0;
    for e in o["evaluated"].as_array().unwrap() {
        let beta = e["beta_rad"].as_f64().unwrap();
        let prefix = format!("| {:.1}pi |", beta / std::f64::consts::PI);
        let Some(line) = readme.lines().find(|l| l.starts_with(&prefix)) else {
            continue;
        };
        let (tr, tu, to, arc) = (
            e["transform_j"].as_f64().unwrap(),
            e["turn_j"].as_f64().unwrap(),
            e["total_j"].as_f64().unwrap(),
            e["turn_phase_j"].as_f64().unwrap(),
        );
        let r0 = robot.kinematic_radius_m(beta);
        let want = format!(
            "{prefix} {tr:.1} | {tu:.1} | {to:.1} | {r0:.2} | {arc:.1} | {:.1} |",
            arc / (r0 * 0.5 * std::f64::consts::PI)
        );
        assert_eq!(line, want);
        checked += 1;
    }
    assert_eq!(checked, 6, "the README's B = 1.2 m table has six rows");
}

/// A CSV as rows of `column -> value`.
fn csv_rows(path: &str) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_owned).collect();
    lines
        .map(|l| {
            // The last column (a reason) may hold commas; the others never do.
            let mut cells: Vec<String> = l.splitn(header.len(), ',').map(str::to_owned).collect();
            cells.resize(header.len(), String::new());
            header.iter().cloned().zip(cells).collect()
        })
        .collect()
}

/// What the stopped-fold slow-down does to Table 2, from the CSVs of `docs/table2/` and
/// `docs/table2/no-slow-down/`: the block docs/table2/README.md quotes.
fn slow_down_block(with: &str, without: &str) -> String {
    use std::collections::BTreeMap;
    let cells = |dir: &str| -> BTreeMap<(String, String), std::collections::HashMap<String, String>> {
        csv_rows(&format!("{dir}/table2.csv"))
            .into_iter()
            .map(|r| ((r["B_m"].clone(), r["alpha_rad"].clone()), r))
            .collect()
    };
    // (energy, beta, turn, transform) of each cell's least-energy safe stopped fold.
    let best_stopped = |dir: &str| -> BTreeMap<(String, String), (f64, f64, f64, f64)> {
        let mut best: BTreeMap<(String, String), (f64, f64, f64, f64)> = BTreeMap::new();
        for r in csv_rows(&format!("{dir}/table2-candidates.csv")) {
            if r["fold"] != "stopped" || r["safe"] != "true" {
                continue;
            }
            let k = (r["B_m"].clone(), r["alpha_rad"].clone());
            let e: f64 = r["total_j"].parse().unwrap();
            let v = (
                e,
                r["beta_pi"].parse().unwrap(),
                r["turn_j"].parse().unwrap(),
                r["transform_j"].parse().unwrap(),
            );
            if best.get(&k).is_none_or(|b| e < b.0) {
                best.insert(k, v);
            }
        }
        best
    };
    let (a, b) = (cells(with), cells(without));
    let feasible = |t: &BTreeMap<_, std::collections::HashMap<String, String>>| {
        t.values().filter(|r| !r["beta_pi"].is_empty()).count()
    };
    let both: Vec<_> = a
        .keys()
        .filter(|k| !a[*k]["beta_pi"].is_empty() && !b[*k]["beta_pi"].is_empty())
        .collect();
    let moved = both
        .iter()
        .filter(|k| a[**k]["beta_pi"] != b[**k]["beta_pi"] || a[**k]["total_j"] != b[**k]["total_j"])
        .count();
    let folds: std::collections::BTreeSet<&str> = both.iter().map(|k| a[*k]["fold"].as_str()).collect();
    let (sa, sb) = (best_stopped(with), best_stopped(without));
    let common: Vec<_> = sa.keys().filter(|k| sb.contains_key(*k)).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let rel: Vec<f64> = common.iter().map(|k| sb[*k].0 / sa[*k].0 - 1.0).collect();
    let dbeta: Vec<f64> = common.iter().map(|k| (sb[*k].1 - sa[*k].1).abs()).collect();
    let dturn: Vec<f64> = common.iter().map(|k| sb[*k].2 - sa[*k].2).collect();
    let dtransform: Vec<f64> = common.iter().map(|k| sb[*k].3 - sa[*k].3).collect();
    let max = |v: &[f64]| v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let min = |v: &[f64]| v.iter().cloned().fold(f64::INFINITY, f64::min);
    format!(
        "eq. 30 winners: {} cells feasible in both, {moved} with another beta or energy; winners' folds: {}\n\
         feasible cells: {} with the slow-down, {} without\n\
         best stopped-fold candidate: safe in {} cells with the slow-down, {} without, {} in both\n\
         \x20 its energy without the slow-down: {:+.1}% on average ({:+.1}% to {:+.1}%)\n\
         \x20 turn energy {:+.2} J, transformation {:+.2} J on average\n\
         \x20 its beta changes in {} of {} cells, by up to {:.2}pi\n",
        both.len(),
        folds.into_iter().collect::<Vec<_>>().join(", "),
        feasible(&a),
        feasible(&b),
        sa.len(),
        sb.len(),
        common.len(),
        100.0 * mean(&rel),
        100.0 * min(&rel),
        100.0 * max(&rel),
        mean(&dturn),
        mean(&dtransform),
        dbeta.iter().filter(|x| **x > 1e-9).count(),
        common.len(),
        max(&dbeta)
    )
}

#[test]
fn table2_slow_down_figures_are_the_csvs() {
    // docs/table2/README.md's slow-down block, computed from the committed CSVs (which the
    // test above holds to a fresh run for docs/table2/, and `ameoba optimize --table
    // --tuning crawl_fraction=1` regenerates for no-slow-down/).
    let block = slow_down_block("docs/table2", "docs/table2/no-slow-down");
    println!("{block}");
    let readme = std::fs::read_to_string("docs/table2/README.md").unwrap();
    assert!(
        readme.contains(&block),
        "docs/table2/README.md's slow-down block is stale; now:\n{block}"
    );
    // The paper's feasibility with and without the slow-down, as the README says.
    let paper = csv_rows("docs/table2/table2.csv");
    let matches = |dir: &str| {
        csv_rows(&format!("{dir}/table2.csv"))
            .iter()
            .zip(&paper)
            .filter(|(r, p)| r["beta_pi"].is_empty() == p["paper_beta_pi"].is_empty())
            .count()
    };
    let sentence = format!(
        "{} of 48 cells then match its feasibility, against {}.",
        matches("docs/table2/no-slow-down"),
        matches("docs/table2")
    );
    let flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(flat.contains(&sentence), "docs/table2/README.md lacks `{sentence}`");
    // A doctored figure is seen.
    assert!(!readme.contains(&block.replace("29 with", "30 with")));
}
