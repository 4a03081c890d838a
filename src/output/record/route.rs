//! What a recording of a drive holds about its corridor beyond the walls: an occupancy
//! map's image under the top view, the route (the segment chain's centreline), each
//! corner labelled with the beta planned there (the metadata document lists the rest),
//! and the corner a drive stops before, marked where it blocks and logged as an event
//! with its widths and angle.

use super::*;

/// Grey levels of the map image: free, occupied, unknown.
const MAP_GREYS: [u8; 3] = [255, 40, 170];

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
            rec.log_static(
                "world/map/image",
                &crate::output::rr::Image::from_l8(bytes, [w as u32, h as u32]).with_draw_order(-10.0),
            )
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
                .with_radii([0.03]),
        )
        .map_err(rr_err)?;
        let corners: Vec<(P2, String, [u8; 3])> = c
            .corners
            .iter()
            .enumerate()
            .map(|(k, corner)| {
                let at = p2(c.segments[k].end);
                match plans.get(k) {
                    Some(p) => {
                        let beta = if corner.alpha_rad > 0.0 {
                            2.0 * PI - p.beta_rad
                        } else {
                            p.beta_rad
                        };
                        (at, format!("{k}: beta {:.2}pi", beta / PI), [30, 160, 60])
                    }
                    // Not driven: the blocked corner is marked on its own, the ones
                    // after it are never reached.
                    None => (at, String::new(), [150, 150, 150]),
                }
            })
            .collect();
        if !corners.is_empty() {
            rec.log_static(
                "world/route/corners",
                &Points2D::new(corners.iter().map(|c| c.0))
                    .with_labels(corners.iter().map(|c| c.1.clone()))
                    .with_colors(corners.iter().map(|c| c.2))
                    .with_radii([0.06]),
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
