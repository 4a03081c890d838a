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

/// Das and Dennis's structured reference points: every vector of `m` non-negative
/// multiples of `1/p` summing to one.
pub fn reference_points(m: usize, p: usize) -> Vec<Vec<f64>> {
    fn fill(m: usize, left: usize, p: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<f64>>) {
        if cur.len() + 1 == m {
            cur.push(left);
            out.push(cur.iter().map(|&k| k as f64 / p as f64).collect());
            cur.pop();
            return;
        }
        for k in (0..=left).rev() {
            cur.push(k);
            fill(m, left - k, p, cur, out);
            cur.pop();
        }
    }
    let mut out = Vec::new();
    if m > 0 && p > 0 {
        fill(m, p, p, &mut Vec::new(), &mut out);
    }
    out
}

/// Divisions for `m` objectives: the most whose reference points (`C(m + p - 1, p)`) do
/// not outnumber the population, at least one.
pub fn divisions(m: usize, population: usize) -> usize {
    let count = |p: usize| -> usize {
        let mut c = 1usize;
        for i in 1..=p {
            c = c * (m - 1 + i) / i;
        }
        c
    };
    let mut p = 1;
    while p < 64 && count(p + 1) <= population {
        p += 1;
    }
    p
}

/// NSGA-III's survivor selection (Deb and Jain 2014) from the last front that does not
/// fit: objectives translated by the ideal point and divided by the intercepts of the
/// hyperplane through the extreme points (the nadir where that plane is degenerate), each
/// design associated with the nearest reference line, and `k` designs taken one at a time
/// for the least crowded lines. `kept` are the designs already surviving; `last` the front
/// to choose from.
fn niche_select(outcomes: &[&Outcome], kept: &[usize], last: &[usize], k: usize, rng: &mut Rng) -> Vec<usize> {
    let all: Vec<usize> = kept.iter().chain(last).copied().collect();
    let m = outcomes[last[0]].objectives.len();
    let ideal: Vec<f64> = (0..m)
        .map(|j| {
            all.iter()
                .map(|&i| outcomes[i].objectives[j])
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let translated = |i: usize| -> Vec<f64> { (0..m).map(|j| outcomes[i].objectives[j] - ideal[j]).collect() };
    // Extreme points: for each axis the design minimising the achievement scalarising
    // function with that axis's weight (the others 1e-6).
    let extremes: Vec<Vec<f64>> = (0..m)
        .map(|axis| {
            let asf = |i: usize| {
                let t = translated(i);
                (0..m)
                    .map(|j| t[j] / if j == axis { 1.0 } else { 1e-6 })
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            let best = all
                .iter()
                .copied()
                .min_by(|&a, &b| asf(a).total_cmp(&asf(b)).then(a.cmp(&b)))
                .unwrap_or(last[0]);
            translated(best)
        })
        .collect();
    let nadir: Vec<f64> = (0..m)
        .map(|j| all.iter().map(|&i| translated(i)[j]).fold(0.0, f64::max))
        .collect();
    let e = nalgebra::DMatrix::from_fn(m, m, |r, c| extremes[r][c]);
    let plane: Option<Vec<f64>> = e
        .lu()
        .solve(&nalgebra::DVector::from_element(m, 1.0))
        .filter(|b| b.iter().all(|v| v.is_finite() && *v > 1e-12))
        .map(|b| b.iter().map(|v| 1.0 / v).collect());
    let scale: Vec<f64> = (0..m)
        .map(|j| {
            let a = plane.as_ref().map_or(0.0, |p| p[j]);
            if a > 1e-12 && a.is_finite() {
                a
            } else if nadir[j] > 1e-12 {
                nadir[j]
            } else {
                1.0
            }
        })
        .collect();
    let refs = reference_points(m, divisions(m, kept.len() + k));
    let associate = |i: usize| -> (usize, f64) {
        let t = translated(i);
        let x: Vec<f64> = (0..m).map(|j| t[j] / scale[j]).collect();
        let mut best = (0, f64::INFINITY);
        for (r, w) in refs.iter().enumerate() {
            let ww: f64 = w.iter().map(|v| v * v).sum();
            let along = x.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() / ww;
            let d = x
                .iter()
                .zip(w)
                .map(|(a, b)| (a - along * b).powi(2))
                .sum::<f64>()
                .sqrt();
            if d < best.1 {
                best = (r, d);
            }
        }
        best
    };
    let mut niche = vec![0usize; refs.len()];
    for &i in kept {
        niche[associate(i).0] += 1;
    }
    let mut candidates: Vec<(usize, usize, f64)> = last
        .iter()
        .map(|&i| {
            let (r, d) = associate(i);
            (i, r, d)
        })
        .collect();
    let mut open = vec![true; refs.len()];
    let mut chosen = Vec::with_capacity(k);
    while chosen.len() < k && !candidates.is_empty() {
        let least = (0..refs.len()).filter(|&r| open[r]).map(|r| niche[r]).min();
        let Some(least) = least else { break };
        let lines: Vec<usize> = (0..refs.len()).filter(|&r| open[r] && niche[r] == least).collect();
        let r = lines[rng.below(lines.len())];
        let members: Vec<usize> = (0..candidates.len()).filter(|&c| candidates[c].1 == r).collect();
        if members.is_empty() {
            open[r] = false;
            continue;
        }
        let pick = if niche[r] == 0 {
            *members
                .iter()
                .min_by(|&&a, &&b| candidates[a].2.total_cmp(&candidates[b].2).then(a.cmp(&b)))
                .unwrap_or(&members[0])
        } else {
            members[rng.below(members.len())]
        };
        chosen.push(candidates.remove(pick).0);
        niche[r] += 1;
    }
    chosen
}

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

/// The hypervolume that `points` (objective vectors, minimised) dominate up to the
/// reference point `reference` (points not strictly better than it in every objective
/// add nothing). Exact, by slicing along the last objective (Zitzler's HSO): fine for the
/// few hundred points and two to four objectives of a design study.
pub fn hypervolume(points: &[Vec<f64>], reference: &[f64]) -> f64 {
    let pts: Vec<&[f64]> = points
        .iter()
        .map(Vec::as_slice)
        .filter(|p| p.iter().zip(reference).all(|(a, r)| a < r))
        .collect();
    hv(&pts, reference)
}

/// The hypervolume estimated by Monte Carlo: the share of `samples` points drawn uniformly
/// (seeded) in the box between the points' ideal and `reference` that some point
/// dominates, times the box's volume. Its standard error is at most
/// `0.5 / sqrt(samples)` of the box. For four or five objectives, where the exact
/// slicing grows as the front's size to the power `m - 1`.
pub fn hypervolume_estimate(points: &[Vec<f64>], reference: &[f64], samples: usize, seed: u64) -> f64 {
    let pts: Vec<&[f64]> = points
        .iter()
        .map(Vec::as_slice)
        .filter(|p| p.iter().zip(reference).all(|(a, r)| a < r))
        .collect();
    if pts.is_empty() || samples == 0 {
        return 0.0;
    }
    let m = reference.len();
    let lo: Vec<f64> = (0..m)
        .map(|j| pts.iter().map(|p| p[j]).fold(f64::INFINITY, f64::min))
        .collect();
    let volume: f64 = (0..m).map(|j| reference[j] - lo[j]).product();
    let mut rng = Rng::new(seed);
    let mut y = vec![0.0; m];
    let mut hit = 0usize;
    for _ in 0..samples {
        for j in 0..m {
            y[j] = lo[j] + rng.uniform() * (reference[j] - lo[j]);
        }
        if pts.iter().any(|p| p.iter().zip(&y).all(|(a, b)| a <= b)) {
            hit += 1;
        }
    }
    volume * hit as f64 / samples as f64
}

fn hv(points: &[&[f64]], reference: &[f64]) -> f64 {
    let d = reference.len();
    if points.is_empty() {
        return 0.0;
    }
    if d == 1 {
        let best = points.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
        return reference[0] - best;
    }
    let mut sorted: Vec<&[f64]> = points.to_vec();
    sorted.sort_by(|a, b| a[d - 1].total_cmp(&b[d - 1]));
    let mut total = 0.0;
    for i in 0..sorted.len() {
        let top = if i + 1 < sorted.len() {
            sorted[i + 1][d - 1]
        } else {
            reference[d - 1]
        };
        let depth = top - sorted[i][d - 1];
        if depth > 0.0 {
            let slab: Vec<&[f64]> = sorted[..=i].iter().map(|p| &p[..d - 1]).collect();
            total += depth * hv(&slab, &reference[..d - 1]);
        }
    }
    total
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

    fn dtlz2(x: &[f64], m: usize) -> Vec<f64> {
        let g: f64 = x[m - 1..].iter().map(|v| (v - 0.5).powi(2)).sum();
        let h = std::f64::consts::FRAC_PI_2;
        (0..m)
            .map(|i| {
                let mut f = 1.0 + g;
                for v in &x[..m - 1 - i] {
                    f *= (v * h).cos();
                }
                if i > 0 {
                    f *= (x[m - 1 - i] * h).sin();
                }
                f
            })
            .collect()
    }

    /// NSGA-III on DTLZ2 with four objectives (Deb, Thiele, Laumanns and Zitzler 2005; 13
    /// variables): the true front is the positive part of the unit sphere. After 84 designs
    /// over 400 generations the front lies within 1% of the sphere on average, and it covers
    /// it: the mean distance from each reference direction's point on the sphere to the
    /// nearest front member (the inverted generational distance) is under 0.1. Five
    /// generations reach neither.
    #[test]
    fn on_dtlz2_with_four_objectives_nsga3_converges_and_spreads() {
        let m = 4;
        let run = |generations: usize| {
            let pop = nsga2(
                &Settings::new(84, generations, 3),
                &vec![(0.0, 1.0); m + 9],
                &mut |xs| {
                    xs.iter()
                        .map(|x| Outcome {
                            objectives: dtlz2(x, m),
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
            let off = front
                .iter()
                .map(|f| (f.iter().map(|v| v * v).sum::<f64>().sqrt() - 1.0).abs())
                .sum::<f64>()
                / front.len() as f64;
            let refs = reference_points(m, divisions(m, 84));
            let igd = refs
                .iter()
                .map(|w| {
                    let n = w.iter().map(|v| v * v).sum::<f64>().sqrt();
                    front
                        .iter()
                        .map(|f| f.iter().zip(w).map(|(a, b)| (a - b / n).powi(2)).sum::<f64>().sqrt())
                        .fold(f64::INFINITY, f64::min)
                })
                .sum::<f64>()
                / refs.len() as f64;
            (off, igd, front.len())
        };
        let (off, igd, n) = run(400);
        eprintln!("DTLZ2, 4 objectives: {n} front members, mean distance from the sphere {off:.4}, IGD {igd:.4}");
        assert!(off < 0.01 && igd < 0.1, "{off} {igd}");
        let (off, igd, _) = run(5);
        assert!(off >= 0.01 || igd >= 0.1, "{off} {igd}");
    }

    /// The estimate agrees with the exact slicing within four standard errors, in three and
    /// four dimensions.
    #[test]
    fn the_hypervolume_estimate_agrees_with_the_exact_one() {
        let mut rng = Rng::new(9);
        for m in [3usize, 4] {
            let pts: Vec<Vec<f64>> = (0..40)
                .map(|_| {
                    let v: Vec<f64> = (0..m).map(|_| rng.uniform() + 1e-3).collect();
                    let n = v.iter().map(|a| a * a).sum::<f64>().sqrt();
                    v.iter().map(|a| a / n).collect()
                })
                .collect();
            let reference = vec![1.1; m];
            let exact = hypervolume(&pts, &reference);
            let est = hypervolume_estimate(&pts, &reference, 200_000, 1);
            let lo: Vec<f64> = (0..m)
                .map(|j| pts.iter().map(|p| p[j]).fold(f64::INFINITY, f64::min))
                .collect();
            let box_v: f64 = (0..m).map(|j| 1.1 - lo[j]).product();
            let se = 0.5 / (200_000f64).sqrt() * box_v;
            eprintln!("{m} objectives: exact {exact:.5}, estimate {est:.5} (standard error at most {se:.5})");
            assert!((exact - est).abs() < 4.0 * se, "{exact} {est} {se}");
        }
    }

    #[test]
    fn reference_points_fill_the_simplex() {
        // C(4 + 6 - 1, 6) = 84 points for four objectives and six divisions, each summing
        // to one; the most divisions whose points fit a population of 84 is six.
        let r = reference_points(4, 6);
        assert_eq!(r.len(), 84);
        assert!(r.iter().all(|w| (w.iter().sum::<f64>() - 1.0).abs() < 1e-12));
        assert_eq!(divisions(4, 84), 6);
        assert_eq!(divisions(4, 83), 5);
        assert_eq!(reference_points(3, 1).len(), 3);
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
    fn hypervolume_of_boxes_is_their_union() {
        // Two points against (4, 4): boxes 3 x 1 and 1 x 3 overlapping in 1 x 1.
        assert!((hypervolume(&[vec![1.0, 3.0], vec![3.0, 1.0]], &[4.0, 4.0]) - 5.0).abs() < 1e-12);
        // Three dimensions: a unit-corner point against (2, 2, 2) is the 1-cube... plus nothing.
        assert!((hypervolume(&[vec![1.0, 1.0, 1.0]], &[2.0, 2.0, 2.0]) - 1.0).abs() < 1e-12);
        // (0,1,1) and (1,0,1) and (1,1,0) against (2,2,2): 3 boxes of 2 x 1 x 1 ... by
        // inclusion-exclusion 3 x 2 - 3 x 1 + 1 = 4.
        let p = [vec![0.0, 1.0, 1.0], vec![1.0, 0.0, 1.0], vec![1.0, 1.0, 0.0]];
        assert!((hypervolume(&p, &[2.0, 2.0, 2.0]) - 4.0).abs() < 1e-12);
        // A point outside the reference adds nothing.
        assert_eq!(hypervolume(&[vec![5.0, 0.0]], &[4.0, 4.0]), 0.0);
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
