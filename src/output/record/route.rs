//! What a recording of a drive holds about its corridor beyond the walls: an occupancy
//! map's image under the top view, the route (the segment chain's centreline), each
//! corner labelled with the beta planned there (the metadata document lists the rest),
//! and the corner a drive stops before, marked where it blocks and logged as an event
//! with its widths and angle.

use super::*;

/// Grey levels of the map image: free, occupied, unknown.
const MAP_GREYS: [u8; 3] = [255, 40, 170];

/// The map's grey image as a PNG, fast compression: a building's map is mostly runs of
/// one grey, so the file carries a few tens of kB instead of a byte per cell (690 kB for
/// a 0.02 m apartment), which the encoder, the file and its sync would otherwise pay for.
fn map_png(grey: &[u8], w: usize, h: usize) -> Result<crate::output::rr::EncodedImage, String> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let mut png = Vec::new();
    PngEncoder::new_with_quality(&mut png, CompressionType::Fast, FilterType::Sub)
        .write_image(grey, w as u32, h as u32, image::ExtendedColorType::L8)
        .map_err(|e| format!("cannot encode the map image: {e}"))?;
    Ok(crate::output::rr::EncodedImage::from_file_contents(png)
        .with_media_type(crate::output::rr::components::MediaType::PNG))
}

impl Recorder {
    pub(super) fn log_route(&mut self) -> Result<(), String> {
        use std::f64::consts::PI;
        // Labels stay short: the viewer draws them at a fixed size over the map.
        let Some(c) = self.model.corridor.clone() else {
            return Ok(());
        };
        let rec = &self.rec;
        if let Some(m) = &c.map {
            let (w, h) = (m.grid.width, m.grid.height);
            let mut bytes = Vec::with_capacity(w * h);
            for row in (0..h).rev() {
                bytes.extend(m.grid.cells[row * w..(row + 1) * w].iter().map(|cell| match cell {
                    crate::spec::occupancy::Cell::Free => MAP_GREYS[0],
                    crate::spec::occupancy::Cell::Occupied => MAP_GREYS[1],
                    crate::spec::occupancy::Cell::Unknown => MAP_GREYS[2],
                }));
            }
            // Pixel (u, v), v down from the top row, to the world: scaled by the cell size
            // with v flipped, turned by the map's yaw about its lower-left corner.
            let res = m.resolution_m();
            let [x0, y0, yaw] = m.grid.meta.origin;
            let top_left = Vector2::new(x0, y0) + nalgebra::Rotation2::new(yaw) * Vector2::new(0.0, h as f64 * res);
            rec.log_static(
                "world/map",
                &Transform3D::from_translation_rotation_scale(
                    [top_left.x as f32, top_left.y as f32, 0.0],
                    RotationAxisAngle::new([0.0, 0.0, 1.0], Angle::from_radians(yaw as f32)),
                    [res as f32, -res as f32, 1.0],
                ),
            )
            .map_err(rr_err)?;
            rec.log_static("world/map/image", &map_png(&bytes, w, h)?.with_draw_order(-10.0))
                .map_err(rr_err)?;
        }
        let crate::data::plan::ControlProgram::Drive { plans, stop, .. } = &self.model.control else {
            return Ok(());
        };
        if c.segments.is_empty() {
            return Ok(());
        }
        let mut line: Vec<P2> = vec![p2(c.segments[0].start)];
        line.extend(c.segments.iter().map(|s| p2(s.end)));
        rec.log_static(
            "world/route",
            &LineStrips2D::new([line])
                .with_colors([[40, 90, 220]])
                // At least 1.5 points wide on screen, also over a map of a whole building.
                .with_radii([if c.map.is_some() {
                    crate::output::rr::components::Radius::new_ui_points(1.5)
                } else {
                    crate::output::rr::components::Radius::from(0.03)
                }]),
        )
        .map_err(rr_err)?;
        let corners: Vec<(Vector2<f64>, Option<f64>)> = c
            .corners
            .iter()
            .enumerate()
            .map(|(k, corner)| {
                // Not driven: the blocked corner is marked on its own, the ones after it
                // are never reached.
                let beta = plans.get(k).map(|p| {
                    if corner.alpha_rad > 0.0 {
                        2.0 * PI - p.beta_rad
                    } else {
                        p.beta_rad
                    }
                });
                (c.segments[k].end, beta)
            })
            .collect();
        if !corners.is_empty() {
            // The top view fits the map (or the route): the labels' size on screen is a
            // share of that extent.
            let pts: Vec<Vector2<f64>> = match &c.map {
                Some(m) => {
                    let (lo, hi) = m.extent();
                    vec![lo, hi]
                }
                None => c.segments.iter().flat_map(|s| [s.start, s.end]).collect(),
            };
            let span = |f: fn(&Vector2<f64>) -> f64| {
                let v = pts.iter().map(f);
                v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
            };
            let extent_m = span(|p| p.x).max(span(|p| p.y)).max(1.0);
            let labels = corner_labels(&corners, extent_m);
            rec.log_static(
                "world/route/corners",
                &Points2D::new(corners.iter().map(|c| p2(c.0)))
                    .with_colors(
                        corners
                            .iter()
                            .map(|c| if c.1.is_some() { [30, 160, 60] } else { [150, 150, 150] }),
                    )
                    .with_radii([0.06]),
            )
            .map_err(rr_err)?;
            rec.log_static(
                "world/route/corner_labels",
                &Points2D::new(labels.iter().map(|l| p2(l.0)))
                    .with_labels(labels.iter().map(|l| l.1.clone()))
                    .with_colors([[30, 160, 60]])
                    .with_radii([0.0]),
            )
            .map_err(rr_err)?;
        }
        // A drive that stops before a corner: that corner had no safe turn.
        let blocked = stop
            .as_ref()
            .and_then(|_| (plans.len() < c.corners.len()).then_some(plans.len()));
        if let Some(k) = blocked {
            let at = c.segments[k].end;
            let text = format!(
                "blocked: corner {k} at ({:.2}, {:.2}) ({:+.3}pi, {:.3} m into {:.3} m) has no safe turn; the drive stops before it",
                at.x,
                at.y,
                c.corners[k].alpha_rad / PI,
                c.segments[k].width_m,
                c.segments[k + 1].width_m
            );
            rec.log_static(
                "world/route/blocked",
                &Points2D::new([p2(at)])
                    .with_labels([format!("blocked: corner {k}")])
                    .with_colors([[220, 30, 30]])
                    .with_radii([0.12]),
            )
            .map_err(rr_err)?;
            self.event(0.0, 0, TextLogLevel_ERROR, text);
        }
        Ok(())
    }
}

/// A label's width per character and its height, as shares of the extent the top view
/// fits (the viewer draws labels at a fixed size on screen: about 12 px characters in a
/// view some 500 px across).
const LABEL_CHAR_SHARE: f64 = 0.016;
const LABEL_HEIGHT_SHARE: f64 = 0.05;

/// The corners' labels (where, text) for a top view fitting `extent_m`: one per corner,
/// "k: beta 0.56pi", unless labels would cover each other, when the corners they stand for
/// share one label at their middle ("1, 2: beta 0.56pi, 0.61pi", or "3-7" for more than
/// two). Corners not driven
/// (`None`) are not labelled.
pub(super) fn corner_labels(corners: &[(Vector2<f64>, Option<f64>)], extent_m: f64) -> Vec<(Vector2<f64>, String)> {
    use std::f64::consts::PI;
    // Up to two corners name their betas; more name their numbers only ("3-7" for a run),
    // so that a merged label does not grow over its neighbours.
    let text = |group: &[usize]| {
        let ks: Vec<String> = group.iter().map(|k| k.to_string()).collect();
        if group.len() > 2 {
            let run = group.windows(2).all(|w| w[1] == w[0] + 1);
            return if run {
                format!("{}-{}", group[0], group[group.len() - 1])
            } else {
                ks.join(", ")
            };
        }
        let betas: Vec<String> = group
            .iter()
            .map(|k| format!("{:.2}pi", corners[*k].1.unwrap_or(0.0) / PI))
            .collect();
        format!("{}: beta {}", ks.join(", "), betas.join(", "))
    };
    let middle = |group: &[usize]| group.iter().map(|k| corners[*k].0).sum::<Vector2<f64>>() / group.len() as f64;
    let size = |group: &[usize]| {
        Vector2::new(
            text(group).chars().count() as f64 * LABEL_CHAR_SHARE * extent_m,
            LABEL_HEIGHT_SHARE * extent_m,
        )
    };
    let overlap = |a: &[usize], b: &[usize]| {
        let d = middle(a) - middle(b);
        let s = 0.5 * (size(a) + size(b));
        d.x.abs() < s.x && d.y.abs() < s.y
    };
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for k in (0..corners.len()).filter(|k| corners[*k].1.is_some()) {
        groups.push(vec![k]);
        // Merging moves a label: merge again until none covers another.
        while let Some((i, j)) = (0..groups.len())
            .flat_map(|i| (i + 1..groups.len()).map(move |j| (i, j)))
            .find(|(i, j)| overlap(&groups[*i], &groups[*j]))
        {
            let g = groups.remove(j);
            groups[i].extend(g);
            groups[i].sort_unstable();
        }
    }
    groups.iter().map(|g| (middle(g), text(g))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn covers(a: &(Vector2<f64>, String), b: &(Vector2<f64>, String), extent_m: f64) -> bool {
        let w = |l: &(Vector2<f64>, String)| l.1.chars().count() as f64 * LABEL_CHAR_SHARE * extent_m;
        let d = a.0 - b.0;
        d.x.abs() < 0.5 * (w(a) + w(b)) && d.y.abs() < LABEL_HEIGHT_SHARE * extent_m
    }

    /// Two corners half a metre apart on a 50 m map share a label; 20 m apart they have
    /// one each; a corner not driven has none; and no two labels cover each other.
    #[test]
    fn labels_that_would_cover_each_other_are_merged() {
        let b = Some(0.56 * std::f64::consts::PI);
        let near = [(Vector2::new(10.0, 10.0), b), (Vector2::new(10.5, 10.0), b)];
        let l = corner_labels(&near, 50.0);
        assert_eq!(l.len(), 1, "{l:?}");
        assert_eq!(l[0].1, "0, 1: beta 0.56pi, 0.56pi");
        assert!((l[0].0 - Vector2::new(10.25, 10.0)).norm() < 1e-12);
        let far = [
            (Vector2::new(10.0, 10.0), b),
            (Vector2::new(30.0, 10.0), b),
            (Vector2::new(30.0, 40.0), None),
        ];
        let l = corner_labels(&far, 50.0);
        assert_eq!(
            l.iter().map(|l| l.1.as_str()).collect::<Vec<_>>(),
            ["0: beta 0.56pi", "1: beta 0.56pi"]
        );
        // A row of corners 2 m apart: merged until no label covers another.
        let row: Vec<_> = (0..12).map(|k| (Vector2::new(2.0 * k as f64, 5.0), b)).collect();
        let l = corner_labels(&row, 50.0);
        assert!(l.len() < 12, "{l:?}");
        for i in 0..l.len() {
            for j in i + 1..l.len() {
                assert!(!covers(&l[i], &l[j], 50.0), "{:?} {:?}", l[i], l[j]);
            }
        }
        let named = |t: &str| -> Vec<usize> {
            let ks = t.split(':').next().unwrap();
            match ks.split_once('-') {
                Some((a, b)) => (a.parse().unwrap()..=b.parse().unwrap()).collect(),
                None => ks.split(", ").map(|k| k.parse().unwrap()).collect(),
            }
        };
        let mut labelled: Vec<usize> = l.iter().flat_map(|l| named(&l.1)).collect();
        labelled.sort_unstable();
        assert_eq!(labelled, (0..12).collect::<Vec<_>>());
    }
}
