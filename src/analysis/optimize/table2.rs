//! Table 2: the energy-optimal beta for B = 0.20..0.75 m and four turn angles, against
//! the paper's, with its agreement counts and its CSV and markdown renderings.

use std::f64::consts::PI;

use rayon::prelude::*;

use crate::analysis::optimize::{Corner, Evaluation, Optimum, Search, optimize};
use crate::data::plan::FoldMode;
use crate::error::InputError;
use crate::spec::scene::{GroundKind, RobotSpec, SimSpec, TuningSpec};

/// The paper's Table 2 (`assets/paper/table2.csv`): optimal beta in units of pi per
/// width and turn angle; `None` = no safe turn.
pub const PAPER_TABLE2: &str = include_str!("../../../assets/paper/table2.csv");

/// Parses the paper's table: rows `(B, [beta/pi or None; 4])` for alpha = pi/6, pi/3,
/// pi/2, 2pi/3.
pub fn paper_table() -> Vec<(f64, [Option<f64>; 4])> {
    PAPER_TABLE2
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("B_m") && !l.trim().is_empty())
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let b = f.first()?.trim().parse().ok()?;
            let mut v = [None; 4];
            for (k, x) in f.iter().skip(1).take(4).enumerate() {
                v[k] = x.trim().parse().ok();
            }
            Some((b, v))
        })
        .collect()
}

/// Widths of Table 2 (m): 0.20 to 0.75 by 0.05.
pub fn table2_widths_m() -> Vec<f64> {
    (0..12).map(|k| 0.20 + 0.05 * k as f64).collect()
}

/// Turn angles of Table 2 (rad), the order of the paper's columns.
pub const TABLE2_ALPHAS_RAD: [f64; 4] = [PI / 6.0, PI / 3.0, PI / 2.0, 2.0 * PI / 3.0];

/// One cell of the Table 2 reproduction.
#[derive(Clone, Debug, PartialEq)]
pub struct Table2Cell {
    /// Corridor width B1 = B2 (m).
    pub b_m: f64,
    /// Turn angle (rad).
    pub alpha_rad: f64,
    /// The paper's optimal beta in units of pi (`None`: "-").
    pub paper_beta_pi: Option<f64>,
    /// The optimiser's result.
    pub optimum: Optimum,
    /// Wall time of the cell (s), measured while the other cells ran beside it.
    pub wall_s: f64,
}

/// Objectives the Table 2 comparison tries on the same simulated candidates, to see
/// which one the paper's numbers look like.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    /// Eq. 30 as this project reads it: motor energy of fold + turn + unfold, either fold.
    Eq30,
    /// Eq. 30 with the paper's quasi-static fold only (tracks stopped while folding).
    Eq30Stopped,
    /// The turn phase's energy alone (transformation free), stopped folds.
    TurnOnly,
    /// The deepest fold that passes (smallest safe beta), either fold.
    SmallestSafeBeta,
}

impl Objective {
    /// All objectives, in report order.
    pub const ALL: [Objective; 4] = [
        Objective::Eq30,
        Objective::Eq30Stopped,
        Objective::TurnOnly,
        Objective::SmallestSafeBeta,
    ];

    /// Short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Eq30 => "eq. 30, either fold",
            Objective::Eq30Stopped => "eq. 30, stopped fold",
            Objective::TurnOnly => "turn energy only",
            Objective::SmallestSafeBeta => "smallest safe beta",
        }
    }

    /// The candidate this objective picks among the safe ones.
    pub fn pick(self, o: &Optimum) -> Option<&Evaluation> {
        let safe = o.evaluated.iter().filter(|e| e.safe);
        match self {
            Objective::Eq30 => o.best.as_ref(),
            Objective::Eq30Stopped => safe
                .filter(|e| e.fold == FoldMode::Stopped)
                .min_by(|a, b| a.total_j.total_cmp(&b.total_j)),
            Objective::TurnOnly => safe
                .filter(|e| e.fold == FoldMode::Stopped)
                .min_by(|a, b| a.turn_j.total_cmp(&b.turn_j)),
            Objective::SmallestSafeBeta => safe.min_by(|a, b| a.beta_rad.total_cmp(&b.beta_rad)),
        }
    }
}

/// Runs the optimiser over every Table 2 cell (in parallel; results in table order).
pub fn table2(
    robot: &RobotSpec,
    ground: GroundKind,
    v_t_m_s: f64,
    tuning: Option<&TuningSpec>,
    search: &Search,
) -> Result<Vec<Table2Cell>, InputError> {
    let cells: Vec<(f64, usize)> = table2_widths_m()
        .into_iter()
        .flat_map(|b| (0..4).map(move |k| (b, k)))
        .collect();
    table2_cells(robot, ground, v_t_m_s, tuning, None, search, &cells)
}

/// [`table2`] for the cells `(B, alpha index)` only, each candidate's scene with the
/// simulation settings `sim` (if given).
pub fn table2_cells(
    robot: &RobotSpec,
    ground: GroundKind,
    v_t_m_s: f64,
    tuning: Option<&TuningSpec>,
    sim: Option<&SimSpec>,
    search: &Search,
    cells: &[(f64, usize)],
) -> Result<Vec<Table2Cell>, InputError> {
    let paper = paper_table();
    cells
        .par_iter()
        .map(|&(b, k)| {
            let t = std::time::Instant::now();
            let corner = Corner {
                robot: robot.clone(),
                ground,
                b1_m: b,
                b2_m: b,
                alpha_rad: TABLE2_ALPHAS_RAD[k],
                v_t_m_s,
                tuning: tuning.cloned(),
                sim: sim.cloned(),
            };
            let optimum = optimize(&corner, search)?;
            let paper_beta_pi = paper
                .iter()
                .find(|(pb, _)| (pb - b).abs() < 1e-6)
                .and_then(|(_, v)| v[k]);
            Ok(Table2Cell {
                b_m: b,
                alpha_rad: TABLE2_ALPHAS_RAD[k],
                paper_beta_pi,
                optimum,
                wall_s: t.elapsed().as_secs_f64(),
            })
        })
        .collect()
}

/// Agreement of one objective with the paper over the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Agreement {
    /// Cells where both say feasible or both say "-".
    pub feasibility_match: usize,
    /// Cells feasible in both.
    pub both_feasible: usize,
    /// Of those, optimal betas within 0.05 pi of the paper's.
    pub within_005pi: usize,
    /// Mean |beta - paper| over the cells feasible in both (units of pi).
    pub mean_abs_diff_pi: f64,
}

/// How one objective's picks compare with the paper's table.
pub fn agreement(cells: &[Table2Cell], objective: Objective) -> Agreement {
    let mut a = Agreement {
        feasibility_match: 0,
        both_feasible: 0,
        within_005pi: 0,
        mean_abs_diff_pi: 0.0,
    };
    let mut sum = 0.0;
    for c in cells {
        let ours = objective.pick(&c.optimum).map(|e| e.beta_rad / PI);
        if ours.is_some() == c.paper_beta_pi.is_some() {
            a.feasibility_match += 1;
        }
        if let (Some(x), Some(y)) = (ours, c.paper_beta_pi) {
            a.both_feasible += 1;
            sum += (x - y).abs();
            if (x - y).abs() <= 0.05 + 1e-9 {
                a.within_005pi += 1;
            }
        }
    }
    a.mean_abs_diff_pi = if a.both_feasible > 0 {
        sum / a.both_feasible as f64
    } else {
        f64::NAN
    };
    a
}

fn opt_str(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| v.to_string())
}

/// The winners, one row per cell (CSV).
pub fn table2_csv(cells: &[Table2Cell]) -> String {
    let mut csv = String::from(
        "B_m,alpha_rad,fold,beta_pi,d1_m,d2_m,transform_j,turn_j,total_j,time_s,turn_time_s,min_clearance_m,paper_beta_pi,\
         beta_pi_eq30_stopped,beta_pi_turn_only,beta_pi_smallest_safe,why_none,cell_wall_s\n",
    );
    for c in cells {
        let e = c.optimum.best.as_ref();
        let f = |g: fn(&Evaluation) -> f64| e.map_or(String::new(), |e| g(e).to_string());
        let alt = |o: Objective| opt_str(o.pick(&c.optimum).map(|e| e.beta_rad / PI));
        csv.push_str(&format!(
            "{:.2},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.2}\n",
            c.b_m,
            c.alpha_rad,
            e.map_or(String::new(), |e| e.fold.to_string()),
            f(|e| e.beta_rad / PI),
            f(|e| e.d1_m),
            f(|e| e.d2_m),
            f(|e| e.transform_j),
            f(|e| e.turn_j),
            f(|e| e.total_j),
            f(|e| e.time_s),
            f(|e| e.turn_time_s),
            f(|e| e.min_clearance_m),
            opt_str(c.paper_beta_pi),
            alt(Objective::Eq30Stopped),
            alt(Objective::TurnOnly),
            alt(Objective::SmallestSafeBeta),
            c.optimum.why_none.as_deref().unwrap_or("").replace(',', ";"),
            c.wall_s,
        ));
    }
    csv
}

/// Every simulated candidate of every cell (CSV), for other objectives and plots.
pub fn table2_candidates_csv(cells: &[Table2Cell]) -> String {
    let mut csv = String::from(
        "B_m,alpha_rad,fold,beta_pi,beta_reached_pi,d1_m,d2_m,safe,transform_j,turn_j,total_j,time_s,turn_time_s,\
         min_clearance_m,exact_safe,paper_safe,reason\n",
    );
    let num = |v: f64| if v.is_finite() { v.to_string() } else { String::new() };
    for c in cells {
        for e in &c.optimum.evaluated {
            csv.push_str(&format!(
                "{:.2},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                c.b_m,
                c.alpha_rad,
                e.fold.as_str(),
                e.beta_rad / PI,
                num(e.beta_reached_rad / PI),
                e.d1_m,
                e.d2_m,
                e.safe,
                num(e.transform_j),
                num(e.turn_j),
                num(e.total_j),
                num(e.time_s),
                num(e.turn_time_s),
                num(e.min_clearance_m),
                e.exact_safe,
                e.paper_safe,
                e.reason.as_deref().unwrap_or("").replace(',', ";"),
            ));
        }
    }
    csv
}

/// The side-by-side table with the paper's, then each objective's agreement (Markdown).
pub fn table2_md(cells: &[Table2Cell]) -> String {
    let fmt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}pi"));
    let mut md = String::from(
        "| B (m) | pi/6 ours | pi/6 paper | pi/3 ours | pi/3 paper | pi/2 ours | pi/2 paper | 2pi/3 ours | 2pi/3 paper |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for row in cells.chunks(4) {
        md.push_str(&format!("| {:.2} |", row[0].b_m));
        for c in row {
            let ours = c.optimum.best.as_ref().map(|e| e.beta_rad / PI);
            md.push_str(&format!(" {} | {} |", fmt(ours), fmt(c.paper_beta_pi)));
        }
        md.push('\n');
    }
    md.push_str(
        "\nThe same simulated candidates under other objectives (beta in units of pi, grid picks):\n\n\
         | B (m) | alpha | paper | eq. 30, either fold | eq. 30, stopped fold | turn energy only | smallest safe beta |\n\
         |---|---|---|---|---|---|---|\n",
    );
    let alpha_names = ["pi/6", "pi/3", "pi/2", "2pi/3"];
    for (i, c) in cells.iter().enumerate() {
        md.push_str(&format!(
            "| {:.2} | {} | {} |",
            c.b_m,
            alpha_names[i % 4],
            fmt(c.paper_beta_pi)
        ));
        for o in Objective::ALL {
            md.push_str(&format!(" {} |", fmt(o.pick(&c.optimum).map(|e| e.beta_rad / PI))));
        }
        md.push('\n');
    }
    md.push_str(
        "\n| objective | cells matching the paper's feasibility | feasible in both | beta within 0.05pi | mean abs. difference |\n\
         |---|---|---|---|---|\n",
    );
    for o in Objective::ALL {
        let a = agreement(cells, o);
        md.push_str(&format!(
            "| {} | {} of {} | {} | {} | {:.3}pi |\n",
            o.name(),
            a.feasibility_match,
            cells.len(),
            a.both_feasible,
            a.within_005pi,
            a.mean_abs_diff_pi
        ));
    }
    md
}
