//! Design studies: the study's robots, the physics of its objectives against independent
//! routes to the same numbers, the cache, and bad study files.

use std::f64::consts::PI;

use ameoba::analysis::design::evaluate::{Cache, corner, min_width_m, width_tol_m};
use ameoba::analysis::design::study::{StudyCorner, compile, load};
use ameoba::spec::design::DesignSpec;

use crate::common::ameoba;

const BUNDLED: &str = "scenes/design/prototype-corridors.toml";

/// A design at the base robot's values is the base robot, and its turn through a Table 2
/// corner is that cell of docs/table2/table2.csv (the same optimiser run).
#[test]
fn a_design_at_the_base_robots_values_reproduces_its_table2_cells() {
    let study = load(std::path::Path::new(BUNDLED)).unwrap();
    let (_, robot) = study.robot(&study.base_x()).unwrap();
    assert_eq!(robot, study.base);
    let cache = Cache::memory();
    let csv = std::fs::read_to_string("docs/table2/table2.csv").unwrap();
    let mut checked = 0;
    for c in &study.corners {
        let got = corner(&cache, &study.robot(&study.base_x()).unwrap().0, c).unwrap();
        let line = csv
            .lines()
            .find(|l| {
                let f: Vec<&str> = l.split(',').collect();
                f[0].parse::<f64>().is_ok_and(|b| (b - c.b1_m).abs() < 1e-9)
                    && f[1].parse::<f64>().is_ok_and(|a| (a - c.alpha_rad).abs() < 1e-9)
            })
            .unwrap();
        let f: Vec<&str> = line.split(',').collect();
        let want: f64 = f[8].parse().unwrap();
        let got = got.total_j.unwrap();
        assert!(
            (got - want).abs() <= 1e-9 * want,
            "B = {} alpha = {}: {got} vs {want}",
            c.b1_m,
            c.alpha_rad
        );
        checked += 1;
    }
    assert_eq!(checked, 3);
}

/// The base robot's narrowest corridor agrees with a bisection by hand: `ameoba optimize`
/// finds a safe turn at that width and none a tolerance narrower; and `ameoba validate`
/// at that width simulates a safe turn for one of the optimiser's betas and offsets.
#[test]
fn min_width_agrees_with_optimize_either_side_and_with_validate() {
    let study = load(std::path::Path::new(BUNDLED)).unwrap();
    let (table, robot) = study.robot(&study.base_x()).unwrap();
    let w = min_width_m(&Cache::memory(), &table, &robot, 0.5 * PI)
        .unwrap()
        .unwrap();
    let s = ameoba::analysis::optimize::Search::default();
    let betas: Vec<String> = s.betas_rad.iter().map(|b| format!("{}", b)).collect();
    let betas = betas.join(",");
    let offsets: Vec<String> = s.offset_fracs.iter().map(|f| format!("{f}")).collect();
    let offsets = offsets.join(",");
    let safe_at = |b: f64| -> bool {
        let out = ameoba(&["optimize", "--b1", &format!("{b}"), "--alpha", "pi/2", "--json"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        !v["best"].is_null()
    };
    assert!(safe_at(w), "no safe turn at the min width {w} m");
    let tol = width_tol_m(w);
    assert!(!safe_at(w - tol), "a safe turn {tol} m below the min width {w} m");
    // The paper's Table 2 and ours: infeasible at 0.40 m, feasible at 0.45 m (pi/2).
    assert!(w > 0.40 && w <= 0.45, "{w}");
    let csv = std::env::temp_dir().join(format!("ameoba-design-validate-{}.csv", std::process::id()));
    // validate simulates one fold mode at a time: both, as the search tries both.
    let mut text = String::new();
    for fold in ["stopped", "driving"] {
        let out = ameoba(&[
            "validate",
            "--widths",
            &format!("{w}"),
            "--alphas",
            "pi/2",
            "--betas",
            &betas,
            "--d1-fracs",
            &offsets,
            "--fold",
            fold,
            "--csv",
            csv.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        text.push_str(&std::fs::read_to_string(&csv).unwrap());
    }
    std::fs::remove_file(&csv).unwrap();
    let header: Vec<&str> = text
        .lines()
        .find(|l| l.contains("sim_safe"))
        .unwrap()
        .split(',')
        .collect();
    let k = header.iter().position(|c| *c == "sim_safe").unwrap();
    let safe_rows = text
        .lines()
        .filter(|l| l.split(',').count() == header.len())
        .filter(|l| l.split(',').nth(k) == Some("true"))
        .count();
    assert!(safe_rows >= 1, "validate at {w} m: no simulated safe turn\n{text}");
}

/// The cache: a second run of the same designs simulates nothing.
#[test]
fn a_cached_answer_is_not_simulated_again() {
    let dir = std::env::temp_dir().join(format!("ameoba-design-cache-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cache.jsonl");
    let study = load(std::path::Path::new(BUNDLED)).unwrap();
    let table = study.robot(&study.base_x()).unwrap().0;
    let c = StudyCorner {
        b1_m: 0.5,
        b2_m: 0.5,
        alpha_rad: PI / 3.0,
    };
    let first = {
        let cache = Cache::journal(&path).unwrap();
        let r = corner(&cache, &table, &c).unwrap();
        assert_eq!(cache.simulated.load(std::sync::atomic::Ordering::Relaxed), 1);
        r
    };
    let cache = Cache::journal(&path).unwrap();
    assert_eq!(corner(&cache, &table, &c).unwrap(), first);
    assert_eq!(cache.simulated.load(std::sync::atomic::Ordering::Relaxed), 0);
    // A line cut short by a kill is ignored, and the answer simulated again.
    std::fs::write(&path, "{\"key\": \"cut").unwrap();
    let cache = Cache::journal(&path).unwrap();
    assert!(cache.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Bad study files: exit 2 naming the file and the field.
#[test]
fn bad_studies_name_the_file_and_the_field() {
    let base = std::fs::read_to_string(BUNDLED).unwrap();
    let spec: DesignSpec = toml::from_str(&base).unwrap();
    let path = std::path::Path::new("study.toml");
    let check = |f: &dyn Fn(&mut DesignSpec), want: &[&str]| {
        let mut s = spec.clone();
        f(&mut s);
        let e = compile(&s, path).unwrap_err().to_string();
        for w in want {
            assert!(e.contains(w), "`{w}` not in {e}");
        }
    };
    check(
        &|s| s.variable[0].field = "wheel_m".into(),
        &["study.toml", "variable[0].field", "allowed track_length_m"],
    );
    check(
        &|s| s.variable[0].max = 1e-3,
        &["variable[0].max", "allowed 0 < min < max"],
    );
    check(
        &|s| s.variable[0].max = 9.0,
        &["variable[0].max", "robot.track_length_m", "[0.05, 3] m"],
    );
    check(&|s| s.objective.truncate(1), &["objective", "allowed 2 to 5"]);
    check(
        &|s| s.objective[0].name = "speed".into(),
        &["objective[0].name", "allowed min_width_m"],
    );
    check(&|s| s.corner[0].alpha.rad = 4.0, &["corner[0].alpha", "(0, pi)"]);
    check(
        &|s| s.search.as_mut().unwrap().population = Some(7),
        &["search.population", "even number in [4, 1000]"],
    );
    check(
        &|s| s.variable[0].step = Some(0.03),
        &["variable[0].step", "whole number of steps"],
    );
    check(
        &|s| s.variable[0].step = Some(-0.01),
        &["variable[0].step", "allowed > 0"],
    );
    let out = ameoba(&["design", "no-such-study.toml", "--out", "/tmp/never"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no-such-study.toml"));
}

fn design_run(out: &std::path::Path, threads: &str) -> (String, String) {
    let o = ameoba(&[
        "design",
        "tests/data/design-tiny.toml",
        "--out",
        out.to_str().unwrap(),
        "--threads",
        threads,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (
        String::from_utf8(o.stdout).unwrap(),
        std::fs::read_to_string(out.join("front.csv")).unwrap(),
    )
}

/// Deterministic whatever the thread count; a rerun simulates nothing and writes the same
/// front; a run killed (SIGKILL) part way and run again gives the front an uninterrupted
/// run gives, simulating only what the killed one had not.
#[test]
fn the_front_is_the_same_on_one_and_two_threads_after_a_rerun_and_after_a_kill() {
    let base = std::env::temp_dir().join(format!("ameoba-design-runs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let (one, two, killed) = (base.join("one"), base.join("two"), base.join("killed"));
    let (text, front1) = design_run(&one, "1");
    let (_, front2) = design_run(&two, "2");
    assert_eq!(front1, front2);
    assert!(front1.lines().count() >= 3, "{front1}");
    let total: usize = std::fs::read_to_string(one.join("cache.jsonl"))
        .unwrap()
        .lines()
        .count();
    assert!(
        text.contains(&format!("({total} answers simulated, 0 were cached)")),
        "{text}"
    );
    chosen_recording_holds_the_chosen_designs(&one);
    let (again, front) = design_run(&one, "1");
    assert_eq!(front, front1);
    assert!(
        again.contains(&format!("(0 answers simulated, {total} were cached)")),
        "{again}"
    );

    // Killed once the cache holds two answers.
    std::fs::create_dir_all(&killed).unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_ameoba"))
        .env_remove("CI")
        .args([
            "design",
            "tests/data/design-tiny.toml",
            "--out",
            killed.to_str().unwrap(),
            "--threads",
            "1",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    loop {
        let n = std::fs::read_to_string(killed.join("cache.jsonl")).map_or(0, |t| t.lines().count());
        if n >= 2 || t0.elapsed().as_secs() > 120 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    let _ = child.wait();
    assert!(
        !killed.join("front.csv").exists(),
        "the killed run finished before the kill"
    );
    // Complete lines only: the kill may cut the last one short.
    let kept = std::fs::read_to_string(killed.join("cache.jsonl"))
        .unwrap()
        .split_inclusive('\n')
        .filter(|l| l.ends_with('\n'))
        .count();
    let (resumed, front) = design_run(&killed, "1");
    assert_eq!(front, front1);
    assert!(kept >= 2 && kept < total, "{kept} of {total}");
    assert!(
        resumed.contains(&format!("({} answers simulated, {kept} were cached)", total - kept)),
        "{resumed}"
    );
    std::fs::remove_dir_all(&base).unwrap();
}

/// docs/design/ is `ameoba design scenes/design/prototype-corridors.toml --out docs/design`:
/// its first front member, measured again now, gives the numbers its front.csv row holds,
/// and its robot file is that design's robot. (A snapshot of the bundled study's result,
/// re-measured for one member: the whole study takes minutes.)
#[test]
fn the_committed_front_is_a_fresh_measurement() {
    let study = load(std::path::Path::new(BUNDLED)).unwrap();
    let csv = std::fs::read_to_string("docs/design/front.csv").unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv
        .lines()
        .find(|l| l.starts_with("front-0,"))
        .unwrap()
        .split(',')
        .collect();
    let x: Vec<f64> = study
        .variables
        .iter()
        .map(|(f, _, _)| row[header.iter().position(|h| h == f).unwrap()].parse().unwrap())
        .collect();
    let m = ameoba::analysis::design::evaluate::measure(&study, &Cache::memory(), &x).unwrap();
    for o in &study.objectives {
        let k = header.iter().position(|h| *h == o.column()).unwrap();
        let want: f64 = row[k].parse().unwrap();
        let got = m.values[&o.column()].unwrap();
        assert_eq!(got, want, "{}", o.column());
    }
    let (_, robot) = study.robot(&x).unwrap();
    let (_, from_file) = ameoba::analysis::scenes::robot_choice("docs/design/robots/front-0.toml", &[]).unwrap();
    assert_eq!(
        ameoba::model::robot_spec_of(&from_file).track_length_m,
        ameoba::model::robot_spec_of(&robot).track_length_m
    );
    let mut named = robot.clone();
    named.name = from_file.name.clone();
    assert_eq!(from_file, named);
}

/// The README quotes docs/design/design.md: the base robot's place and one member's lead.
#[test]
fn the_readme_quotes_the_committed_design_result() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    let md = std::fs::read_to_string("docs/design/design.md").unwrap();
    let quoted: Vec<&str> = readme
        .lines()
        .filter(|l| l.starts_with("> The base robot") || l.starts_with("> - front-"))
        .map(|l| l.trim_start_matches("> "))
        .collect();
    assert!(!quoted.is_empty(), "the README quotes the base robot's place");
    for q in quoted {
        assert!(md.lines().any(|l| l == q), "docs/design/design.md lacks `{q}`");
    }
}

/// Against brute force: the tiny two-variable study evaluated on a full 7 x 7 grid gives a
/// front whose hypervolume the search (20 designs x 15 generations, 320 designs) matches
/// within 2%, and no grid design dominates a search front member by more than 1% of the
/// fronts' range in every objective. Hypervolumes in the objectives normalised over both
/// fronts, reference 1.1.
///
/// Why a margin: this study's front lies on two faces of the box (the shortest track,
/// the longest link), where the grid's designs sit exactly. A search design a few
/// millimetres inside a face is dominated by face designs in a window a few millimetres
/// wide; whether a grid point falls in that window is chance (this seed leaves six such
/// designs, the largest lead 0.33% of the range; seeds 1, 2 and 5 leave 2, 2 and 4).
#[test]
fn the_search_matches_a_brute_force_grid_on_two_variables() {
    use ameoba::analysis::design::nsga::{dominates, hypervolume};
    use ameoba::analysis::design::run::{Evaluated, front_of, run};
    let mut study = load(std::path::Path::new("tests/data/design-tiny.toml")).unwrap();
    study.search.population = 20;
    study.search.generations = 15;
    let cache = Cache::memory();
    let searched = run(&study, &cache).unwrap();
    let bounds = study.bounds();
    let n = 7;
    let grid: Vec<Evaluated> = (0..n * n)
        .map(|k| {
            let x: Vec<f64> = [(k / n), (k % n)]
                .iter()
                .zip(&bounds)
                .map(|(&i, &(lo, hi))| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                .collect();
            let measured = ameoba::analysis::design::evaluate::measure(&study, &cache, &x).unwrap();
            Evaluated {
                generation: 0,
                outcome: measured.outcome(&study),
                measured,
            }
        })
        .collect();
    let grid_front = front_of(&grid);
    let search_front: Vec<&Evaluated> = searched.front.iter().map(|&i| &searched.evaluated[i]).collect();
    let all: Vec<&Vec<f64>> = grid_front
        .iter()
        .map(|&i| &grid[i].outcome.objectives)
        .chain(search_front.iter().map(|e| &e.outcome.objectives))
        .collect();
    let lo: Vec<f64> = (0..2)
        .map(|k| all.iter().map(|o| o[k]).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (0..2)
        .map(|k| all.iter().map(|o| o[k]).fold(f64::NEG_INFINITY, f64::max))
        .collect();
    let norm = |o: &Vec<f64>| -> Vec<f64> { (0..2).map(|k| (o[k] - lo[k]) / (hi[k] - lo[k])).collect() };
    let hv_grid = hypervolume(
        &grid_front
            .iter()
            .map(|&i| norm(&grid[i].outcome.objectives))
            .collect::<Vec<_>>(),
        &[1.1, 1.1],
    );
    let hv_search = hypervolume(
        &search_front
            .iter()
            .map(|e| norm(&e.outcome.objectives))
            .collect::<Vec<_>>(),
        &[1.1, 1.1],
    );
    // How far each search front member is dominated by the grid: the smallest of the
    // per-objective leads (normalised) of the best dominating grid design.
    let margins: Vec<(f64, String)> = search_front
        .iter()
        .filter_map(|e| {
            let (m, g) = grid
                .iter()
                .filter(|g| dominates(&g.outcome, &e.outcome))
                .map(|g| {
                    let lead = (0..2)
                        .map(|k| (e.outcome.objectives[k] - g.outcome.objectives[k]) / (hi[k] - lo[k]))
                        .fold(f64::INFINITY, f64::min);
                    (lead, g)
                })
                .max_by(|a, b| a.0.total_cmp(&b.0))?;
            Some((
                m,
                format!(
                    "{:?} {:?} by grid {:?} {:?} (lead {:.2}% of the range)",
                    e.measured.x,
                    e.outcome.objectives,
                    g.measured.x,
                    g.outcome.objectives,
                    100.0 * m
                ),
            ))
        })
        .collect();
    let worst = margins.iter().map(|m| m.0).fold(0.0, f64::max);
    eprintln!(
        "grid {} designs, front {}, hypervolume {hv_grid:.4}; search {} designs, front {}, hypervolume {hv_search:.4}; \
         {} search front members dominated by a grid design, the largest lead {:.2}% of the range",
        grid.len(),
        grid_front.len(),
        searched.evaluated.len(),
        search_front.len(),
        margins.len(),
        100.0 * worst
    );
    for (_, m) in &margins {
        eprintln!("  {m}");
    }
    assert!(hv_search >= 0.98 * hv_grid, "search {hv_search} against grid {hv_grid}");
    assert!(
        worst < 0.01,
        "a grid design dominates a search front member by {:.2}%",
        100.0 * worst
    );
    // The criterion can fail: the initial population alone (generation 0, 20 designs) is
    // dominated by more.
    let first: Vec<Evaluated> = searched
        .evaluated
        .iter()
        .filter(|e| e.generation == 0)
        .cloned()
        .collect();
    let first_worst = front_of(&first)
        .iter()
        .filter_map(|&i| {
            grid.iter()
                .filter(|g| dominates(&g.outcome, &first[i].outcome))
                .map(|g| {
                    (0..2)
                        .map(|k| (first[i].outcome.objectives[k] - g.outcome.objectives[k]) / (hi[k] - lo[k]))
                        .fold(f64::INFINITY, f64::min)
                })
                .reduce(f64::max)
        })
        .fold(0.0, f64::max);
    eprintln!(
        "the initial population's front: largest lead {:.2}%",
        100.0 * first_worst
    );
    assert!(first_worst >= 0.01, "{first_worst}");
}

/// A sampled study cut into three shards (run as three processes, as a job array runs
/// them) and merged gives byte for byte the front, evaluations and hypervolume of one
/// unsharded run; the merge simulates nothing, and refuses a missing shard, a shard given
/// twice and a shard of another study.
#[test]
fn three_shards_merged_give_the_unsharded_sample() {
    let dir = std::env::temp_dir().join(format!("ameoba-design-shards-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = |n: &str| dir.join(n).to_str().unwrap().to_owned();
    let study = "tests/data/design-tiny.toml";
    let run = |args: &[&str]| {
        let o = ameoba(args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    run(&["design", study, "--sample", "10", "--out", &d("whole")]);
    for i in 0..3 {
        let shard = format!("{i}/3");
        let out = run(&[
            "design",
            study,
            "--sample",
            "10",
            "--shard",
            &shard,
            "--out",
            &d(&format!("s{i}")),
        ]);
        assert!(out.contains(&format!("shard {shard} of a sample of 10")), "{out}");
    }
    let merged = run(&[
        "design",
        "merge",
        study,
        &d("s2"),
        &d("s0"),
        &d("s1"),
        "--out",
        &d("merged"),
    ]);
    assert!(
        merged.contains("10 designs evaluated") && merged.contains("0 answers simulated"),
        "{merged}"
    );
    for f in ["front.csv", "evaluations.csv", "hypervolume.csv"] {
        let a = std::fs::read_to_string(dir.join("whole").join(f)).unwrap();
        let b = std::fs::read_to_string(dir.join("merged").join(f)).unwrap();
        assert_eq!(a, b, "{f}");
    }
    // The shards' designs are disjoint and together the sample's.
    let rows = |n: &str| -> Vec<String> {
        std::fs::read_to_string(dir.join(n).join("evaluations.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(str::to_owned)
            .collect()
    };
    let mut parts: Vec<String> = (0..3).flat_map(|i| rows(&format!("s{i}"))).collect();
    let mut whole = rows("whole");
    parts.sort();
    whole.sort();
    assert_eq!(parts, whole);
    let fail = |args: &[&str], want: &str| {
        let o = ameoba(args);
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(want), "`{want}` not in {e}");
    };
    fail(
        &["design", "merge", study, &d("s0"), &d("s2"), "--out", &d("m")],
        "missing shards: 1/3",
    );
    fail(
        &[
            "design",
            "merge",
            study,
            &d("s0"),
            &d("s1"),
            &d("s1"),
            &d("s2"),
            "--out",
            &d("m"),
        ],
        "shard 1/3 is given twice",
    );
    fail(
        &[
            "design",
            "merge",
            BUNDLED,
            &d("s0"),
            &d("s1"),
            &d("s2"),
            "--out",
            &d("m"),
        ],
        "ran a different study file",
    );
    // A shard cut short (its cache emptied) leaves a question no shard answers.
    std::fs::write(dir.join("s1").join("cache.jsonl"), "").unwrap();
    fail(
        &[
            "design",
            "merge",
            study,
            &d("s0"),
            &d("s1"),
            &d("s2"),
            "--out",
            &d("m2"),
        ],
        "no shard holds the answer",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The study's one recording holds the chosen front members (the ones design.md lists),
/// each with its robot's outline over time and its corridor's walls.
fn chosen_recording_holds_the_chosen_designs(out: &std::path::Path) {
    let md = std::fs::read_to_string(out.join("design.md")).unwrap();
    let chosen: std::collections::BTreeSet<String> = md
        .lines()
        .filter_map(|l| l.strip_prefix("| front-"))
        .map(|l| format!("front-{}", l.split_whitespace().next().unwrap()))
        .collect();
    assert!(chosen.len() >= 2, "{md}");
    let mut robots = std::collections::BTreeSet::new();
    let mut walls: Vec<String> = Vec::new();
    for chunk in crate::common::recording_chunks(&out.join("turns").join("chosen.rrd")) {
        let path = chunk.entity_path().to_string();
        if let Some(label) = path.strip_prefix("/world/runs/").and_then(|p| p.strip_suffix("/robot")) {
            robots.insert(label.to_owned());
        }
        if path.ends_with("/walls") {
            walls.push(path);
        }
    }
    assert_eq!(robots, chosen);
    assert_eq!(walls.len(), chosen.len(), "{walls:?}");
}

/// A study's corridor scene file contributes each of its corners, with the widths and
/// angles its `[[corridor.segment]]`s give (read here from the scene's TOML itself); a
/// scene without a segment chain is refused naming the field.
#[test]
fn a_corridor_file_gives_the_study_its_corners() {
    let scene = "scenes/regression/drive-three-corners.toml";
    let text = std::fs::read_to_string(scene).unwrap();
    let table: toml::Table = toml::from_str(&text).unwrap();
    let segments = table["corridor"]["segment"].as_array().unwrap();
    let turn = |v: &toml::Value| -> f64 {
        // "pi/2", "-pi/3", "2pi/3": a pi multiple.
        let s = v.as_str().unwrap().trim_start_matches('-');
        let (k, d) = s.split_once("pi").unwrap();
        let k: f64 = if k.is_empty() { 1.0 } else { k.parse().unwrap() };
        let d: f64 = d.strip_prefix('/').map_or(1.0, |d| d.parse().unwrap());
        k * PI / d
    };
    let want: Vec<(f64, f64, f64)> = segments
        .windows(2)
        .map(|w| {
            (
                w[0]["width_m"].as_float().unwrap(),
                w[1]["width_m"].as_float().unwrap(),
                turn(&w[1]["turn"]),
            )
        })
        .collect();
    assert_eq!(want.len(), 3);
    let mut spec: DesignSpec =
        toml::from_str(&std::fs::read_to_string("tests/data/design-tiny.toml").unwrap()).unwrap();
    spec.corridor = vec!["../../".to_owned() + scene];
    let study = compile(&spec, std::path::Path::new("tests/data/design-tiny.toml")).unwrap();
    let got: Vec<(f64, f64, f64)> = study.corners[1..]
        .iter()
        .map(|c| (c.b1_m, c.b2_m, c.alpha_rad))
        .collect();
    assert_eq!(got.len(), 3);
    for (g, w) in got.iter().zip(&want) {
        assert!(
            (g.0 - w.0).abs() < 1e-12 && (g.1 - w.1).abs() < 1e-12 && (g.2 - w.2).abs() < 1e-9,
            "{got:?} vs {want:?}"
        );
    }
    spec.corridor = vec!["../../scenes/prototype-straight.toml".into()];
    let e = compile(&spec, std::path::Path::new("tests/data/design-tiny.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("corridor[0]") && e.contains("segment-chain"), "{e}");
}

/// Four objectives: the tiny study with turn time and mass added searches by NSGA-III
/// (8 designs over 2 generations); no evaluated design dominates a front member (checked
/// here, objective by objective, on `evaluations.csv` against `front.csv`), and each
/// generation's hypervolume estimate never falls.
#[test]
fn a_four_objective_study_searches_by_nsga3() {
    let mut spec: DesignSpec =
        toml::from_str(&std::fs::read_to_string("tests/data/design-tiny.toml").unwrap()).unwrap();
    for name in ["turn_time_s", "mass_kg"] {
        let mut o = spec.objective[0].clone();
        o.name = name.into();
        spec.objective.push(o);
    }
    let s = spec.search.as_mut().unwrap();
    s.population = Some(8);
    s.generations = Some(2);
    let path = std::path::Path::new("tests/data/design-tiny.toml");
    let study = compile(&spec, path).unwrap();
    let cache = Cache::memory();
    let result = ameoba::analysis::design::run::run(&study, &cache).unwrap();
    assert_eq!(result.evaluated.len(), 8 * 3);
    let signs: Vec<f64> = study
        .objectives
        .iter()
        .map(|o| if o.maximise { -1.0 } else { 1.0 })
        .collect();
    let value = |e: &ameoba::analysis::design::run::Evaluated| -> Vec<f64> {
        study
            .objectives
            .iter()
            .zip(&signs)
            .map(|(o, s)| s * e.measured.values[&o.column()].unwrap())
            .collect()
    };
    for &i in &result.front {
        let f = value(&result.evaluated[i]);
        for e in result.evaluated.iter().filter(|e| e.outcome.feasible()) {
            let g = value(e);
            let dominated = g.iter().zip(&f).all(|(a, b)| a <= b) && g.iter().zip(&f).any(|(a, b)| a < b);
            assert!(!dominated, "{:?} dominated by {:?}", f, g);
        }
    }
    assert!(
        result.hypervolume.windows(2).all(|w| w[1] >= w[0] - 0.01),
        "{:?}",
        result.hypervolume
    );
    for alpha in ["pi/2", "pi/3"] {
        let o: ameoba::spec::design::ObjectiveSpec =
            toml::from_str(&format!("name = \"min_width_m\"\nalpha = \"{alpha}\"")).unwrap();
        spec.objective.push(o);
    }
    let e = compile(&spec, path).unwrap_err().to_string();
    assert!(e.contains("6 objectives: allowed 2 to 5"), "{e}");
}
