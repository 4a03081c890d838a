//! Pictures of an occupancy map with things drawn over it (routes, driven paths, the
//! cells the robot reaches), written as PNG: each cell a square of `scale` pixels, free
//! cells white, occupied black, unknown grey, north up.

use std::path::Path;

use image::{Rgb, RgbImage};
use nalgebra::Vector2;

use crate::data::map::MapCorridor;
use crate::error::InputError;
use crate::spec::occupancy::Cell;

/// A colour.
pub type Colour = [u8; 3];

/// A map picture being drawn.
pub struct Picture<'a> {
    map: &'a MapCorridor,
    scale: u32,
    img: RgbImage,
}

impl<'a> Picture<'a> {
    /// The map drawn at `scale` pixels per cell (at most 4096 pixels a side: the scale
    /// falls to fit).
    pub fn new(map: &'a MapCorridor, scale: u32) -> Self {
        let side = map.grid.width.max(map.grid.height) as u32;
        let scale = scale.clamp(1, (4096 / side.max(1)).max(1));
        let (w, h) = (map.grid.width as u32 * scale, map.grid.height as u32 * scale);
        let mut img = RgbImage::new(w, h);
        for row in 0..map.grid.height {
            for col in 0..map.grid.width {
                let c = match map.grid.at(col, row) {
                    Cell::Free => [255, 255, 255],
                    Cell::Occupied => [30, 30, 30],
                    Cell::Unknown => [170, 170, 170],
                };
                Self::fill(&mut img, scale, map.grid.height, col, row, c);
            }
        }
        Self { map, scale, img }
    }

    fn fill(img: &mut RgbImage, scale: u32, height: usize, col: usize, row: usize, c: Colour) {
        let y0 = (height - 1 - row) as u32 * scale;
        for dy in 0..scale {
            for dx in 0..scale {
                img.put_pixel(col as u32 * scale + dx, y0 + dy, Rgb(c));
            }
        }
    }

    /// Tints cell (`col`, `row`) with `c` (half and half with what is there).
    pub fn tint(&mut self, col: usize, row: usize, c: Colour) {
        let y0 = (self.map.grid.height - 1 - row) as u32 * self.scale;
        for dy in 0..self.scale {
            for dx in 0..self.scale {
                let p = self.img.get_pixel_mut(col as u32 * self.scale + dx, y0 + dy);
                for k in 0..3 {
                    p.0[k] = ((p.0[k] as u16 + c[k] as u16) / 2) as u8;
                }
            }
        }
    }

    /// The pixel of world point `p` (may lie off the picture).
    fn pixel(&self, p: Vector2<f64>) -> (f64, f64) {
        let r = self.map.resolution_m();
        let [x0, y0, yaw] = self.map.grid.meta.origin;
        let (s, c) = yaw.sin_cos();
        let d = p - Vector2::new(x0, y0);
        let (u, v) = ((c * d.x + s * d.y) / r, (-s * d.x + c * d.y) / r);
        let k = self.scale as f64;
        (u * k, (self.map.grid.height as f64 - v) * k)
    }

    /// A filled disc of `radius_px` pixels at world point `p`.
    pub fn dot(&mut self, p: Vector2<f64>, radius_px: f64, c: Colour) {
        let (x, y) = self.pixel(p);
        self.disc(x, y, radius_px, c);
    }

    fn disc(&mut self, x: f64, y: f64, radius_px: f64, c: Colour) {
        let (w, h) = (self.img.width() as i64, self.img.height() as i64);
        let r = radius_px.max(0.5);
        for py in (y - r).floor() as i64..=(y + r).ceil() as i64 {
            for px in (x - r).floor() as i64..=(x + r).ceil() as i64 {
                let (dx, dy) = (px as f64 + 0.5 - x, py as f64 + 0.5 - y);
                if px >= 0 && py >= 0 && px < w && py < h && dx * dx + dy * dy <= r * r {
                    self.img.put_pixel(px as u32, py as u32, Rgb(c));
                }
            }
        }
    }

    /// A polyline through world points, `width_px` wide.
    pub fn polyline(&mut self, pts: &[Vector2<f64>], width_px: f64, c: Colour) {
        for w in pts.windows(2) {
            let (a, b) = (self.pixel(w[0]), self.pixel(w[1]));
            let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) * 2.0).ceil().max(1.0) as usize;
            for k in 0..=n {
                let t = k as f64 / n as f64;
                self.disc(a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1), 0.5 * width_px, c);
            }
        }
    }

    /// A cross of `size_px` at world point `p`.
    pub fn cross(&mut self, p: Vector2<f64>, size_px: f64, width_px: f64, c: Colour) {
        let (x, y) = self.pixel(p);
        let s = size_px;
        for (ax, ay, bx, by) in [(x - s, y - s, x + s, y + s), (x - s, y + s, x + s, y - s)] {
            let n = (2.0 * s * 2.0).ceil() as usize;
            for k in 0..=n {
                let t = k as f64 / n as f64;
                self.disc(ax + t * (bx - ax), ay + t * (by - ay), 0.5 * width_px, c);
            }
        }
    }

    /// Writes the picture as PNG, atomically.
    pub fn save(&self, path: &Path) -> Result<(), InputError> {
        let mut bytes = Vec::new();
        self.img
            .write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
            .map_err(|e| InputError::Io {
                path: path.to_owned(),
                message: format!("cannot encode the picture: {e}"),
            })?;
        crate::output::files::write_atomic(path, |w| w.write_all(&bytes))
    }
}
