//! Figures (PNG or SVG, by the file's extension) with the plotters crate: lines and
//! points in data coordinates, labelled axes with units, a legend.
//!
//! The PNG text uses DejaVu Sans, bundled in `assets/fonts/` (its licence beside it), so
//! plots look the same on every machine. Files are written atomically.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::error::InputError;
use crate::output::files::write_atomic;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// A polyline through the points in order.
    Line,
    /// A dashed polyline (a reference curve).
    Dashed,
    /// Filled circles.
    Points,
    /// Crosses (measured data).
    Crosses,
    /// Line and circles.
    LinePoints,
}

/// One named series.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Points (x, y); non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub mark: Mark,
    /// Palette index (default: the series' position).
    pub color: Option<usize>,
}

/// Where the legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Legend {
    /// Upper left corner.
    UpperLeft,
    /// Upper right corner.
    UpperRight,
    /// Lower right corner.
    LowerRight,
}

/// A figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Title above the plot.
    pub title: String,
    /// X axis label, with units.
    pub x_label: String,
    /// Y axis label, with units.
    pub y_label: String,
    /// Series, drawn in order, colours from a fixed palette.
    pub series: Vec<Series>,
    /// Same scale on both axes (trajectories in the plane).
    pub equal_aspect: bool,
    /// Optional fixed y range.
    pub y_range: Option<(f64, f64)>,
    /// Legend position.
    pub legend: Legend,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Size of every figure (pixels).
pub const SIZE: (u32, u32) = (960, 640);

static FONT: Once = Once::new();

pub(crate) fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        // The bundled font is valid; if registering failed, text would be missing, not
        // wrong, and the PNG test would catch it.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

fn finite(points: &[(f64, f64)]) -> impl Iterator<Item = (f64, f64)> + '_ {
    points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite())
}

/// Data bounds with a margin; `None` when no series has a finite point.
fn bounds(fig: &Figure) -> Option<((f64, f64), (f64, f64))> {
    let pts: Vec<(f64, f64)> = fig.series.iter().flat_map(|s| finite(&s.points)).collect();
    if pts.is_empty() {
        return None;
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in &pts {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    if let Some(r) = fig.y_range {
        (y0, y1) = r;
    }
    let pad = |a: f64, b: f64| {
        let w = (b - a).abs().max(1e-9);
        (a - 0.05 * w, b + 0.05 * w)
    };
    let (mut xr, mut yr) = (pad(x0, x1), pad(y0, y1));
    if fig.equal_aspect {
        // Make data units per pixel equal on both axes (plot area about 820 x 520 px).
        let (wx, wy) = (xr.1 - xr.0, yr.1 - yr.0);
        let (px, py) = (820.0, 520.0);
        let scale = (wx / px).max(wy / py);
        let (cx, cy) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
        xr = (cx - 0.5 * scale * px, cx + 0.5 * scale * px);
        yr = (cy - 0.5 * scale * py, cy + 0.5 * scale * py);
    }
    Some((xr, yr))
}

/// A tick label: no "-0.0", no trailing zeros beyond what the step needs.
fn tick(v: f64) -> String {
    let v = if v.abs() < 1e-9 { 0.0 } else { v };
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0');
    s.strip_suffix('.').map_or(s.to_string(), |t| format!("{t}.0"))
}

fn draw<DB: DrawingBackend>(fig: &Figure, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let Some(((x0, x1), (y0, y1))) = bounds(fig) else {
        return Err("no finite data to plot".into());
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(52)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    for (k, s) in fig.series.iter().enumerate() {
        let color = PALETTE[s.color.unwrap_or(k) % PALETTE.len()];
        let pts: Vec<(f64, f64)> = finite(&s.points).collect();
        let style = color.stroke_width(2);
        let anno = match s.mark {
            Mark::Line => chart.draw_series(LineSeries::new(pts.clone(), style)).map_err(err)?,
            Mark::Dashed => chart
                .draw_series(DashedLineSeries::new(pts.clone(), 8, 6, style))
                .map_err(err)?,
            Mark::Points => chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 4, color.filled())))
                .map_err(err)?,
            Mark::Crosses => chart
                .draw_series(pts.iter().map(|p| Cross::new(*p, 7, color.stroke_width(3))))
                .map_err(err)?,
            Mark::LinePoints => {
                chart.draw_series(LineSeries::new(pts.clone(), style)).map_err(err)?;
                chart
                    .draw_series(pts.iter().map(|p| Circle::new(*p, 3, color.filled())))
                    .map_err(err)?
            }
        };
        let mark = s.mark;
        anno.label(s.name.clone())
            .legend(move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
                match mark {
                    Mark::Points => Circle::new((x + 10, y), 4, color.filled()).into_dyn(),
                    Mark::Crosses => Cross::new((x + 10, y), 6, color.stroke_width(3)).into_dyn(),
                    _ => PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)).into_dyn(),
                }
            });
    }
    chart
        .configure_series_labels()
        .position(match fig.legend {
            Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
            Legend::UpperRight => SeriesLabelPosition::UpperRight,
            Legend::LowerRight => SeriesLabelPosition::LowerRight,
        })
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Renders `fig` to `path`: `.png` or `.svg`.
pub fn render(fig: &Figure, path: &Path) -> Result<(), InputError> {
    let fail = |m: String| InputError::Io {
        path: path.to_owned(),
        message: m,
    };
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "svg" => {
            // Text is laid out with the font's metrics in SVG too.
            register_font();
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
                draw(fig, root).map_err(|m| fail(format!("cannot plot: {m}")))?;
            }
            write_atomic(path, |w| w.write_all(text.as_bytes()))
        }
        "png" => {
            register_font();
            let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
                draw(fig, root).map_err(|m| fail(format!("cannot plot: {m}")))?;
            }
            let img = image::RgbImage::from_raw(SIZE.0, SIZE.1, buf)
                .ok_or_else(|| fail("cannot plot: image buffer has the wrong size".into()))?;
            let mut png = Vec::new();
            img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
                .map_err(|e| fail(format!("cannot encode PNG: {e}")))?;
            write_atomic(path, |w| w.write_all(&png))
        }
        other => Err(fail(format!("unknown plot format `.{other}`: allowed .png, .svg"))),
    }
}
