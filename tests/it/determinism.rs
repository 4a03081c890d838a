//! The same scene gives bit-identical numbers, run after run.

use crate::common::ameoba;

#[test]
fn two_runs_give_identical_json_summaries() {
    let args = ["run", "scenes/prototype-fold-turn-unfold.toml", "--json"];
    let a = ameoba(&args);
    let b = ameoba(&args);
    assert_eq!(a.status.code(), Some(0), "{}", String::from_utf8_lossy(&a.stderr));
    assert!(!a.stdout.is_empty());
    assert_eq!(a.stdout, b.stdout, "summaries differ between runs");
}

#[test]
fn two_runs_in_one_process_give_identical_trajectories() {
    let a = crate::common::run(&["control.beta=0.7pi", "sim.duration_s=3"]);
    let b = crate::common::run(&["control.beta=0.7pi", "sim.duration_s=3"]);
    assert_eq!(a.run.samples, b.run.samples);
    assert_eq!(a.summary, b.summary);
}
