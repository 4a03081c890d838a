//! The README's front page against what the commands print now (its quick start block
//! runs with every other console block, in doc_blocks.rs): the validation table `ameoba validate`'s counts, the Table 2
//! verdict the generated report's, the speed figures docs/PERFORMANCE.md's; and the page
//! stays a front page. Each comparison is shown to fail on a doctored figure.

use crate::common::ameoba;

fn readme() -> String {
    std::fs::read_to_string("README.md").unwrap()
}

/// The rows of the README's validation table: `(method, [4 counts])`.
fn validation_rows(text: &str) -> Vec<(String, [u32; 4])> {
    let section = &text[text.find("| method | safe & sim safe").expect("validation table")..];
    section
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let c: Vec<&str> = l.split('|').map(str::trim).filter(|c| !c.is_empty()).collect();
            let n: Vec<u32> = c[1..5].iter().map(|x| x.parse().unwrap()).collect();
            (c[0].to_string(), [n[0], n[1], n[2], n[3]])
        })
        .collect()
}

/// `ameoba validate`'s confusion matrices: `(method, [safe&safe, safe&unsafe,
/// unsafe&safe, unsafe&unsafe])`.
fn validate_counts(stdout: &str) -> Vec<(String, [u32; 4])> {
    let lines: Vec<&str> = stdout.lines().collect();
    let mut out = Vec::new();
    for (k, l) in lines.iter().enumerate() {
        if l.contains("analytic safe:") && k + 1 < lines.len() {
            let nums = |s: &str| -> Vec<u32> { s.split_whitespace().filter_map(|w| w.parse().ok()).collect() };
            let (a, b) = (nums(l), nums(lines[k + 1]));
            out.push((
                l.split_whitespace().next().unwrap().to_string(),
                [a[0], a[1], b[0], b[1]],
            ));
        }
    }
    out
}

fn validation_differences(readme: &[(String, [u32; 4])], fresh: &[(String, [u32; 4])]) -> Vec<String> {
    let mut d = Vec::new();
    if readme.len() != fresh.len() {
        d.push(format!(
            "{} rows in README, {} methods in validate",
            readme.len(),
            fresh.len()
        ));
    }
    for ((name, a), (method, b)) in readme.iter().zip(fresh) {
        if !name.starts_with(method.as_str()) || a != b {
            d.push(format!("README `{name}` {a:?}, validate `{method}` {b:?}"));
        }
    }
    d
}

#[test]
fn the_validation_table_is_what_validate_counts_now() {
    let out = ameoba(&["validate", "--show", "0"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let fresh = validate_counts(&String::from_utf8(out.stdout).unwrap());
    let rows = validation_rows(&readme());
    let d = validation_differences(&rows, &fresh);
    assert!(d.is_empty(), "README's validation table is stale:\n{}", d.join("\n"));
    let mut doctored = rows.clone();
    doctored[0].1[1] += 1;
    assert_eq!(validation_differences(&doctored, &fresh).len(), 1);
}

#[test]
fn the_table2_verdict_is_the_reports_and_the_speed_figures_come_from_data() {
    let text = readme();
    // The quoted verdict is the generated report's sentence, word for word (the report
    // itself is held to a fresh run by docs::committed_reproduction_and_table2_agree...).
    let report = std::fs::read_to_string("docs/reproduction/REPORT.md").unwrap();
    let quote = text
        .lines()
        .find(|l| l.starts_with("> Eq. 30 against the paper"))
        .expect("README quotes the Table 2 verdict")
        .trim_start_matches("> ");
    assert!(
        report.contains(quote),
        "README's Table 2 verdict is not REPORT.md's:\n{quote}"
    );
    // Every measured figure of the speed paragraph comes from docs/data (figures.rs holds
    // each marked one to its data): none is left unmarked.
    let para = &text[text.find("Speed (docs/PERFORMANCE.md").unwrap()..];
    let para = &para[..para.find("\n\n").unwrap()];
    let unmarked = |p: &str| -> Vec<String> {
        let bare = regex::Regex::new(r"<!-- fig \S+ \S+ -->.*?<!-- /fig -->")
            .unwrap()
            .replace_all(p, "");
        regex::Regex::new(r"\d+\.\d+")
            .unwrap()
            .find_iter(&bare)
            .map(|m| m.as_str().to_owned())
            .collect()
    };
    assert!(para.matches("<!-- fig ").count() >= 4, "{para}");
    assert!(
        unmarked(para).is_empty(),
        "README speed figures not from docs/data: {:?}",
        unmarked(para)
    );
    assert_eq!(unmarked(&format!("{para} It was 0.908 ms.")), ["0.908"]);
}

#[test]
fn the_readme_is_a_front_page() {
    let text = readme();
    let lines = text.lines().count();
    assert!(
        lines <= 160,
        "README.md has {lines} lines: the reference belongs in docs/"
    );
    for section in [
        "## Install",
        "## Quick start",
        "## Bundled scenes",
        "## Results",
        "## Documentation",
        "## Citing",
        "## Licence",
    ] {
        assert!(text.contains(section), "README lacks `{section}`");
    }
    // Every image and document it links exists.
    for part in text.split("](").skip(1) {
        let target = &part[..part.find(')').unwrap()];
        if !target.starts_with("http") {
            assert!(
                std::path::Path::new(target).exists(),
                "README links {target}, which is not there"
            );
        }
    }
    // Every bundled scene is in its table.
    for e in std::fs::read_dir("scenes").unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let name = format!("`scenes/{}`", p.file_name().unwrap().to_string_lossy());
            assert!(text.contains(&name), "README's scene table lacks {name}");
        }
    }
}

/// The scenes `scenes/` and `scenes/regression/` bundle, by file stem.
fn bundled_scene_stems() -> std::collections::BTreeSet<String> {
    let mut out = std::collections::BTreeSet::new();
    for dir in ["scenes", "scenes/regression"] {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                out.insert(p.file_stem().unwrap().to_string_lossy().into_owned());
            }
        }
    }
    out
}

#[test]
fn the_performance_tables_cover_every_bundled_scene() {
    // docs/PERFORMANCE.md's `ameoba bench` table has one row per bundled scene, no more,
    // no fewer (a scene added without measuring it, or a table of another set, fails).
    let perf = std::fs::read_to_string("docs/PERFORMANCE.md").unwrap();
    let table = &perf[perf.find("| entry | us_per_step |").expect("the bench table")..];
    let rows: std::collections::BTreeSet<String> = table
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.split('|').nth(1).unwrap().trim().to_string())
        .collect();
    let scenes = bundled_scene_stems();
    assert_eq!(
        rows, scenes,
        "docs/PERFORMANCE.md's bench table against the bundled scenes"
    );
    // Where the document counts the bundled scenes, the count is right.
    let words: Vec<&str> = perf.split_whitespace().collect();
    for w in words.windows(3) {
        if w[1] == "bundled" && w[2].starts_with("scene") {
            if let Ok(n) = w[0].parse::<usize>() {
                assert_eq!(n, scenes.len(), "docs/PERFORMANCE.md says {n} bundled scenes");
            }
        }
    }
}
