//! Helpers shared by the integration tests.

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use ameoba::model::{Model, from_str};
use ameoba::run::{Outcome, run_model};

/// A steady constant-input scene; tests override fields with `--set`-style strings.
pub const BASE: &str = r#"
name = "test"
[robot]
preset = "prototype"
[control]
type = "constant"
beta = "pi/2"
v_t_m_s = 1.0
[sim]
dt_s = 0.001
duration_s = 10.0
"#;

/// Compiles `BASE` with overrides.
pub fn model(overrides: &[&str]) -> Model {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    from_str("test.toml", BASE, &o).unwrap_or_else(|e| panic!("test scene does not compile: {e}"))
}

/// Compiles and runs `BASE` with overrides; panics on a simulation fault.
pub fn run(overrides: &[&str]) -> Outcome {
    let o = run_model(model(overrides));
    assert!(o.fault.is_none(), "simulation fault: {:?}", o.fault);
    o
}

/// A fresh empty directory under the system temp dir.
pub fn temp_dir(tag: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "ameoba-it-{}-{}-{}",
        tag,
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the `ameoba` binary.
pub fn ameoba(args: &[&str]) -> Output {
    // Without the CI variable, whether or not the suite runs in CI (`check --bless`
    // refuses under it; the tests that want it set it themselves).
    Command::new(env!("CARGO_BIN_EXE_ameoba"))
        .env_remove("CI")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cannot start the ameoba binary")
}

/// The chunks of a recording's data store, in file order (the layout store left out),
/// decoded with the SDK's own decoder: what the viewer reads.
pub fn recording_chunks(path: &std::path::Path) -> Vec<ameoba::output::rr::log::Chunk> {
    use ameoba::output::rr::external::re_log_encoding::DecoderApp;
    use ameoba::output::rr::external::re_log_types::{LogMsg, StoreKind};
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(f))
        .unwrap_or_else(|e| panic!("{} does not decode: {e}", path.display()));
    let mut out = Vec::new();
    for msg in decoder {
        let msg = msg.unwrap_or_else(|e| panic!("{}: a message does not decode: {e}", path.display()));
        if let LogMsg::ArrowMsg(store, arrow) = msg {
            if store.kind() == StoreKind::Recording {
                out.push(
                    ameoba::output::rr::log::Chunk::from_arrow_msg(&arrow)
                        .unwrap_or_else(|e| panic!("{}: a chunk does not decode: {e}", path.display())),
                );
            }
        }
    }
    out
}

/// README.md, CHANGELOG.md and every Markdown document under docs/ (the guides
/// included), relative to the repository's root, sorted.
pub fn documents() -> Vec<PathBuf> {
    fn walk(dir: &std::path::Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    let mut out = vec![PathBuf::from("README.md"), PathBuf::from("CHANGELOG.md")];
    walk(std::path::Path::new("docs"), &mut out);
    out.sort();
    out
}
