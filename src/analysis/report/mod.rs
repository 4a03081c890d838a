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

    /// (axis value, metric) pairs of `rows`, the axis value evaluated as a number (pi
    /// multiples allowed), for ok rows with both finite.
    fn xy(&self, rows: &[&Row], field: &str, metric: &str) -> Vec<(f64, f64)> {
        let (Some(fx), Some(my)) = (self.field(field), self.metric(metric)) else {
            return Vec::new();
        };
        let mut v: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.status == Status::Ok)
            .filter_map(|r| {
                let x = crate::spec::angle::parse_angle(&display_value(&r.values[fx])).ok()?;
                let y: f64 = r.metrics[my].parse().ok()?;
                (x.is_finite() && y.is_finite()).then_some((x, y))
            })
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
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

fn r0_curve(robot: &str, betas: impl Iterator<Item = f64>) -> Result<Vec<(f64, f64)>, InputError> {
    let r = crate::analysis::scenes::robot_of(robot, &[])?;
    Ok(betas.map(|b| (b / PI, r.kinematic_radius_m(b))).collect())
}

fn monotonic(pts: &[(f64, f64)], rising: bool) -> bool {
    pts.windows(2).all(|w| {
        if rising {
            w[1].1 > w[0].1
        } else {
            w[1].1 <= w[0].1 + 1e-9
        }
    })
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
         lumped traction model (MODEL.md section 5). Relative errors are (simulation - paper) / paper.\n",
        out.display(),
        sweeps_dir.display()
    );

    let robot_sim = crate::analysis::scenes::robot_of("paper-sim", &[])?;
    let pts7 = figures::fig7(&mut doc, &fig7, &robot_sim)?;
    let pts8 = figures::fig8(&mut doc, &fig8, &robot_sim)?;
    figures::fig9(&mut doc, &fig9, &robot_sim)?;
    figures::fig10(&mut doc, &fig10)?;
    let compare_s = conclusions::conclusions(&mut doc, &fig7, &fig10, &pts7, &pts8)?;
    let table2_s = conclusions::table2(&mut doc, table2)?;
    let Doc { md, mut files, .. } = doc;
    let mut md = md;

    // Timing.
    let _ = writeln!(
        md,
        "## Cost\n\n\
         On this machine ({} threads): Fig. 7 {:.1} s ({} runs), Fig. 8 {:.1} s ({} runs), Fig. 9 {:.1} s \
         ({} runs), Fig. 10 {:.1} s ({} runs): the four sweeps {sweeps_s:.1} s of wall time; the strategy \
         comparison {compare_s:.1} s{}.",
        rayon::current_num_threads(),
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
