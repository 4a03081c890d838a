//! The hypervolume a front dominates: exact by slicing for two or three objectives, a
//! seeded Monte Carlo estimate beyond.

use crate::analysis::design::nsga::Rng;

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
}
