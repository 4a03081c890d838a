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
