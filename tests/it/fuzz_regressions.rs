//! Every input the fuzzer (`fuzz/`, `cargo fuzz run inputs`) found a crash with, replayed
//! through the same code as the fuzz target: it must now give a clean error, no panic.
//! Inputs live in `tests/fuzz-regressions/`; the first byte is the kind (0 scene, 1 sweep,
//! 2 corridor file, 3 map YAML, 4 map image), the rest the file's text or bytes.

use std::path::Path;

fn replay(data: &[u8]) -> Result<(), String> {
    let Some((&kind, rest)) = data.split_first() else {
        return Ok(());
    };
    let text = String::from_utf8_lossy(rest);
    match kind % 5 {
        0 => ameoba::model::from_str("fuzz.toml", &text, &[])
            .map(|_| ())
            .map_err(|e| e.to_string()),
        1 => {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sweeps/fuzz.toml");
            ameoba::spec::sweep::Sweep::from_str(&path, &text)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }
        3 => ameoba::spec::occupancy::parse_meta(Path::new("fuzz.yaml"), &text)
            .map(|_| ())
            .map_err(|e| e.to_string()),
        4 => {
            let meta = ameoba::spec::occupancy::MapMeta::saved("fuzz.pgm", 0.05, [0.0, 0.0]);
            ameoba::spec::occupancy::from_image_bytes(meta, rest, Default::default())
                .map(|_| ())
                .map_err(|e| format!("fuzz.pgm: {e}"))
        }
        _ => ameoba::spec::corridor::parse_wall_file(&text, Path::new("fuzz.txt")).map(|_| ()),
    }
}

#[test]
fn every_fuzzer_finding_is_a_clean_error_now() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let result = std::panic::catch_unwind(|| replay(&data));
        match result {
            Err(_) => panic!("{} still panics", path.display()),
            Ok(Ok(())) => {}
            Ok(Err(e)) => assert!(
                e.contains("fuzz.toml") || e.contains("fuzz.txt") || e.contains("fuzz.yaml") || e.contains("fuzz.pgm"),
                "{}: {e}",
                path.display()
            ),
        }
        n += 1;
    }
    assert!(n >= 1, "no regression inputs in {}", dir.display());
}

#[test]
fn a_range_with_a_huge_span_is_an_error_not_a_wrapped_count() {
    // The first finding: `to = "3.3e88 pi/10"` made the value count wrap to zero and the
    // grid empty, then `run % 0` panicked.
    let text = "name = \"w\"\nbase = \"base-steady-turn.toml\"\nmetrics = [\"turn.radius_m\"]\n[[axis]]\nfield = \"control.beta\"\nrange = { from = 0, to = 1e300, step = 1e-300 }\n";
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sweeps/fuzz.toml");
    let e = ameoba::spec::sweep::Sweep::from_str(&path, text)
        .err()
        .expect("rejected")
        .to_string();
    assert!(
        e.contains("fuzz.toml") && e.contains("axis[0].range") && e.contains("at most"),
        "{e}"
    );
}
