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
//! Each pixel value `x` in 0..=255 becomes an occupancy probability `p = (255 - x) / 255`
//! (`x / 255` with `negate: 1`); `p > occupied_thresh` is occupied, `p < free_thresh`
//! free, anything between unknown. Image row 0 is the top of the map (largest y). Colour
//! images are averaged to grey. In `scale` mode a PNG's transparent pixels are unknown;
//! in `raw` mode the value itself is the occupancy in percent (0 free, 100 occupied,
//! anything else unknown).

use std::path::{Path, PathBuf};

use crate::error::InputError;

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

fn field_err(path: &Path, field: &str, message: String) -> InputError {
    InputError::Field {
        location: path.display().to_string(),
        field: field.into(),
        message,
    }
}

/// The flat `key: value` pairs of a map YAML (comments and blank lines skipped).
fn pairs(path: &Path, text: &str) -> Result<Vec<(String, String, usize)>, InputError> {
    let mut out: Vec<(String, String, usize)> = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = match raw.find('#') {
            Some(i) if !raw[..i].contains('"') && !raw[..i].contains('\'') => &raw[..i],
            _ => raw,
        };
        if line.trim().is_empty() || line.trim() == "---" {
            continue;
        }
        let Some((key, value)) = line.split_once(':') else {
            return Err(InputError::Io {
                path: path.to_owned(),
                message: format!("line {}: expected `key: value`, found `{}`", k + 1, raw.trim()),
            });
        };
        let key = key.trim().to_owned();
        if out.iter().any(|(k2, _, _)| *k2 == key) {
            return Err(field_err(path, &key, format!("given twice (line {})", k + 1)));
        }
        let value = value.trim().trim_matches('"').trim_matches('\'').to_owned();
        out.push((key, value, k + 1));
    }
    Ok(out)
}

/// Reads and checks a map's YAML (not its image).
pub fn read_meta(path: &Path) -> Result<MapMeta, InputError> {
    let text = crate::spec::source::read_input(path).map_err(|e| InputError::Io {
        path: path.to_owned(),
        message: format!("cannot read the map: {e}"),
    })?;
    let kv = pairs(path, &text)?;
    let get = |key: &str| kv.iter().find(|(k, _, _)| k == key).map(|(_, v, _)| v.as_str());
    let need =
        |key: &str| get(key).ok_or_else(|| field_err(path, key, "missing: the map_server format requires it".into()));
    let number = |key: &str| -> Result<f64, InputError> {
        let v = need(key)?;
        v.parse::<f64>()
            .map_err(|_| field_err(path, key, format!("`{v}` is not a number")))
    };
    for (k, _, line) in &kv {
        if ![
            "image",
            "resolution",
            "origin",
            "negate",
            "occupied_thresh",
            "free_thresh",
            "mode",
        ]
        .contains(&k.as_str())
        {
            return Err(field_err(
                path,
                k,
                format!(
                    "unknown key (line {line}): allowed image, resolution, origin, negate, occupied_thresh, free_thresh, mode"
                ),
            ));
        }
    }
    let image = need("image")?;
    if image.is_empty() {
        return Err(field_err(path, "image", "empty: name the map's image file".into()));
    }
    let image = path.parent().unwrap_or(Path::new("")).join(image);
    let resolution_m = number("resolution")?;
    if !(resolution_m.is_finite() && resolution_m > 0.0 && resolution_m <= 10.0) {
        return Err(field_err(
            path,
            "resolution",
            format!("{resolution_m} m per cell: allowed (0, 10]"),
        ));
    }
    let origin_text = need("origin")?;
    let inner = origin_text
        .strip_prefix('[')
        .and_then(|s| s.strip_suffix(']'))
        .ok_or_else(|| field_err(path, "origin", format!("`{origin_text}`: expected [x, y, yaw]")))?;
    let parts: Vec<f64> = inner
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            field_err(
                path,
                "origin",
                format!("`{origin_text}`: expected three numbers [x, y, yaw]"),
            )
        })?;
    if parts.len() != 3 || parts.iter().any(|v| !v.is_finite()) {
        return Err(field_err(
            path,
            "origin",
            format!("`{origin_text}`: expected three finite numbers [x, y, yaw]"),
        ));
    }
    let negate = match need("negate")? {
        "0" | "false" => false,
        "1" | "true" => true,
        o => return Err(field_err(path, "negate", format!("`{o}`: allowed 0 or 1"))),
    };
    let occupied_thresh = number("occupied_thresh")?;
    let free_thresh = number("free_thresh")?;
    for (key, v) in [("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)] {
        if !(0.0..=1.0).contains(&v) {
            return Err(field_err(path, key, format!("{v}: allowed [0, 1]")));
        }
    }
    if free_thresh >= occupied_thresh {
        return Err(field_err(
            path,
            "free_thresh",
            format!("{free_thresh}: must be below occupied_thresh ({occupied_thresh})"),
        ));
    }
    let mode = match get("mode").unwrap_or("trinary") {
        "trinary" => Mode::Trinary,
        "scale" => Mode::Scale,
        "raw" => Mode::Raw,
        o => return Err(field_err(path, "mode", format!("`{o}`: allowed trinary, scale, raw"))),
    };
    Ok(MapMeta {
        image,
        resolution_m,
        origin: [parts[0], parts[1], parts[2]],
        negate,
        occupied_thresh,
        free_thresh,
        mode,
    })
}

/// One pixel's cell by the map's rules: `grey` in 0..=255, `alpha` 255 for opaque.
pub fn classify(meta: &MapMeta, grey: u8, alpha: u8) -> Cell {
    match meta.mode {
        Mode::Raw => match grey {
            0 => Cell::Free,
            100 => Cell::Occupied,
            _ => Cell::Unknown,
        },
        Mode::Trinary | Mode::Scale => {
            if meta.mode == Mode::Scale && alpha < 255 {
                return Cell::Unknown;
            }
            let x = grey as f64;
            let p = if meta.negate { x / 255.0 } else { (255.0 - x) / 255.0 };
            if p > meta.occupied_thresh {
                Cell::Occupied
            } else if p < meta.free_thresh {
                Cell::Free
            } else {
                Cell::Unknown
            }
        }
    }
}

/// Reads a map: its YAML, then its image (PGM or PNG, at most [`MAX_MAP_CELLS`] cells).
pub fn load(path: &Path) -> Result<OccupancyGrid, InputError> {
    let meta = read_meta(path)?;
    let img_err = |message: String| field_err(path, "image", format!("{}: {message}", meta.image.display()));
    let reader = image::ImageReader::open(&meta.image)
        .map_err(|e| img_err(format!("cannot open: {e}")))?
        .with_guessed_format()
        .map_err(|e| img_err(format!("cannot read: {e}")))?;
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| img_err(format!("not a PGM or PNG image this reader knows: {e}")))?;
    let (width, height) = (w as usize, h as usize);
    if width == 0 || height == 0 || width.saturating_mul(height) > MAX_MAP_CELLS {
        return Err(img_err(format!(
            "{width} x {height} cells: allowed 1 to {MAX_MAP_CELLS} cells"
        )));
    }
    let img = image::ImageReader::open(&meta.image)
        .map_err(|e| img_err(format!("cannot open: {e}")))?
        .with_guessed_format()
        .map_err(|e| img_err(format!("cannot read: {e}")))?
        .decode()
        .map_err(|e| img_err(format!("cannot decode: {e}")))?;
    let la = img.to_luma_alpha8();
    let mut cells = vec![Cell::Unknown; width * height];
    for (x, y, px) in la.enumerate_pixels() {
        let row = height - 1 - y as usize;
        cells[row * width + x as usize] = classify(&meta, px.0[0], px.0[1]);
    }
    Ok(OccupancyGrid {
        meta,
        width,
        height,
        cells,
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

    /// The thresholds by the map_server rule, p = (255 - x) / 255: with 0.65 and 0.196,
    /// x <= 89 is occupied (p = 0.651), x >= 206 free (p = 0.192), 205 unknown; negate
    /// turns the scale around.
    #[test]
    fn thresholds_and_negate_follow_the_map_server_rule() {
        let d = dir("thresh");
        let meta = read_meta(&write_map(&d, YAML)).unwrap();
        assert_eq!(classify(&meta, 89, 255), Cell::Occupied);
        assert_eq!(classify(&meta, 90, 255), Cell::Unknown);
        assert_eq!(classify(&meta, 205, 255), Cell::Unknown);
        assert_eq!(classify(&meta, 206, 255), Cell::Free);
        let neg = MapMeta {
            negate: true,
            ..meta.clone()
        };
        assert_eq!(classify(&neg, 254, 255), Cell::Occupied);
        assert_eq!(classify(&neg, 0, 255), Cell::Free);
        let scale = MapMeta {
            mode: Mode::Scale,
            ..meta.clone()
        };
        assert_eq!(classify(&scale, 254, 0), Cell::Unknown);
        let raw = MapMeta {
            mode: Mode::Raw,
            ..meta
        };
        assert_eq!(
            [
                classify(&raw, 0, 255),
                classify(&raw, 100, 255),
                classify(&raw, 50, 255)
            ],
            [Cell::Free, Cell::Occupied, Cell::Unknown]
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
            ("negate: 0", "negate: 2", "allowed 0 or 1"),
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
