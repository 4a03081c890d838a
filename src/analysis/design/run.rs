//! A study run: the search or the sample, every evaluation, the front and the
//! hypervolume per generation (`outputs.rs` writes them out).

use rayon::prelude::*;

use crate::analysis::design::evaluate::{Cache, Measured, measure};
use crate::analysis::design::nsga::{
    Individual, Outcome, dominates, hypervolume, hypervolume_estimate, nsga2, on_lattice,
};
use crate::analysis::design::sample::{Shard, sobol};
use crate::analysis::design::study::Study;
use crate::error::InputError;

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

impl Evaluated {
    /// A measured design, made in `generation`.
    pub fn new(study: &Study, generation: usize, measured: Measured) -> Self {
        Self {
            generation,
            outcome: measured.outcome(study),
            measured,
        }
    }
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
    let base = Evaluated::new(study, 0, measure(study, cache, &study.base_x())?);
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
                        let e = Evaluated::new(study, generation, m);
                        outs.push(e.outcome.clone());
                        evaluated.push(e);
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
    let base = Evaluated::new(study, 0, measure(study, cache, &study.base_x())?);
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
        evaluated.push(Evaluated::new(study, 0, m?));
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
