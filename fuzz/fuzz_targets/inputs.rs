//! Coverage-guided fuzzing of everything `ameoba` reads: the first byte picks the input
//! kind (0: scene, 1: sweep, 2: corridor wall file, 3: map YAML, 4: map image), the rest
//! is the file's text (or, for an image, its bytes). Scenes
//! go through parse and compile and, when they compile, a few simulation steps; sweeps
//! through parse, grid expansion and the metric check against their base scene;
//! corridor files through parsing and wall validation; map YAML through the map_server
//! reader, map images (PGM, PNG, BMP) through decoding, classification and the walls'
//! tracing. Any panic is a finding; an error must name the file.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&kind, rest)) = data.split_first() else {
        return;
    };
    let text = String::from_utf8_lossy(rest);
    match kind % 5 {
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
        3 => {
            if let Err(e) = ameoba::spec::occupancy::parse_meta(Path::new("fuzz.yaml"), &text) {
                assert!(e.to_string().contains("fuzz.yaml"), "{e}");
            }
        }
        4 => {
            let meta = ameoba::spec::occupancy::MapMeta::saved("fuzz.pgm", 0.05, [0.0, 0.0]);
            if let Ok(l) = ameoba::spec::occupancy::from_image_bytes(meta, rest, Default::default()) {
                // Small images only: tracing a large one is slow, not a finding.
                if l.grid.cells.len() <= 1 << 16 {
                    let map = ameoba::data::map::MapCorridor::new(l.grid, "fuzz.yaml".into(), false);
                    let _ = map.walls();
                }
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
