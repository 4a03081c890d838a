//! NSGA-II (Deb, Pratap, Agarwal and Meyarivan 2002, "A fast and elitist multiobjective
//! genetic algorithm"), and NSGA-III (Deb and Jain 2014) for more than three objectives,
//! where crowding distance loses the front's spread: a population of box-bounded real vectors, every objective
//! minimised, constraints by constrained domination (a feasible design dominates an
//! infeasible one; of two infeasible ones, the smaller violation wins). Offspring by
//! binary tournament on rank and crowding distance, simulated binary crossover and
//! polynomial mutation (the bounded forms of Deb's reference code), survivors by fast
//! non-dominated sorting and crowding.
//!
//! One addition to Deb's operators: a mutated variable is, with a small probability
//! (`boundary_prob`), moved onto its nearer bound instead. Engineering fronts often lie
//! on a variable's bound (the shortest link allowed, the longest track), and the bounded
//! SBX and polynomial mutation only approach a bound, never reach it. Once one design
//! sits on a bound, crossover keeps the value (equal parents' values are not crossed),
//! so the search goes on along that face of the box.
//!
//! Deterministic for a seed: the random stream is this module's own (SplitMix64), it is
//! drawn in a fixed order, evaluation is handed whole generations (the caller may
//! evaluate them in parallel, in any order, as long as it returns them in order), and
//! every sort breaks ties by index.

use std::cmp::Ordering;

pub use crate::analysis::design::hypervolume::{hypervolume, hypervolume_estimate};
use crate::analysis::design::nsga3::niche_select;
pub use crate::analysis::design::nsga3::{divisions, reference_points};

/// SplitMix64 (Steele, Lea and Flood 2014): a small, fast generator whose stream depends
/// on the seed alone.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n - 1)
    }
}

/// What evaluating one design gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Objectives, each minimised.
    pub objectives: Vec<f64>,
    /// Total constraint violation: 0 when every constraint holds, larger the further off.
    pub violation: f64,
}

impl Outcome {
    /// Whether every constraint holds.
    pub fn feasible(&self) -> bool {
        self.violation <= 0.0
    }
}

/// One design of the population.
#[derive(Clone, Debug, PartialEq)]
pub struct Individual {
    /// Its variables.
    pub x: Vec<f64>,
    /// What it evaluated to.
    pub outcome: Outcome,
    /// Its non-domination rank (0 = the front).
    pub rank: usize,
    /// Its crowding distance within its rank.
    pub crowding: f64,
}

/// The search's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Population size (even, >= 4).
    pub population: usize,
    /// Generations after the initial population.
    pub generations: usize,
    /// Seed of the random stream.
    pub seed: u64,
    /// Probability that a pair is crossed (SBX).
    pub crossover_prob: f64,
    /// SBX distribution index.
    pub eta_c: f64,
    /// Probability that a variable is mutated (`None`: one over the number of variables).
    pub mutation_prob: Option<f64>,
    /// Polynomial mutation distribution index.
    pub eta_m: f64,
    /// Probability that a mutated variable moves onto its nearer bound instead of by
    /// polynomial mutation.
    pub boundary_prob: f64,
    /// Designs placed in the initial population before the uniform random ones (at most
    /// the population; clamped to the bounds).
    pub seeds: Vec<Vec<f64>>,
    /// Each variable's resolution, or `None` for a continuous one: a variable with a step
    /// takes only the values `lo + k step` (its range a whole number of steps).
    pub steps: Vec<Option<f64>>,
}

impl Settings {
    /// Deb's usual settings (crossover 0.9 with index 15, mutation 1/n with index 20),
    /// and one mutation in five onto the nearer bound.
    pub fn new(population: usize, generations: usize, seed: u64) -> Self {
        Self {
            population,
            generations,
            seed,
            crossover_prob: 0.9,
            eta_c: 15.0,
            mutation_prob: None,
            eta_m: 20.0,
            boundary_prob: 0.2,
            seeds: Vec::new(),
            steps: Vec::new(),
        }
    }
}

/// Whether `a` constrained-dominates `b` (all objectives minimised).
pub fn dominates(a: &Outcome, b: &Outcome) -> bool {
    match (a.feasible(), b.feasible()) {
        (true, false) => true,
        (false, true) => false,
        (false, false) => a.violation < b.violation,
        (true, true) => {
            let mut better = false;
            for (x, y) in a.objectives.iter().zip(&b.objectives) {
                if x > y {
                    return false;
                }
                if x < y {
                    better = true;
                }
            }
            better
        }
    }
}

/// Fast non-dominated sorting: the fronts, each a list of indices in increasing order.
pub fn fronts(outcomes: &[&Outcome]) -> Vec<Vec<usize>> {
    let n = outcomes.len();
    let mut dominated_by = vec![0usize; n];
    let mut dominates_list: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in (i + 1)..n {
            if dominates(outcomes[i], outcomes[j]) {
                dominates_list[i].push(j);
                dominated_by[j] += 1;
            } else if dominates(outcomes[j], outcomes[i]) {
                dominates_list[j].push(i);
                dominated_by[i] += 1;
            }
        }
    }
    let mut out = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| dominated_by[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &dominates_list[i] {
                dominated_by[j] -= 1;
                if dominated_by[j] == 0 {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        out.push(current);
        current = next;
    }
    out
}

/// Crowding distance of each member of one front (same order as `front`): the sum over
/// objectives of the normalised gap between its neighbours; the extremes get infinity.
pub fn crowding(outcomes: &[&Outcome], front: &[usize]) -> Vec<f64> {
    let n = front.len();
    let mut d = vec![0.0; n];
    if n == 0 {
        return d;
    }
    let m = outcomes[front[0]].objectives.len();
    for k in 0..m {
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| {
            outcomes[front[a]].objectives[k]
                .total_cmp(&outcomes[front[b]].objectives[k])
                .then(a.cmp(&b))
        });
        let lo = outcomes[front[order[0]]].objectives[k];
        let hi = outcomes[front[order[n - 1]]].objectives[k];
        d[order[0]] = f64::INFINITY;
        d[order[n - 1]] = f64::INFINITY;
        let span = hi - lo;
        if span > 0.0 && span.is_finite() {
            for w in 1..n.saturating_sub(1) {
                let gap = outcomes[front[order[w + 1]]].objectives[k] - outcomes[front[order[w - 1]]].objectives[k];
                d[order[w]] += gap / span;
            }
        }
    }
    d
}

/// Ranks and crowding distances for `pop`, in place.
fn assign(pop: &mut [Individual]) {
    let outs: Vec<&Outcome> = pop.iter().map(|i| &i.outcome).collect();
    let fr = fronts(&outs);
    let mut rank = vec![0; pop.len()];
    let mut crowd = vec![0.0; pop.len()];
    for (r, f) in fr.iter().enumerate() {
        let c = crowding(&outs, f);
        for (k, &i) in f.iter().enumerate() {
            rank[i] = r;
            crowd[i] = c[k];
        }
    }
    for (i, ind) in pop.iter_mut().enumerate() {
        ind.rank = rank[i];
        ind.crowding = crowd[i];
    }
}

/// The better of two by rank, then crowding (larger wins), then index.
fn better(pop: &[Individual], a: usize, b: usize) -> usize {
    let (x, y) = (&pop[a], &pop[b]);
    match x.rank.cmp(&y.rank) {
        Ordering::Less => a,
        Ordering::Greater => b,
        Ordering::Equal => match y.crowding.total_cmp(&x.crowding) {
            Ordering::Less => a,
            Ordering::Greater => b,
            Ordering::Equal => a.min(b),
        },
    }
}

/// Simulated binary crossover of one variable within `[lo, hi]`.
fn sbx(rng: &mut Rng, x1: f64, x2: f64, lo: f64, hi: f64, eta: f64) -> (f64, f64) {
    if (x1 - x2).abs() <= 1e-14 || hi <= lo {
        return (x1, x2);
    }
    let (y1, y2) = if x1 < x2 { (x1, x2) } else { (x2, x1) };
    let u = rng.uniform();
    let spread = |beta: f64| {
        let alpha = 2.0 - beta.powf(-(eta + 1.0));
        if u <= 1.0 / alpha {
            (u * alpha).powf(1.0 / (eta + 1.0))
        } else {
            (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
        }
    };
    let bq1 = spread(1.0 + 2.0 * (y1 - lo) / (y2 - y1));
    let c1 = (0.5 * ((y1 + y2) - bq1 * (y2 - y1))).clamp(lo, hi);
    let bq2 = spread(1.0 + 2.0 * (hi - y2) / (y2 - y1));
    let c2 = (0.5 * ((y1 + y2) + bq2 * (y2 - y1))).clamp(lo, hi);
    if rng.uniform() < 0.5 { (c2, c1) } else { (c1, c2) }
}

/// Polynomial mutation of one variable within `[lo, hi]`.
fn mutate(rng: &mut Rng, y: f64, lo: f64, hi: f64, eta: f64) -> f64 {
    if hi <= lo {
        return y;
    }
    let (d1, d2) = ((y - lo) / (hi - lo), (hi - y) / (hi - lo));
    let u = rng.uniform();
    let p = 1.0 / (eta + 1.0);
    let dq = if u < 0.5 {
        let v = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - d1).powf(eta + 1.0);
        v.powf(p) - 1.0
    } else {
        let v = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - d2).powf(eta + 1.0);
        1.0 - v.powf(p)
    };
    (y + dq * (hi - lo)).clamp(lo, hi)
}

/// `y` on its variable's lattice `lo + k step` within `[lo, hi]` (the nearest point).
pub fn on_lattice(y: f64, lo: f64, hi: f64, step: Option<f64>) -> f64 {
    match step {
        Some(step) if step > 0.0 => {
            let last = ((hi - lo) / step).round();
            let k = ((y - lo) / step).round().clamp(0.0, last);
            if k == last { hi } else { lo + k * step }
        }
        _ => y.clamp(lo, hi),
    }
}

/// Tries to give a child equal to a design made before (in any generation) a value of its
/// own, by further mutations.
const DUPLICATE_TRIES: usize = 20;

/// Runs NSGA-II; with more than three objectives NSGA-III (the last front that does not
/// fit is cut by reference-point niching instead of crowding). `evaluate` gets each generation's new designs and returns their
/// outcomes in the same order; `on_generation(k, population)` sees the population after
/// generation `k` (0 = the initial one). Returns the final population, ranked.
pub fn nsga2(
    settings: &Settings,
    bounds: &[(f64, f64)],
    evaluate: &mut dyn FnMut(&[Vec<f64>]) -> Vec<Outcome>,
    on_generation: &mut dyn FnMut(usize, &[Individual]),
) -> Vec<Individual> {
    let n = settings.population.max(4) & !1;
    let nv = bounds.len();
    let pm = settings.mutation_prob.unwrap_or(1.0 / nv.max(1) as f64);
    let mut rng = Rng::new(settings.seed);
    let step = |v: usize| settings.steps.get(v).copied().flatten();
    let snap = |x: Vec<f64>| -> Vec<f64> {
        x.into_iter()
            .zip(bounds)
            .enumerate()
            .map(|(v, (y, &(lo, hi)))| on_lattice(y, lo, hi, step(v)))
            .collect()
    };
    let key = |x: &[f64]| -> Vec<u64> { x.iter().map(|v| v.to_bits()).collect() };
    let mut xs: Vec<Vec<f64>> = settings.seeds.iter().take(n).map(|s| snap(s.clone())).collect();
    while xs.len() < n {
        xs.push(snap(
            bounds.iter().map(|&(lo, hi)| lo + rng.uniform() * (hi - lo)).collect(),
        ));
    }
    // Every design made so far: a child equal to one of them is mutated further.
    let mut seen: std::collections::BTreeSet<Vec<u64>> = xs.iter().map(|x| key(x)).collect();
    let outs = evaluate(&xs);
    let mut pop: Vec<Individual> = xs
        .into_iter()
        .zip(outs)
        .map(|(x, outcome)| Individual {
            x,
            outcome,
            rank: 0,
            crowding: 0.0,
        })
        .collect();
    assign(&mut pop);
    on_generation(0, &pop);
    for generation in 1..=settings.generations {
        // Offspring: tournaments, crossover, mutation, in a fixed order of draws.
        let mut children: Vec<Vec<f64>> = Vec::with_capacity(n);
        while children.len() < n {
            let mut pick = || {
                let (a, b) = (rng.below(pop.len()), rng.below(pop.len()));
                better(&pop, a, b)
            };
            let (p1, p2) = (pick(), pick());
            let (mut c1, mut c2) = (pop[p1].x.clone(), pop[p2].x.clone());
            if rng.uniform() < settings.crossover_prob {
                for v in 0..nv {
                    if rng.uniform() < 0.5 {
                        let (a, b) = sbx(&mut rng, c1[v], c2[v], bounds[v].0, bounds[v].1, settings.eta_c);
                        c1[v] = a;
                        c2[v] = b;
                    }
                }
            }
            let mutate_var = |rng: &mut Rng, c: &mut Vec<f64>, v: usize| {
                let (lo, hi) = bounds[v];
                c[v] = if rng.uniform() < settings.boundary_prob {
                    if c[v] - lo <= hi - c[v] { lo } else { hi }
                } else {
                    mutate(rng, c[v], lo, hi, settings.eta_m)
                };
            };
            for mut c in [c1, c2] {
                for v in 0..nv {
                    if rng.uniform() < pm {
                        mutate_var(&mut rng, &mut c, v);
                    }
                }
                c = snap(c);
                // A duplicate would spend a generation's slot on a known design and crowd
                // the population: mutate it further, one random variable at a time.
                let mut tries = 0;
                // A variable in steps moves by one step (a polynomial mutation would mostly
                // round back to where it was).
                while nv > 0 && seen.contains(&key(&c)) && tries < DUPLICATE_TRIES {
                    let v = rng.below(nv);
                    let (lo, hi) = bounds[v];
                    match step(v) {
                        Some(h) => {
                            let up = if c[v] + h > hi + 1e-12 {
                                false
                            } else if c[v] - h < lo - 1e-12 {
                                true
                            } else {
                                rng.uniform() < 0.5
                            };
                            c[v] += if up { h } else { -h };
                        }
                        None => mutate_var(&mut rng, &mut c, v),
                    }
                    c = snap(c);
                    tries += 1;
                }
                seen.insert(key(&c));
                if children.len() < n {
                    children.push(c);
                }
            }
        }
        let outs = evaluate(&children);
        let mut all = pop;
        all.extend(children.into_iter().zip(outs).map(|(x, outcome)| Individual {
            x,
            outcome,
            rank: 0,
            crowding: 0.0,
        }));
        // Survivors: whole fronts while they fit, then the least crowded of the next.
        let outcomes: Vec<&Outcome> = all.iter().map(|i| &i.outcome).collect();
        let fr = fronts(&outcomes);
        let mut keep: Vec<usize> = Vec::with_capacity(n);
        for f in &fr {
            if keep.len() + f.len() <= n {
                keep.extend(f);
            } else if outcomes[f[0]].objectives.len() > 3 {
                let chosen = niche_select(&outcomes, &keep, f, n - keep.len(), &mut rng);
                keep.extend(chosen);
            } else {
                let c = crowding(&outcomes, f);
                let mut order: Vec<usize> = (0..f.len()).collect();
                order.sort_by(|&a, &b| c[b].total_cmp(&c[a]).then(f[a].cmp(&f[b])));
                keep.extend(order.into_iter().take(n - keep.len()).map(|k| f[k]));
            }
            if keep.len() == n {
                break;
            }
        }
        keep.sort_unstable();
        let mut slots: Vec<Option<Individual>> = all.into_iter().map(Some).collect();
        pop = keep.into_iter().filter_map(|i| slots[i].take()).collect();
        assign(&mut pop);
        on_generation(generation, &pop);
    }
    pop
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zdt(x: &[f64], second: bool) -> Vec<f64> {
        let n = x.len() as f64;
        let f1 = x[0];
        let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (n - 1.0);
        let h = if second {
            1.0 - (f1 / g).powi(2)
        } else {
            1.0 - (f1 / g).sqrt()
        };
        vec![f1, g * h]
    }

    fn front_hv(second: bool, settings: &Settings) -> f64 {
        let bounds = vec![(0.0, 1.0); 30];
        let pop = nsga2(
            settings,
            &bounds,
            &mut |xs| {
                xs.iter()
                    .map(|x| Outcome {
                        objectives: zdt(x, second),
                        violation: 0.0,
                    })
                    .collect()
            },
            &mut |_, _| {},
        );
        let front: Vec<Vec<f64>> = pop
            .iter()
            .filter(|i| i.rank == 0)
            .map(|i| i.outcome.objectives.clone())
            .collect();
        hypervolume(&front, &[1.1, 1.1])
    }

    /// ZDT1 and ZDT2 (Zitzler, Deb and Thiele 2000; 30 variables): their true fronts are
    /// f2 = 1 - sqrt(f1) and f2 = 1 - f1^2 on [0, 1], whose hypervolumes up to (1.1, 1.1)
    /// are 0.1 + 2/3 + 0.11 and 0.1 + 1/3 + 0.11 (the integral of 1.1 - f2 over [0, 1], plus
    /// the strip beyond f1 = 1). Budget: 200 designs x 300 generations (60,200 evaluations; a front of 100 points cannot
    /// reach 0.99 on ZDT2 however well spread: its staircase loses about half a point spacing).
    #[test]
    fn on_zdt1_and_zdt2_the_front_reaches_99_percent_of_the_true_hypervolume() {
        let settings = Settings::new(200, 300, 7);
        for (second, truth) in [(false, 0.1 + 2.0 / 3.0 + 0.11), (true, 0.1 + 1.0 / 3.0 + 0.11)] {
            let got = front_hv(second, &settings);
            eprintln!(
                "ZDT{}: hypervolume {got:.5} of {truth:.5} ({:.4})",
                1 + second as u8,
                got / truth
            );
            assert!(
                got >= 0.99 * truth && got <= truth + 1e-9,
                "ZDT{}: {got} of {truth}",
                1 + second as u8
            );
        }
        // A search too short to converge falls short: the criterion can fail.
        let short = front_hv(false, &Settings::new(20, 5, 7));
        assert!(short < 0.99 * (0.1 + 2.0 / 3.0 + 0.11), "{short}");
    }

    #[test]
    fn the_same_seed_gives_the_same_population() {
        let run = |seed| {
            nsga2(
                &Settings::new(12, 6, seed),
                &[(0.0, 1.0); 3],
                &mut |xs| {
                    xs.iter()
                        .map(|x| Outcome {
                            objectives: zdt(x, false),
                            violation: 0.0,
                        })
                        .collect()
                },
                &mut |_, _| {},
            )
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }

    /// Variables in steps: every design made lies on the lattice, bounds included, and no
    /// design is made twice while the lattice has designs left (4 x 5 = 20 designs, a
    /// population of 4 over 3 generations makes 16).
    #[test]
    fn variables_in_steps_stay_on_the_lattice_and_are_not_repeated() {
        let mut settings = Settings::new(4, 3, 5);
        settings.steps = vec![Some(0.25), Some(0.5)];
        let bounds = [(0.0, 0.75), (1.0, 3.0)];
        let mut made: Vec<Vec<f64>> = Vec::new();
        nsga2(
            &settings,
            &bounds,
            &mut |xs| {
                made.extend(xs.iter().cloned());
                xs.iter()
                    .map(|x| Outcome {
                        objectives: vec![x[0], (x[1] - 2.0).abs() - x[0]],
                        violation: 0.0,
                    })
                    .collect()
            },
            &mut |_, _| {},
        );
        assert_eq!(made.len(), 16);
        for x in &made {
            assert!([0.0, 0.25, 0.5, 0.75].contains(&x[0]), "{x:?}");
            assert!([1.0, 1.5, 2.0, 2.5, 3.0].contains(&x[1]), "{x:?}");
        }
        let mut keys: Vec<(u64, u64)> = made.iter().map(|x| (x[0].to_bits(), x[1].to_bits())).collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), 16, "{made:?}");
    }

    #[test]
    fn constrained_domination_puts_feasible_first_then_smaller_violation() {
        let o = |f: f64, v: f64| Outcome {
            objectives: vec![f, f],
            violation: v,
        };
        assert!(dominates(&o(9.0, 0.0), &o(1.0, 0.1)));
        assert!(dominates(&o(9.0, 0.1), &o(1.0, 0.2)));
        assert!(dominates(&o(1.0, 0.0), &o(2.0, 0.0)));
        assert!(!dominates(&o(2.0, 0.0), &o(1.0, 0.0)));
        let a = o(1.0, 0.0);
        let b = Outcome {
            objectives: vec![0.0, 2.0],
            violation: 0.0,
        };
        assert!(!dominates(&a, &b) && !dominates(&b, &a));
        assert_eq!(
            fronts(&[&o(2.0, 0.0), &a, &b, &o(0.5, 1.0)]),
            vec![vec![1, 2], vec![0], vec![3]]
        );
    }
}
