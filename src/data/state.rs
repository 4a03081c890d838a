//! The planar state of one body, the common currency of the simulation, the controllers,
//! the footprint geometry and the measurements.

use nalgebra::Vector2;

/// Planar state of one body's centre of mass, world frame, f64.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyState {
    /// Position of the centre (m).
    pub pos: Vector2<f64>,
    /// Orientation of the body's +x axis (rad).
    pub angle_rad: f64,
    /// Velocity of the centre (m/s).
    pub vel: Vector2<f64>,
    /// Yaw rate (rad/s).
    pub omega_rad_s: f64,
}

impl BodyState {
    /// Unit vector of the body's +x axis.
    pub fn heading(&self) -> Vector2<f64> {
        let (s, c) = self.angle_rad.sin_cos();
        Vector2::new(c, s)
    }
}
