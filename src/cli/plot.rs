//! `ameoba plot`: sweep CSV columns against each other.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::batch::csv::Table;
use crate::error::Error;
use crate::output::plot::{Figure, Legend, Mark, Series};

/// `ameoba plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// A sweep CSV.
    pub csv: PathBuf,
    /// Column for the x axis.
    #[arg(long)]
    pub x: String,
    /// Column(s) for the y axis (repeat for several).
    #[arg(long, required = true)]
    pub y: Vec<String>,
    /// Column whose values split the rows into series.
    #[arg(long)]
    pub group: Option<String>,
    /// Divide x by pi (angles shown in units of pi).
    #[arg(long)]
    pub x_in_pi: bool,
    /// Axis labels [default: the column names].
    #[arg(long)]
    pub x_label: Option<String>,
    /// Y axis label.
    #[arg(long)]
    pub y_label: Option<String>,
    /// Title [default: the CSV's file name].
    #[arg(long)]
    pub title: Option<String>,
    /// Output file, `.png` or `.svg`.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

fn num(s: Option<&String>) -> f64 {
    s.and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN)
}

/// A number, or a pi multiple such as `2pi/3` (axis values as written in sweep files).
fn angle_or_num(s: Option<&String>) -> f64 {
    s.and_then(|v| crate::spec::angle::parse_angle(v).ok())
        .unwrap_or(f64::NAN)
}

pub(crate) fn cmd_plot(args: &PlotArgs) -> Result<ExitCode, Error> {
    let t = Table::read(&args.csv)?;
    let xc = t.col("--x", &args.x)?;
    let ycs: Vec<usize> = args.y.iter().map(|y| t.col("--y", y)).collect::<Result<_, _>>()?;
    let gc = args.group.as_ref().map(|g| t.col("--group", g)).transpose()?;
    let rows = t.ok_rows();
    let skipped = t.rows.len() - rows.len();
    let scale = if args.x_in_pi { std::f64::consts::PI } else { 1.0 };
    let mut series: Vec<Series> = Vec::new();
    for (k, yc) in ycs.iter().enumerate() {
        let mut groups: Vec<String> = Vec::new();
        for r in &rows {
            let g = gc.and_then(|c| r.get(c).cloned()).unwrap_or_default();
            if !groups.contains(&g) {
                groups.push(g);
            }
        }
        for g in groups {
            let mut pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| gc.is_none_or(|c| r.get(c).is_some_and(|v| *v == g)))
                .map(|r| (angle_or_num(r.get(xc)) / scale, num(r.get(*yc))))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let name = match (g.is_empty(), ycs.len() > 1) {
                (true, _) => args.y[k].clone(),
                (false, false) => g.trim_matches('"').to_owned(),
                (false, true) => format!("{} ({})", args.y[k], g.trim_matches('"')),
            };
            series.push(Series {
                name,
                points: pts,
                mark: Mark::LinePoints,
                color: None,
            });
        }
    }
    let fig = Figure {
        title: args.title.clone().unwrap_or_else(|| {
            args.csv
                .file_name()
                .map_or(String::new(), |f| f.to_string_lossy().into_owned())
        }),
        x_label: args
            .x_label
            .clone()
            .unwrap_or_else(|| format!("{}{}", args.x, if args.x_in_pi { " / pi" } else { "" })),
        y_label: args.y_label.clone().unwrap_or_else(|| args.y.join(", ")),
        series,
        equal_aspect: false,
        y_range: None,
        legend: Legend::UpperLeft,
    };
    crate::output::plot::render(&fig, &args.out)?;
    println!(
        "plot    {} rows ({} not ok, left out) -> {}",
        rows.len(),
        skipped,
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
