//! Cross-references in the documentation resolve: every "section N" names a heading of
//! the file it points to, every repository path a document names exists, every `ameoba
//! SUBCOMMAND --flag` it shows is in that command's `--help`, and every subcommand has
//! its row and its section in docs/CLI.md.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::common::{ameoba, documents};

/// The numbers of a document's numbered headings (`## 12. Occupancy maps` gives `12`,
/// `### 12.4 Where` gives `12.4`).
fn heading_numbers(text: &str) -> BTreeSet<String> {
    let re = regex::Regex::new(r"^#+\s+(\d+(?:\.\d+)*)[.\s]").unwrap();
    text.lines()
        .filter_map(|l| re.captures(l).map(|c| c[1].to_owned()))
        .collect()
}

/// Each "section N" or "§N" in `text` that is not the paper's, with the document it
/// points to: the nearest `*.md` named in the 40 characters before it, else `own`.
fn section_refs(own: &Path, text: &str) -> Vec<(usize, String, PathBuf)> {
    let re = regex::Regex::new(r"(?:section|§)\s*(\d+(?:\.\d+)*)").unwrap();
    let md = regex::Regex::new(r"([\w./-]+\.md)").unwrap();
    let mut out = Vec::new();
    for m in re.captures_iter(text) {
        let whole = m.get(0).unwrap();
        let start = whole.start();
        let before = &text[text.floor_char_boundary(start.saturating_sub(40))..start];
        if before.contains("paper") {
            continue;
        }
        let line = text[..start].matches('\n').count() + 1;
        let target = match md.captures_iter(before).last() {
            None => own.to_owned(),
            Some(c) => {
                let name = &c[1];
                let candidates = [
                    own.parent().unwrap().join(name),
                    PathBuf::from(name),
                    Path::new("docs").join(name),
                ];
                candidates
                    .into_iter()
                    .find(|p| p.exists())
                    .unwrap_or_else(|| PathBuf::from(name))
            }
        };
        out.push((line, m[1].trim_end_matches('.').to_owned(), target));
    }
    out
}

/// What is wrong with the section references of `docs`: (document, its text) pairs.
fn bad_sections(docs: &[(PathBuf, String)]) -> Vec<String> {
    let mut bad = Vec::new();
    for (path, text) in docs {
        for (line, n, target) in section_refs(path, text) {
            let Ok(t) = std::fs::read_to_string(&target)
                .or_else(|e| docs.iter().find(|(p, _)| p == &target).map(|(_, t)| t.clone()).ok_or(e))
            else {
                bad.push(format!(
                    "{}:{line}: section {n} of {}, which does not exist",
                    path.display(),
                    target.display()
                ));
                continue;
            };
            if !heading_numbers(&t).contains(&n) {
                bad.push(format!(
                    "{}:{line}: section {n} is not a heading of {}",
                    path.display(),
                    target.display()
                ));
            }
        }
    }
    bad
}

#[test]
fn every_section_reference_names_a_heading_of_its_document() {
    let docs: Vec<(PathBuf, String)> = documents()
        .into_iter()
        .map(|p| {
            let t = std::fs::read_to_string(&p).unwrap();
            (p, t)
        })
        .collect();
    let bad = bad_sections(&docs);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    // The check sees a reference to a section that is not there.
    let doctored = vec![(
        PathBuf::from("docs/X.md"),
        "## 1. One\nSee docs/NO-SUCH.md section 2.\nThe heading above, which this text names from well away, is section 1.\n".to_owned(),
    )];
    assert_eq!(bad_sections(&doctored).len(), 1, "{:?}", bad_sections(&doctored));
}

#[test]
fn every_repository_path_a_document_names_exists() {
    let re = regex::Regex::new(
        r"(?:^|[^\w./-])((?:src|docs|scenes|assets|tests|benches|python|examples|fuzz|\.ci)/[\w./*{},-]*[\w*/}])",
    )
    .unwrap();
    let mut bad = Vec::new();
    for p in documents() {
        let text = std::fs::read_to_string(&p).unwrap();
        for c in re.captures_iter(&text) {
            let name = c[1].trim_end_matches('.');
            let last = name.rsplit('/').next().unwrap_or("");
            // Patterns and placeholders (`*.toml`, `fig{7,8}.toml`, `NAME.csv`).
            if name.contains(['*', '{', '<'])
                || last.chars().filter(char::is_ascii_uppercase).count() >= 3 && !last.ends_with(".md")
            {
                continue;
            }
            if !(Path::new(name).exists() || p.parent().unwrap().join(name).exists()) {
                let line = text[..c.get(1).unwrap().start()].matches('\n').count() + 1;
                bad.push(format!("{}:{line}: {name}", p.display()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "paths that are not in the repository:\n{}",
        bad.join("\n")
    );
}

/// Every subcommand (with `design merge`) and the flags its `--help` lists.
fn subcommand_flags() -> BTreeMap<String, BTreeSet<String>> {
    let flag = regex::Regex::new(r"--[a-z][a-z0-9-]*").unwrap();
    let help = String::from_utf8(ameoba(&["--help"]).stdout).unwrap();
    let subs: Vec<String> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .filter(|s| s != "help")
        .collect();
    assert!(subs.len() > 10, "{help}");
    subs.into_iter()
        .map(|s| {
            let mut text = String::from_utf8(ameoba(&[&s, "--help"]).stdout).unwrap();
            if s == "design" {
                text += &String::from_utf8(ameoba(&["design", "merge", "--help"]).stdout).unwrap();
            }
            let mut flags: BTreeSet<String> = flag.find_iter(&text).map(|m| m.as_str().to_owned()).collect();
            flags.extend(["--help".to_owned(), "--version".to_owned()]);
            (s, flags)
        })
        .collect()
}

/// `ameoba SUB --flag ...` shown in `text` (in backticks or on a command line) whose
/// subcommand or flag does not exist.
fn bad_commands(name: &str, text: &str, flags: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    let span = regex::Regex::new(r"`([^`\n]+)`").unwrap();
    let cmd = regex::Regex::new(r"\bameoba ([a-z][a-z-]*)([^|;&#`]*)").unwrap();
    let flag = regex::Regex::new(r"(?:^|\s|\[)(--[a-z][a-z0-9-]*)").unwrap();
    let mut pieces: Vec<&str> = span.captures_iter(text).map(|c| c.get(1).unwrap().as_str()).collect();
    pieces.extend(text.lines().filter(|l| {
        let t = l.trim_start().trim_start_matches("$ ");
        t.starts_with("ameoba ")
    }));
    let mut bad = BTreeSet::new();
    for piece in pieces {
        for c in cmd.captures_iter(piece) {
            let sub = &c[1];
            let Some(known) = flags.get(sub) else {
                // Prose: "ameoba is", "ameoba turns".
                if sub.len() > 2
                    && piece.trim_start().starts_with("ameoba ")
                    && sub.chars().all(|ch| ch.is_ascii_lowercase())
                {
                    bad.insert(format!("{name}: `ameoba {sub}` is no subcommand: {piece}"));
                }
                continue;
            };
            // After ` -- ` come another command's arguments (`ameoba timing -- optimize
            // --table`): that command is checked instead.
            let (own, inner) = c[2].split_once(" -- ").map_or((&c[2], None), |(a, b)| (a, Some(b)));
            for f in flag.captures_iter(own) {
                if !known.contains(&f[1]) {
                    bad.insert(format!("{name}: `ameoba {sub}` has no {}: {piece}", &f[1]));
                }
            }
            if let Some(inner) = inner {
                bad.extend(bad_commands(name, &format!("ameoba {inner}"), flags));
            }
        }
    }
    bad.into_iter().collect()
}

#[test]
fn every_command_a_document_shows_exists_with_its_flags() {
    let flags = subcommand_flags();
    let mut bad = Vec::new();
    for p in documents() {
        let text = std::fs::read_to_string(&p).unwrap();
        bad.extend(bad_commands(&p.display().to_string(), &text, &flags));
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    // The check sees a flag that is not there.
    assert_eq!(
        bad_commands("x", "`ameoba run scene.toml --no-such-flag`", &flags).len(),
        1
    );
    // Every subcommand has its row in docs/CLI.md's table and a section of its own.
    let cli = std::fs::read_to_string("docs/CLI.md").unwrap();
    for sub in flags.keys() {
        assert!(
            cli.contains(&format!("| `{sub}")),
            "docs/CLI.md's command table lacks `{sub}`"
        );
        let heading = cli
            .lines()
            .any(|l| l.starts_with("## ") && l.contains(&format!("`{sub}`")));
        assert!(heading, "docs/CLI.md has no section for `{sub}`");
    }
}

/// `pattern` with its `{a,b}` alternatives spelled out.
fn expand(pattern: &str) -> Vec<String> {
    match (pattern.find('{'), pattern.find('}')) {
        (Some(a), Some(b)) if a < b => pattern[a + 1..b]
            .split(',')
            .flat_map(|alt| expand(&format!("{}{alt}{}", &pattern[..a], &pattern[b + 1..])))
            .collect(),
        _ => vec![pattern.to_owned()],
    }
}

/// Whether `path` matches `pattern`, where `*` stands for any run of characters but `/`.
fn matches(pattern: &str, path: &str) -> bool {
    let re = format!("^{}$", regex::escape(pattern).replace(r"\*", "[^/]*"));
    regex::Regex::new(&re).is_ok_and(|r| r.is_match(path))
}

fn bundled(dir: &str, ext: &str) -> Vec<String> {
    fn walk(dir: &Path, ext: &str, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, ext, out);
            } else if p.extension().is_some_and(|x| x == ext) {
                out.push(p.display().to_string());
            }
        }
    }
    let mut out = Vec::new();
    walk(Path::new(dir), ext, &mut out);
    out.sort();
    out
}

#[test]
fn every_bundled_scene_and_map_is_described_in_a_document() {
    let re = regex::Regex::new(r"((?:scenes|assets)/[\w./*{},-]+)").unwrap();
    let mut patterns = Vec::new();
    for p in documents() {
        let text = std::fs::read_to_string(&p).unwrap();
        for c in re.captures_iter(&text) {
            patterns.extend(expand(c[1].trim_end_matches(['.', ','])));
        }
    }
    let described = |f: &str| patterns.iter().any(|p| p == f || matches(p, f));
    let mut files = bundled("scenes", "toml");
    files.extend(bundled("assets/maps", "yaml"));
    let missing: Vec<&String> = files.iter().filter(|f| !described(f)).collect();
    assert!(missing.is_empty(), "named in no document: {missing:?}");
    assert!(files.len() > 50, "{files:?}");
    // A file no document names is seen.
    assert!(!described("scenes/nowhere/unnamed.toml"));
    assert!(matches(
        "assets/maps/real/*/*.yaml",
        "assets/maps/real/uos_cic/cic.yaml"
    ));
}
