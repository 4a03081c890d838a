//! An independent measure of how much room a map leaves between two places, for judging
//! the route planner from outside it: a distance transform by vector propagation
//! (Danielsson's two-pass 8SSEDT, not the planner's lower envelope of parabolas), and the
//! widest path between two cells by a maximin Dijkstra over it (the planner searches for
//! a shortest path with a clearance cost). Only the map reader is shared with the code
//! under test.
//!
//! A cell's clearance `d` (cells) is the distance from its centre to the nearest blocked
//! cell's centre, the outside of the map counting as blocked. A passage `n` free cells
//! across has `d = (n + 1) / 2` on its middle line, so its width is taken as
//! `(2 d - 1) * resolution`: exact for an odd `n`, one cell short for an even one.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use ameoba::spec::occupancy::{Cell, OccupancyGrid};

/// The squared clearance of every cell (cells squared), row 0 at the bottom.
pub struct Field {
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Cell size (m).
    pub resolution_m: f64,
    /// Squared distance in cells to the nearest blocked cell centre (0 on blocked cells).
    pub d2: Vec<u32>,
}

impl Field {
    /// The field of `grid`, with unknown cells blocked.
    pub fn new(grid: &OccupancyGrid) -> Self {
        let (w, h) = (grid.width, grid.height);
        // A ring of blocked cells stands for the outside: padded indices.
        let (pw, ph) = (w + 2, h + 2);
        const FAR: i32 = 1 << 14;
        let mut off = vec![(FAR, FAR); pw * ph];
        for r in 0..ph {
            for c in 0..pw {
                let inside = r >= 1 && c >= 1 && r <= h && c <= w;
                if !inside || grid.at(c - 1, r - 1) != Cell::Free {
                    off[r * pw + c] = (0, 0);
                }
            }
        }
        let len2 = |o: (i32, i32)| (o.0 as i64).pow(2) + (o.1 as i64).pow(2);
        let relax = |off: &mut Vec<(i32, i32)>, r: usize, c: usize, dc: i32, dr: i32| {
            let (nc, nr) = (c as i32 + dc, r as i32 + dr);
            if nc < 0 || nr < 0 || nc >= pw as i32 || nr >= ph as i32 {
                return;
            }
            let o = off[nr as usize * pw + nc as usize];
            let cand = (o.0 + dc, o.1 + dr);
            if len2(cand) < len2(off[r * pw + c]) {
                off[r * pw + c] = cand;
            }
        };
        for r in 0..ph {
            for c in 0..pw {
                for (dc, dr) in [(-1, 0), (0, -1), (-1, -1), (1, -1)] {
                    relax(&mut off, r, c, dc, dr);
                }
            }
            for c in (0..pw).rev() {
                relax(&mut off, r, c, 1, 0);
            }
        }
        for r in (0..ph).rev() {
            for c in (0..pw).rev() {
                for (dc, dr) in [(1, 0), (0, 1), (1, 1), (-1, 1)] {
                    relax(&mut off, r, c, dc, dr);
                }
            }
            for c in 0..pw {
                relax(&mut off, r, c, -1, 0);
            }
        }
        let mut d2 = vec![0u32; w * h];
        for r in 0..h {
            for c in 0..w {
                d2[r * w + c] = len2(off[(r + 1) * pw + c + 1]) as u32;
            }
        }
        Self {
            width: w,
            height: h,
            resolution_m: grid.meta.resolution_m,
            d2,
        }
    }

    /// The eight neighbours of cell index `i` that lie on the map.
    fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + use<> {
        let (w, h) = (self.width as i64, self.height as i64);
        let (c, r) = ((i as i64) % w, (i as i64) / w);
        [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)]
            .into_iter()
            .map(move |(dc, dr)| (c + dc, r + dr))
            .filter(move |(nc, nr)| *nc >= 0 && *nr >= 0 && *nc < w && *nr < h)
            .map(move |(nc, nr)| (nr * w + nc) as usize)
    }

    /// The width of a passage whose middle cell has squared clearance `d2` (m).
    pub fn width_m(&self, d2: u32) -> f64 {
        ((2.0 * (d2 as f64).sqrt() - 1.0) * self.resolution_m).max(0.0)
    }

    /// The narrowest passage on the widest path from cell `a` to cell `b` (8-connected):
    /// its width (m) and a cell where it is; `None` if either cell is blocked or they
    /// are not joined.
    pub fn narrowest(&self, a: (usize, usize), b: (usize, usize)) -> Option<(f64, (usize, usize))> {
        let w = self.width;
        let (ia, ib) = (a.1 * w + a.0, b.1 * w + b.0);
        if self.d2[ia] == 0 || self.d2[ib] == 0 {
            return None;
        }
        // best[i]: the greatest bottleneck (squared clearance) of a path from a to i.
        let mut best = vec![0u32; self.d2.len()];
        let mut from = vec![usize::MAX; self.d2.len()];
        let mut heap = BinaryHeap::new();
        best[ia] = self.d2[ia];
        heap.push((best[ia], Reverse(ia)));
        while let Some((bn, Reverse(i))) = heap.pop() {
            if bn < best[i] {
                continue;
            }
            if i == ib {
                break;
            }
            for j in self.neighbours(i) {
                let v = bn.min(self.d2[j]);
                if v > best[j] {
                    best[j] = v;
                    from[j] = i;
                    heap.push((v, Reverse(j)));
                }
            }
        }
        if best[ib] == 0 {
            return None;
        }
        // A cell where the bottleneck is: the first on the way back with that value.
        let mut i = ib;
        while self.d2[i] != best[ib] && from[i] != usize::MAX {
            i = from[i];
        }
        Some((self.width_m(best[ib]), (i % w, i / w)))
    }

    /// Up to `n` places across the building for routes: cells with at least `open_m` of
    /// clearance (room for the robot to stand in any heading), joined to each other by
    /// passages at least `passable_m` wide, chosen by farthest-point sampling (the first
    /// the farthest from the open cells' mean, each next the farthest from those chosen).
    pub fn places(&self, open_m: f64, passable_m: f64, n: usize) -> Vec<(usize, usize)> {
        let w = self.width;
        let open2 = (open_m / self.resolution_m).powi(2);
        let passable = |i: usize| self.width_m(self.d2[i]) >= passable_m;
        // The components of passable cells; the one with the most open cells is used.
        let mut comp = vec![usize::MAX; self.d2.len()];
        let mut sizes = Vec::new();
        for s in 0..self.d2.len() {
            if comp[s] != usize::MAX || !passable(s) {
                continue;
            }
            let id = sizes.len();
            let mut open = 0usize;
            let mut stack = vec![s];
            comp[s] = id;
            while let Some(i) = stack.pop() {
                if self.d2[i] as f64 >= open2 {
                    open += 1;
                }
                for j in self.neighbours(i) {
                    if comp[j] == usize::MAX && passable(j) {
                        comp[j] = id;
                        stack.push(j);
                    }
                }
            }
            sizes.push(open);
        }
        let Some(main) = (0..sizes.len()).max_by_key(|k| (sizes[*k], Reverse(*k))) else {
            return Vec::new();
        };
        let open: Vec<(f64, f64)> = (0..self.d2.len())
            .filter(|i| comp[*i] == main && self.d2[*i] as f64 >= open2)
            .map(|i| ((i % w) as f64, (i / w) as f64))
            .collect();
        if open.is_empty() {
            return Vec::new();
        }
        let mean = open.iter().fold((0.0, 0.0), |m, p| (m.0 + p.0, m.1 + p.1));
        let mean = (mean.0 / open.len() as f64, mean.1 / open.len() as f64);
        let dist2 = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).powi(2) + (a.1 - b.1).powi(2);
        let mut nearest: Vec<f64> = open.iter().map(|p| dist2(*p, mean)).collect();
        let mut chosen = Vec::new();
        while chosen.len() < n.min(open.len()) {
            let k = (0..open.len())
                .max_by(|a, b| nearest[*a].total_cmp(&nearest[*b]).then(b.cmp(a)))
                .expect("open cells");
            let p = open[k];
            chosen.push((p.0 as usize, p.1 as usize));
            for (q, d) in open.iter().zip(nearest.iter_mut()) {
                *d = d.min(dist2(*q, p));
            }
        }
        chosen
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ameoba::spec::occupancy::MapMeta;

    fn grid(rows: &[&str], res: f64) -> OccupancyGrid {
        let (w, h) = (rows[0].len(), rows.len());
        let mut cells = vec![Cell::Free; w * h];
        for (k, row) in rows.iter().enumerate() {
            for (c, ch) in row.chars().enumerate() {
                cells[(h - 1 - k) * w + c] = if ch == '#' { Cell::Occupied } else { Cell::Free };
            }
        }
        OccupancyGrid {
            meta: MapMeta::saved("m.pgm", res, [0.0, 0.0]),
            width: w,
            height: h,
            cells,
        }
    }

    /// The field against brute force (every blocked cell and the outside ring) on a
    /// cluttered 40 x 30 map; and the widest path's bottleneck between two rooms joined
    /// by doors 5 and 3 cells wide: 5 cells, through the wider door; 3 with only the
    /// narrower; none with neither.
    #[test]
    fn the_field_is_the_nearest_blocked_distance_and_the_widest_path_takes_the_wider_door() {
        let rows: Vec<String> = (0..30)
            .map(|r| {
                (0..40)
                    .map(|c| {
                        if (c * 7 + r * 13) % 23 == 0 || (c == 20 && r % 9 != 0) {
                            '#'
                        } else {
                            '.'
                        }
                    })
                    .collect()
            })
            .collect();
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        let g = grid(&rows, 0.1);
        let f = Field::new(&g);
        for r in 0..30i64 {
            for c in 0..40i64 {
                let mut best = i64::MAX;
                for rr in -1..=30i64 {
                    for cc in -1..=40i64 {
                        let out = rr < 0 || cc < 0 || rr >= 30 || cc >= 40;
                        if out || g.at(cc as usize, rr as usize) != Cell::Free {
                            best = best.min((rr - r).pow(2) + (cc - c).pow(2));
                        }
                    }
                }
                assert_eq!(f.d2[r as usize * 40 + c as usize] as i64, best, "cell ({c}, {r})");
            }
        }
        // Two rooms 11 cells high, and between them a wall one cell thick at column 15
        // with doors 5 cells (rows 2 to 6) and 3 cells (rows 8 to 10) wide.
        let rooms = |doors: &[std::ops::Range<usize>]| {
            let rows: Vec<String> = (0..13)
                .map(|k| {
                    let r = 12 - k;
                    (0..31)
                        .map(|c| {
                            let edge = r == 0 || r == 12 || c == 0 || c == 30;
                            let wall = c == 15 && !doors.iter().any(|d| d.contains(&r));
                            if edge || wall { '#' } else { '.' }
                        })
                        .collect()
                })
                .collect();
            let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
            Field::new(&grid(&rows, 0.1))
        };
        let (width, _) = rooms(&[2..7, 8..11]).narrowest((3, 6), (27, 6)).expect("joined");
        assert!((width - 0.5).abs() < 1e-9, "{width}");
        let (width, _) = rooms(&[8..11]).narrowest((3, 6), (27, 6)).expect("joined");
        assert!((width - 0.3).abs() < 1e-9, "{width}");
        assert!(rooms(&[]).narrowest((3, 6), (27, 6)).is_none());
    }
}
