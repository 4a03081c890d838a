//! The compiled robot: geometry, masses and joint actuators, plus its kinematics in the
//! frames of docs/MODEL.md section 2.
//!
//! Link frame: origin at module 3's centre, x along J1 -> J2, joints at `(-d/2, 0)` and
//! `(+d/2, 0)`. With `s = sin(beta/2)`, `c = cos(beta/2)`, `a = l/2 + p`:
//! `C1 = (-d/2 - a s, -a c)`, `h1 = (s, c)`, `C2 = (d/2 + a s, -a c)`, `h2 = (s, -c)`,
//! `q1 = (pi - beta)/2`, `q2 = -(pi - beta)/2`.

use std::f64::consts::PI;

use nalgebra::Vector2;

/// Body index: module 1, module 2, link.
pub const BODY_NAMES: [&str; 3] = ["module1", "module2", "link"];

/// Bundled robot presets: `(name, file text)`.
pub const PRESETS: [(&str, &str); 2] = [
    ("prototype", include_str!("../../assets/robots/prototype.toml")),
    ("paper-sim", include_str!("../../assets/robots/paper-sim.toml")),
];

/// Joint actuator: PD on each joint angle toward its target, torque-limited.
#[derive(Clone, Debug, PartialEq)]
pub struct JointParams {
    /// Proportional gain (N m / rad).
    pub kp_nm_rad: f64,
    /// Derivative gain (N m s / rad).
    pub kd_nm_s_rad: f64,
    /// Integral gain (N m / (rad s)).
    pub ki_nm_rad_s: f64,
    /// Torque limit (N m).
    pub max_torque_nm: f64,
    /// Joint limit: |q_i| <= limit_rad.
    pub limit_rad: f64,
    /// Rate limit of the commanded beta (rad/s; 0 = none).
    pub max_fold_rate_rad_s: f64,
}

/// A validated robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// Name (preset name or file stem).
    pub name: String,
    /// Track contact length l (m).
    pub track_length_m: f64,
    /// Track width b (m).
    pub track_width_m: f64,
    /// Pitch arm length p (m).
    pub pitch_length_m: f64,
    /// Joint spacing d (m).
    pub joint_spacing_m: f64,
    /// Link module footprint width (m).
    pub link_width_m: f64,
    /// Pitch arm footprint width (m).
    pub arm_width_m: f64,
    /// Drive module mass m1 = m2 (kg).
    pub drive_mass_kg: f64,
    /// Link module mass m3 (kg).
    pub link_mass_kg: f64,
    /// Drive module inertia about its centre (kg m^2).
    pub drive_inertia_kg_m2: f64,
    /// Link module inertia about its centre (kg m^2).
    pub link_inertia_kg_m2: f64,
    /// Joint actuators.
    pub joint: JointParams,
    /// Drive train (efficiency, internal losses).
    pub drive: DriveParams,
}

/// Drive train parameters of the energy model (section 4.2, eqs. 25 and 28).
#[derive(Clone, Debug, PartialEq)]
pub struct DriveParams {
    /// Mechanical transmission efficiency eta, in (0, 1].
    pub efficiency: f64,
    /// Internal friction torque of a track drive tau_ci (N m), measured by spinning the
    /// lifted robot; its loss is `tau_ci |sigma|` with sigma = v_t / sprocket radius.
    pub internal_loss_torque_nm: f64,
    /// Drive sprocket radius (m).
    pub sprocket_radius_m: f64,
}

/// Positions and headings of the modules in the link frame for one beta.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// Centre of module 1 (link frame, m).
    pub c1: Vector2<f64>,
    /// Heading of module 1 (unit vector, link frame).
    pub h1: Vector2<f64>,
    /// Centre of module 2 (link frame, m).
    pub c2: Vector2<f64>,
    /// Heading of module 2 (unit vector, link frame).
    pub h2: Vector2<f64>,
    /// Joint 1 angle, module 1 relative to the link (rad).
    pub q1: f64,
    /// Joint 2 angle, module 2 relative to the link (rad).
    pub q2: f64,
}

impl Robot {
    /// Joint to track centre distance `a = l/2 + p` (m).
    pub fn arm_m(&self) -> f64 {
        0.5 * self.track_length_m + self.pitch_length_m
    }

    /// Whether the robot in line configuration fits with its link centre `offset_m` from
    /// one wall of a corridor `width_m` wide (half its footprint width either side).
    pub fn fits_in_line(&self, offset_m: f64, width_m: f64) -> bool {
        let half = 0.5 * self.track_width_m.max(self.link_width_m);
        offset_m > half && width_m - offset_m > half
    }

    /// Module layout in the link frame for configuration angle `beta_rad`.
    pub fn layout(&self, beta_rad: f64) -> Layout {
        let (s, c) = (0.5 * beta_rad).sin_cos();
        let a = self.arm_m();
        let hd = 0.5 * self.joint_spacing_m;
        Layout {
            c1: Vector2::new(-hd - a * s, -a * c),
            h1: Vector2::new(s, c),
            c2: Vector2::new(hd + a * s, -a * c),
            h2: Vector2::new(s, -c),
            q1: joint_angles(beta_rad).0,
            q2: joint_angles(beta_rad).1,
        }
    }

    /// Kinematic (no-slip) turning radius of the link centre, docs/MODEL.md section 3:
    /// `r0 = (a + (d/2) sin(beta/2)) / cos(beta/2)`; infinite at beta = pi.
    /// For beta in (pi, 2 pi) (the mirror V) the same radius, turning the other way.
    pub fn kinematic_radius_m(&self, beta_rad: f64) -> f64 {
        let (s, c) = (0.5 * beta_rad).sin_cos();
        let r = (self.arm_m() + 0.5 * self.joint_spacing_m * s) / c.abs();
        if r.is_finite() { r } else { f64::INFINITY }
    }
}

/// Joint targets `(q1, q2)` for a configuration angle.
pub fn joint_angles(beta_rad: f64) -> (f64, f64) {
    let q = 0.5 * (PI - beta_rad);
    (q, -q)
}

/// Configuration angle from measured joint angles: `beta = pi - (q1 - q2)`.
pub fn beta_from_joints(q1: f64, q2: f64) -> f64 {
    PI - (q1 - q2)
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn prototype() -> Robot {
        Robot {
            name: "prototype".into(),
            track_length_m: 0.352,
            track_width_m: 0.146,
            pitch_length_m: 0.141,
            joint_spacing_m: 0.163,
            link_width_m: 0.146,
            arm_width_m: 0.05,
            drive_mass_kg: 3.5,
            link_mass_kg: 3.0,
            drive_inertia_kg_m2: 3.5 * 0.352 * 0.352 / 12.0,
            link_inertia_kg_m2: 3.0 * 0.163 * 0.163 / 12.0,
            joint: JointParams {
                kp_nm_rad: 400.0,
                kd_nm_s_rad: 4.0,
                ki_nm_rad_s: 2000.0,
                max_torque_nm: 30.0,
                limit_rad: 0.55 * PI,
                max_fold_rate_rad_s: 0.0,
            },
            drive: DriveParams {
                efficiency: 1.0,
                internal_loss_torque_nm: 0.0,
                sprocket_radius_m: 0.04,
            },
        }
    }

    #[test]
    fn kinematic_radii_match_model_md() {
        // docs/MODEL.md section 4: 0.317, 0.530 and 2.54 m at beta = 0, pi/2, 9pi/10.
        let r = prototype();
        for (beta, want) in [(0.0, 0.317), (0.5 * PI, 0.530), (0.9 * PI, 2.54)] {
            let got = r.kinematic_radius_m(beta);
            assert!((got - want).abs() < 0.005, "beta {beta}: {got} vs {want}");
        }
    }

    #[test]
    fn layout_joints_coincide() {
        // Module i's joint end (centre -/+ a h_i) sits on the link's joint.
        let r = prototype();
        for beta in [0.0, 0.3, 1.0, PI, 4.0] {
            let l = r.layout(beta);
            let j1 = l.c1 + r.arm_m() * l.h1;
            let j2 = l.c2 - r.arm_m() * l.h2;
            assert!((j1 - Vector2::new(-0.0815, 0.0)).norm() < 1e-12);
            assert!((j2 - Vector2::new(0.0815, 0.0)).norm() < 1e-12);
            // Heading angles equal the joint angles (link frame).
            assert!((l.h1.y.atan2(l.h1.x) - l.q1).abs() < 1e-12);
            assert!((l.h2.y.atan2(l.h2.x) - l.q2).abs() < 1e-12);
            assert!((beta_from_joints(l.q1, l.q2) - beta).abs() < 1e-12);
        }
    }
}
