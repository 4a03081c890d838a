//! Pictures of an occupancy map with things drawn over it (routes, driven paths, the
//! cells the robot reaches), written as PNG: each cell a square of `scale` pixels, free
//! cells white, occupied black, unknown grey, the map frame's +y up. Below the map, a
//! strip with a scale bar and a key of what is drawn.

use std::path::Path;

use image::{Rgb, RgbImage};
use nalgebra::Vector2;

use crate::data::map::MapCorridor;
use crate::error::InputError;
use crate::spec::occupancy::Cell;

/// A colour.
pub type Colour = [u8; 3];

/// How a key entry is drawn beside its label.
#[derive(Clone, Copy, Debug)]
pub enum Mark {
    /// A filled square: tinted cells.
    Swatch,
    /// A short line: a path.
    Line,
    /// A filled disc: a point.
    Dot,
    /// A cross: a blocked place.
    Cross,
}

/// One entry of a picture's key.
#[derive(Clone, Debug)]
pub struct Key {
    /// How it is drawn.
    pub mark: Mark,
    /// Its colour, as drawn on the map.
    pub colour: Colour,
    /// What it stands for.
    pub label: String,
}

impl Key {
    /// An entry: `mark` in `colour`, then `label`.
    pub fn new(mark: Mark, colour: Colour, label: impl Into<String>) -> Self {
        Self {
            mark,
            colour,
            label: label.into(),
        }
    }
}

/// `c` as `Picture::tint` leaves it on a free (white) cell: the key's swatch for it.
pub fn tinted(c: Colour) -> Colour {
    c.map(|k| ((k as u16 + 255) / 2) as u8)
}

/// The key entries of the map's own cells: free, occupied, unknown.
pub fn cell_keys() -> [Key; 3] {
    [
        Key::new(Mark::Swatch, FREE, "free"),
        Key::new(Mark::Swatch, OCCUPIED, "occupied"),
        Key::new(Mark::Swatch, UNKNOWN, "unknown"),
    ]
}

const FREE: Colour = [255, 255, 255];
const OCCUPIED: Colour = [30, 30, 30];
const UNKNOWN: Colour = [170, 170, 170];

/// The scale bar's length (m): the round figure (1, 2 or 5 times a power of ten) nearest
/// below a fifth of `width_m`.
pub fn scale_bar_m(width_m: f64) -> f64 {
    let target = (width_m / 5.0).max(1e-9);
    let p = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|k| k * p)
        .find(|&l| l <= target)
        .unwrap_or(p)
}

/// Text height of the key (px) and the height of one key row.
const KEY_TEXT_PX: u32 = 15;
const KEY_ROW_PX: u32 = 24;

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
                    Cell::Free => FREE,
                    Cell::Occupied => OCCUPIED,
                    Cell::Unknown => UNKNOWN,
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

    /// Writes the picture as PNG, atomically, with a strip below the map holding a scale
    /// bar and `keys`.
    pub fn save(&self, path: &Path, keys: &[Key]) -> Result<(), InputError> {
        let img = self.with_key(keys);
        let mut bytes = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
            .map_err(|e| InputError::Io {
                path: path.to_owned(),
                message: format!("cannot encode the picture: {e}"),
            })?;
        crate::output::files::write_atomic(path, |w| w.write_all(&bytes))
    }

    /// The map above a white strip: the scale bar first, then the key's entries in rows
    /// as wide as the picture (at least 560 px, so that the text fits a small map).
    fn with_key(&self, keys: &[Key]) -> RgbImage {
        use plotters::prelude::*;
        crate::output::plot::register_font();
        let (mw, mh) = (self.img.width(), self.img.height());
        let width = mw.max(560);
        let font = ("sans-serif", KEY_TEXT_PX as f64).into_font();
        let text_w = |t: &str| font.box_size(t).map(|(w, _)| w).unwrap_or(8 * t.len() as u32);
        // Lay the entries out in rows: a scale bar, then each key (mark 22 px + text).
        let px_per_m = self.scale as f64 / self.map.resolution_m();
        let bar_m = scale_bar_m(mw as f64 / px_per_m);
        let bar_px = (bar_m * px_per_m).round().max(1.0) as u32;
        let bar_label = format!("{} m", trim_number(bar_m));
        let mut items: Vec<(u32, Option<&Key>)> = vec![(bar_px + 8 + text_w(&bar_label), None)];
        items.extend(keys.iter().map(|k| (22 + text_w(&k.label), Some(k))));
        let mut rows: Vec<Vec<(u32, u32, Option<&Key>)>> = vec![vec![]];
        let mut x = 10;
        for (w, k) in items {
            if x + w + 10 > width && x > 10 {
                rows.push(vec![]);
                x = 10;
            }
            rows.last_mut().unwrap().push((x, w, k));
            x += w + 18;
        }
        let height = mh + 8 + rows.len() as u32 * KEY_ROW_PX + 4;
        let mut buf = vec![255u8; (width * height * 3) as usize];
        for y in 0..mh {
            let from = (y * mw * 3) as usize;
            let to = (y * width * 3) as usize;
            buf[to..to + (mw * 3) as usize].copy_from_slice(&self.img.as_raw()[from..from + (mw * 3) as usize]);
        }
        {
            let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
            let black = RGBColor(20, 20, 20);
            for (r, row) in rows.iter().enumerate() {
                let cy = (mh + 8 + r as u32 * KEY_ROW_PX + KEY_ROW_PX / 2) as i32;
                for &(x, _, k) in row {
                    let x = x as i32;
                    let (mark, colour, label) = match k {
                        None => {
                            let b = bar_px as i32;
                            let _ = root.draw(&Rectangle::new([(x, cy - 2), (x + b, cy + 2)], black.filled()));
                            for tx in [x, x + b] {
                                let _ =
                                    root.draw(&Rectangle::new([(tx - 1, cy - 7), (tx + 1, cy + 7)], black.filled()));
                            }
                            let t = Text::new(
                                bar_label.clone(),
                                (x + b + 8, cy - KEY_TEXT_PX as i32 / 2 + 1),
                                font.clone().color(&black),
                            );
                            let _ = root.draw(&t);
                            continue;
                        }
                        Some(k) => (k.mark, RGBColor(k.colour[0], k.colour[1], k.colour[2]), &k.label),
                    };
                    match mark {
                        Mark::Swatch => {
                            let _ = root.draw(&Rectangle::new([(x, cy - 7), (x + 14, cy + 7)], colour.filled()));
                            let _ = root.draw(&Rectangle::new([(x, cy - 7), (x + 14, cy + 7)], black.stroke_width(1)));
                        }
                        Mark::Line => {
                            let _ = root.draw(&Rectangle::new([(x, cy - 2), (x + 16, cy + 2)], colour.filled()));
                        }
                        Mark::Dot => {
                            let _ = root.draw(&Circle::new((x + 7, cy), 6, colour.filled()));
                        }
                        Mark::Cross => {
                            for (a, b) in [((x, cy - 7), (x + 14, cy + 7)), ((x, cy + 7), (x + 14, cy - 7))] {
                                let _ = root.draw(&PathElement::new(vec![a, b], colour.stroke_width(3)));
                            }
                        }
                    }
                    let t = Text::new(
                        label.clone(),
                        (x + 22, cy - KEY_TEXT_PX as i32 / 2 + 1),
                        font.clone().color(&black),
                    );
                    let _ = root.draw(&t);
                }
            }
            let _ = root.present();
        }
        RgbImage::from_raw(width, height, buf).expect("the buffer is width x height x 3")
    }
}

/// `2` for 2.0, `0.5` for 0.5: a scale bar's figure without trailing zeros.
fn trim_number(x: f64) -> String {
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

#[cfg(test)]
mod tests {
    use super::scale_bar_m;

    #[test]
    fn the_scale_bar_is_a_round_length_near_a_fifth_of_the_width() {
        // Independent of the code: the round figures below a fifth, by hand.
        for (width_m, bar_m) in [
            (10.0, 2.0),
            (15.0, 2.0),
            (20.0, 2.0),
            (26.0, 5.0),
            (49.0, 5.0),
            (100.0, 20.0),
            (3.0, 0.5),
            (0.4, 0.05),
        ] {
            let got = scale_bar_m(width_m);
            assert!(
                (got - bar_m).abs() < 1e-12,
                "width {width_m} m: bar {got} m, expected {bar_m} m"
            );
        }
    }
}
