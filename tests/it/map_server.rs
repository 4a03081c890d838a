//! Maps read as the ROS map_servers read them. The map_server test suites (ROS 1
//! `map_server/test/`, Nav2 `nav2_map_server/test/`) load a 10 x 10 test map from PNG,
//! BMP and PGM (the PGM with white at 254) and assert its exact cell array; ROS 1 also
//! reads a negated map with other thresholds and a grey spectrum in each mode. The
//! images here are drawn from those suites' published cell array and rules (the peers'
//! files are not copied); every expected value is written out by hand from the rules,
//! not computed by the reader under test.

use std::path::Path;

use ameoba::spec::occupancy::{self, Cell, Mode, Thresholds};

use crate::common::temp_dir;

/// The test map's cells as the map_server suites give them: row-major, the lower-left
/// cell first (100 occupied, 0 free).
const TESTMAP: [i8; 100] = [
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, //
    100, 100, 100, 100, 0, 0, 100, 100, 100, 0, //
    100, 100, 100, 100, 0, 0, 100, 100, 100, 0, //
    100, 0, 0, 0, 0, 0, 0, 0, 0, 0, //
    100, 0, 0, 0, 0, 0, 0, 0, 0, 0, //
    100, 0, 0, 0, 0, 0, 100, 100, 0, 0, //
    100, 0, 0, 0, 0, 0, 100, 100, 0, 0, //
    100, 0, 0, 0, 0, 0, 100, 100, 0, 0, //
    100, 0, 0, 0, 0, 0, 100, 100, 0, 0, //
    100, 0, 0, 0, 0, 0, 0, 0, 0, 0, //
];

/// Nav2's testmap.yaml: 0.1 m cells, origin (2, 3) turned by 1 rad.
const TESTMAP_YAML: &str = "image: testmap.png\nresolution: 0.1\norigin: [2.0, 3.0, 1.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

/// The test map as image rows, top row first: occupied black, free `white`.
fn testmap_rows(white: u8) -> Vec<u8> {
    let mut px = Vec::with_capacity(100);
    for row in (0..10).rev() {
        for col in 0..10 {
            px.push(if TESTMAP[row * 10 + col] == 100 { 0 } else { white });
        }
    }
    px
}

fn write_pgm(path: &Path, w: usize, h: usize, px: &[u8]) {
    let mut out = format!("P5\n# CREATOR: ameoba test\n{w} {h}\n255\n").into_bytes();
    out.extend_from_slice(px);
    std::fs::write(path, out).unwrap();
}

fn load(dir: &Path, yaml: &str) -> occupancy::Loaded {
    let y = dir.join("m.yaml");
    std::fs::write(&y, yaml).unwrap();
    occupancy::load_with(&y, Thresholds::Strict).unwrap_or_else(|e| panic!("{e}"))
}

fn assert_testmap(l: &occupancy::Loaded, what: &str) {
    assert_eq!((l.grid.width, l.grid.height), (10, 10), "{what}");
    assert_eq!(l.grid.meta.resolution_m, 0.1, "{what}");
    assert_eq!(l.values, TESTMAP.to_vec(), "{what}");
    let cells: Vec<Cell> = TESTMAP
        .iter()
        .map(|v| if *v == 100 { Cell::Occupied } else { Cell::Free })
        .collect();
    assert_eq!(l.grid.cells, cells, "{what}");
}

/// testmap.png, .bmp and .pgm (white at 254 in the PGM, 255 in the others) read to the
/// suites' cell array, size and resolution, with their YAML; the cell centres carry the
/// origin's yaw: `origin + R(1 rad) ((c + 0.5) res, (r + 0.5) res)`, written out here.
#[test]
fn the_map_server_test_map_reads_to_its_cell_array_from_png_bmp_and_pgm() {
    let d = temp_dir("map-server-testmap");
    image::save_buffer(d.join("testmap.png"), &testmap_rows(255), 10, 10, image::ColorType::L8).unwrap();
    let rgb: Vec<u8> = testmap_rows(255).iter().flat_map(|v| [*v; 3]).collect();
    image::save_buffer_with_format(
        d.join("testmap.bmp"),
        &rgb,
        10,
        10,
        image::ColorType::Rgb8,
        image::ImageFormat::Bmp,
    )
    .unwrap();
    write_pgm(&d.join("testmap.pgm"), 10, 10, &testmap_rows(254));
    for image in ["testmap.png", "testmap.bmp", "testmap.pgm"] {
        let l = load(&d, &TESTMAP_YAML.replace("testmap.png", image));
        assert_testmap(&l, image);
        // ROS 1's test reads the same images with free_thresh 0.1.
        let l = load(&d, &TESTMAP_YAML.replace("testmap.png", image).replace("0.196", "0.1"));
        assert_testmap(&l, image);
    }
    let l = load(&d, TESTMAP_YAML);
    assert_eq!(l.grid.meta.origin, [2.0, 3.0, 1.0]);
    let map = ameoba::data::map::MapCorridor::new(l.grid.clone(), d.join("m.yaml"), false);
    for ((c, r), want) in [
        ((0, 0), [1.984941566053, 3.069088664534]),
        ((9, 0), [2.471213641334, 3.826412550861]),
        ((0, 9), [1.227617679726, 3.555360739815]),
        ((9, 9), [1.713889755007, 4.312684626142]),
        ((3, 7), [1.558002568448, 3.699741574084]),
    ] {
        let got = l.grid.center(c, r);
        assert!(
            (got[0] - want[0]).abs() < 1e-9 && (got[1] - want[1]).abs() < 1e-9,
            "{c},{r}: {got:?}"
        );
        let got = map.center(c as i64, r as i64);
        assert!(
            (got.x - want[0]).abs() < 1e-9 && (got.y - want[1]).abs() < 1e-9,
            "{c},{r}: {got:?}"
        );
        // And back: the centre lies in its own cell.
        assert_eq!(map.cell_of(got), (c as i64, r as i64));
    }
    // The turned map's extent: its four corners, x 1.159 to 2.540 m, y 3.000 to 4.382 m.
    let (lo, hi) = map.extent();
    for (got, want) in [(lo.x, 1.158529), (hi.x, 2.540302), (lo.y, 3.0), (hi.y, 4.381773)] {
        assert!((got - want).abs() < 1e-6, "{got} vs {want}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// testmap2: negated (white occupied, black free) with occupied_thresh 0.5 and
/// free_thresh 0.2, so p = x / 255: occupied for x >= 128 (p > 0.5), free for x <= 50,
/// unknown from 51 (p = 0.2 exactly: strict thresholds keep it unknown) to 127.
#[test]
fn a_negated_map_with_other_thresholds_reads_by_the_strict_rule() {
    let d = temp_dir("map-server-negate");
    // The test map with black and white swapped, then a probe row of greys on top.
    let mut px: Vec<u8> = vec![0, 50, 51, 52, 100, 127, 128, 129, 200, 255];
    px.extend(testmap_rows(255).iter().map(|v| 255 - v));
    write_pgm(&d.join("testmap2.pgm"), 10, 11, &px);
    let yaml =
        "image: testmap2.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 1\noccupied_thresh: 0.5\nfree_thresh: 0.2\n";
    let l = load(&d, yaml);
    assert_eq!((l.grid.width, l.grid.height), (10, 11));
    assert_eq!(l.values[..100], TESTMAP);
    assert_eq!(l.values[100..], [0, 0, -1, -1, -1, -1, 100, 100, 100, 100]);
    // Inclusive thresholds (p <= free is free) differ only at the tie, x = 51.
    let y = d.join("m.yaml");
    let inclusive = occupancy::load_with(&y, Thresholds::Inclusive).unwrap();
    assert_eq!(inclusive.values[100..], [0, 0, 0, -1, -1, -1, 100, 100, 100, 100]);
    // `negate: true` is the same as 1, `false` as 0.
    let t = load(&d, &yaml.replace("negate: 1", "negate: true"));
    assert_eq!(t.values, l.values);
    // Not negated, p = (255 - x) / 255: occupied up to x = 127 (p = 0.502), free only at
    // 255 (200 gives p = 0.216).
    let f = load(&d, &yaml.replace("negate: 1", "negate: false"));
    assert_eq!(f.values[100..], [100, 100, 100, 100, 100, 100, -1, -1, -1, 0]);
    let _ = std::fs::remove_dir_all(&d);
}

/// A grey spectrum (pixel x = 0 to 255, one row) in each mode, thresholds 0.65 and 0.196:
/// - trinary: p = (255 - x) / 255 is above 0.65 for x <= 89 and below 0.196 for x >= 206;
/// - scale: the same ends, and between them rint((p - 0.196) / 0.454 * 100): 99 at
///   x = 90, 91 at 100, 73 at 120, 50 at 147, 4 at 200, 0 at 205;
/// - raw: x itself up to 100, unknown above.
#[test]
fn a_spectrum_reads_in_trinary_scale_and_raw_mode() {
    let d = temp_dir("map-server-spectrum");
    let px: Vec<u8> = (0..=255).collect();
    image::save_buffer(d.join("spectrum.png"), &px, 256, 1, image::ColorType::L8).unwrap();
    let yaml = |mode: &str| {
        format!(
            "image: spectrum.png\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: {mode}\n"
        )
    };
    let t = load(&d, &yaml("trinary"));
    assert_eq!(t.grid.meta.mode, Mode::Trinary);
    for (x, v) in t.values.iter().enumerate() {
        let want = match x {
            0..=89 => 100,
            90..=205 => -1,
            _ => 0,
        };
        assert_eq!(*v, want, "trinary x = {x}");
    }
    let s = load(&d, &yaml("scale"));
    for (x, v) in s.values.iter().enumerate() {
        match x {
            0..=89 => assert_eq!(*v, 100, "scale x = {x}"),
            206..=255 => assert_eq!(*v, 0, "scale x = {x}"),
            _ => assert!((0..=99).contains(v), "scale x = {x}: {v}"),
        }
    }
    for (x, want) in [(90, 99), (100, 91), (120, 73), (147, 50), (200, 4), (205, 0)] {
        assert_eq!(s.values[x], want, "scale x = {x}");
    }
    // Between the thresholds the cells are neither free nor occupied: unknown, and they
    // block unless the scene says unknown space is free.
    assert_eq!(s.grid.cells[147], Cell::Unknown);
    assert_eq!(s.grid.cells[205], Cell::Free);
    let r = load(&d, &yaml("raw"));
    for (x, v) in r.values.iter().enumerate() {
        assert_eq!(*v, if x <= 100 { x as i8 } else { -1 }, "raw x = {x}");
    }
    assert_eq!(
        [r.grid.cells[0], r.grid.cells[50], r.grid.cells[100], r.grid.cells[101]],
        [Cell::Free, Cell::Unknown, Cell::Occupied, Cell::Unknown]
    );
    // Raw values ignore negate, as in both map_servers.
    let rn = load(&d, &yaml("raw").replace("negate: 0", "negate: 1"));
    assert_eq!(rn.values, r.values);
    let _ = std::fs::remove_dir_all(&d);
}

/// Alpha, as the map_servers read it: in trinary mode it is averaged in with the colour
/// (so an opaque grey-and-alpha pixel reads lighter than its grey), in scale mode a
/// pixel that is not opaque is unknown.
#[test]
fn alpha_is_averaged_in_trinary_mode_and_unknown_in_scale_mode() {
    let d = temp_dir("map-server-alpha");
    // Grey and alpha pairs: black opaque, black transparent, white transparent, 205
    // opaque, white opaque.
    let px: Vec<u8> = vec![0, 255, 0, 0, 254, 0, 205, 255, 254, 255];
    image::save_buffer(d.join("a.png"), &px, 5, 1, image::ColorType::La8).unwrap();
    let yaml = |mode: &str| {
        format!(
            "image: a.png\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: {mode}\n"
        )
    };
    // Trinary: shades (0 + 0 + 0 + 255) / 4 = 63.75 -> p 0.75 occupied; 0 -> p 1
    // occupied; 762 / 4 = 190.5 -> p 0.253 unknown; 870 / 4 = 217.5 -> p 0.147 free;
    // 1017 / 4 -> p 0.003 free.
    assert_eq!(load(&d, &yaml("trinary")).values, [100, 100, -1, 0, 0]);
    // Scale: the transparent two unknown; 205 opaque at p = 0.19608 is just above 0.196:
    // rint(0.017) = 0.
    assert_eq!(load(&d, &yaml("scale")).values, [100, -1, -1, 0, 0]);
    let _ = std::fs::remove_dir_all(&d);
}

/// Map YAML that yaml-cpp reads and the map_servers accept: block and flow lists, a flow
/// mapping, quoted values, `negate: true`, comments, `---` and `...`, CRLF line ends,
/// unknown keys (kept as warnings, not errors). Each reads to the same map as the plain
/// file.
#[test]
fn yaml_the_map_servers_accept_is_read_the_same() {
    let d = temp_dir("map-server-yaml");
    image::save_buffer(d.join("testmap.png"), &testmap_rows(255), 10, 10, image::ColorType::L8).unwrap();
    let plain = load(&d, TESTMAP_YAML);
    let variants = [
        (
            "block origin",
            "image: testmap.png\nresolution: 0.1\norigin:\n  - 2.0\n  - 3.0\n  - 1.0\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        ),
        (
            "flow mapping",
            "{image: testmap.png, resolution: 0.1, origin: [2.0, 3.0, 1.0], negate: 0, occupied_thresh: 0.65, free_thresh: 0.196}\n",
        ),
        ("document markers", &*format!("%YAML 1.2\n---\n{TESTMAP_YAML}...\n")),
        (
            "quoted values",
            "image: \"testmap.png\"\nresolution: '0.1'\norigin: [\"2.0\", '3.0', 1.0]\nnegate: \"0\"\noccupied_thresh: \"0.65\"\nfree_thresh: '0.196'\nmode: \"trinary\"\n",
        ),
        ("negate: false", &*TESTMAP_YAML.replace("negate: 0", "negate: false")),
        (
            "comments",
            "# saved by hand\nimage: testmap.png   # the image\nresolution: 0.1 # m\n#origin: [0, 0, 0]\norigin: [2.0, 3.0, 1.0]  # turned\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        ),
        ("CRLF", &*TESTMAP_YAML.replace('\n', "\r\n")),
        ("integers", &*TESTMAP_YAML.replace("[2.0, 3.0, 1.0]", "[2, 3, 1]")),
        ("no final newline", TESTMAP_YAML.trim_end()),
    ];
    for (what, yaml) in variants {
        let l = load(&d, yaml);
        assert_eq!(l.grid, plain.grid, "{what}");
        assert!(l.grid.meta.ignored.is_empty(), "{what}");
    }
    // Unknown keys are ignored, each named with its line.
    let extra = format!("{TESTMAP_YAML}free_thresh_comment: none\nsetting:\n  nested: [1, 2]\n");
    let l = load(&d, &extra);
    assert_eq!(l.values, plain.values);
    assert_eq!(l.grid.meta.ignored.len(), 2, "{:?}", l.grid.meta.ignored);
    assert!(
        l.grid.meta.ignored[0].contains("`free_thresh_comment` (line 7)"),
        "{:?}",
        l.grid.meta.ignored
    );
    assert!(
        l.grid.meta.ignored[1].contains("`setting` (line 8)"),
        "{:?}",
        l.grid.meta.ignored
    );
    // A `#` inside a quoted image name is part of the name.
    image::save_buffer(d.join("map#1.png"), &testmap_rows(255), 10, 10, image::ColorType::L8).unwrap();
    let l = load(&d, &TESTMAP_YAML.replace("image: testmap.png", "image: \"map#1.png\""));
    assert_eq!(l.values, plain.values);
    let _ = std::fs::remove_dir_all(&d);
}

/// Bad maps are refused naming the file and the field: a missing or truncated image,
/// a 0 x 0 image, a NaN resolution, a YAML that is not a mapping or not YAML, a bad
/// origin, a negate that is neither.
#[test]
fn bad_maps_are_refused_naming_the_file_and_the_field() {
    let d = temp_dir("map-server-bad");
    image::save_buffer(d.join("testmap.png"), &testmap_rows(255), 10, 10, image::ColorType::L8).unwrap();
    let mut truncated = b"P5\n10 10\n255\n".to_vec();
    truncated.extend([254u8; 37]);
    std::fs::write(d.join("short.pgm"), truncated).unwrap();
    std::fs::write(d.join("empty.pgm"), b"P5\n0 0\n255\n").unwrap();
    std::fs::write(d.join("text.png"), b"not an image at all").unwrap();
    let cases: Vec<(String, &str)> = vec![
        (TESTMAP_YAML.replace("testmap.png", "gone.png"), "field `image`: "),
        (
            TESTMAP_YAML.replace("testmap.png", "short.pgm"),
            "short.pgm: cannot decode",
        ),
        (TESTMAP_YAML.replace("testmap.png", "empty.pgm"), "empty.pgm"),
        (TESTMAP_YAML.replace("testmap.png", "text.png"), "field `image`"),
        (
            TESTMAP_YAML.replace("resolution: 0.1", "resolution: .nan"),
            "field `resolution`: NaN m per cell",
        ),
        (
            TESTMAP_YAML.replace("resolution: 0.1", "resolution: nan"),
            "field `resolution`: NaN m per cell",
        ),
        (
            TESTMAP_YAML.replace("resolution: 0.1", "resolution: [0.1]"),
            "field `resolution`: expected a number, found a list",
        ),
        (
            TESTMAP_YAML.replace("resolution: 0.1", "resolution: fine"),
            "field `resolution`: `fine` is not a number",
        ),
        ("- image: testmap.png\n- resolution: 0.1\n".into(), "must be a mapping"),
        ("just some words\n".into(), "must be a mapping"),
        ("".into(), "must be a mapping"),
        ("image: [unclosed\n".into(), "not valid YAML"),
        (
            TESTMAP_YAML.replace("[2.0, 3.0, 1.0]", "[2.0, 3.0]"),
            "field `origin`: 2 numbers",
        ),
        (
            TESTMAP_YAML.replace("[2.0, 3.0, 1.0]", "[2.0, .inf, 1.0]"),
            "field `origin`",
        ),
        (
            TESTMAP_YAML.replace("[2.0, 3.0, 1.0]", "2.0"),
            "field `origin`: expected a list",
        ),
        (
            TESTMAP_YAML.replace("negate: 0", "negate: maybe"),
            "field `negate`: `maybe`",
        ),
        (TESTMAP_YAML.replace("negate: 0\n", ""), "field `negate`: missing"),
        (
            TESTMAP_YAML.replace("free_thresh: 0.196", "free_thresh: 0.9"),
            "field `free_thresh`",
        ),
        (format!("{TESTMAP_YAML}mode: fancy\n"), "field `mode`: `fancy`"),
    ];
    for (yaml, want) in cases {
        let y = d.join("m.yaml");
        std::fs::write(&y, &yaml).unwrap();
        let e = occupancy::load(&y).err().unwrap_or_else(|| panic!("{yaml:?} loaded"));
        let e = e.to_string();
        assert!(
            e.contains("m.yaml") && e.contains(want),
            "`{want}` not in `{e}` for {yaml:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Through the command line: a bad map exits 2 naming the map file; a map with an
/// unknown key loads, with a warning naming the key on standard error.
#[test]
fn the_command_line_warns_of_an_unknown_key_and_refuses_a_bad_map() {
    let d = temp_dir("map-server-cli");
    std::fs::copy("assets/maps/no-route.pgm", d.join("m.pgm")).unwrap();
    let scene = d.join("s.toml");
    std::fs::write(
        &scene,
        "[robot]\npreset = \"prototype\"\n[control]\ntype = \"constant\"\nbeta = \"pi\"\nv_t_m_s = 0.0\n[sim]\nduration_s = 0.1\n[initial]\nx_m = 1.5\ny_m = 1.5\n[corridor]\nmap = \"m.yaml\"\n",
    )
    .unwrap();
    let good = "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    std::fs::write(d.join("m.yaml"), format!("{good}robot_radius: 0.3\n")).unwrap();
    let o = crate::common::ameoba(&["run", scene.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("warning") && err.contains("m.yaml") && err.contains("`robot_radius` (line 7)"),
        "{err}"
    );
    for (yaml, want) in [
        ("- a\n- b\n".to_string(), "must be a mapping"),
        (
            good.replace("resolution: 0.05", "resolution: .nan"),
            "field `resolution`",
        ),
    ] {
        std::fs::write(d.join("m.yaml"), yaml).unwrap();
        let o = crate::common::ameoba(&["run", scene.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("m.yaml") && err.contains(want), "`{want}` not in {err}");
    }
    let _ = std::fs::remove_dir_all(&d);
}
