//! The line each piece's leg runs along (docs/MODEL.md section 12.3, step 4), before it
//! is measured and moved.

use nalgebra::Vector2;

use super::LINE_CHOICE_M;
use super::path::{GridPath, Site};
use super::pieces::Pieces;
use super::strip::{Line, fit, strip};

/// Piece `i`'s line: through the start along the heading for the first (with no heading
/// given, along its chord, or the fit to its path through the start if that strip is
/// clearly wider; a single piece from the start to the goal), else the fit to the middle
/// half of its path, unless the fit to all of it or its chord has a strip wider by more
/// than [`LINE_CHOICE_M`] (a piece whose path bends within a cell or two fits askew).
/// The last piece's line runs through the goal. With the pieces chorded, the second
/// piece's line is its chord (to the goal, if it is the last).
pub(super) fn line_of(site: &Site, path: &GridPath, pieces: &Pieces, i: usize) -> Line {
    let (pts, keep, s0, goal) = (&path.points, &pieces.keep, path.start, path.goal);
    let (a, b) = (keep[i], keep[i + 1]);
    if i == 0 {
        return match path.heading_rad {
            Some(h) => Line {
                p: s0,
                d: Vector2::new(h.cos(), h.sin()),
            },
            None if keep.len() == 2 => Line {
                p: s0,
                d: (goal - s0).try_normalize(1e-12).unwrap_or(Vector2::x()),
            },
            // The chord to the piece's end (clear, by the pieces' cut), or the fit to the
            // piece through the start if its strip is clearly wider.
            None => {
                let chord = Line {
                    p: s0,
                    d: (pts[b] - s0).try_normalize(1e-12).unwrap_or(Vector2::x()),
                };
                let fitted = Line {
                    p: s0,
                    ..fit(&pts[a..=b], pts[b] - s0)
                };
                let w = |l: &Line| strip(site.map, l, s0, pts[b]).width();
                if w(&fitted) > w(&chord) + LINE_CHOICE_M {
                    fitted
                } else {
                    chord
                }
            }
        };
    }
    let q = (b - a) / 4;
    let along = pts[b] - pts[a];
    let last = i + 2 == keep.len();
    if i == 1 && pieces.chorded {
        let end = if last { goal } else { pts[b] };
        return Line {
            p: if last { goal } else { pts[a] },
            d: (end - pts[a]).try_normalize(1e-12).unwrap_or(Vector2::x()),
        };
    }
    let mut best: Option<(f64, Line)> = None;
    for mut l in [
        fit(&pts[a + q..=b - q], along),
        fit(&pts[a..=b], along),
        Line {
            p: pts[a],
            d: along.try_normalize(1e-12).unwrap_or(Vector2::x()),
        },
    ] {
        if last {
            l.p = goal;
        }
        let st = strip(site.map, &l, pts[a], pts[b]);
        let w = if last {
            2.0 * st.left.0.min(st.right.0)
        } else {
            st.width()
        };
        if best.as_ref().is_none_or(|b| w > b.0 + LINE_CHOICE_M) {
            best = Some((w, l));
        }
    }
    best.expect("a line").1
}
