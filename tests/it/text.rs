//! What the repository says of itself: every citation of docs/MODEL.md names a section
//! that exists, nothing refers to a file outside the repository, and the text a user
//! reads (README, docs/, `--help`, the schemas' descriptions) speaks of the project, not
//! of how it was built (no issue numbers, no "rounds" or "sessions"). Each rule is shown
//! to fail on doctored text.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::common::ameoba;

/// Every text file under the given roots (relative to the repository), sorted.
fn files(roots: &[&str], exts: &[&str]) -> Vec<PathBuf> {
    fn walk(p: &Path, exts: &[&str], out: &mut Vec<PathBuf>) {
        if p.is_dir() {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if matches!(name, "target" | "corpus" | "artifacts" | ".git") {
                return;
            }
            let mut entries: Vec<_> = std::fs::read_dir(p).unwrap().map(|e| e.unwrap().path()).collect();
            entries.sort();
            for e in entries {
                walk(&e, exts, out);
            }
        } else if p
            .extension()
            .and_then(|x| x.to_str())
            .is_some_and(|x| exts.contains(&x))
        {
            out.push(p.to_path_buf());
        }
    }
    let mut out = Vec::new();
    for r in roots {
        walk(Path::new(r), exts, &mut out);
    }
    out
}

/// The sources a reader of the code or the docs meets.
fn repository_text() -> Vec<(String, String)> {
    let mut out = Vec::new();
    let roots = [
        "src", "assets", "docs", "scenes", "tests", "benches", "examples", "fuzz", ".ci",
    ];
    let exts = ["rs", "toml", "json", "md", "py", "sh", "txt", "cff"];
    let mut paths = files(&roots, &exts);
    for top in ["README.md", "CHANGELOG.md", "CITATION.cff", "Cargo.toml", "build.rs"] {
        if Path::new(top).exists() {
            paths.push(PathBuf::from(top));
        }
    }
    for p in paths {
        if let Ok(t) = std::fs::read_to_string(&p) {
            out.push((p.display().to_string(), t));
        }
    }
    out
}

/// The section numbers docs/MODEL.md defines (`## 5.` and `### 5.1`).
fn model_sections(model_md: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in model_md.lines() {
        let rest = line.trim_start_matches('#');
        if rest.len() == line.len() || !rest.starts_with(' ') {
            continue;
        }
        let num: String = rest
            .trim()
            .chars()
            .take_while(|c| c.is_ascii_digit() || *c == '.')
            .collect();
        let num = num.trim_end_matches('.');
        if !num.is_empty() {
            out.insert(num.to_string());
        }
    }
    out
}

/// Text with line breaks inside comments joined, so that a citation broken across lines
/// (`docs/MODEL.md` at the end of one comment line, `section 5` at the start of the next)
/// reads as one.
fn joined(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let t = line.trim_start();
        let t = ["//!", "///", "//", "#", "*"]
            .iter()
            .find_map(|m| t.strip_prefix(m))
            .unwrap_or(t);
        out.push_str(t.trim());
        out.push(' ');
    }
    out
}

/// Every citation of the model in `text`: `(what it says, section numbers cited)`; a
/// citation without `docs/` before it is an error (`Err`), since the file is there.
fn citations(text: &str) -> Vec<Result<(String, Vec<String>), String>> {
    let t = joined(text);
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = t[from..].find("MODEL.md") {
        let at = from + k;
        from = at + "MODEL.md".len();
        let before = &t[..at];
        let context = t[at.saturating_sub(20)..(at + 40).min(t.len())].to_string();
        if !before.ends_with("docs/") {
            out.push(Err(context));
            continue;
        }
        let rest = t[from..].trim_start_matches('`').trim_start();
        let rest = match rest.strip_prefix("sections ").or_else(|| rest.strip_prefix("section ")) {
            Some(r) => r,
            None => {
                out.push(Ok((context, Vec::new())));
                continue;
            }
        };
        // Numbers separated by ", " or " and ".
        let mut nums = Vec::new();
        let mut r = rest;
        loop {
            let n: String = r.chars().take_while(|c| c.is_ascii_digit() || *c == '.').collect();
            let n = n.trim_end_matches('.').to_string();
            if n.is_empty() {
                break;
            }
            r = &r[n.len()..];
            nums.push(n);
            if let Some(x) = r.strip_prefix(", ").or_else(|| r.strip_prefix(" and ")) {
                if x.starts_with(|c: char| c.is_ascii_digit()) {
                    r = x;
                    continue;
                }
            }
            break;
        }
        out.push(Ok((context, nums)));
    }
    out
}

/// The broken citations among `texts`, as `file: what it says`.
fn broken_citations(texts: &[(String, String)], sections: &BTreeSet<String>) -> Vec<String> {
    let mut bad = Vec::new();
    for (name, text) in texts {
        if name == "docs/MODEL.md" || name.ends_with("tests/it/text.rs") {
            continue;
        }
        for c in citations(text) {
            match c {
                Err(ctx) => bad.push(format!("{name}: `{ctx}` does not say docs/MODEL.md")),
                Ok((ctx, nums)) => {
                    for n in nums {
                        if !sections.contains(&n) {
                            bad.push(format!("{name}: `{ctx}` cites section {n}, which docs/MODEL.md lacks"));
                        }
                    }
                }
            }
        }
    }
    bad
}

#[test]
fn every_citation_of_the_model_names_a_section_that_exists() {
    let model = std::fs::read_to_string("docs/MODEL.md").expect("docs/MODEL.md ships with the code");
    let sections = model_sections(&model);
    for s in [
        "2", "3", "4.2", "5.1", "5.2", "6", "7.1", "7.2", "8.2", "8.3", "10.1", "10.2",
    ] {
        assert!(sections.contains(s), "docs/MODEL.md has no section {s}: {sections:?}");
    }
    let texts = repository_text();
    let cited: usize = texts
        .iter()
        .map(|(_, t)| {
            citations(t)
                .iter()
                .filter(|c| c.as_ref().is_ok_and(|(_, n)| !n.is_empty()))
                .count()
        })
        .sum();
    assert!(
        cited >= 30,
        "only {cited} citations found: is the scan reading the sources?"
    );
    let bad = broken_citations(&texts, &sections);
    assert!(
        bad.is_empty(),
        "citations of docs/MODEL.md that resolve to nothing:\n{}",
        bad.join("\n")
    );

    // The check can fail: a section that does not exist, a citation without its path.
    let doctored = vec![
        (
            "a.rs".to_string(),
            "//! as in docs/MODEL.md\n//! section 14.4, and".to_string(),
        ),
        ("b.md".to_string(), "see MODEL.md section 5".to_string()),
        ("c.md".to_string(), "docs/MODEL.md sections 2 and 13".to_string()),
    ];
    let bad = broken_citations(&doctored, &sections);
    assert_eq!(bad.len(), 3, "{bad:?}");
}

/// References to places outside the repository, as `file: the reference`.
fn outside_references(texts: &[(String, String)]) -> Vec<String> {
    let mut bad = Vec::new();
    for (name, text) in texts {
        if name.ends_with("tests/it/text.rs") {
            continue;
        }
        // (Spelled in pieces, so that this file does not point outside the repository.)
        let parent_shared = format!("{}/shared", "..");
        for pat in [parent_shared.as_str(), "shared/MODEL", "/work/", "/root/", "/home/"] {
            for (k, _) in text.match_indices(pat) {
                let line = text[..k].matches('\n').count() + 1;
                bad.push(format!("{name}:{line}: {pat}"));
            }
        }
    }
    bad
}

#[test]
fn nothing_refers_to_a_file_outside_the_repository() {
    let bad = outside_references(&repository_text());
    assert!(bad.is_empty(), "references outside the repository:\n{}", bad.join("\n"));
    let doctored = vec![(
        "x.toml".to_string(),
        format!("# See {}/shared/MODEL.md section 4.", ".."),
    )];
    assert_eq!(outside_references(&doctored).len(), 2);
}

/// The words of `text`, lower case, split at anything but letters, digits and `-`.
fn words(text: &str) -> Vec<String> {
    text.split(|c: char| !(c.is_alphanumeric() || c == '-'))
        .filter(|w| !w.is_empty())
        .map(|w| w.to_lowercase())
        .collect()
}

/// Words about how the project was built, in `text`: each as the phrase found.
fn process_words(text: &str) -> Vec<String> {
    let w = words(text);
    let number = |s: &str| {
        s.trim_start_matches('#')
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit())
    };
    let mut out = Vec::new();
    for (k, word) in w.iter().enumerate() {
        let next = w.get(k + 1).map(String::as_str).unwrap_or("");
        let prev = if k > 0 { w[k - 1].as_str() } else { "" };
        let phrase = || format!("{prev} {word} {next}").trim().to_string();
        match word.as_str() {
            "issue" | "issues" | "task" | "tasks" if number(next) => out.push(phrase()),
            w if w.starts_with("pre-issue") || w.starts_with("post-issue") => out.push(phrase()),
            "round" | "rounds"
                if matches!(prev, "this" | "last" | "next" | "previous" | "earlier" | "every") || number(next) =>
            {
                out.push(phrase())
            }
            "session" | "sessions" => out.push(phrase()),
            _ => {}
        }
    }
    out
}

#[test]
fn process_words_are_found_and_ordinary_words_are_not() {
    for doctored in [
        "as issue 15 pinned it",
        "the pre-issue-17 figures",
        "measured this round",
        "unlike last round,",
        "in round 3",
        "this session's numbers",
        "see task 4",
    ] {
        assert_eq!(process_words(doctored).len(), 1, "{doctored}");
    }
    for fine in [
        "f32 round-off, rounded down to 5 ms",
        "an issue tracker",
        "a round trip",
        "Table 2's 48 cells",
    ] {
        assert!(process_words(fine).is_empty(), "{fine}: {:?}", process_words(fine));
    }
}

/// What a user reads: README, docs/, `--help` of every command, schema descriptions.
fn user_facing_text() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for p in files(&["docs"], &["md"]).into_iter().chain(
        ["README.md", "CHANGELOG.md", "CITATION.cff"]
            .iter()
            .map(PathBuf::from)
            .filter(|p| p.exists()),
    ) {
        let mut text = std::fs::read_to_string(&p).unwrap();
        if p.extension().is_some_and(|x| x == "cff") {
            // CITATION.cff's `issue: 2` is the journal's issue, a field of the format.
            text = text.replace("issue: ", "journal-issue: ");
        }
        out.push((p.display().to_string(), text));
    }
    for p in files(&["assets/schemas"], &["json"]) {
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let mut descriptions = String::new();
        fn collect(v: &serde_json::Value, out: &mut String) {
            match v {
                serde_json::Value::Object(m) => {
                    for (k, x) in m {
                        if k == "description" || k == "title" {
                            if let Some(s) = x.as_str() {
                                out.push_str(s);
                                out.push('\n');
                            }
                        }
                        collect(x, out);
                    }
                }
                serde_json::Value::Array(a) => a.iter().for_each(|x| collect(x, out)),
                _ => {}
            }
        }
        collect(&v, &mut descriptions);
        out.push((p.display().to_string(), descriptions));
    }
    let help = String::from_utf8(ameoba(&["--help"]).stdout).unwrap();
    let commands: Vec<String> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .filter(|c| c != "help")
        .collect();
    assert!(commands.len() >= 10, "{help}");
    out.push(("ameoba --help".into(), help));
    for c in commands {
        let h = String::from_utf8(ameoba(&[&c, "--help"]).stdout).unwrap();
        out.push((format!("ameoba {c} --help"), h));
    }
    out
}

#[test]
fn user_facing_text_speaks_of_the_project_not_of_how_it_was_built() {
    let texts = user_facing_text();
    assert!(texts.len() >= 20, "{}", texts.len());
    let mut bad = Vec::new();
    for (name, text) in &texts {
        for p in process_words(text) {
            bad.push(format!("{name}: \"{p}\""));
        }
    }
    assert!(bad.is_empty(), "process words in user-facing text:\n{}", bad.join("\n"));
}
