//! A space-filling sample of a study's box, and its shards.
//!
//! The sample is a Sobol sequence (Bratley and Fox's construction with the direction
//! numbers of Joe and Kuo 2008 for the first dimensions a study can have), digitally
//! shifted: every dimension's 32-bit fractions are XORed with a random word drawn from
//! the study's seed. A digital shift keeps the sequence's net structure (any `2^m`
//! consecutive points from the start put one point in each of the `2^m` elementary
//! boxes of a (0, m, 2)-net in the first two dimensions) while making the sample one
//! draw of a randomised family. Point `k` depends on `k` and the seed alone, so shards
//! evaluate disjoint sets of points that together are the whole sample.

use crate::analysis::design::nsga::Rng;

/// Dimensions the direction numbers below cover (a study has at most six variables).
pub const MAX_DIMENSIONS: usize = 6;

/// Joe and Kuo's primitive polynomials (degree `s`, coefficients `a`) and initial
/// direction numbers `m` for dimensions 2 to 6 (dimension 1 is the van der Corput
/// sequence in base 2).
const POLYNOMIALS: [(u32, u32, &[u32]); MAX_DIMENSIONS - 1] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
];

const BITS: usize = 32;

/// Direction numbers `v[j][i]` (as 32-bit fractions) of each dimension.
fn directions(dims: usize) -> Vec<[u32; BITS]> {
    let mut out = Vec::with_capacity(dims);
    for d in 0..dims {
        let mut v = [0u32; BITS];
        if d == 0 {
            for (i, vi) in v.iter_mut().enumerate() {
                *vi = 1u32 << (BITS - 1 - i);
            }
        } else {
            let (s, a, m) = POLYNOMIALS[d - 1];
            let s = s as usize;
            for i in 0..s.min(BITS) {
                v[i] = m[i] << (BITS - 1 - i);
            }
            for i in s..BITS {
                let mut x = v[i - s] ^ (v[i - s] >> s);
                for k in 1..s {
                    if (a >> (s - 1 - k)) & 1 == 1 {
                        x ^= v[i - k];
                    }
                }
                v[i] = x;
            }
        }
        out.push(v);
    }
    out
}

/// Points `0..n` of the digitally shifted Sobol sequence in `[0, 1)^dims`.
pub fn sobol(n: usize, dims: usize, seed: u64) -> Vec<Vec<f64>> {
    assert!(dims <= MAX_DIMENSIONS, "at most {MAX_DIMENSIONS} dimensions");
    let v = directions(dims);
    let mut rng = Rng::new(seed ^ 0x5_0B01);
    let shift: Vec<u32> = (0..dims).map(|_| (rng.next_u64() >> 32) as u32).collect();
    let mut x = vec![0u32; dims];
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        if k > 0 {
            // Gray-code order: point k differs from point k - 1 in the direction number
            // of the lowest zero bit of k - 1.
            let c = (!(k - 1)).trailing_zeros() as usize;
            for d in 0..dims {
                x[d] ^= v[d][c.min(BITS - 1)];
            }
        }
        out.push(
            x.iter()
                .zip(&shift)
                .map(|(&xi, &s)| (xi ^ s) as f64 / (1u64 << BITS) as f64)
                .collect(),
        );
    }
    out
}

/// A shard of a sample: `index` of `count` (from 0), taking the points `k` with
/// `k % count == index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// How many shards the sample is cut into.
    pub count: usize,
}

impl Shard {
    /// The whole sample.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Whether sample point `k` is this shard's.
    pub fn owns(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first points of the unshifted sequence in two dimensions are the textbook ones
    /// (0, 0), (1/2, 1/2), (3/4, 1/4), (1/4, 3/4), (3/8, 3/8), (7/8, 7/8).
    #[test]
    fn the_unshifted_sequence_starts_as_the_textbook_one() {
        let v = directions(2);
        let mut x = [0u32; 2];
        let mut got = vec![[0.0, 0.0]];
        for k in 1..6usize {
            let c = (!(k - 1)).trailing_zeros() as usize;
            for d in 0..2 {
                x[d] ^= v[d][c];
            }
            got.push([x[0] as f64 / 2f64.powi(32), x[1] as f64 / 2f64.powi(32)]);
        }
        assert_eq!(
            got,
            vec![
                [0.0, 0.0],
                [0.5, 0.5],
                [0.75, 0.25],
                [0.25, 0.75],
                [0.375, 0.375],
                [0.875, 0.875]
            ]
        );
    }

    /// Net property, shift included: the first 2^m points put exactly one point in every
    /// elementary box 2^-a x 2^-(m-a) of dimensions (d, d') for the pairs where Sobol's
    /// construction gives t = 0 (dimensions 1 and 2), and every one-dimensional
    /// projection of 2^m points is stratified (one point per 2^-m interval) in all six.
    #[test]
    fn a_shifted_sample_is_a_net() {
        let m = 6;
        let n = 1usize << m;
        let pts = sobol(n, MAX_DIMENSIONS, 11);
        for d in 0..MAX_DIMENSIONS {
            let mut cells: Vec<usize> = pts.iter().map(|p| (p[d] * n as f64) as usize).collect();
            cells.sort_unstable();
            assert_eq!(cells, (0..n).collect::<Vec<_>>(), "dimension {d}");
        }
        for a in 0..=m {
            let (ca, cb) = (1usize << a, 1usize << (m - a));
            let mut seen = vec![0; n];
            for p in &pts {
                seen[(p[0] * ca as f64) as usize * cb + (p[1] * cb as f64) as usize] += 1;
            }
            assert!(seen.iter().all(|&c| c == 1), "boxes 2^-{a} x 2^-{}", m - a);
        }
        // A uniform random sample of the same size is not stratified: the test can fail.
        let mut rng = Rng::new(11);
        let mut cells: Vec<usize> = (0..n).map(|_| (rng.uniform() * n as f64) as usize).collect();
        cells.sort_unstable();
        assert_ne!(cells, (0..n).collect::<Vec<_>>());
    }

    #[test]
    fn shards_partition_the_sample() {
        let s = Shard { index: 2, count: 5 };
        let owned: Vec<usize> = (0..12).filter(|&k| s.owns(k)).collect();
        assert_eq!(owned, vec![2, 7]);
        for k in 0..40 {
            assert_eq!((0..5).filter(|&i| Shard { index: i, count: 5 }.owns(k)).count(), 1);
        }
    }
}
