//! `ameoba reproduce`: runs the bundled sweeps of the paper's Figs. 7-10 (and Table 2),
//! writes their CSVs and plots, and a `REPORT.md` that sets each result beside the
//! paper's statement or number, with the relative error, and says where the simulation
//! disagrees.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::batch::sweep::{Row, Status};
use crate::error::InputError;
use crate::output::files::write_atomic;
use crate::output::plot::{Figure, render};

mod conclusions;
mod figures;
pub mod verdict;
use crate::spec::sweep::{Sweep, display_value};

/// What `reproduce` produced.
pub struct Report {
    /// Short summary for the terminal.
    pub summary: String,
    /// The report's Markdown.
    pub markdown: String,
    /// Files written (relative to the output directory).
    pub files: Vec<PathBuf>,
}

/// The results of one bundled sweep.
struct Done {
    sweep: Sweep,
    rows: Vec<Row>,
    wall_s: f64,
}

impl Done {
    fn field(&self, field: &str) -> Option<usize> {
        self.sweep.fields.iter().position(|f| f == field)
    }

    fn metric(&self, m: &str) -> Option<usize> {
        self.sweep.metrics.iter().position(|x| x == m)
    }

    /// Rows whose `field` shows `value`.
    fn rows_where(&self, field: &str, value: &str) -> Vec<&Row> {
        let Some(k) = self.field(field) else {
            return self.rows.iter().collect();
        };
        self.rows
            .iter()
            .filter(|r| display_value(&r.values[k]) == value)
            .collect()
    }

    /// The metric over `field` for `rows`: `(axis value, metric)` of the ok rows with a
    /// finite value (the axis value evaluated as a number, pi multiples allowed), sorted
    /// by the axis value, and for every other row its axis value and why it is missing.
    fn xy(&self, rows: &[&Row], field: &str, metric: &str) -> verdict::Grid {
        let (Some(fx), Some(my)) = (self.field(field), self.metric(metric)) else {
            return verdict::Grid::default();
        };
        let mut g = verdict::Grid::default();
        for r in rows {
            let shown = display_value(&r.values[fx]);
            let Ok(x) = crate::spec::angle::parse_angle(&shown) else {
                continue;
            };
            let raw = r.metrics.get(my).map_or("", String::as_str);
            let y: Option<f64> = raw.parse().ok().filter(|y: &f64| y.is_finite());
            match (r.status == Status::Ok, y) {
                (true, Some(y)) => g.pts.push((x, y)),
                (true, None) => g.missing.push((
                    x,
                    if raw.is_empty() {
                        format!("{field} = {shown}: no {metric}")
                    } else {
                        format!("{field} = {shown}: {metric} = {raw}")
                    },
                )),
                (false, _) => g.missing.push((x, format!("{field} = {shown}: {}", status_text(r)))),
            }
        }
        g.pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        g.missing.sort_by(|a, b| a.0.total_cmp(&b.0));
        g
    }
}

/// A row that did not run cleanly, in words: `error: <message>` or `collided`.
fn status_text(r: &Row) -> String {
    let e = r.error.trim();
    if e.is_empty() {
        r.status.as_str().to_string()
    } else {
        format!("{}: {e}", r.status.as_str())
    }
}

fn run_bundled(dir: &Path, name: &str, out: &Path) -> Result<Done, crate::error::Error> {
    let sweep = Sweep::load(&dir.join(format!("{name}.toml")))?;
    let t = std::time::Instant::now();
    let rows = crate::batch::journal::run_sweep(&sweep, (0, 1), &out.join(format!("{name}.csv")), None, true, false)?;
    Ok(Done {
        sweep,
        rows,
        wall_s: t.elapsed().as_secs_f64(),
    })
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b) / b
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:+.1}%", 100.0 * x)
    } else {
        "-".into()
    }
}

fn f3(x: Option<f64>) -> String {
    x.filter(|v| v.is_finite()).map_or("-".into(), |v| format!("{v:.3}"))
}

fn lookup(pts: &[(f64, f64)], x: f64) -> Option<f64> {
    pts.iter().find(|p| (p.0 - x).abs() < 1e-6).map(|p| p.1)
}

fn in_pi(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    pts.iter().map(|(x, y)| (x / PI, *y)).collect()
}

fn save(fig: &Figure, out: &Path, stem: &str, files: &mut Vec<PathBuf>) -> Result<(), InputError> {
    for ext in ["png", "svg"] {
        let name = PathBuf::from(format!("{stem}.{ext}"));
        render(fig, &out.join(&name))?;
        files.push(name);
    }
    Ok(())
}

fn r0_curve(
    robot: &crate::spec::scene::RobotSpec,
    betas: impl Iterator<Item = f64>,
) -> Result<Vec<(f64, f64)>, InputError> {
    let r = crate::analysis::scenes::robot_of(robot, &[])?;
    Ok(betas.map(|b| (b / PI, r.kinematic_radius_m(b))).collect())
}

/// The fit centre's drift (m) of the `model` row of a speed sweep at `v_t` as written, or
/// why there is none.
fn center_drift_m(sweep: &Done, model: &str, v_t: &str) -> Result<f64, String> {
    let rows = sweep.rows_where("ground.model", model);
    let row = rows.iter().find(|r| {
        sweep
            .field("control.v_t_m_s")
            .is_some_and(|k| display_value(&r.values[k]) == v_t)
    });
    let Some(row) = row else {
        return Err(format!("control.v_t_m_s = {v_t}: not in the sweep"));
    };
    if row.status != Status::Ok {
        return Err(format!("control.v_t_m_s = {v_t}: {}", status_text(row)));
    }
    sweep
        .metric("turn.center_drift_m")
        .and_then(|k| row.metrics[k].parse::<f64>().ok())
        .filter(|d| d.is_finite())
        .ok_or_else(|| format!("control.v_t_m_s = {v_t}: no turn.center_drift_m"))
}

/// The report being written: its output directory, its Markdown, the files written.
struct Doc<'a> {
    out: &'a Path,
    md: String,
    files: Vec<PathBuf>,
}

/// The ground models of the bundled sweeps, in their order.
const MODELS: [&str; 2] = ["patch", "lumped"];

fn model_name(m: &str) -> &'static str {
    if m == "patch" {
        "model A (patch)"
    } else {
        "model B (lumped)"
    }
}

/// Runs everything and writes the report. `table2`: also the optimiser over Table 2.
pub fn reproduce(sweeps_dir: &Path, out: &Path, table2: bool) -> Result<Report, crate::error::Error> {
    std::fs::create_dir_all(out).map_err(|e| InputError::Io {
        path: out.to_owned(),
        message: format!("cannot create output directory: {e}"),
    })?;
    let t0 = std::time::Instant::now();
    let fig7 = run_bundled(sweeps_dir, "fig7", out)?;
    let fig8 = run_bundled(sweeps_dir, "fig8", out)?;
    let fig9 = run_bundled(sweeps_dir, "fig9", out)?;
    let fig10 = run_bundled(sweeps_dir, "fig10", out)?;
    let sweeps_s = t0.elapsed().as_secs_f64();
    let mut doc = Doc {
        out,
        md: String::new(),
        files: ["fig7.csv", "fig8.csv", "fig9.csv", "fig10.csv"]
            .map(PathBuf::from)
            .to_vec(),
    };

    let _ = writeln!(
        doc.md,
        "# Reproduction of the paper's results\n\n\
         Generated by `ameoba reproduce --out {}` from the sweeps in `{}` (every number below \
         is in the CSVs beside this file). Model A is the patch model, model B the paper's \
         lumped traction model (docs/MODEL.md section 5). Relative errors are (simulation - paper) / paper.\n",
        out.display(),
        sweeps_dir.display()
    );

    let robot_sim = crate::analysis::scenes::robot_of(&crate::spec::scene::RobotSpec::preset("paper-sim"), &[])?;
    let pts7 = figures::fig7(&mut doc, &fig7, &robot_sim)?;
    let pts8 = figures::fig8(&mut doc, &fig8, &robot_sim)?;
    figures::fig9(&mut doc, &fig9, &robot_sim)?;
    figures::fig10(&mut doc, &fig10)?;
    let compare_s = conclusions::conclusions(&mut doc, &fig7, &fig8, &fig10, &pts7, &pts8)?;
    let table2_s = conclusions::table2(&mut doc, table2)?;
    let Doc { md, mut files, .. } = doc;
    let mut md = md;

    // Timing.
    let _ = writeln!(
        md,
        "## Cost\n\n\
         On {}, {} threads, {}: Fig. 7 {:.1} s ({} runs), Fig. 8 {:.1} s ({} runs), Fig. 9 {:.1} s \
         ({} runs), Fig. 10 {:.1} s ({} runs): the four sweeps {sweeps_s:.1} s of wall time; the strategy \
         comparison {compare_s:.1} s{}.",
        crate::output::figures::machine(),
        rayon::current_num_threads(),
        crate::output::figures::today(),
        fig7.wall_s,
        fig7.rows.len(),
        fig8.wall_s,
        fig8.rows.len(),
        fig9.wall_s,
        fig9.rows.len(),
        fig10.wall_s,
        fig10.rows.len(),
        table2_s.map_or(String::new(), |s| format!("; Table 2 {s:.0} s"))
    );
    write_atomic(&out.join("REPORT.md"), |w| w.write_all(md.as_bytes()))?;
    files.push("REPORT.md".into());
    let summary = format!(
        "reproduce: Figs. 7-10 sweeps in {sweeps_s:.1} s ({} runs){}; {} files",
        fig7.rows.len() + fig8.rows.len() + fig9.rows.len() + fig10.rows.len(),
        table2_s.map_or(String::new(), |s| format!(", Table 2 in {s:.0} s")),
        files.len()
    );
    Ok(Report {
        summary,
        markdown: md,
        files,
    })
}

#[cfg(test)]
mod tests {
    //! The report's verdicts on doctored sweep rows and Table 2 cells: each flips when the
    //! data says the opposite of the paper.

    use super::*;
    use crate::analysis::optimize::table2::{TABLE2_ALPHAS_RAD, Table2Cell, paper_table};
    use crate::analysis::optimize::{Corner, Evaluation, Optimum};
    use crate::data::plan::FoldMode;
    use crate::spec::angle::parse_angle;
    use crate::spec::scene::GroundKind;

    fn bundled(name: &str) -> Sweep {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/sweeps/{name}.toml"));
        Sweep::parse(&p, &std::fs::read_to_string(&p).unwrap()).unwrap()
    }

    /// The sweep's grid with every metric from `f(axis values, metric)`.
    fn done(sweep: Sweep, f: impl Fn(&[f64], &str) -> f64) -> Done {
        let rows = (0..sweep.len())
            .map(|i| {
                let v = sweep.point(i);
                let x: Vec<f64> = v
                    .iter()
                    .map(|s| match display_value(s).as_str() {
                        "patch" => 0.0,
                        "lumped" => 1.0,
                        t => parse_angle(t).unwrap(),
                    })
                    .collect();
                Row {
                    index: i,
                    values: v,
                    status: Status::Ok,
                    error: String::new(),
                    metrics: sweep.metrics.iter().map(|m| f(&x, m).to_string()).collect(),
                    trajectory: None,
                    interrupted: false,
                }
            })
            .collect();
        Done {
            sweep,
            rows,
            wall_s: 0.0,
        }
    }

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ameoba-report-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn doc(out: &Path) -> Doc<'_> {
        Doc {
            out,
            md: String::new(),
            files: Vec::new(),
        }
    }

    #[test]
    fn fig7_verdicts_flip_when_the_radius_falls_with_beta() {
        let out = temp("fig7");
        let robot =
            crate::analysis::scenes::robot_of(&crate::spec::scene::RobotSpec::preset("paper-sim"), &[]).unwrap();
        let section = |radius: &dyn Fn(f64) -> f64| {
            let d = done(
                bundled("fig7"),
                |x, m| if m == "turn.radius_m" { radius(x[1]) } else { 1.0 },
            );
            let mut doc = doc(&out);
            figures::fig7(&mut doc, &d, &robot).unwrap();
            doc.md
        };
        let real = section(&|b| 0.3 + 0.05 * b + 2.0 * (b - 0.5 * PI).max(0.0));
        assert_eq!(real.matches("\"r rises with beta\": **agrees**").count(), 2, "{real}");
        assert_eq!(real.matches("regulates r strongly\": **agrees**").count(), 2, "{real}");
        // One run failed (model A at 0.3pi): model A's verdicts are not judged, model B's
        // still are; the table shows the gap.
        let mut d = done(bundled("fig7"), |x, m| {
            if m == "turn.radius_m" {
                0.3 + 0.05 * x[1] + 2.0 * (x[1] - 0.5 * PI).max(0.0)
            } else {
                1.0
            }
        });
        let k = d
            .rows
            .iter()
            .position(|r| {
                display_value(&r.values[0]) == "patch"
                    && (parse_angle(&display_value(&r.values[1])).unwrap() - 0.3 * PI).abs() < 1e-9
            })
            .expect("the grid has model A at 0.3pi");
        d.rows[k].status = Status::Error;
        d.rows[k].error = "guard fault at t = 1.2 s".into();
        d.rows[k].metrics.iter_mut().for_each(|m| m.clear());
        let mut part = doc(&out);
        figures::fig7(&mut part, &d, &robot).unwrap();
        let md = part.md;
        assert_eq!(
            md.matches("\"r rises with beta\": **not judged** (1 of 10 points missing: control.beta = ")
                .count(),
            1,
            "{md}"
        );
        assert!(md.contains("error: guard fault at t = 1.2 s"), "{md}");
        assert_eq!(md.matches("\"r rises with beta\": **agrees**").count(), 1, "{md}");
        assert_eq!(md.matches("regulates r strongly\": **not judged**").count(), 1, "{md}");
        assert!(
            md.contains("model A (a patch of Coulomb elements) not judged (1 of 10 points missing"),
            "{md}"
        );
        let falling = section(&|b| 3.0 - 0.5 * b);
        assert_eq!(
            falling.matches("\"r rises with beta\": **disagrees**").count(),
            2,
            "{falling}"
        );
        assert_eq!(
            falling.matches("regulates r strongly\": **disagrees**").count(),
            2,
            "{falling}"
        );
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn fig8_spiral_verdict_flips_without_a_centre_drift_at_4_m_s() {
        let out = temp("fig8");
        let robot =
            crate::analysis::scenes::robot_of(&crate::spec::scene::RobotSpec::preset("paper-sim"), &[]).unwrap();
        let section = |drift_at: &dyn Fn(f64) -> f64| {
            let d = done(bundled("fig8"), |x, m| match m {
                "turn.radius_m" => 1.0 - 0.1 * x[1],
                "turn.center_drift_m" => drift_at(x[1]),
                _ => 1.0,
            });
            // The paths the section plots, one short file per model A run.
            let dir = crate::batch::journal::trajectory_dir(&out.join("fig8.csv"));
            std::fs::create_dir_all(&dir).unwrap();
            for r in &d.rows {
                std::fs::write(
                    dir.join(format!("run-{:05}.csv", r.index)),
                    "link_x_m,link_y_m\n0,0\n1,1\n",
                )
                .unwrap();
            }
            let mut doc = doc(&out);
            figures::fig8(&mut doc, &d, &robot).unwrap();
            doc.md
        };
        let spiral = section(&|v| 1e-5 * v.powi(4));
        assert_eq!(spiral.matches("the path spirals\": **agrees**").count(), 2, "{spiral}");
        assert_eq!(
            spiral.matches("\"r falls as v_t rises\": **agrees**").count(),
            2,
            "{spiral}"
        );
        // The 4 m/s drift not measured: the spiral verdict is not judged (it was
        // "disagrees" on a NaN).
        let missing = section(&|v| if v > 3.5 { f64::NAN } else { 1e-5 * v.powi(4) });
        assert_eq!(
            missing.matches("the path spirals\": **not judged** (1 of 2 points missing: control.v_t_m_s = 4.0: no turn.center_drift_m").count(),
            2,
            "{missing}"
        );
        let closed = section(&|_| 0.0);
        assert_eq!(
            closed.matches("the path spirals\": **disagrees**").count(),
            2,
            "{closed}"
        );
        let _ = std::fs::remove_dir_all(&out);
    }

    /// Table 2 cells whose optimum is `beta_pi(paper's beta)`, feasible where the paper's is.
    fn cells(beta_pi: impl Fn(f64) -> f64) -> Vec<Table2Cell> {
        let mut out = Vec::new();
        for (b, row) in paper_table() {
            for (k, paper) in row.iter().enumerate() {
                let corner = Corner {
                    robot: crate::spec::scene::RobotSpec::preset("prototype"),
                    ground: GroundKind::Patch,
                    b1_m: b,
                    b2_m: b,
                    alpha_rad: TABLE2_ALPHAS_RAD[k],
                    v_t_m_s: 1.0,
                    tuning: None,
                    sim: None,
                };
                let best = paper.map(|p| Evaluation {
                    fold: FoldMode::Stopped,
                    beta_rad: beta_pi(p) * PI,
                    beta_reached_rad: beta_pi(p) * PI,
                    v_t_m_s: 1.0,
                    d1_m: 0.5 * b,
                    d2_m: 0.5 * b,
                    safe: true,
                    transform_j: 10.0,
                    turn_j: 20.0,
                    total_j: 30.0,
                    run_motor_j: 40.0,
                    time_s: 5.0,
                    turn_time_s: 2.0,
                    turn_phase_j: 15.0,
                    min_clearance_m: 0.01,
                    reason: None,
                    exact_safe: true,
                    paper_safe: true,
                });
                out.push(Table2Cell {
                    b_m: b,
                    alpha_rad: TABLE2_ALPHAS_RAD[k],
                    paper_beta_pi: *paper,
                    optimum: Optimum {
                        corner,
                        evaluated: best.iter().cloned().collect(),
                        best,
                        why_none: paper.is_none().then(|| "doctored".into()),
                    },
                    wall_s: 0.0,
                });
            }
        }
        out
    }

    #[test]
    fn table2_optimal_beta_verdict_flips_with_the_optimum_at_0_3pi_everywhere() {
        let out = temp("table2");
        let section = |c: &[Table2Cell]| {
            let mut doc = doc(&out);
            conclusions::table2_section(&mut doc, c, 0.0).unwrap();
            doc.md
        };
        let same = section(&cells(|p| p));
        assert!(
            same.contains("feasibility **agrees**") && same.contains("optimal beta **agrees**"),
            "{same}"
        );
        // Our optimiser's picks sit at 0.55-0.77pi: far from most of the paper's angles.
        let ours = section(&cells(|_| 0.65));
        assert!(ours.contains("optimal beta **disagrees**"), "{ours}");
        // The optimum at 0.3pi everywhere: the paper's wide corridors (0.25-0.35pi) are half
        // of its feasible cells, so the verdict flips to agree, at its bound (15 of 30).
        let fixed = section(&cells(|_| 0.3));
        assert!(fixed.contains("feasibility **agrees**"), "{fixed}");
        assert!(
            fixed.contains("optimal beta **agrees**") && fixed.contains("15 of 30 cells"),
            "{fixed}"
        );
        // And feasibility flips when every cell is said to be feasible at 0.3pi.
        let all: Vec<Table2Cell> = cells(|_| 0.3)
            .into_iter()
            .map(|mut c| {
                if c.optimum.best.is_none() {
                    let mut e = cells(|_| 0.3)[47].optimum.best.clone().unwrap();
                    e.beta_rad = 0.3 * PI;
                    c.optimum.best = Some(e);
                    c.optimum.why_none = None;
                }
                c
            })
            .collect();
        let v = section(&all);
        assert!(v.contains("feasibility **disagrees**"), "{v}");
        // A cell missing (its optimiser did not run): neither verdict is judged.
        let short = &cells(|p| p)[1..];
        let v = section(short);
        assert!(
            v.contains("feasibility **not judged** (1 of 48 cells missing")
                && v.contains("optimal beta **not judged** (1 of 48 cells missing"),
            "{v}"
        );
        let _ = std::fs::remove_dir_all(&out);
    }
}
