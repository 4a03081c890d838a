//! A study run to its outputs: the search, every evaluation, the front, the base robot's
//! place in it, a robot file per front member, the hypervolume per generation.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::analysis::design::evaluate::{Cache, Measured, measure};
use crate::analysis::design::nsga::{
    Individual, Outcome, dominates, hypervolume, hypervolume_estimate, nsga2, on_lattice,
};
use crate::analysis::design::sample::{Shard, sobol};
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
    /// The hypervolume of the front of every design evaluated up to each generation
    /// (normalised objectives, reference 1.1).
    pub hypervolume: Vec<f64>,
    /// Answers simulated in this run (the rest came from the cache).
    pub simulated: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// How the designs were chosen.
    pub plan: Plan,
}

/// How a run chose its designs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Plan {
    /// The evolutionary search of the study's `[search]`.
    Search,
    /// A space-filling sample of `points` designs, or one shard of it.
    Sample {
        /// Points in the whole sample.
        points: usize,
        /// The shard this run evaluated.
        shard: Shard,
    },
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
    // The initial population starts with the base robot and, when they fit in half of it,
    // the corners of the variables' box: a front often lies on the bounds, which
    // crossover and mutation reach only slowly from inside.
    let mut settings = study.search.clone();
    let bounds = study.bounds();
    settings.seeds.push(study.base_x());
    let corners = 1usize << bounds.len();
    if corners <= settings.population / 2 {
        for c in 0..corners {
            settings.seeds.push(
                bounds
                    .iter()
                    .enumerate()
                    .map(|(v, &(lo, hi))| if c >> v & 1 == 1 { hi } else { lo })
                    .collect(),
            );
        }
    }
    nsga2(
        &settings,
        &bounds,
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
        &mut |_, _: &[Individual]| {},
    );
    if let Some(e) = error {
        return Err(e);
    }
    // The front of every design evaluated up to each generation: what the search had
    // found by then (never smaller than the generation before).
    let fronts_per_gen: Vec<Vec<Vec<f64>>> = (0..generation)
        .map(|g| {
            let upto: Vec<Evaluated> = evaluated.iter().filter(|e| e.generation <= g).cloned().collect();
            front_of(&upto)
                .into_iter()
                .map(|i| upto[i].outcome.objectives.clone())
                .collect()
        })
        .collect();
    let hypervolume = hypervolumes(study, &evaluated, &base, &fronts_per_gen);
    Ok(StudyResult {
        front: front_of(&evaluated),
        evaluated,
        base,
        hypervolume,
        simulated: cache.simulated.load(std::sync::atomic::Ordering::Relaxed) - start,
        wall_s: t0.elapsed().as_secs_f64(),
        plan: Plan::Search,
    })
}

/// Evaluates a study's space-filling sample (docs/DESIGN.md): the first `points` points of
/// its seeded Sobol sequence scaled to the variables' box (and put on the lattice of
/// variables in steps), or only those of `shard`. Every point is generation 0; the front
/// of a shard is the front of its points alone, and merging the shards' caches gives the
/// whole sample's.
pub fn run_sample(study: &Study, cache: &Cache, points: usize, shard: Shard) -> Result<StudyResult, InputError> {
    let t0 = std::time::Instant::now();
    let start = cache.simulated.load(std::sync::atomic::Ordering::Relaxed);
    let base_m = measure(study, cache, &study.base_x())?;
    let base = Evaluated {
        generation: 0,
        outcome: base_m.outcome(study),
        measured: base_m,
    };
    let xs = sample_points(study, points);
    let mine: Vec<&Vec<f64>> = xs
        .iter()
        .enumerate()
        .filter(|(k, _)| shard.owns(*k))
        .map(|(_, x)| x)
        .collect();
    let measured: Vec<Result<Measured, InputError>> = mine.par_iter().map(|x| measure(study, cache, x)).collect();
    let mut evaluated = Vec::with_capacity(mine.len());
    for m in measured {
        let m = m?;
        evaluated.push(Evaluated {
            generation: 0,
            outcome: m.outcome(study),
            measured: m,
        });
    }
    let front = front_of(&evaluated);
    let fronts = vec![front.iter().map(|&i| evaluated[i].outcome.objectives.clone()).collect()];
    let hypervolume = hypervolumes(study, &evaluated, &base, &fronts);
    Ok(StudyResult {
        front,
        evaluated,
        base,
        hypervolume,
        simulated: cache.simulated.load(std::sync::atomic::Ordering::Relaxed) - start,
        wall_s: t0.elapsed().as_secs_f64(),
        plan: Plan::Sample { points, shard },
    })
}

/// The study's sample: Sobol points (seeded by the study's seed) in its variables' box.
pub fn sample_points(study: &Study, points: usize) -> Vec<Vec<f64>> {
    let bounds = study.bounds();
    sobol(points, bounds.len(), study.search.seed)
        .into_iter()
        .map(|u| {
            u.iter()
                .zip(&bounds)
                .enumerate()
                .map(|(v, (&u, &(lo, hi)))| {
                    on_lattice(lo + u * (hi - lo), lo, hi, study.search.steps.get(v).copied().flatten())
                })
                .collect()
        })
        .collect()
}

/// Samples of the hypervolume's Monte Carlo estimate with four or five objectives
/// (standard error at most 0.11% of the reference box).
pub const HV_SAMPLES: usize = 200_000;

/// The hypervolume of each of `fronts`, in objectives normalised over every feasible
/// design evaluated (the base robot included), reference 1.1 in each.
fn hypervolumes(study: &Study, evaluated: &[Evaluated], base: &Evaluated, fronts: &[Vec<Vec<f64>>]) -> Vec<f64> {
    let feasible: Vec<&Vec<f64>> = evaluated
        .iter()
        .chain(std::iter::once(base))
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
    fronts
        .iter()
        .map(|f| {
            let pts: Vec<Vec<f64>> = f.iter().map(|o| norm(o)).collect();
            if m <= 3 {
                hypervolume(&pts, &reference)
            } else {
                hypervolume_estimate(&pts, &reference, HV_SAMPLES, 1)
            }
        })
        .collect()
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
    // A rerun into the same directory may have a smaller front or choose other designs:
    // the front files of an earlier run go first, so that every one left is this run's.
    for sub in ["robots", "turns"] {
        if let Ok(entries) = std::fs::read_dir(out.join(sub)) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with("front-") || name == "chosen.rrd" {
                    std::fs::remove_file(e.path()).map_err(|err| io(&e.path(), err))?;
                }
            }
        }
    }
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
    files.extend(plots(study, result, out)?);
    files.extend(recordings(study, result, out)?);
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
    let how = match result.plan {
        Plan::Search => format!(
            "{} generations of {}, seed {}",
            study.search.generations, study.search.population, study.search.seed
        ),
        Plan::Sample { points, shard } if shard.count == 1 => {
            format!("a Sobol sample of {points}, seed {}", study.search.seed)
        }
        Plan::Sample { points, shard } => format!(
            "shard {shard} of a Sobol sample of {points}, seed {}: the front of this shard's designs only; \
             `ameoba design merge` gives the whole sample's",
            study.search.seed
        ),
    };
    let mut s = format!(
        "# Design study `{}`\n\n{} designs evaluated ({how}), {} answers simulated \
         (the rest from the cache), {:.1} s: {:.2} s per design, {:.3} s per simulated answer.\n\n",
        study.name,
        result.evaluated.len(),
        result.simulated,
        result.wall_s,
        result.wall_s / result.evaluated.len().max(1) as f64,
        result.wall_s / result.simulated.max(1) as f64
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
    for (label, k) in chosen(study, result) {
        let i = result.front[k];
        let _ = writeln!(
            s,
            "| front-{k} ({label}) | {} |",
            fmt(row(study, &result.evaluated[i].measured))
        );
    }
    let _ = writeln!(s, "| **base** | {} |", fmt(row(study, &result.base.measured)));
    let _ = writeln!(
        s,
        "\nThe extremes of each objective and the knee (the member nearest the ideal point, every objective\n\
         normalised over the front) of the {} front members; all of them are in `front.csv`.",
        result.front.len()
    );
    let _ = writeln!(s, "\n{}\n", base_place(study, result));
    let by_gen: BTreeMap<usize, f64> = result.hypervolume.iter().copied().enumerate().collect();
    let _ = writeln!(
        s,
        "Hypervolume of the front of every design evaluated up to each generation (for a sample, of the whole sample's; objectives normalised over every feasible design, reference 1.1): {}.",
        by_gen
            .values()
            .map(|v| format!("{v:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s
}

/// One Pareto plot per pair of objectives (PNG and SVG): every feasible design evaluated,
/// the front highlighted, the base robot marked.
fn plots(study: &Study, result: &StudyResult, out: &Path) -> Result<Vec<PathBuf>, InputError> {
    use crate::output::plot::{Figure, Legend, Mark, Series, render};
    let value = |e: &Evaluated, k: usize| -> f64 {
        let o = &study.objectives[k];
        e.measured
            .values
            .get(&o.column())
            .copied()
            .flatten()
            .unwrap_or(f64::NAN)
    };
    let mut files = Vec::new();
    let m = study.objectives.len();
    for a in 0..m {
        for b in (a + 1)..m {
            let pts = |es: &mut dyn Iterator<Item = &Evaluated>| -> Vec<(f64, f64)> {
                es.map(|e| (value(e, a), value(e, b))).collect()
            };
            let mut front: Vec<(f64, f64)> = pts(&mut result.front.iter().map(|&i| &result.evaluated[i]));
            front.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
            let goal = |k: usize| if study.objectives[k].maximise { "max" } else { "min" };
            // The legend in the corner with the fewest points.
            let all: Vec<(f64, f64)> = pts(&mut result.evaluated.iter().chain(std::iter::once(&result.base)))
                .into_iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            let (x0, x1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.0), hi.max(p.0))
            });
            let (y0, y1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.1), hi.max(p.1))
            });
            let count = |fx: &dyn Fn(f64) -> bool, fy: &dyn Fn(f64) -> bool| {
                all.iter()
                    .filter(|p| fx((p.0 - x0) / (x1 - x0).max(1e-12)) && fy((p.1 - y0) / (y1 - y0).max(1e-12)))
                    .count()
            };
            let legend = [
                (count(&|x| x > 0.55, &|y| y > 0.7), Legend::UpperRight),
                (count(&|x| x < 0.45, &|y| y > 0.7), Legend::UpperLeft),
                (count(&|x| x > 0.55, &|y| y < 0.3), Legend::LowerRight),
            ]
            .into_iter()
            .min_by_key(|c| c.0)
            .map_or(Legend::UpperRight, |c| c.1);
            let fig = Figure {
                title: format!(
                    "{}: {} against {}",
                    study.name,
                    study.objectives[b].column(),
                    study.objectives[a].column()
                ),
                x_label: format!("{} ({})", study.objectives[a].column(), goal(a)),
                y_label: format!("{} ({})", study.objectives[b].column(), goal(b)),
                series: vec![
                    Series {
                        name: "feasible designs evaluated".into(),
                        points: pts(&mut result.evaluated.iter().filter(|e| e.outcome.feasible())),
                        mark: Mark::Points,
                        color: Some(7),
                    },
                    Series {
                        name: "front".into(),
                        points: front,
                        mark: Mark::Points,
                        color: Some(1),
                    },
                    Series {
                        name: "base robot".into(),
                        points: vec![(value(&result.base, a), value(&result.base, b))],
                        mark: Mark::Crosses,
                        color: Some(0),
                    },
                ],
                equal_aspect: false,
                y_range: None,
                legend,
            };
            for ext in ["png", "svg"] {
                let path = out.join(format!(
                    "pareto-{}-{}.{ext}",
                    study.objectives[a].column().replace('@', "-at-"),
                    study.objectives[b].column().replace('@', "-at-")
                ));
                render(&fig, &path)?;
                files.push(path);
            }
        }
    }
    Ok(files)
}

/// The front members worth naming: the best in each objective and the knee, the member
/// nearest the ideal point with every objective normalised over the front. Indices into
/// `result.front`, each once, with what it is.
pub fn chosen(study: &Study, result: &StudyResult) -> Vec<(String, usize)> {
    let f: Vec<&Vec<f64>> = result
        .front
        .iter()
        .map(|&i| &result.evaluated[i].outcome.objectives)
        .collect();
    if f.is_empty() {
        return Vec::new();
    }
    let m = study.objectives.len();
    let mut out: Vec<(String, usize)> = Vec::new();
    for k in 0..m {
        let best = (0..f.len())
            .min_by(|&a, &b| f[a][k].total_cmp(&f[b][k]).then(a.cmp(&b)))
            .unwrap_or(0);
        let label = format!("best {}", study.objectives[k].column());
        match out.iter_mut().find(|(_, j)| *j == best) {
            Some(e) => e.0 = format!("{}, {label}", e.0),
            None => out.push((label, best)),
        }
    }
    let lo: Vec<f64> = (0..m)
        .map(|k| f.iter().map(|o| o[k]).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (0..m)
        .map(|k| f.iter().map(|o| o[k]).fold(f64::NEG_INFINITY, f64::max))
        .collect();
    let dist = |o: &[f64]| -> f64 {
        (0..m)
            .map(|k| {
                let span = hi[k] - lo[k];
                if span > 0.0 {
                    ((o[k] - lo[k]) / span).powi(2)
                } else {
                    0.0
                }
            })
            .sum()
    };
    let knee = (0..f.len())
        .min_by(|&a, &b| dist(f[a]).total_cmp(&dist(f[b])).then(a.cmp(&b)))
        .unwrap_or(0);
    match out.iter_mut().find(|(_, j)| *j == knee) {
        Some(e) => e.0 = format!("{}, knee", e.0),
        None => out.push(("knee".into(), knee)),
    }
    out
}

/// The chosen front members ([`chosen`]) turning through the study's first corner, each
/// the optimiser's winner for it: a scene that `ameoba run` replays
/// (`turns/front-K.toml`), and one Rerun recording of them all on the same corner
/// (`turns/chosen.rrd`).
fn recordings(study: &Study, result: &StudyResult, out: &Path) -> Result<Vec<PathBuf>, InputError> {
    let Some(c) = study.corners.first() else {
        return Ok(Vec::new());
    };
    let dir = out.join("turns");
    std::fs::create_dir_all(&dir).map_err(|e| InputError::Io {
        path: dir.clone(),
        message: format!("cannot create: {e}"),
    })?;
    let mut files = Vec::new();
    let mut tracks = Vec::new();
    let mut about = format!(
        "# Design study `{}`: chosen front members\n\nEach one's energy-optimal turn through B1 = {} m, B2 = {} m, alpha = {:.4} rad \
         (the study's first corner), simulated; every robot in its own colour on the same corner.\n\n",
        study.name, c.b1_m, c.b2_m, c.alpha_rad
    );
    for (label, k) in chosen(study, result) {
        let x = &result.evaluated[result.front[k]].measured.x;
        let Ok((mut table, robot)) = study.robot(x) else {
            continue;
        };
        table.name = Some(format!("{}-front-{k}", study.name));
        let corner = crate::analysis::optimize::Corner {
            robot: table,
            ground: crate::spec::scene::GroundKind::Patch,
            b1_m: c.b1_m,
            b2_m: c.b2_m,
            alpha_rad: c.alpha_rad,
            v_t_m_s: 1.0,
            tuning: None,
            sim: None,
        };
        let o = crate::analysis::optimize::optimize(&corner, &crate::analysis::optimize::Search::default())?;
        let Some(b) = o.best else { continue };
        let case = crate::analysis::optimize::turn_case(&robot, &corner, b.beta_rad, b.d1_m, b.d2_m);
        let mut scene = crate::analysis::optimize::manoeuvre_scene(&corner, &case, b.fold, None);
        scene.name = Some(format!("{} front-{k} ({label})", study.name));
        let text = format!(
            "# Front member {k} of design study `{}` ({label}): its energy-optimal turn through B1 = {} m, B2 = {} m, alpha = {:.4} rad.\n{}",
            study.name,
            c.b1_m,
            c.b2_m,
            c.alpha_rad,
            crate::spec::source::to_toml(&scene).map_err(|m| InputError::Cli {
                flag: "design".into(),
                message: m,
            })?
        );
        let path = dir.join(format!("front-{k}.toml"));
        write_atomic(&path, |w| w.write_all(text.as_bytes()))?;
        files.push(path);
        let model = crate::model::compile_generated(&format!("front-{k}.toml"), &scene, &[])?;
        let mut track = crate::output::record::overlay::Track::new(&format!("front-{k}"), &model);
        let run = crate::run::run_model_with(model, &mut track);
        let _ = writeln!(
            about,
            "- **front-{k}** ({label}): beta {:.3}pi, {}{}",
            b.beta_rad / std::f64::consts::PI,
            study
                .variables
                .iter()
                .zip(x)
                .map(|((f, _, _), v)| format!("{f} = {v:.4}"))
                .collect::<Vec<_>>()
                .join(", "),
            run.fault.as_ref().map_or(String::new(), |e| format!("; stopped: {e}"))
        );
        tracks.push(track);
    }
    if !tracks.is_empty() {
        let rrd = dir.join("chosen.rrd");
        files.push(crate::output::record::overlay::write_overlay(&rrd, &tracks, &about)?);
    }
    Ok(files)
}
