//! A study run to its outputs: the search, every evaluation, the front, the base robot's
//! place in it, a robot file per front member, the hypervolume per generation.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::analysis::design::evaluate::{Cache, Measured, measure};
use crate::analysis::design::nsga::{Individual, Outcome, dominates, hypervolume, nsga2};
use crate::analysis::design::study::Study;
use crate::error::InputError;
use crate::output::files::write_atomic;

/// One evaluated design, as the outputs list it.
#[derive(Clone, Debug)]
pub struct Evaluated {
    /// Generation it was made in (0 = the initial population).
    pub generation: usize,
    /// What it measured.
    pub measured: Measured,
    /// The search's view of it.
    pub outcome: Outcome,
}

/// What a study run gives.
#[derive(Clone, Debug)]
pub struct StudyResult {
    /// Every design evaluated, in the order the search made them.
    pub evaluated: Vec<Evaluated>,
    /// The final front: indices into `evaluated` of the feasible non-dominated designs.
    pub front: Vec<usize>,
    /// The base robot, measured.
    pub base: Evaluated,
    /// The hypervolume of each generation's front (normalised objectives, reference 1.1).
    pub hypervolume: Vec<f64>,
    /// Answers simulated in this run (the rest came from the cache).
    pub simulated: usize,
    /// Wall time (s).
    pub wall_s: f64,
}

/// Runs a study: the base robot and the search, every design measured through `cache`.
pub fn run(study: &Study, cache: &Cache) -> Result<StudyResult, InputError> {
    let t0 = std::time::Instant::now();
    let start = cache.simulated.load(std::sync::atomic::Ordering::Relaxed);
    let base_m = measure(study, cache, &study.base_x())?;
    let base = Evaluated {
        generation: 0,
        outcome: base_m.outcome(study),
        measured: base_m,
    };
    let mut evaluated: Vec<Evaluated> = Vec::new();
    let mut generation = 0;
    let mut error: Option<InputError> = None;
    let mut fronts_per_gen: Vec<Vec<Vec<f64>>> = Vec::new();
    nsga2(
        &study.search,
        &study.bounds(),
        &mut |xs| {
            let results: Vec<Result<Measured, InputError>> = xs.par_iter().map(|x| measure(study, cache, x)).collect();
            let mut outs = Vec::with_capacity(xs.len());
            for r in results {
                match r {
                    Ok(m) => {
                        let o = m.outcome(study);
                        outs.push(o.clone());
                        evaluated.push(Evaluated {
                            generation,
                            measured: m,
                            outcome: o,
                        });
                    }
                    Err(e) => {
                        error.get_or_insert(e);
                        outs.push(Outcome {
                            objectives: vec![f64::INFINITY; study.objectives.len()],
                            violation: f64::INFINITY,
                        });
                    }
                }
            }
            generation += 1;
            outs
        },
        &mut |_, pop: &[Individual]| {
            fronts_per_gen.push(
                pop.iter()
                    .filter(|i| i.rank == 0 && i.outcome.feasible())
                    .map(|i| i.outcome.objectives.clone())
                    .collect(),
            );
        },
    );
    if let Some(e) = error {
        return Err(e);
    }
    let front = front_of(&evaluated);
    // Hypervolume per generation, in objectives normalised over every feasible design
    // evaluated (the base robot included), reference 1.1 in each.
    let feasible: Vec<&Vec<f64>> = evaluated
        .iter()
        .chain(std::iter::once(&base))
        .filter(|e| e.outcome.feasible())
        .map(|e| &e.outcome.objectives)
        .collect();
    let m = study.objectives.len();
    let lo: Vec<f64> = (0..m)
        .map(|k| feasible.iter().map(|o| o[k]).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (0..m)
        .map(|k| feasible.iter().map(|o| o[k]).fold(f64::NEG_INFINITY, f64::max))
        .collect();
    let norm = |o: &[f64]| -> Vec<f64> {
        (0..m)
            .map(|k| {
                let span = hi[k] - lo[k];
                if span > 0.0 { (o[k] - lo[k]) / span } else { 0.0 }
            })
            .collect()
    };
    let reference = vec![1.1; m];
    let hypervolume = fronts_per_gen
        .iter()
        .map(|f| hypervolume(&f.iter().map(|o| norm(o)).collect::<Vec<_>>(), &reference))
        .collect();
    Ok(StudyResult {
        evaluated,
        front,
        base,
        hypervolume,
        simulated: cache.simulated.load(std::sync::atomic::Ordering::Relaxed) - start,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The feasible designs no other evaluated design dominates (the first of equal ones).
pub fn front_of(evaluated: &[Evaluated]) -> Vec<usize> {
    (0..evaluated.len())
        .filter(|&i| {
            let a = &evaluated[i].outcome;
            a.feasible()
                && !evaluated.iter().enumerate().any(|(j, b)| {
                    dominates(&b.outcome, a) || (j < i && b.outcome.objectives == a.objectives && b.outcome.feasible())
                })
        })
        .collect()
}

fn header(study: &Study) -> Vec<String> {
    let mut h: Vec<String> = study.variables.iter().map(|(f, _, _)| f.clone()).collect();
    h.extend(study.objectives.iter().map(|o| o.column()));
    for c in &study.constraints {
        h.push(format!("margin_{}", c.objective.column()));
    }
    for extra in ["mass_kg", "line_length_m"] {
        if !h.iter().any(|c| c == extra) {
            h.push(extra.into());
        }
    }
    h
}

fn row(study: &Study, m: &Measured) -> Vec<String> {
    let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
    let mut r: Vec<String> = m.x.iter().map(|v| format!("{v}")).collect();
    for o in &study.objectives {
        r.push(num(m.values.get(&o.column()).copied().flatten()));
    }
    for c in &study.constraints {
        let v = m.values.get(&c.objective.column()).copied().flatten();
        let margin = v.map(|v| {
            let a = c.max.map_or(f64::INFINITY, |hi| hi - v);
            let b = c.min.map_or(f64::INFINITY, |lo| v - lo);
            a.min(b)
        });
        r.push(num(margin));
    }
    let have = |c: &str| study.objectives.iter().any(|o| o.column() == c);
    if !have("mass_kg") {
        r.push(num(Some(m.mass_kg).filter(|v| v.is_finite())));
    }
    if !have("line_length_m") {
        r.push(num(Some(m.line_length_m).filter(|v| v.is_finite())));
    }
    r
}

/// Writes a study's outputs into `out`: `front.csv` (the front, then the base robot's row),
/// `evaluations.csv`, `hypervolume.csv`, `robots/front-K.toml` and `design.md`. Returns
/// the files written.
pub fn write(study: &Study, result: &StudyResult, out: &Path) -> Result<Vec<PathBuf>, InputError> {
    let io = |p: &Path, e: std::io::Error| InputError::Io {
        path: p.to_owned(),
        message: format!("cannot write: {e}"),
    };
    std::fs::create_dir_all(out.join("robots")).map_err(|e| io(out, e))?;
    let mut files = Vec::new();
    let h = header(study);
    let mut front = format!("design,{}\n", h.join(","));
    for (k, &i) in result.front.iter().enumerate() {
        let _ = writeln!(
            front,
            "front-{k},{}",
            row(study, &result.evaluated[i].measured).join(",")
        );
    }
    let _ = writeln!(front, "base,{}", row(study, &result.base.measured).join(","));
    let path = out.join("front.csv");
    write_atomic(&path, |w| w.write_all(front.as_bytes()))?;
    files.push(path);

    let mut all = format!("generation,feasible,violation,{},why\n", h.join(","));
    for e in &result.evaluated {
        let why = e.measured.invalid.clone().unwrap_or_default().replace([',', '\n'], ";");
        let _ = writeln!(
            all,
            "{},{},{},{},{why}",
            e.generation,
            e.outcome.feasible(),
            e.outcome.violation,
            row(study, &e.measured).join(",")
        );
    }
    let path = out.join("evaluations.csv");
    write_atomic(&path, |w| w.write_all(all.as_bytes()))?;
    files.push(path);

    let mut hv = String::from("generation,hypervolume\n");
    for (g, v) in result.hypervolume.iter().enumerate() {
        let _ = writeln!(hv, "{g},{v}");
    }
    let path = out.join("hypervolume.csv");
    write_atomic(&path, |w| w.write_all(hv.as_bytes()))?;
    files.push(path);

    for (k, &i) in result.front.iter().enumerate() {
        let (mut table, _) = study
            .robot(&result.evaluated[i].measured.x)
            .map_err(|m| InputError::Cli {
                flag: "design".into(),
                message: m,
            })?;
        table.name = Some(format!("{}-front-{k}", study.name));
        let text = format!(
            "# Front member {k} of design study `{}`: load it with robot.file or --robot.\n{}",
            study.name,
            crate::spec::source::robot_to_toml(&table).map_err(|m| InputError::Cli {
                flag: "design".into(),
                message: m,
            })?
        );
        let path = out.join("robots").join(format!("front-{k}.toml"));
        write_atomic(&path, |w| w.write_all(text.as_bytes()))?;
        files.push(path);
    }
    let path = out.join("design.md");
    let md = markdown(study, result);
    write_atomic(&path, |w| w.write_all(md.as_bytes()))?;
    files.push(path);
    Ok(files)
}

/// Where the base robot stands: on the front, or dominated by which front members and by
/// how much in each objective.
pub fn base_place(study: &Study, result: &StudyResult) -> String {
    let b = &result.base;
    if !b.outcome.feasible() {
        return format!(
            "The base robot does not satisfy the study (violation {:.3}: an impassable corner, a missing value or a constraint).",
            b.outcome.violation
        );
    }
    let by: Vec<usize> = result
        .front
        .iter()
        .copied()
        .filter(|&i| dominates(&result.evaluated[i].outcome, &b.outcome))
        .collect();
    if by.is_empty() {
        return "The base robot is on the front: no evaluated design dominates it.".into();
    }
    let mut s = format!(
        "The base robot is dominated by {} of the {} front members:",
        by.len(),
        result.front.len()
    );
    for &i in &by {
        let k = result.front.iter().position(|&f| f == i).unwrap_or(0);
        let diffs: Vec<String> = study
            .objectives
            .iter()
            .enumerate()
            .map(|(j, o)| {
                let (d, base) = (result.evaluated[i].outcome.objectives[j], b.outcome.objectives[j]);
                let (d, base) = if o.maximise { (-d, -base) } else { (d, base) };
                format!(
                    "{} {:+.4} ({:+.1}%)",
                    o.column(),
                    d - base,
                    100.0 * (d - base) / base.abs().max(1e-12)
                )
            })
            .collect();
        let _ = write!(s, "\n- front-{k}: {}", diffs.join(", "));
    }
    s
}

fn markdown(study: &Study, result: &StudyResult) -> String {
    let mut s = format!(
        "# Design study `{}`\n\n{} designs evaluated ({} generations of {}, seed {}), {} answers simulated \
         (the rest from the cache), {:.1} s.\n\n",
        study.name,
        result.evaluated.len(),
        study.search.generations,
        study.search.population,
        study.search.seed,
        result.simulated,
        result.wall_s
    );
    let h = header(study);
    let _ = writeln!(s, "| design | {} |", h.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(h.len() + 1));
    let fmt = |r: Vec<String>| {
        r.iter()
            .map(|c| c.parse::<f64>().map_or(c.clone(), |v| format!("{v:.4}")))
            .collect::<Vec<_>>()
            .join(" | ")
    };
    for (k, &i) in result.front.iter().enumerate() {
        let _ = writeln!(s, "| front-{k} | {} |", fmt(row(study, &result.evaluated[i].measured)));
    }
    let _ = writeln!(s, "| **base** | {} |", fmt(row(study, &result.base.measured)));
    let _ = writeln!(s, "\n{}\n", base_place(study, result));
    let by_gen: BTreeMap<usize, f64> = result.hypervolume.iter().copied().enumerate().collect();
    let _ = writeln!(
        s,
        "Hypervolume of each generation's front (objectives normalised over every feasible design, reference 1.1): {}.",
        by_gen
            .values()
            .map(|v| format!("{v:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s
}
