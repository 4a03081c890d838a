//! The grid search: A* over the cells whose clearance lets the line configuration pass
//! (8-connected), each step's cost its length weighted up where the clearance is below a
//! comfortable one, so that the route keeps to the middle of corridors and doorways.

use crate::analysis::route::clearance::Clearance;

/// Cost weight of a cell at no clearance margin: a step there costs `1 + CENTRE_WEIGHT`
/// times its length.
pub const CENTRE_WEIGHT: f64 = 2.0;

/// A cell.
pub type CellIx = (i64, i64);

/// Where the search may go and what it costs.
pub struct Grid<'a> {
    /// The clearance map.
    pub clearance: &'a Clearance,
    /// The least clearance a cell on the route needs (m): half the robot's width.
    pub needed_m: f64,
    /// Clearance beyond which a cell costs no more than its length (m).
    pub comfortable_m: f64,
    /// Discs `(centre cell, radius in cells)` the search must avoid: the places where an
    /// earlier route was blocked.
    pub avoid: Vec<(CellIx, f64)>,
}

impl Grid<'_> {
    /// Whether the route may use cell `c`.
    pub fn passable(&self, c: CellIx) -> bool {
        self.clearance.at(c.0, c.1) >= self.needed_m
            && !self
                .avoid
                .iter()
                .any(|(a, r)| ((c.0 - a.0).pow(2) + (c.1 - a.1).pow(2)) as f64 <= r * r)
    }

    fn weight(&self, c: CellIx) -> f64 {
        let cl = self.clearance.at(c.0, c.1);
        let short = ((self.comfortable_m - cl) / (self.comfortable_m - self.needed_m).max(1e-9)).clamp(0.0, 1.0);
        1.0 + CENTRE_WEIGHT * short
    }

    /// The least-cost path of cells from `from` to `to`, both included; `None` if the
    /// cells that are passable do not join them. Costs are in micro-cells, so that they
    /// are integers and the result does not depend on float rounding of sums.
    pub fn path(&self, from: CellIx, to: CellIx) -> Option<Vec<CellIx>> {
        const SCALE: f64 = 1e6;
        let heuristic = |c: &CellIx| {
            let (dx, dy) = ((c.0 - to.0) as f64, (c.1 - to.1) as f64);
            ((dx * dx + dy * dy).sqrt() * SCALE).floor() as u64
        };
        let successors = |c: &CellIx| {
            let c = *c;
            let mut out: Vec<(CellIx, u64)> = Vec::with_capacity(8);
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                let n = (c.0 + dx, c.1 + dy);
                if !self.passable(n) {
                    continue;
                }
                // A diagonal step may not cut between two blocked cells.
                if dx != 0 && dy != 0 && !(self.passable((c.0 + dx, c.1)) || self.passable((c.0, c.1 + dy))) {
                    continue;
                }
                let len = if dx != 0 && dy != 0 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                };
                let w = 0.5 * (self.weight(c) + self.weight(n));
                out.push((n, (len * w * SCALE).round() as u64));
            }
            out
        };
        pathfinding::directed::astar::astar(&from, successors, heuristic, |c| *c == to).map(|(p, _)| p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::map::MapCorridor;

    /// Around a wall with one gap: the path goes through the gap, keeps to its middle,
    /// and finds nothing once the gap is avoided.
    #[test]
    fn the_path_takes_the_gap_and_its_middle() {
        let mut rows = vec!["....................".to_string(); 15];
        rows[7] = "#########.....######".to_string();
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        let map = MapCorridor::new(crate::data::map::tests::grid(&rows, 0.1), "m.yaml".into(), false);
        let cl = Clearance::new(&map);
        let mut g = Grid {
            clearance: &cl,
            needed_m: 0.1,
            comfortable_m: 0.3,
            avoid: Vec::new(),
        };
        let (from, to) = ((3, 1), (3, 13));
        let p = g.path(from, to).expect("through the gap");
        let crossing = p.iter().find(|c| c.1 == 7).expect("crosses row 7");
        // The gap's free cells are columns 9 to 13; its middle is column 11.
        assert_eq!(crossing.0, 11, "{p:?}");
        assert!(p.iter().all(|c| g.passable(*c)));
        g.avoid.push(((11, 7), 2.5));
        assert_eq!(g.path(from, to), None);
    }
}
