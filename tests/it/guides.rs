//! The guides' files: a ```` ```toml file=PATH ```` block shows PATH as it is (from the
//! line `from=LINE` on, when given), and the guide's check file is what the optimiser
//! writes with an `[expect]` table added.

use std::path::Path;

use crate::common::{ameoba, documents, temp_dir};
use crate::doc_blocks::blocks;

/// Each `file=` block of a Markdown text that differs from its file: `(line, why)`.
fn file_block_problems(text: &str, root: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for b in blocks(text) {
        let tags: Vec<&str> = b.info.split_whitespace().collect();
        let Some(path) = tags.iter().find_map(|t| t.strip_prefix("file=")) else {
            continue;
        };
        let body: String = b.body.iter().map(|l| format!("{l}\n")).collect();
        let Ok(file) = std::fs::read_to_string(root.join(path)) else {
            out.push(format!("line {}: {path} does not exist", b.line));
            continue;
        };
        let shown = match tags.iter().find_map(|t| t.strip_prefix("from=")) {
            None => file.as_str(),
            Some(from) => match file.find(&format!("\n{from}\n")) {
                Some(k) => &file[k + 1..],
                None => {
                    out.push(format!("line {}: {path} has no line `{from}`", b.line));
                    continue;
                }
            },
        };
        if shown != body {
            out.push(format!("line {}: the block is not {path} as it is", b.line));
        }
    }
    out
}

#[test]
fn every_file_block_shows_its_file_as_it_is() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut problems = Vec::new();
    let mut blocks = 0;
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        blocks += text.matches(" file=").count();
        problems.extend(
            file_block_problems(&text, root)
                .into_iter()
                .map(|p| format!("{}: {p}", doc.display())),
        );
    }
    assert!(blocks >= 4, "{blocks} file blocks found: the guides show their files");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // Doctored: one changed character in a shown file.
    let guide = std::fs::read_to_string(root.join("docs/guides/corridor-turn.md")).unwrap();
    let doctored = guide.replacen("width_m = 0.65", "width_m = 0.66", 1);
    assert!(!file_block_problems(&doctored, root).is_empty());
}

#[test]
fn the_guides_check_file_is_the_optimisers_scene_with_an_expect_table() {
    let dir = temp_dir("guide-best");
    let best = dir.join("best.toml");
    let out = ameoba(&[
        "optimize",
        "--b1",
        "0.65",
        "--alpha",
        "pi/2",
        "--write-scene",
        best.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let written = std::fs::read_to_string(&best).unwrap();
    let check = std::fs::read_to_string("docs/guides/corridor-turn/corner-check.toml").unwrap();
    let body = check.split_once('\n').unwrap().1; // after the `#:schema` line
    let kept = &body[..body.find("\n# Kept as a check").expect("the check's [expect] comment")];
    assert_eq!(
        kept.trim_end(),
        written.trim_end(),
        "corner-check.toml is no longer what --write-scene writes"
    );
}

/// The `$ ameoba ...` lines of the `regenerates` blocks of docs/images/README.md.
fn picture_commands() -> Vec<Vec<String>> {
    let text = std::fs::read_to_string("docs/images/README.md").unwrap();
    blocks(&text)
        .into_iter()
        .filter(|b| b.info.contains("regenerates"))
        .flat_map(|b| b.body)
        .filter_map(|l| {
            l.strip_prefix("$ ameoba ")
                .map(|c| c.split_whitespace().map(str::to_owned).collect())
        })
        .collect()
}

#[test]
fn the_map_pictures_are_what_their_commands_draw() {
    let cmds = picture_commands();
    assert!(
        cmds.len() >= 3,
        "{} picture commands found in docs/images/README.md",
        cmds.len()
    );
    let dir = temp_dir("pictures");
    for args in cmds {
        // The same command, writing into a scratch directory.
        let mut pictures = Vec::new();
        let moved: Vec<String> = args
            .iter()
            .map(|a| match a.strip_prefix("docs/images/") {
                Some(name) => {
                    pictures.push((a.clone(), dir.join(name)));
                    dir.join(name).display().to_string()
                }
                None if a.ends_with(".toml") && !a.contains('/') => dir.join(a).display().to_string(),
                None => a.clone(),
            })
            .collect();
        let refs: Vec<&str> = moved.iter().map(String::as_str).collect();
        let out = ameoba(&refs);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!pictures.is_empty(), "{args:?} draws no picture of docs/images/");
        for (committed, fresh) in pictures {
            let (a, b) = (std::fs::read(&committed).unwrap(), std::fs::read(&fresh).unwrap());
            assert!(
                a == b,
                "{committed} is not what `ameoba {}` draws now; run it again",
                args.join(" ")
            );
        }
    }
}

/// Numbers a guide's prose may give without a block of the guide showing them: settings
/// and arithmetic the prose itself explains, each with its reason.
const PROSE_NUMBERS_EXPLAINED: &[(&str, &str, &str)] = &[
    (
        "choosing-a-geometry.md",
        "0.05",
        "the optimiser's default beta grid, a setting",
    ),
    (
        "choosing-a-geometry.md",
        "0.95",
        "the optimiser's default beta grid, a setting",
    ),
    (
        "your-building.md",
        "6.825",
        "a pixel's map coordinates, worked out in the text",
    ),
    (
        "your-building.md",
        "13.775",
        "a pixel's map coordinates, worked out in the text",
    ),
    (
        "your-robot.md",
        "0.65",
        "the coefficients the fit test starts from, a setting",
    ),
];

/// The decimal numbers of a guide's prose (outside fenced blocks, inline code, figure
/// markers and section numbers) that no block of the guide shows to the same decimals:
/// `(line, number)`. A guide reads its numbers off the outputs it shows, which the suite
/// runs, so a number in the prose that no output gives has drifted.
fn unshown_prose_numbers(text: &str, root: &Path) -> Vec<(usize, String)> {
    let number = regex::Regex::new(r"(?:^|[^\w.])(\d+\.\d+)").unwrap();
    let code = regex::Regex::new(r"`[^`]*`|<!-- fig .*?<!-- /fig -->|section \d+(\.\d+)*").unwrap();
    let mut shown: Vec<String> = Vec::new();
    let mut in_block = vec![false; text.lines().count()];
    for b in blocks(text) {
        let mut body = b.body.join("\n");
        if let Some(path) = b.info.split_whitespace().find_map(|t| t.strip_prefix("file=")) {
            body.push_str(&std::fs::read_to_string(root.join(path)).unwrap_or_default());
        }
        shown.extend(number.captures_iter(&body).map(|c| c[1].to_owned()));
        for flag in in_block.iter_mut().skip(b.line - 1).take(b.body.len() + 2) {
            *flag = true;
        }
    }
    let gives = |prose: &str| {
        let d = prose.split_once('.').map_or(0, |(_, f)| f.len());
        let p: f64 = prose.parse().unwrap();
        shown.iter().any(|o| {
            o.split_once('.').is_some_and(|(_, f)| f.len() >= d)
                && format!("{:.d$}", o.parse::<f64>().unwrap()) == format!("{p:.d$}")
        })
    };
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if in_block.get(i).copied().unwrap_or(false) {
            continue;
        }
        let prose = code.replace_all(line, " ");
        for c in number.captures_iter(&prose) {
            if !gives(&c[1]) {
                out.push((i + 1, c[1].to_owned()));
            }
        }
    }
    out
}

#[test]
fn a_guides_numbers_are_the_ones_its_outputs_show() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut problems = Vec::new();
    let mut guides = 0;
    for doc in documents().into_iter().filter(|d| d.starts_with("docs/guides")) {
        guides += 1;
        let name = doc.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&doc).unwrap();
        for (line, n) in unshown_prose_numbers(&text, root) {
            if !PROSE_NUMBERS_EXPLAINED.iter().any(|(f, x, _)| *f == name && *x == n) {
                problems.push(format!("{}:{line}: {n} is in no block of the guide", doc.display()));
            }
        }
    }
    assert!(guides >= 6, "{guides} guides read");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // Doctored: the first guess's energy in the prose, off by a tenth of a joule.
    let guide = std::fs::read_to_string(root.join("docs/guides/corridor-turn.md")).unwrap();
    let doctored = guide.replacen("the first guess's 71.0 J", "the first guess's 71.1 J", 1);
    assert_ne!(doctored, guide);
    assert!(
        unshown_prose_numbers(&doctored, root).iter().any(|(_, n)| n == "71.1"),
        "a doctored prose figure is caught"
    );
}
