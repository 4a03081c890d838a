//! NSGA-III's survivor selection (Deb and Jain 2014), which [`nsga2`](super::nsga::nsga2)
//! uses for more than three objectives: Das and Dennis's reference directions and the
//! niching that cuts the last front that does not fit.

use crate::analysis::design::nsga::{Outcome, Rng};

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
pub(crate) fn niche_select(
    outcomes: &[&Outcome],
    kept: &[usize],
    last: &[usize],
    k: usize,
    rng: &mut Rng,
) -> Vec<usize> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::design::nsga::{Settings, nsga2};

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
}
