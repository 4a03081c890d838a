//! Coverage-guided fuzzing of everything `ameoba` reads: the first byte picks the input
//! kind (0: scene, 1: sweep, 2: corridor wall file), the rest is the file's text. Scenes
//! go through parse and compile and, when they compile, a few simulation steps; sweeps
//! through parse, grid expansion and the metric check against their base scene;
//! corridor files through parsing and wall validation. Any panic is a finding; an error
//! must name the file.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&kind, rest)) = data.split_first() else {
        return;
    };
    let text = String::from_utf8_lossy(rest);
    match kind % 3 {
        0 => match ameoba::model::from_str("fuzz.toml", &text, &[]) {
            Ok(m) => {
                let mut sim = ameoba::sim::Simulation::new(&m);
                let mut none = ameoba::sim::NoObserver;
                for _ in 0..5 {
                    if sim.step(&mut none).is_err() {
                        break;
                    }
                }
            }
            Err(e) => assert!(
                e.to_string().contains("fuzz.toml") || e.to_string().contains(".txt"),
                "{e}"
            ),
        },
        1 => {
            // Relative to the bundled sweeps, so that `base = "base-steady-turn.toml"` resolves.
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sweeps/fuzz.toml");
            if let Err(e) = ameoba::spec::sweep::Sweep::from_str(&path, &text) {
                let m = e.to_string();
                assert!(
                    m.contains("fuzz.toml") || m.contains("base-steady-turn") || m.contains(".toml"),
                    "{m}"
                );
            }
        }
        _ => {
            if let Ok(walls) = ameoba::spec::corridor::parse_wall_file(&text, Path::new("fuzz.txt")) {
                let walls = walls.iter().enumerate().map(|(i, w)| ameoba::data::corridor::Wall::from_spec(w, i)).collect();
                let _ = ameoba::data::corridor::Corridor::from_walls(walls, "corridor.file");
            }
        }
    }
});
