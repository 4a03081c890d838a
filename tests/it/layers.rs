//! The layer rule of docs/ARCHITECTURE.md, enforced: every `crate::...` (and `super::...`)
//! path in `src/` names a module of its own layer or of a layer below; no import cycles
//! between top-level modules; `src/lib.rs` declares exactly the modules listed here, so a
//! new module must be given its place. Comments and string literals are not paths.
//!
//! The checker is tested on doctored sources too (an upward import, a cycle, an
//! unplaced module), so that it can be seen to fail.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, lowest first. A module may import its own layer and the layers below.
const LAYERS: &[(&str, &[&str])] = &[
    ("base", &["error", "interrupt"]),
    ("spec", &["spec"]),
    ("data", &["data"]),
    ("model", &["model"]),
    ("control", &["control"]),
    ("sim", &["sim"]),
    ("measure", &["measure"]),
    ("run", &["run"]),
    ("output", &["output"]),
    ("batch", &["batch"]),
    ("analysis", &["analysis"]),
    ("cli", &["cli"]),
];

fn rank(module: &str) -> Option<usize> {
    LAYERS.iter().position(|(_, ms)| ms.contains(&module))
}

/// Source text with comments and the contents of string and char literals blanked out
/// (newlines kept, so line numbers stay right).
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let blank = |ch: char| if ch == '\n' { '\n' } else { ' ' };
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            let mut depth = 0;
            loop {
                if i >= c.len() {
                    break;
                }
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(c[i]));
                    i += 1;
                }
            }
        } else if c[i] == 'r'
            && (next == Some('"') || next == Some('#'))
            && !c
                .get(i.wrapping_sub(1))
                .is_some_and(|p| p.is_alphanumeric() || *p == '_')
        {
            // A raw string r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            out.push_str(&" ".repeat(j + 1 - i));
            i = j + 1;
            while i < c.len() {
                if c[i] == '"' && (0..hashes).all(|k| c.get(i + 1 + k) == Some(&'#')) {
                    out.push_str(&" ".repeat(1 + hashes));
                    i += 1 + hashes;
                    break;
                }
                out.push(blank(c[i]));
                i += 1;
            }
        } else if c[i] == '"' {
            out.push(' ');
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < c.len() {
                    out.push(blank(c[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c[i] == '\'' {
            // A char literal ('x', '\n', '\''), or a lifetime ('a).
            if next == Some('\\') {
                let mut j = i + 2;
                while j < c.len() && c[j] != '\'' {
                    j += 1;
                }
                out.push_str(&" ".repeat(j + 1 - i));
                i = j + 1;
            } else if c.get(i + 2) == Some(&'\'') {
                out.push_str("   ");
                i += 3;
            } else {
                out.push('\'');
                i += 1;
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The module path of a file under `src/`: `sim/ground.rs` -> `[sim, ground]`,
/// `sim/mod.rs` -> `[sim]`.
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    if let Some(last) = parts.pop() {
        let stem = last.trim_end_matches(".rs").to_owned();
        if stem != "mod" {
            parts.push(stem);
        }
    }
    parts
}

fn ident_at(chars: &[char], mut i: usize) -> (String, usize) {
    let mut s = String::new();
    while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
        s.push(chars[i]);
        i += 1;
    }
    (s, i)
}

/// The top-level modules a file's code names, with the line of each mention.
fn references(rel: &Path, text: &str) -> Vec<(String, usize)> {
    let code = code_only(text);
    let chars: Vec<char> = code.chars().collect();
    let here = module_path(rel);
    let mut out = Vec::new();
    let mut line = 1;
    let mut i = 0;
    let word_start =
        |i: usize| i == 0 || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '_' || chars[i - 1] == ':');
    while i < chars.len() {
        if chars[i] == '\n' {
            line += 1;
            i += 1;
            continue;
        }
        if !word_start(i) || !(chars[i].is_alphabetic()) {
            i += 1;
            continue;
        }
        let (word, end) = ident_at(&chars, i);
        let colons = |j: usize| chars.get(j) == Some(&':') && chars.get(j + 1) == Some(&':');
        if (word == "crate" || word == "super") && colons(end) {
            // Resolve the path's first module below the crate root.
            let mut base: Vec<String> = if word == "crate" {
                Vec::new()
            } else {
                let mut b = here.clone();
                b.pop();
                b
            };
            let mut j = end + 2;
            loop {
                let (seg, e) = ident_at(&chars, j);
                if seg == "super" && colons(e) {
                    base.pop();
                    j = e + 2;
                } else {
                    break;
                }
            }
            if let Some(top) = base.first() {
                out.push((top.clone(), line));
            } else if chars.get(j) == Some(&'{') {
                // `crate::{a::X, b}`: the first segment of each item at depth 1.
                let mut depth = 0;
                let mut expect_item = true;
                while j < chars.len() {
                    match chars[j] {
                        '{' => {
                            depth += 1;
                            expect_item = depth == 1;
                        }
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                break;
                            }
                        }
                        ',' if depth == 1 => expect_item = true,
                        ch if ch.is_alphabetic() && expect_item && depth == 1 => {
                            let (seg, e) = ident_at(&chars, j);
                            out.push((seg, line));
                            expect_item = false;
                            j = e;
                            continue;
                        }
                        _ => {}
                    }
                    j += 1;
                }
            } else {
                let (seg, _) = ident_at(&chars, j);
                if !seg.is_empty() {
                    out.push((seg, line));
                }
            }
        }
        i = end;
    }
    out
}

/// What the checker found.
#[derive(Debug, Default)]
struct Report {
    /// Module -> the modules it imports (itself excluded).
    graph: BTreeMap<String, BTreeSet<String>>,
    /// Each rule broken, as text.
    violations: Vec<String>,
}

fn check(files: &[(PathBuf, String)], lib_rs: &str) -> Report {
    let mut r = Report::default();
    // lib.rs declares exactly the placed modules.
    let declared: BTreeSet<String> = code_only(lib_rs)
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod ").and_then(|m| m.strip_suffix(';')))
        .map(|m| m.trim().to_owned())
        .collect();
    let placed: BTreeSet<String> = LAYERS
        .iter()
        .flat_map(|(_, ms)| ms.iter().map(|m| m.to_string()))
        .collect();
    for m in declared.difference(&placed) {
        r.violations
            .push(format!("src/lib.rs declares `{m}`, which has no layer in LAYERS"));
    }
    for m in placed.difference(&declared) {
        r.violations
            .push(format!("LAYERS places `{m}`, which src/lib.rs does not declare"));
    }
    for (rel, text) in files {
        let here = module_path(rel);
        let Some(top) = here.first().cloned() else { continue };
        if top == "lib" || top == "main" {
            continue;
        }
        let Some(own) = rank(&top) else {
            r.violations
                .push(format!("src/{}: module `{top}` has no layer", rel.display()));
            continue;
        };
        r.graph.entry(top.clone()).or_default();
        for (dep, line) in references(rel, text) {
            if dep == top {
                continue;
            }
            match rank(&dep) {
                None => r.violations.push(format!(
                    "src/{}:{line}: `{dep}` is not a module with a layer",
                    rel.display()
                )),
                Some(d) if d > own => r.violations.push(format!(
                    "src/{}:{line}: `{top}` (layer {}) imports `{dep}` (layer {}), a layer above it",
                    rel.display(),
                    LAYERS[own].0,
                    LAYERS[d].0
                )),
                Some(_) => {}
            }
            r.graph.entry(top.clone()).or_default().insert(dep);
        }
    }
    // Cycles: a depth-first search over the module graph.
    fn visit(
        m: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
        out: &mut Vec<String>,
    ) {
        if let Some(k) = stack.iter().position(|s| s == m) {
            let mut cycle = stack[k..].to_vec();
            cycle.push(m.to_owned());
            out.push(format!("import cycle: {}", cycle.join(" -> ")));
            return;
        }
        if done.contains(m) {
            return;
        }
        stack.push(m.to_owned());
        for d in g.get(m).into_iter().flatten() {
            visit(d, g, stack, done, out);
        }
        stack.pop();
        done.insert(m.to_owned());
    }
    let mut done = BTreeSet::new();
    for m in r.graph.keys() {
        visit(m, &r.graph, &mut Vec::new(), &mut done, &mut r.violations);
    }
    r
}

fn source_files() -> Vec<(PathBuf, String)> {
    fn walk(dir: &Path, root: &Path, out: &mut Vec<(PathBuf, String)>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, root, out);
            } else if p.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&p).unwrap();
                out.push((p.strip_prefix(root).unwrap().to_owned(), text));
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = Vec::new();
    walk(&root, &root, &mut out);
    out
}

#[test]
fn every_import_goes_down_the_layers_and_none_forms_a_cycle() {
    let files = source_files();
    let lib = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs")).unwrap();
    let r = check(&files, &lib);
    println!("layers, lowest first, and what each module imports:");
    for (k, (name, modules)) in LAYERS.iter().enumerate() {
        for m in *modules {
            let deps: Vec<&str> = r.graph.get(*m).into_iter().flatten().map(String::as_str).collect();
            println!(
                "  {:>2} {name:<9} {m:<10} -> {}",
                k + 1,
                if deps.is_empty() { "-".into() } else { deps.join(", ") }
            );
        }
    }
    println!("{} files, {} violations", files.len(), r.violations.len());
    assert!(
        r.violations.is_empty(),
        "layer rule broken:\n{}",
        r.violations.join("\n")
    );
    // The graph really was read: the simulation uses the controllers and the model.
    assert!(
        r.graph["sim"].contains("control") && r.graph["sim"].contains("model"),
        "{:?}",
        r.graph["sim"]
    );
}

fn lib_with(modules: &[&str]) -> String {
    modules.iter().map(|m| format!("pub mod {m};\n")).collect()
}

fn all_modules() -> Vec<&'static str> {
    LAYERS.iter().flat_map(|(_, ms)| ms.iter().copied()).collect()
}

#[test]
fn the_layer_check_fails_on_an_upward_import_a_cycle_and_an_unplaced_module() {
    let f = |p: &str, t: &str| (PathBuf::from(p), t.to_owned());
    let lib = lib_with(&all_modules());
    // Clean: a downward import, an upward one only in a comment and a string.
    let clean = [
        f(
            "sim/mod.rs",
            "use crate::model::Model;\n// crate::cli::x\nconst S: &str = \"crate::cli\";\n",
        ),
        f(
            "cli/mod.rs",
            "use crate::{run::Outcome, sim::Run};\nfn f<'a>(c: char) -> bool { c == '\"' }\n",
        ),
    ];
    assert!(
        check(&clean, &lib).violations.is_empty(),
        "{:?}",
        check(&clean, &lib).violations
    );
    // Upward: the simulation reaching into the command line, in a group and by super.
    let up = [
        f("sim/mod.rs", "use crate::{model::Model, cli::main_with};\n"),
        f("sim/world.rs", "fn f() { super::super::batch::x(); }\n"),
    ];
    let v = check(&up, &lib).violations;
    assert!(
        v.iter().any(|m| m.contains("src/sim/mod.rs:1") && m.contains("`cli`")),
        "{v:?}"
    );
    assert!(
        v.iter()
            .any(|m| m.contains("src/sim/world.rs:1") && m.contains("`batch`")),
        "{v:?}"
    );
    // A cycle within one layer.
    let cyc = [
        f("error.rs", "use crate::interrupt::x;\n"),
        f("interrupt.rs", "use crate::error::Error;\n"),
    ];
    let v = check(&cyc, &lib).violations;
    assert!(v.iter().any(|m| m.starts_with("import cycle")), "{v:?}");
    // A module lib.rs declares without a layer, and a file of it.
    let v = check(&[f("extra/mod.rs", "")], &(lib.clone() + "pub mod extra;\n")).violations;
    assert!(v.iter().any(|m| m.contains("`extra`, which has no layer")), "{v:?}");
    assert!(v.iter().any(|m| m.contains("module `extra` has no layer")), "{v:?}");
}
