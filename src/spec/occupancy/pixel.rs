//! Pixels to occupancy values by the map_servers' rules, and values to cells.

use super::{Cell, MapMeta, Mode};

/// How a pixel whose occupancy equals a threshold is read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Thresholds {
    /// `p > occupied_thresh` is occupied and `p < free_thresh` free: a pixel exactly at
    /// a threshold is unknown (ROS 1 map_server, and Nav2's map_io). The default.
    #[default]
    Strict,
    /// `p >= occupied_thresh` is occupied and `p <= free_thresh` free.
    Inclusive,
}

/// One pixel: its colour channels (grey repeated in all three for a grey image), its
/// alpha (255 where the image has none), and whether the image has an alpha channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pixel {
    /// Red, green, blue.
    pub rgb: [u8; 3],
    /// Alpha: 255 opaque, 0 transparent.
    pub alpha: u8,
    /// Whether the image has an alpha channel.
    pub has_alpha: bool,
}

/// The map_servers' occupancy value of a pixel (nav_msgs/OccupancyGrid data: -1 unknown,
/// 0 free to 100 occupied), by their rules:
///
/// - **trinary**: the shade is the mean of the red, green and blue channels, and of the
///   alpha channel when the image has one (both map_servers average it in); the
///   occupancy `p = 1 - shade` (`shade` with `negate`); occupied (100) above
///   `occupied_thresh`, free (0) below `free_thresh`, unknown (-1) between;
/// - **scale**: the shade of red, green and blue; a pixel that is not opaque is unknown;
///   above and below the thresholds as trinary; between them the value
///   `rint((p - free) / (occupied - free) * 100)`;
/// - **raw**: the value is the shade in 0..=255 (rounded; `negate` does not apply);
///   0 to 100 are kept, anything above is unknown.
pub fn value_of(meta: &MapMeta, px: Pixel, thresholds: Thresholds) -> i8 {
    let [r, g, b] = px.rgb.map(f64::from);
    let with_alpha = meta.mode == Mode::Trinary && px.has_alpha;
    let sum = r + g + b + if with_alpha { f64::from(px.alpha) } else { 0.0 };
    let shade = sum / if with_alpha { 4.0 } else { 3.0 } / 255.0;
    if meta.mode == Mode::Raw {
        let v = (shade * 255.0).round();
        return if (0.0..=100.0).contains(&v) { v as i8 } else { -1 };
    }
    if meta.mode == Mode::Scale && px.alpha != 255 {
        return -1;
    }
    let p = if meta.negate { shade } else { 1.0 - shade };
    let (occupied, free) = match thresholds {
        Thresholds::Strict => (p > meta.occupied_thresh, p < meta.free_thresh),
        Thresholds::Inclusive => (p >= meta.occupied_thresh, p <= meta.free_thresh),
    };
    if occupied {
        100
    } else if free {
        0
    } else if meta.mode == Mode::Scale {
        ((p - meta.free_thresh) / (meta.occupied_thresh - meta.free_thresh) * 100.0)
            .round_ties_even()
            .clamp(0.0, 100.0) as i8
    } else {
        -1
    }
}

impl Cell {
    /// The cell of an occupancy value: 0 free, 100 occupied, anything else (-1, and the
    /// 1 to 99 a scale or raw map gives between its thresholds) unknown, which blocks the
    /// robot unless the scene says unknown space is free.
    pub fn of_value(v: i8) -> Self {
        match v {
            0 => Cell::Free,
            100 => Cell::Occupied,
            _ => Cell::Unknown,
        }
    }
}

/// One pixel's cell by the map's rules (strict thresholds): [`value_of`], then
/// [`Cell::of_value`].
pub fn classify(meta: &MapMeta, px: Pixel) -> Cell {
    Cell::of_value(value_of(meta, px, Thresholds::Strict))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grey pixel with alpha `a`.
    fn px(x: u8, a: u8) -> Pixel {
        Pixel {
            rgb: [x; 3],
            alpha: a,
            has_alpha: a != 255,
        }
    }

    /// The thresholds by the map_server rule, p = (255 - x) / 255: with 0.65 and 0.196,
    /// x <= 89 is occupied (p = 0.651), x >= 206 free (p = 0.192), 205 unknown; negate
    /// turns the scale around.
    #[test]
    fn thresholds_and_negate_follow_the_map_server_rule() {
        let meta = MapMeta::saved("m.pgm", 0.05, [-1.0, 2.0]);
        assert_eq!(classify(&meta, px(89, 255)), Cell::Occupied);
        assert_eq!(classify(&meta, px(90, 255)), Cell::Unknown);
        assert_eq!(classify(&meta, px(205, 255)), Cell::Unknown);
        assert_eq!(classify(&meta, px(206, 255)), Cell::Free);
        let neg = MapMeta {
            negate: true,
            ..meta.clone()
        };
        assert_eq!(classify(&neg, px(254, 255)), Cell::Occupied);
        assert_eq!(classify(&neg, px(0, 255)), Cell::Free);
        let scale = MapMeta {
            mode: Mode::Scale,
            ..meta.clone()
        };
        assert_eq!(classify(&scale, px(254, 0)), Cell::Unknown);
        let raw = MapMeta {
            mode: Mode::Raw,
            ..meta
        };
        assert_eq!(
            [
                classify(&raw, px(0, 255)),
                classify(&raw, px(100, 255)),
                classify(&raw, px(50, 255))
            ],
            [Cell::Free, Cell::Occupied, Cell::Unknown]
        );
    }
}
