//! Sweeps, shards, merge, plots and the reproduction report.

use std::path::Path;

use crate::common::{ameoba, temp_dir};

/// A tiny sweep: 2 x 3 runs of 3 s; with `bad_point`, beta = 7 rad (beyond 2 pi) is out of range.
fn tiny_sweep(dir: &Path, bad_point: bool) -> std::path::PathBuf {
    let base = std::fs::canonicalize("scenes/sweeps/base-steady-turn.toml").unwrap();
    let betas = if bad_point {
        "[\"pi/2\", \"2pi/3\", 7.0]"
    } else {
        "[\"pi/2\", \"2pi/3\", \"0.8pi\"]"
    };
    let text = format!(
        "name = \"tiny\"\nbase = \"{}\"\nmetrics = [\"turn.radius_m\", \"turn.omega_rad_s\", \"energy.electrical_j\"]\n\
         [set]\n\"sim.duration_s\" = 3.0\n\"measure.fit_from_s\" = 1.5\n\"robot.preset\" = \"prototype\"\n\
         [[axis]]\nfield = \"ground.model\"\nvalues = [\"patch\", \"lumped\"]\n\
         [[axis]]\nfield = \"control.beta\"\nvalues = {betas}\n",
        base.display()
    );
    let p = dir.join("tiny.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run_ok(args: &[&str]) -> String {
    let out = ameoba(args);
    let (so, se) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert_eq!(out.status.code(), Some(0), "{args:?}\n{so}{se}");
    format!("{so}{se}")
}

#[test]
fn sweep_csv_is_the_same_with_one_and_two_threads() {
    let d = temp_dir("sweep-threads");
    let s = tiny_sweep(&d, false);
    let (a, b) = (d.join("t1.csv"), d.join("t2.csv"));
    run_ok(&[
        "sweep",
        s.to_str().unwrap(),
        "--threads",
        "1",
        "--out",
        a.to_str().unwrap(),
    ]);
    run_ok(&[
        "sweep",
        s.to_str().unwrap(),
        "--threads",
        "2",
        "--out",
        b.to_str().unwrap(),
    ]);
    let (ta, tb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ta, tb, "thread count changed the CSV");
    let text = String::from_utf8(ta).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "run,ground.model,control.beta,status,error,turn.radius_m,turn.omega_rad_s,energy.electrical_j"
    );
    assert_eq!(lines.len(), 7);
    // Grid order: the first axis varies slowest; every run turned.
    assert!(lines[1].starts_with("0,patch,pi/2,ok,,") && lines[4].starts_with("3,lumped,pi/2,ok,,"));
    // Independent check of one row: the point written out as a scene file of its own (no
    // sweep, no --set) and run by `ameoba run --json` gives the radius and yaw rate the
    // CSV holds.
    let scene = d.join("point.toml");
    std::fs::write(
        &scene,
        "name = \"point\"\n[robot]\npreset = \"prototype\"\n[ground]\nmodel = \"lumped\"\n\
         [control]\ntype = \"constant\"\nbeta = \"2pi/3\"\nv_t_m_s = 1.0\n\
         [sim]\nduration_s = 3.0\nrecord_every = 10\n[measure]\nfit_from_s = 1.5\n",
    )
    .unwrap();
    let json = run_ok(&["run", scene.to_str().unwrap(), "--json"]);
    // The number as printed after `"key":` in the turn object, read with Rust's exact
    // parser (serde_json's default float parsing may be one ulp off).
    let turn = &json[json.find("\"turn\":").unwrap()..];
    let number = |key: &str| -> f64 {
        let at = &turn[turn.find(&format!("\"{key}\":")).unwrap() + key.len() + 3..];
        let end = at.find([',', '}']).unwrap();
        at[..end].parse().unwrap()
    };
    let row: Vec<&str> = lines[5].split(',').collect();
    assert_eq!(row[1..3], ["lumped", "2pi/3"]);
    assert_eq!(row[5].parse::<f64>().unwrap(), number("radius_m"));
    assert_eq!(row[6].parse::<f64>().unwrap(), number("omega_rad_s"));
}

#[test]
fn shards_merged_equal_the_unsharded_run() {
    let d = temp_dir("sweep-shards");
    let s = tiny_sweep(&d, false);
    let s = s.to_str().unwrap();
    let whole = d.join("whole.csv");
    run_ok(&["sweep", s, "--out", whole.to_str().unwrap()]);
    let shards: Vec<String> = (0..4)
        .map(|i| {
            let p = d.join(format!("shard{i}.csv"));
            run_ok(&["sweep", s, "--shard", &format!("{i}/4"), "--out", p.to_str().unwrap()]);
            p.to_str().unwrap().to_owned()
        })
        .collect();
    // Shard 1 of 4 holds runs 1 and 5.
    let one = std::fs::read_to_string(&shards[1]).unwrap();
    let idx: Vec<&str> = one.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(idx, ["1", "5"]);
    let merged = d.join("merged.csv");
    // Shards in any order.
    let mut args = vec!["merge", s, &shards[3], &shards[0], &shards[2], &shards[1]];
    let m = merged.to_str().unwrap().to_owned();
    args.extend(["--out", &m]);
    run_ok(&args);
    assert_eq!(std::fs::read(&merged).unwrap(), std::fs::read(&whole).unwrap());
    // A missing shard is an error naming the missing runs; a doubled one names the run.
    let out = ameoba(&["merge", s, &shards[0], &shards[1], &shards[2], "--out", &m]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("runs missing from the shards: 3"), "{err}");
    let out = ameoba(&[
        "merge", s, &shards[0], &shards[1], &shards[2], &shards[3], &shards[0], "--out", &m,
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("run 0 appears twice"));
}

#[test]
fn a_failed_point_is_a_row_with_its_error_and_the_rest_finish() {
    let d = temp_dir("sweep-bad-point");
    let s = tiny_sweep(&d, true);
    let out = d.join("bad.csv");
    let log = run_ok(&["sweep", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(log.contains("6 runs: 4 ok, 0 collided, 2 error"), "{log}");
    let text = std::fs::read_to_string(&out).unwrap();
    let recs = ameoba::batch::csv::csv_records(&text);
    assert_eq!(recs.len(), 7);
    for (i, rec) in recs.iter().enumerate().skip(1) {
        let f = ameoba::batch::csv::split_csv_line(rec);
        if f[2] == "7.0" {
            assert_eq!(f[3], "error");
            assert!(f[4].contains("control.beta"), "the error names the field: {}", f[4]);
            assert!(f[5].is_empty(), "no metric for a failed run");
        } else {
            assert_eq!(f[3], "ok", "row {i}: {rec}");
            assert!(f[5].parse::<f64>().unwrap() > 0.3);
        }
    }
}

#[test]
fn bad_sweep_files_name_the_file_and_field() {
    let d = temp_dir("sweep-bad-file");
    let base = std::fs::canonicalize("scenes/sweeps/base-steady-turn.toml").unwrap();
    let cases = [
        ("metrics = [\"turn.radius_m\"]\n", "base", "missing field `base`"),
        (
            "base = \"nope.toml\"\nmetrics = [\"turn.radius_m\"]\n",
            "base",
            "is not a scene file",
        ),
        (
            &*format!("base = \"{}\"\nmetrics = [\"turn.radiuss\"]\n", base.display()),
            "metrics[0]",
            "no `radiuss`",
        ),
        (
            &*format!(
                "base = \"{}\"\nmetrics = [\"turn.radius_m\"]\n[[axis]]\nfield = \"control.beta\"\nrange = {{ from = 0, to = 1 }}\n",
                base.display()
            ),
            "axis[0].range",
            "exactly one of `step` and `count`",
        ),
        (
            &*format!(
                "base = \"{}\"\nmetrics = [\"turn.radius_m\"]\ncolour = 3\n",
                base.display()
            ),
            "colour",
            "unknown field",
        ),
    ];
    for (k, (text, field, msg)) in cases.iter().enumerate() {
        let p = d.join(format!("bad{k}.toml"));
        std::fs::write(&p, text).unwrap();
        let out = ameoba(&["sweep", p.to_str().unwrap(), "--out", d.join("x.csv").to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "case {k}: {err}");
        assert!(err.contains(p.to_str().unwrap()), "case {k} names the file: {err}");
        assert!(err.contains(field) && err.contains(msg), "case {k}: {err}");
        assert!(!d.join("x.csv").exists(), "no output for a bad sweep");
    }
    let s = tiny_sweep(&d, false);
    for shard in ["4/4", "1", "a/2"] {
        let out = ameoba(&["sweep", s.to_str().unwrap(), "--shard", shard]);
        assert_eq!(out.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&out.stderr).contains("--shard"));
    }
}

/// Counts pixels of `rgb` in a PNG (exact colour match).
fn count_pixels(path: &Path, rgb: [u8; 3]) -> usize {
    let img = image::open(path).unwrap().to_rgb8();
    img.pixels().filter(|p| p.0 == rgb).count()
}

#[test]
fn plot_draws_each_series_and_labels_the_axes() {
    let d = temp_dir("plot");
    let s = tiny_sweep(&d, false);
    let csv = d.join("t.csv");
    run_ok(&["sweep", s.to_str().unwrap(), "--out", csv.to_str().unwrap()]);
    let png = d.join("r.png");
    let svg = d.join("r.svg");
    for out in [&png, &svg] {
        run_ok(&[
            "plot",
            csv.to_str().unwrap(),
            "--x",
            "control.beta",
            "--x-in-pi",
            "--y",
            "turn.radius_m",
            "--group",
            "ground.model",
            "--y-label",
            "radius r (m)",
            "--out",
            out.to_str().unwrap(),
        ]);
    }
    // The first two palette colours: one series per ground model, each drawn.
    assert!(count_pixels(&png, [31, 119, 180]) > 200, "series 1 not drawn");
    assert!(count_pixels(&png, [214, 39, 40]) > 200, "series 2 not drawn");
    let text = std::fs::read_to_string(&svg).unwrap();
    for label in ["radius r (m)", "control.beta / pi", "patch", "lumped"] {
        assert!(text.contains(label), "SVG lacks `{label}`");
    }
    // An unknown column is an error listing the columns.
    let out = ameoba(&[
        "plot",
        csv.to_str().unwrap(),
        "--x",
        "beta",
        "--y",
        "turn.radius_m",
        "--out",
        "x.png",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("columns: run, ground.model, control.beta"));
}

#[test]
fn reproduce_writes_the_report_beside_the_paper() {
    let d = temp_dir("reproduce");
    let log = run_ok(&["reproduce", "--out", d.to_str().unwrap(), "--skip-table2"]);
    assert!(log.contains("74 runs"), "{log}");
    let md = std::fs::read_to_string(d.join("REPORT.md")).unwrap();
    for section in [
        "## Fig. 7",
        "## Fig. 8",
        "## Fig. 9",
        "## Fig. 10",
        "## The paper's conclusions",
        "## Cost",
    ] {
        assert!(md.contains(section), "no `{section}`");
    }
    for f in [
        "fig7-radius-vs-beta.png",
        "fig7-energy-per-turn.svg",
        "fig8-radius-vs-speed.png",
        "fig8-trajectories.png",
        "fig9-radius-vs-v2t.png",
        "fig10-prototype.png",
        "fig8-trajectories/run-00004.csv",
    ] {
        assert!(d.join(f).is_file(), "missing {f}");
    }
    // Fig. 10 against the prototype's measurements (the paper's numbers): every simulated
    // radius within 15%, and the report's row agrees with the CSV.
    let t = std::fs::read_to_string(d.join("fig10.csv")).unwrap();
    for line in t.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let measured = match f[2] {
            "9pi/10" => 2.46,
            "pi/2" => 0.56,
            _ => 0.29,
        };
        let r: f64 = f[5].parse().unwrap();
        assert!((r / measured - 1.0).abs() < 0.15, "{line}");
        // The report's row of this beta: `| beta | measured | r0 | A | A error | A verdict |
        // B | B error | B verdict |`, its model's cells equal to the CSV and its verdict the
        // 15% criterion applied to them.
        let beta_pi = ameoba::spec::angle::parse_angle(f[2]).unwrap() / std::f64::consts::PI;
        let row: Vec<&str> = md
            .lines()
            .find(|l| l.starts_with(&format!("| {beta_pi:.1}pi | {measured} |")))
            .unwrap_or_else(|| panic!("no Fig. 10 row for {}", f[2]))
            .split('|')
            .map(str::trim)
            .collect();
        let k = if f[1] == "patch" { 4 } else { 7 };
        assert_eq!(row[k], format!("{r:.3}"), "{row:?}");
        assert_eq!(row[k + 1], format!("{:+.1}%", 100.0 * (r / measured - 1.0)), "{row:?}");
        assert_eq!(row[k + 2], "agrees", "{row:?}");
    }
}
