//! The documents' command blocks, run. Every ```` ```console ```` block of README.md and
//! docs/ (the guides included) runs through trycmd, and the output it shows is compared
//! with the real output; `[..]` may stand only for a timing or a path. A block that is
//! not meant to run says why in its info string (` ```console,ignore,viewer `), from the
//! reasons below, and the census counts them. Shell blocks in any other dress (`sh`,
//! `bash`, a bare fence) are refused, so that no command escapes the run.
//!
//! The blocks run in a scratch workspace (the repository's entries linked into a
//! directory under cargo's target tmp dir), so the files they write land there and not in
//! the checkout: the test runs itself again in that directory. `TRYCMD=overwrite cargo
//! test --release doc_blocks` rewrites the shown outputs from a fresh run.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::documents;

/// Why a block does not run, and what stands in for running it.
const REASONS: &[(&str, &str)] = &[
    ("ci", "CI runs this line itself: it must appear verbatim in .ci/run"),
    ("viewer", "opens the Rerun viewer, which needs a display"),
    ("slurm", "a Slurm batch script or submission, which needs a cluster"),
    ("network", "downloads from a package registry"),
    ("nightly", "needs a nightly toolchain and cargo-fuzz"),
    ("long", "runs for minutes, more than the suite spends on one block"),
    ("suite", "runs part of the test suite, which CI runs whole"),
    (
        "regenerates",
        "rewrites committed files, which a test holds to a fresh run",
    ),
    ("python", "runs in the Python package's venv, where pytest checks it"),
];

/// Set in the child run: the scratch workspace the blocks run in.
const WORKSPACE: &str = "AMEOBA_DOC_WORKSPACE";

/// One fenced block: where it starts, its info string and its lines.
#[derive(Debug)]
pub struct Block {
    pub line: usize,
    pub info: String,
    pub body: Vec<String>,
}

/// The fenced blocks of a Markdown text (backtick fences of three or more, as trycmd
/// reads them).
pub fn blocks(text: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<(String, Block)> = None;
    for (i, line) in text.lines().enumerate() {
        let ticks = line.chars().take_while(|&c| c == '`').count();
        match &mut open {
            None if ticks >= 3 => {
                let block = Block {
                    line: i + 1,
                    info: line[ticks..].trim().to_owned(),
                    body: vec![],
                };
                open = Some((line[..ticks].to_owned(), block));
            }
            None => {}
            Some((fence, _)) if line.starts_with(fence.as_str()) => {
                out.push(open.take().unwrap().1);
            }
            Some((_, b)) => b.body.push(line.to_owned()),
        }
    }
    out
}

/// What the census found in one text.
#[derive(Default, Debug)]
struct Census {
    run_blocks: usize,
    run_commands: usize,
    not_run: std::collections::BTreeMap<String, usize>,
    problems: Vec<String>,
}

/// An output line's `[..]` stands for a timing (digits followed by a unit of time) or a
/// path (the wildcard touches a `/` or a file name's extension).
fn wildcard_ok(line: &str) -> bool {
    let re_time = regex::Regex::new(r"\[\.\.\]\s?(s|ms|us|min|h)\b").unwrap();
    let re_path = regex::Regex::new(r"(/\[\.\.\]|\[\.\.\]/|\[\.\.\]\.[a-z]{2,5}\b)").unwrap();
    let all = line.matches("[..]").count();
    let good = re_time.find_iter(line).count() + re_path.find_iter(line).count();
    good >= all
}

/// A wall-clock timing in a command's output, as `(prefix)(figure)(unit)`: "simulated in
/// 0.7 s", "(3 expectations, 0.06 s)", "(14.7 s)". Simulated times ("t = 2.405 s", "2.99
/// s, clearance", "66.160 J in 5.61 s") are not timings and stay exact.
fn timing_patterns() -> [regex::Regex; 3] {
    [
        regex::Regex::new(r"(\b(?:[A-Za-z][a-z]+|Table \d+) in )(\d+(?:\.\d+)?)( (?:s|ms|min)\b)").unwrap(),
        regex::Regex::new(r"(, )(\d+\.\d+)( s\))").unwrap(),
        regex::Regex::new(r"(\()(\d+(?:\.\d+)?)( s\))").unwrap(),
    ]
}

/// `line` with every wall-clock timing replaced by `[..]`.
fn mask_timings(line: &str) -> String {
    let mut out = line.to_owned();
    for re in timing_patterns() {
        out = re.replace_all(&out, "${1}[..]${3}").into_owned();
    }
    out
}

/// The census of one document: every block classified, every rule applied. `ci_script`
/// is .ci/run's text, which a `ci` block's commands must appear in.
fn census(name: &str, text: &str, ci_script: &str) -> Census {
    let mut c = Census::default();
    // An indented code block cannot carry an info string: a command there escapes the run.
    let mut fenced = false;
    for (i, l) in text.lines().enumerate() {
        if l.starts_with("```") {
            fenced = !fenced;
        } else if !fenced && l.starts_with("    ") {
            let t = l.trim_start();
            if ["$ ", "ameoba ", "cargo ", "pip ", "python ", "bash "]
                .iter()
                .any(|p| t.starts_with(p))
            {
                c.problems.push(format!(
                    "{name}:{}: a command in an indented code block: fence it as `console` or `console,ignore,REASON`",
                    i + 1
                ));
            }
        }
    }
    for b in blocks(text) {
        let at = format!("{name}:{}", b.line);
        let mut tags = b.info.split(',').map(str::trim);
        let lang = tags.next().unwrap_or("");
        let tags: Vec<&str> = tags.collect();
        match lang {
            "" | "sh" | "bash" | "shell" | "zsh" => c.problems.push(format!(
                "{at}: a `{}` block: commands go in a `console` block (it runs) or \
                 `console,ignore,REASON` (it does not), anything else in `text`",
                if lang.is_empty() { "bare" } else { lang }
            )),
            "console" | "trycmd" if tags.contains(&"ignore") => {
                let reasons: Vec<&&str> = tags.iter().filter(|t| **t != "ignore").collect();
                match reasons.as_slice() {
                    [r] if REASONS.iter().any(|(k, _)| k == *r) => {
                        *c.not_run.entry(r.to_string()).or_default() += 1;
                        if **r == "ci" {
                            for cmd in b.body.iter().filter_map(|l| l.strip_prefix("$ ")) {
                                if !ci_script.lines().any(|l| l.trim() == cmd.trim()) {
                                    c.problems
                                        .push(format!("{at}: `{cmd}` is marked `ci` but is not a line of .ci/run"));
                                }
                            }
                        }
                    }
                    _ => c.problems.push(format!(
                        "{at}: `{}` does not run, so it names one reason, one of {:?}",
                        b.info,
                        REASONS.iter().map(|(k, _)| *k).collect::<Vec<_>>()
                    )),
                }
            }
            "console" | "trycmd" => {
                c.run_blocks += 1;
                for (k, l) in b.body.iter().enumerate() {
                    let here = format!("{name}:{}", b.line + 1 + k);
                    if let Some(cmd) = l.strip_prefix("$ ") {
                        c.run_commands += 1;
                        if !cmd.starts_with("ameoba ") {
                            c.problems
                                .push(format!("{here}: `{cmd}`: a block that runs runs `ameoba` only"));
                        }
                        let words: Vec<String> = cmd.split_whitespace().map(str::to_owned).collect();
                        for w in words.windows(2) {
                            let writes = ["--out", "--png", "--rrd", "--csv", "--junit", "--json", "--rrd-dir"];
                            let top = w[1].split('/').next().unwrap_or("");
                            if writes.contains(&w[0].as_str()) && w[1].contains('/') && Path::new(top).exists() {
                                c.problems.push(format!(
                                    "{here}: `{} {}` would write into the repository's {top}/",
                                    w[0], w[1]
                                ));
                            }
                        }
                    } else if mask_timings(l) != *l {
                        c.problems.push(format!(
                            "{here}: a timing shown exactly, which the next run will not repeat: \
                             `[..]` for it (`TRYCMD=overwrite` does this): {l}"
                        ));
                    } else if l.trim() == "..." {
                        c.problems.push(format!(
                            "{here}: `...` elides lines; only timings and paths may be wildcards"
                        ));
                    } else if l.contains("[..]") && !wildcard_ok(l) {
                        c.problems.push(format!(
                            "{here}: `[..]` stands for something other than a timing or a path: {l}"
                        ));
                    }
                }
            }
            "text" => {
                if let Some(l) = b.body.iter().find(|l| l.starts_with("$ ")) {
                    c.problems.push(format!(
                        "{at}: a `text` block shows a command (`{l}`): make it `console`"
                    ));
                }
            }
            _ => {}
        }
    }
    c
}

#[test]
fn every_command_block_is_run_or_marked_with_its_reason() {
    let ci = std::fs::read_to_string(".ci/run").unwrap();
    let mut total = Census::default();
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        let c = census(&doc.display().to_string(), &text, &ci);
        total.run_blocks += c.run_blocks;
        total.run_commands += c.run_commands;
        for (k, n) in c.not_run {
            *total.not_run.entry(k).or_default() += n;
        }
        total.problems.extend(c.problems);
    }
    let marked: usize = total.not_run.values().sum();
    println!(
        "{} blocks run ({} commands); {marked} marked not to run: {:?}",
        total.run_blocks, total.run_commands, total.not_run
    );
    assert!(total.problems.is_empty(), "{}", total.problems.join("\n"));
    assert!(total.run_blocks > 0, "no console block found: the census reads nothing");
}

#[test]
fn the_census_refuses_a_bare_block_an_unmarked_skip_and_a_stray_wildcard() {
    let ci = "cargo test --release\n";
    let good = "```console\n$ ameoba run x.toml\nwrote out.csv ([..] s)\n```\n\
                ```console,ignore,ci\n$ cargo test --release\n```\n";
    let c = census("good.md", good, ci);
    assert!(c.problems.is_empty(), "{:?}", c.problems);
    assert_eq!((c.run_blocks, c.run_commands, c.not_run.get("ci")), (1, 1, Some(&1)));
    for (doctored, why) in [
        ("```sh\nameoba run x.toml\n```\n", "a `sh` block"),
        ("```\n$ ameoba run x.toml\n```\n", "a `bare` block"),
        ("```console,ignore\n$ rerun x.rrd\n```\n", "names one reason"),
        ("```console,ignore,because\n$ rerun x.rrd\n```\n", "names one reason"),
        ("```console,ignore,ci\n$ cargo bench\n```\n", "not a line of .ci/run"),
        (
            "```console\n$ ameoba run x.toml\nradius [..] m\n```\n",
            "other than a timing",
        ),
        ("```console\n$ ameoba run x.toml\n...\n```\n", "elides lines"),
        ("```console\n$ rerun x.rrd\n```\n", "runs `ameoba` only"),
        (
            "```console\n$ ameoba run x.toml --out docs/x\n```\n",
            "write into the repository",
        ),
        ("```text\n$ ameoba run x.toml\n```\n", "a `text` block shows a command"),
        ("Run it:\n\n    ameoba run x.toml\n", "an indented code block"),
        (
            "```console\n$ ameoba check x\nok x.toml (3 expectations, 0.05 s)\n```\n",
            "a timing shown exactly",
        ),
    ] {
        let c = census("doctored.md", doctored, ci);
        assert!(
            c.problems.iter().any(|p| p.contains(why)),
            "{doctored:?} should be refused ({why}), got {:?}",
            c.problems
        );
    }
}

/// The scratch workspace: every top-level entry of the repository but `target` and
/// `.git`, linked into an empty directory.
fn workspace() -> PathBuf {
    let ws = Path::new(env!("CARGO_TARGET_TMPDIR")).join("doc-blocks");
    let _ = std::fs::remove_dir_all(&ws);
    std::fs::create_dir_all(&ws).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for e in std::fs::read_dir(root).unwrap() {
        let e = e.unwrap();
        let name = e.file_name();
        if name == "target" || name == ".git" || name.to_string_lossy().starts_with(".venv") {
            continue;
        }
        std::os::unix::fs::symlink(e.path(), ws.join(&name)).unwrap();
    }
    ws
}

#[test]
fn every_console_block_runs_and_shows_its_real_output() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    if std::env::var_os(WORKSPACE).is_none() {
        // The parent: make the workspace and run this test again inside it.
        let ws = workspace();
        let out = Command::new(std::env::current_exe().unwrap())
            .args([
                "doc_blocks::every_console_block_runs_and_shows_its_real_output",
                "--exact",
            ])
            .args(["--nocapture", "--test-threads=1"])
            .current_dir(&ws)
            .env(WORKSPACE, &ws)
            .output()
            .unwrap();
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        println!("{text}");
        assert!(out.status.success(), "the documents' console blocks failed (above)");
        assert!(text.contains("1 passed"), "the child ran no test:\n{text}");
        return;
    }
    let cases = trycmd::TestCases::new();
    cases.register_bin("ameoba", trycmd::schema::Bin::Path(env!("CARGO_BIN_EXE_ameoba").into()));
    cases.env("NO_COLOR", "1");
    for doc in documents() {
        cases.case(root.join(doc));
    }
    cases.run();
    // `TRYCMD=overwrite` writes the outputs as they came; their timings become `[..]`.
    if std::env::var("TRYCMD").is_ok_and(|v| v == "overwrite") {
        for doc in documents() {
            let path = root.join(&doc);
            let text = std::fs::read_to_string(&path).unwrap();
            let masked = mask_console_timings(&text);
            if masked != text {
                std::fs::write(&path, masked).unwrap();
            }
        }
    }
}

/// `text` with the timings of its console blocks' output lines masked.
fn mask_console_timings(text: &str) -> String {
    let mut out = String::new();
    let mut in_console = false;
    let mut in_other = false;
    for line in text.split_inclusive('\n') {
        let ticks = line.chars().take_while(|&c| c == '`').count();
        if ticks >= 3 {
            if in_console || in_other {
                (in_console, in_other) = (false, false);
            } else {
                let info = line[ticks..].trim();
                in_console = info == "console" || info == "trycmd";
                in_other = !in_console;
            }
            out.push_str(line);
        } else if in_console && !line.starts_with("$ ") {
            out.push_str(&mask_timings(line));
        } else {
            out.push_str(line);
        }
    }
    out
}

/// The `$ ` commands of a text's console blocks that run.
fn run_commands(text: &str) -> Vec<String> {
    blocks(text)
        .into_iter()
        .filter(|b| b.info == "console" || b.info == "trycmd")
        .flat_map(|b| {
            b.body
                .into_iter()
                .filter_map(|l| l.strip_prefix("$ ").map(str::to_owned))
        })
        .collect()
}

/// The README's tour: each `| \`ameoba ...\` | what | DOC |` row, with the problems found.
fn tour_problems(readme: &str, read: impl Fn(&str) -> Option<String>) -> (usize, Vec<String>) {
    let re = regex::Regex::new(r"^\| `(ameoba [^`]+)` \| [^|]+ \| ([\w./-]+\.md) \|$").unwrap();
    let mut rows = 0;
    let mut problems = Vec::new();
    for line in readme.lines() {
        if let Some(c) = re.captures(line) {
            rows += 1;
            match read(&c[2]) {
                None => problems.push(format!("`{}`: {} does not exist", &c[1], &c[2])),
                Some(doc) if !run_commands(&doc).iter().any(|r| r == &c[1]) => {
                    problems.push(format!("`{}` is not a command that runs in {}", &c[1], &c[2]))
                }
                Some(_) => {}
            }
        }
    }
    (rows, problems)
}

#[test]
fn every_command_of_the_readme_tour_runs_in_the_document_it_names() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    let (rows, problems) = tour_problems(&readme, |p| std::fs::read_to_string(p).ok());
    assert!(
        rows >= 6,
        "the README's tour table has {rows} rows: the pattern reads nothing"
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // Doctored: a command that no block runs.
    let doctored = readme.replace(
        "ameoba optimize --b1 0.65 --alpha pi/2`",
        "ameoba optimize --b1 0.66 --alpha pi/2`",
    );
    let (_, p) = tour_problems(&doctored, |p| std::fs::read_to_string(p).ok());
    assert!(p.iter().any(|p| p.contains("--b1 0.66")), "{p:?}");
}
