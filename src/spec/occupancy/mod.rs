//! Occupancy maps as SLAM tools save them (the ROS map_server format): a YAML file naming
//! an image, read into a grid of free, occupied and unknown cells.
//!
//! The YAML (gmapping, slam_toolbox and Cartographer write it):
//!
//! ```yaml
//! image: office.pgm          # relative to this file, or absolute
//! resolution: 0.05           # m per cell
//! origin: [-10.0, -5.0, 0.0] # x, y (m) and yaw (rad) of the lower-left cell
//! negate: 0
//! occupied_thresh: 0.65
//! free_thresh: 0.196
//! mode: trinary              # optional: trinary (default), scale or raw
//! ```
//!
//! The file is YAML, read as yaml-cpp reads it for the map_servers: quoted or plain
//! values, block or flow lists, a flow mapping, comments, `---` and `...`, CRLF line
//! ends; `negate` is 0, 1, true or false. Keys other than those above are ignored, as the
//! map_servers ignore them, and listed in [`MapMeta::ignored`] for a warning.
//!
//! Each pixel becomes an occupancy value as the map_servers compute it ([`value_of`]):
//! in trinary mode its shade is the mean of its colour channels (and of its alpha, when
//! the image has one), `p = 1 - shade` (`shade` with `negate`), occupied when `p >
//! occupied_thresh`, free when `p < free_thresh`, unknown between (strict thresholds,
//! as ROS 1's map_server and Nav2's map_io; [`Thresholds::Inclusive`] is the other
//! rule); in `scale` mode a pixel that is not opaque is unknown and values between the
//! thresholds scale to 1..99; in `raw` mode the shade itself, 0 to 100, is the value.
//! A value is a cell by [`Cell::of_value`]: 0 free, 100 occupied, anything else unknown.
//! Image row 0 is the top of the map (largest y). PGM, PNG and BMP images are read.

use std::path::{Path, PathBuf};

use crate::error::InputError;

mod pixel;
mod yaml;

pub use pixel::{Pixel, Thresholds, classify, value_of};
pub use yaml::{KEYS, parse_meta, read_meta};

/// The largest map read, in cells (a 5000 x 5000 image: 250 m square at 5 cm).
pub const MAX_MAP_CELLS: usize = 25_000_000;

/// One cell of the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    /// Known free space.
    Free,
    /// An obstacle.
    Occupied,
    /// Never observed.
    Unknown,
}

/// How pixel values are read (`mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Thresholds decide free, occupied or unknown.
    Trinary,
    /// As trinary, and a transparent pixel is unknown.
    Scale,
    /// The value is the occupancy in percent.
    Raw,
}

/// The map's YAML, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct MapMeta {
    /// The image file, resolved against the YAML's directory.
    pub image: PathBuf,
    /// Cell size (m).
    pub resolution_m: f64,
    /// Position (m) of the lower-left cell's lower-left corner, and the map's yaw (rad).
    pub origin: [f64; 3],
    /// Whether white is occupied.
    pub negate: bool,
    /// Occupancy probability above which a cell is occupied.
    pub occupied_thresh: f64,
    /// Occupancy probability below which a cell is free.
    pub free_thresh: f64,
    /// How values are read.
    pub mode: Mode,
    /// The keys read and ignored, each with a warning to show.
    pub ignored: Vec<String>,
}

/// An occupancy grid: `cells[row * width + col]`, row 0 at the bottom (smallest y).
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyGrid {
    /// What the YAML said.
    pub meta: MapMeta,
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// The cells, bottom row first.
    pub cells: Vec<Cell>,
}

impl OccupancyGrid {
    /// The cell at column `col`, row `row` (row 0 at the bottom).
    pub fn at(&self, col: usize, row: usize) -> Cell {
        self.cells[row * self.width + col]
    }

    /// The centre of a cell in map coordinates (m), the origin's yaw applied.
    pub fn center(&self, col: usize, row: usize) -> [f64; 2] {
        let r = self.meta.resolution_m;
        let (u, v) = ((col as f64 + 0.5) * r, (row as f64 + 0.5) * r);
        let (s, c) = self.meta.origin[2].sin_cos();
        [self.meta.origin[0] + c * u - s * v, self.meta.origin[1] + s * u + c * v]
    }

    /// How many cells are free, occupied and unknown.
    pub fn counts(&self) -> [usize; 3] {
        let mut n = [0; 3];
        for c in &self.cells {
            n[match c {
                Cell::Free => 0,
                Cell::Occupied => 1,
                Cell::Unknown => 2,
            }] += 1;
        }
        n
    }
}

impl OccupancyGrid {
    /// The image as map_saver writes it: a binary PGM (P5), top row first, 0 for
    /// occupied, 254 for free and 205 for unknown cells.
    pub fn to_pgm(&self) -> Vec<u8> {
        let mut out = format!(
            "P5\n# CREATOR: ameoba {:.3} m/pix\n{} {}\n255\n",
            self.meta.resolution_m, self.width, self.height
        )
        .into_bytes();
        for row in (0..self.height).rev() {
            out.extend(
                self.cells[row * self.width..(row + 1) * self.width]
                    .iter()
                    .map(|c| match c {
                        Cell::Occupied => 0u8,
                        Cell::Free => 254,
                        Cell::Unknown => 205,
                    }),
            );
        }
        out
    }
}

impl MapMeta {
    /// A map's YAML as map_saver writes it for an image `image` of cells `resolution_m`
    /// wide whose lower-left corner is at `origin` (x, y; no yaw): trinary, thresholds
    /// 0.65 and 0.196, not negated.
    pub fn saved(image: &str, resolution_m: f64, origin: [f64; 2]) -> Self {
        Self {
            image: PathBuf::from(image),
            resolution_m,
            origin: [origin[0], origin[1], 0.0],
            negate: false,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode: Mode::Trinary,
            ignored: Vec::new(),
        }
    }

    /// The YAML naming `image` (relative to the YAML), as map_saver writes it.
    pub fn to_yaml(&self, image: &str) -> String {
        let [x, y, yaw] = self.origin;
        format!(
            "image: {image}\nresolution: {}\norigin: [{x}, {y}, {yaw}]\nnegate: {}\noccupied_thresh: {}\nfree_thresh: {}\nmode: {}\n",
            self.resolution_m,
            u8::from(self.negate),
            self.occupied_thresh,
            self.free_thresh,
            match self.mode {
                Mode::Trinary => "trinary",
                Mode::Scale => "scale",
                Mode::Raw => "raw",
            }
        )
    }
}

pub(super) fn field_err(path: &Path, field: &str, message: String) -> InputError {
    InputError::Field {
        location: path.display().to_string(),
        field: field.into(),
        message,
    }
}

/// A map read: the grid and the map_servers' occupancy value of every cell (bottom row
/// first, as the grid's cells).
#[derive(Clone, Debug, PartialEq)]
pub struct Loaded {
    /// The grid.
    pub grid: OccupancyGrid,
    /// Per cell, -1 unknown or 0 to 100 (nav_msgs/OccupancyGrid data).
    pub values: Vec<i8>,
}

/// Reads a map: its YAML, then its image (PGM, PNG or BMP, at most [`MAX_MAP_CELLS`]
/// cells), with strict thresholds.
pub fn load(path: &Path) -> Result<OccupancyGrid, InputError> {
    load_with(path, Thresholds::Strict).map(|l| l.grid)
}

/// [`load`] with the thresholds' rule chosen, and the occupancy values kept.
pub fn load_with(path: &Path, thresholds: Thresholds) -> Result<Loaded, InputError> {
    let meta = read_meta(path)?;
    let image = meta.image.clone();
    let open = || {
        image::ImageReader::open(&image)
            .map_err(|e| format!("cannot open: {e}"))?
            .with_guessed_format()
            .map_err(|e| format!("cannot read: {e}"))
    };
    decode(meta, open, thresholds).map_err(|m| field_err(path, "image", format!("{}: {m}", image.display())))
}

/// The map of `meta` whose image is the file content `bytes` (the fuzzer's entry; errors
/// say what is wrong with the image, for the caller to place).
pub fn from_image_bytes(meta: MapMeta, bytes: &[u8], thresholds: Thresholds) -> Result<Loaded, String> {
    let open = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| format!("cannot read: {e}"))
    };
    decode(meta, open, thresholds)
}

/// Reads the image `open` gives (twice: its header for the size limit, then the pixels).
fn decode<R: std::io::BufRead + std::io::Seek>(
    meta: MapMeta,
    open: impl Fn() -> Result<image::ImageReader<R>, String>,
    thresholds: Thresholds,
) -> Result<Loaded, String> {
    let (w, h) = open()?
        .into_dimensions()
        .map_err(|e| format!("not a PGM, PNG or BMP image this reader knows: {e}"))?;
    let (width, height) = (w as usize, h as usize);
    if width == 0 || height == 0 || width.saturating_mul(height) > MAX_MAP_CELLS {
        return Err(format!("{width} x {height} cells: allowed 1 to {MAX_MAP_CELLS} cells"));
    }
    let img = open()?.decode().map_err(|e| format!("cannot decode: {e}"))?;
    if (img.width() as usize, img.height() as usize) != (width, height) {
        return Err(format!(
            "decodes to {} x {} pixels, its header says {width} x {height}",
            img.width(),
            img.height()
        ));
    }
    let has_alpha = img.color().has_alpha();
    let rgba = img.to_rgba8();
    let mut values = vec![-1i8; width * height];
    for (x, y, px) in rgba.enumerate_pixels() {
        let row = height - 1 - y as usize;
        let [r, g, b, a] = px.0;
        values[row * width + x as usize] = value_of(
            &meta,
            Pixel {
                rgb: [r, g, b],
                alpha: a,
                has_alpha,
            },
            thresholds,
        );
    }
    let cells = values.iter().map(|v| Cell::of_value(*v)).collect();
    Ok(Loaded {
        grid: OccupancyGrid {
            meta,
            width,
            height,
            cells,
        },
        values,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ameoba-map-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    const YAML: &str = "image: m.pgm\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

    /// A 3 x 2 binary PGM as map_saver writes it (0 occupied, 254 free, 205 unknown):
    /// the top row is occupied, free, unknown; the bottom row free, free, occupied.
    fn write_map(d: &Path, yaml: &str) -> PathBuf {
        let mut pgm = b"P5\n# CREATOR: test\n3 2\n255\n".to_vec();
        pgm.extend([0u8, 254, 205, 254, 254, 0]);
        std::fs::write(d.join("m.pgm"), pgm).unwrap();
        let y = d.join("m.yaml");
        std::fs::write(&y, yaml).unwrap();
        y
    }

    #[test]
    fn a_saved_map_reads_with_its_top_row_at_the_top() {
        let d = dir("read");
        let g = load(&write_map(&d, YAML)).unwrap();
        assert_eq!((g.width, g.height), (3, 2));
        // Row 0 is the bottom of the map: the image's last row.
        assert_eq!(
            [g.at(0, 0), g.at(1, 0), g.at(2, 0)],
            [Cell::Free, Cell::Free, Cell::Occupied]
        );
        assert_eq!(
            [g.at(0, 1), g.at(1, 1), g.at(2, 1)],
            [Cell::Occupied, Cell::Free, Cell::Unknown]
        );
        assert_eq!(g.counts(), [3, 2, 1]);
        // Written back, the same bytes a map_saver image holds, and the YAML reads back.
        assert_eq!(g.to_pgm()[g.to_pgm().len() - 6..], [0u8, 254, 205, 254, 254, 0]);
        std::fs::write(d.join("again.yaml"), g.meta.to_yaml("m.pgm")).unwrap();
        assert_eq!(read_meta(&d.join("again.yaml")).unwrap(), g.meta);
        // Cell (2, 1)'s centre: origin + (2.5, 1.5) cells of 5 cm.
        let c = g.center(2, 1);
        assert!(
            (c[0] - (-1.0 + 0.125)).abs() < 1e-12 && (c[1] - (2.0 + 0.075)).abs() < 1e-12,
            "{c:?}"
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    /// Bad maps name the file and the field.
    #[test]
    fn bad_maps_name_the_file_and_the_field() {
        let d = dir("bad");
        let cases: [(&str, &str, &str); 8] = [
            ("resolution: 0.05", "resolution: 0", "resolution"),
            ("resolution: 0.05", "resolution: -1", "(0, 10]"),
            ("occupied_thresh: 0.65", "occupied_thresh: 1.5", "allowed [0, 1]"),
            (
                "free_thresh: 0.196",
                "free_thresh: 0.7",
                "must be below occupied_thresh",
            ),
            ("negate: 0", "negate: 2", "allowed 0, 1, true or false"),
            ("origin: [-1.0, 2.0, 0.0]", "origin: [1, 2]", "[x, y, yaw]"),
            ("image: m.pgm", "image: missing.pgm", "cannot open"),
            ("negate: 0", "negate: 0\nmode: fancy", "allowed trinary, scale, raw"),
        ];
        for (from, to, want) in cases {
            let y = write_map(&d, &YAML.replace(from, to));
            let e = load(&y).unwrap_err().to_string();
            assert!(e.contains("m.yaml") && e.contains(want), "`{want}` not in {e}");
        }
        let y = write_map(&d, &YAML.replace("resolution: 0.05\n", ""));
        let e = load(&y).unwrap_err().to_string();
        assert!(e.contains("resolution") && e.contains("missing"), "{e}");
        // An image past the size limit is refused from its header, before decoding.
        let mut big = b"P5\n6000 5000\n255\n".to_vec();
        big.extend(std::iter::repeat_n(254u8, 16));
        std::fs::write(d.join("m.pgm"), &big).unwrap();
        std::fs::write(d.join("m.yaml"), YAML).unwrap();
        let e = load(&d.join("m.yaml")).unwrap_err().to_string();
        assert!(e.contains("6000 x 5000 cells") && e.contains("allowed 1 to"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
