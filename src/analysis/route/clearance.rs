//! The clearance map: for every cell, the distance from its centre to the nearest
//! blocked cell (outside the map counts as blocked), by the exact Euclidean distance
//! transform of Felzenszwalb and Huttenlocher (2012): two passes of the lower envelope of
//! parabolas, linear in the number of cells.

use crate::data::map::MapCorridor;

/// Distances from each cell's centre to the nearest blocked cell's centre.
#[derive(Clone, Debug, PartialEq)]
pub struct Clearance {
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Cell size (m).
    pub resolution_m: f64,
    /// Squared centre-to-centre distance in cells, bottom row first (0 on blocked cells).
    dist2: Vec<f64>,
}

/// One dimension's transform: `f` sampled at 0..n, the squared distance to the nearest
/// zero of `f` (the lower envelope of the parabolas `(q - p)^2 + f(p)`).
fn transform_1d(f: &[f64], out: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let Some(first) = f.iter().position(|x| x.is_finite()) else {
        out.fill(f64::INFINITY);
        return;
    };
    let mut k = 0usize;
    v[0] = first;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in first + 1..n {
        if !f[q].is_finite() {
            continue;
        }
        let mut s;
        loop {
            let p = v[k];
            s = ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q - p) as f64);
            // z[0] is minus infinity: the loop ends at k = 0 at the latest.
            if s <= z[k] {
                k -= 1;
            } else {
                break;
            }
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    let mut j = 0usize;
    for (q, o) in out.iter_mut().enumerate().take(n) {
        while z[j + 1] < q as f64 {
            j += 1;
        }
        *o = (q as f64 - v[j] as f64).powi(2) + f[v[j]];
    }
}

impl Clearance {
    /// The clearance map of `map`.
    pub fn new(map: &MapCorridor) -> Self {
        // A border of blocked cells around the grid stands for the outside.
        let (w, h) = (map.grid.width + 2, map.grid.height + 2);
        let mut g = vec![f64::INFINITY; w * h];
        for r in 0..h {
            for c in 0..w {
                if map.is_blocked(c as i64 - 1, r as i64 - 1) {
                    g[r * w + c] = 0.0;
                }
            }
        }
        let n = w.max(h);
        let (mut f, mut out) = (vec![0.0; n], vec![0.0; n]);
        let (mut v, mut z) = (vec![0usize; n], vec![0.0; n + 1]);
        for c in 0..w {
            for r in 0..h {
                f[r] = g[r * w + c];
            }
            transform_1d(&f[..h], &mut out[..h], &mut v, &mut z);
            for r in 0..h {
                g[r * w + c] = out[r];
            }
        }
        for r in 0..h {
            f[..w].copy_from_slice(&g[r * w..(r + 1) * w]);
            transform_1d(&f[..w], &mut out[..w], &mut v, &mut z);
            g[r * w..(r + 1) * w].copy_from_slice(&out[..w]);
        }
        let (gw, gh) = (map.grid.width, map.grid.height);
        let mut dist2 = Vec::with_capacity(gw * gh);
        for r in 0..gh {
            dist2.extend_from_slice(&g[(r + 1) * w + 1..(r + 1) * w + 1 + gw]);
        }
        Self {
            width: gw,
            height: gh,
            resolution_m: map.resolution_m(),
            dist2,
        }
    }

    /// The clearance of cell (`col`, `row`) (m): the distance from its centre to the
    /// nearest point of a blocked cell's square, to within 0.21 cells (the nearest blocked
    /// centre's distance less half a cell); 0 on blocked cells and outside the map.
    pub fn at(&self, col: i64, row: i64) -> f64 {
        if col < 0 || row < 0 || col >= self.width as i64 || row >= self.height as i64 {
            return 0.0;
        }
        let d2 = self.dist2[row as usize * self.width + col as usize];
        ((d2.sqrt() - 0.5) * self.resolution_m).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against brute force on a map with scattered obstacles: every cell's squared
    /// distance to the nearest blocked centre (the border outside included) is exact.
    #[test]
    fn the_transform_is_exact() {
        let rows: Vec<String> = (0..23)
            .map(|r| {
                (0..31)
                    .map(|c| {
                        if (r * 7 + c * 13) % 29 == 0 || (r == 11 && c > 20) {
                            '#'
                        } else {
                            '.'
                        }
                    })
                    .collect()
            })
            .collect();
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        let map = MapCorridor::new(crate::data::map::tests::grid(&rows, 0.1), "m.yaml".into(), false);
        let cl = Clearance::new(&map);
        for r in 0..map.grid.height as i64 {
            for c in 0..map.grid.width as i64 {
                let mut best = i64::MAX;
                for rr in -1..=map.grid.height as i64 {
                    for cc in -1..=map.grid.width as i64 {
                        if map.is_blocked(cc, rr) {
                            best = best.min((cc - c).pow(2) + (rr - r).pow(2));
                        }
                    }
                }
                let got = cl.dist2[r as usize * cl.width + c as usize];
                assert_eq!(got, best as f64, "cell ({c}, {r})");
            }
        }
    }
}
