//! `[control.tuning]`: the turn controller's constants as scene fields. The table of
//! defaults in docs/SCENES.md is the controller's behaviour (setting every field to the
//! value the table gives changes nothing), a changed constant changes the manoeuvre the way it
//! says, and bad values are errors naming the field.

use ameoba::model::load;
use ameoba::run::run_model;

use crate::common::ameoba;

const SCENE: &str = "scenes/regression/wide-right-turn-clean.toml";

/// `(field, value)` of docs/SCENES.md's table under "The turn controller".
fn readme_defaults() -> Vec<(String, String)> {
    let text = std::fs::read_to_string("docs/SCENES.md").unwrap();
    let section = text
        .split("## The turn controller")
        .nth(1)
        .expect("docs/SCENES.md section");
    let mut out = Vec::new();
    for line in section.lines().take_while(|l| !l.starts_with("## ")) {
        // | `name` | value | | `name` (note) | value |
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        for pair in cells.chunks(3) {
            if let [_, name, value] = pair {
                if let Some(n) = name.strip_prefix('`').and_then(|n| n.split('`').next()) {
                    if value.parse::<f64>().is_ok() {
                        out.push((n.to_owned(), value.to_string()));
                    }
                }
            }
        }
    }
    out
}

fn summary(overrides: &[String]) -> String {
    let o = run_model(load(std::path::Path::new(SCENE), overrides).unwrap());
    assert!(o.fault.is_none(), "{:?}", o.fault);
    serde_json::to_string(&o.summary).unwrap()
}

#[test]
fn the_readme_defaults_are_the_controllers_behaviour() {
    let defaults = readme_defaults();
    assert_eq!(defaults.len(), 14, "docs/SCENES.md table rows: {defaults:?}");
    let set: Vec<String> = defaults
        .iter()
        .map(|(n, v)| format!("control.tuning.{n}={v}"))
        .collect();
    assert_eq!(
        summary(&set),
        summary(&[]),
        "the documented defaults differ from the code's"
    );
    // And the check can fail: one default off by a little changes the run.
    let mut off = set.clone();
    off[0] = "control.tuning.path_gain_y_per_m2=6.5".into();
    assert_ne!(summary(&off), summary(&[]));
}

#[test]
fn without_the_slow_down_a_stopped_fold_turn_is_faster_and_ends_where_planned() {
    let run = |o: &[&str]| {
        let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
        run_model(load(std::path::Path::new(SCENE), &o).unwrap())
    };
    let (slow, fast) = (run(&[]), run(&["control.tuning.crawl_fraction=1"]));
    let phase = |o: &ameoba::run::Outcome, name: &str| {
        let p = &o.summary.phases;
        let k = p.iter().position(|(_, n)| n == name).expect(name);
        (p[k].0, p.get(k + 1).map_or(f64::NAN, |q| q.0))
    };
    let (s_turn, f_turn) = (phase(&slow, "turn"), phase(&fast, "turn"));
    // The slow-down covers the last 0.3 rad of the turn at down to 8% of the belt speed:
    // without it the turn phase is shorter and starts earlier (the approach crawls too).
    assert!(
        f_turn.1 - f_turn.0 < s_turn.1 - s_turn.0 - 0.1,
        "turn {f_turn:?} vs {s_turn:?}"
    );
    assert!(phase(&fast, "fold").0 < phase(&slow, "fold").0 - 0.1);
    // Both still turn through the corner: the heading change is alpha within 0.05 rad.
    for o in [&slow, &fast] {
        let turned = o.summary.final_pose.heading_rad - o.summary.initial_heading_rad;
        assert!((turned + std::f64::consts::FRAC_PI_2).abs() < 0.05, "{turned}");
    }
}

#[test]
fn bad_tuning_values_name_the_field_and_the_range() {
    for (set, field) in [
        ("control.tuning.crawl_fraction=0", "control.tuning.crawl_fraction"),
        ("control.tuning.crawl_fraction=1.5", "control.tuning.crawl_fraction"),
        ("control.tuning.fold_timeout_s=-1", "control.tuning.fold_timeout_s"),
        ("control.tuning.max_steer_rad=2", "control.tuning.max_steer_rad"),
    ] {
        let out = ameoba(&["run", SCENE, "--set", set]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(field) && err.contains("must be"), "{set}: {err}");
    }
    let out = ameoba(&["run", SCENE, "--set", "control.tuning.crawl=1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("crawl"));
    // Constant inputs have no manoeuvre to tune.
    let out = ameoba(&[
        "run",
        "scenes/prototype-turn-half-pi.toml",
        "--set",
        "control.tuning.crawl_fraction=0.5",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("control.tuning") && err.contains("only used with"),
        "{err}"
    );
}
