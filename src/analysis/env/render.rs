//! A top-down picture of an episode as RGB pixels: the walls, the robot's five
//! rectangles (modules blue, link orange), north up, the whole corridor in view.

use nalgebra::Vector2;

use crate::data::footprint::Rect;

/// An RGB image, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width (pixels).
    pub width: usize,
    /// Height (pixels).
    pub height: usize,
    /// `height * width * 3` bytes.
    pub rgb: Vec<u8>,
}

const BACKGROUND: [u8; 3] = [250, 250, 246];
const WALL: [u8; 3] = [40, 40, 40];
const MODULE: [u8; 3] = [40, 100, 200];
const LINK: [u8; 3] = [235, 140, 30];

/// Draws `walls` (polylines) and `robot` into a `width` x `height` image whose view holds
/// every wall point with a 0.3 m margin, at one scale for both axes.
pub fn draw(walls: &[Vec<Vector2<f64>>], robot: &[Rect; 5], width: usize, height: usize) -> Image {
    let mut img = Image {
        width,
        height,
        rgb: BACKGROUND.iter().copied().cycle().take(width * height * 3).collect(),
    };
    let pts = walls.iter().flatten();
    let (mut lo, mut hi) = (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY));
    for p in pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    if !lo.x.is_finite() {
        lo = robot[4].center - Vector2::repeat(2.0);
        hi = robot[4].center + Vector2::repeat(2.0);
    }
    lo -= Vector2::repeat(0.3);
    hi += Vector2::repeat(0.3);
    let scale = (width as f64 / (hi.x - lo.x)).min(height as f64 / (hi.y - lo.y));
    // Centre the view.
    let off = Vector2::new(
        0.5 * (width as f64 - scale * (hi.x - lo.x)),
        0.5 * (height as f64 - scale * (hi.y - lo.y)),
    );
    let to_px = |p: Vector2<f64>| {
        Vector2::new(
            off.x + scale * (p.x - lo.x),
            height as f64 - (off.y + scale * (p.y - lo.y)),
        )
    };
    for w in walls {
        for pair in w.windows(2) {
            line(&mut img, to_px(pair[0]), to_px(pair[1]), 1.5, WALL);
        }
    }
    for (i, r) in robot.iter().enumerate() {
        let c = r.corners().map(to_px);
        fill_convex(&mut img, &c, if i == 4 { LINK } else { MODULE });
    }
    img
}

fn put(img: &mut Image, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as usize) < img.width && (y as usize) < img.height {
        let i = 3 * (y as usize * img.width + x as usize);
        img.rgb[i..i + 3].copy_from_slice(&c);
    }
}

/// A line `half_px` pixels either side of `a`-`b`.
fn line(img: &mut Image, a: Vector2<f64>, b: Vector2<f64>, half_px: f64, c: [u8; 3]) {
    let (x0, x1) = (
        (a.x.min(b.x) - half_px).floor() as i64,
        (a.x.max(b.x) + half_px).ceil() as i64,
    );
    let (y0, y1) = (
        (a.y.min(b.y) - half_px).floor() as i64,
        (a.y.max(b.y) + half_px).ceil() as i64,
    );
    let d = b - a;
    let len2 = d.norm_squared().max(1e-12);
    for y in y0.max(0)..=y1.min(img.height as i64 - 1) {
        for x in x0.max(0)..=x1.min(img.width as i64 - 1) {
            let p = Vector2::new(x as f64 + 0.5, y as f64 + 0.5);
            let t = ((p - a).dot(&d) / len2).clamp(0.0, 1.0);
            if (p - (a + t * d)).norm() <= half_px {
                put(img, x, y, c);
            }
        }
    }
}

/// A filled convex polygon (pixel centres inside it).
fn fill_convex(img: &mut Image, poly: &[Vector2<f64>; 4], c: [u8; 3]) {
    let x0 = poly.iter().map(|p| p.x).fold(f64::INFINITY, f64::min).floor() as i64;
    let x1 = poly.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max).ceil() as i64;
    let y0 = poly.iter().map(|p| p.y).fold(f64::INFINITY, f64::min).floor() as i64;
    let y1 = poly.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max).ceil() as i64;
    let cross =
        |a: Vector2<f64>, b: Vector2<f64>, p: Vector2<f64>| (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    for y in y0.max(0)..=y1.min(img.height as i64 - 1) {
        for x in x0.max(0)..=x1.min(img.width as i64 - 1) {
            let p = Vector2::new(x as f64 + 0.5, y as f64 + 0.5);
            let s: Vec<f64> = (0..4).map(|i| cross(poly[i], poly[(i + 1) % 4], p)).collect();
            if s.iter().all(|&v| v >= 0.0) || s.iter().all(|&v| v <= 0.0) {
                put(img, x, y, c);
            }
        }
    }
}
