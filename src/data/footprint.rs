//! The robot's footprint in the plane and the radii it sweeps about a turn centre
//! (the safe-turn geometry of docs/MODEL.md section 7).

use nalgebra::Vector2;

use crate::data::robot::Robot;
use crate::data::state::BodyState;

/// An oriented rectangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Centre (m).
    pub center: Vector2<f64>,
    /// Unit vector of the rectangle's local x axis.
    pub axis: Vector2<f64>,
    /// Half extents along local x and y (m).
    pub half: Vector2<f64>,
}

impl Rect {
    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [Vector2<f64>; 4] {
        let ex = self.axis * self.half.x;
        let ey = Vector2::new(-self.axis.y, self.axis.x) * self.half.y;
        [
            self.center - ex - ey,
            self.center + ex - ey,
            self.center + ex + ey,
            self.center - ex + ey,
        ]
    }

    /// Distance from `p` to the rectangle (0 inside).
    pub fn distance_to(&self, p: Vector2<f64>) -> f64 {
        let d = p - self.center;
        let n = Vector2::new(-self.axis.y, self.axis.x);
        let (u, v) = (d.dot(&self.axis).abs() - self.half.x, d.dot(&n).abs() - self.half.y);
        Vector2::new(u.max(0.0), v.max(0.0)).norm()
    }

    /// Distance from the segment `a`-`b` to the rectangle (0 when they touch or cross).
    pub fn distance_to_segment(&self, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
        let c = self.corners();
        let edges = [(c[0], c[1]), (c[1], c[2]), (c[2], c[3]), (c[3], c[0])];
        if self.distance_to(a) == 0.0 || edges.iter().any(|(p, q)| segments_intersect(a, b, *p, *q)) {
            return 0.0;
        }
        let d_ends = self.distance_to(a).min(self.distance_to(b));
        let d_corners = c
            .iter()
            .map(|p| crate::data::corridor::point_segment_distance(*p, a, b))
            .fold(f64::INFINITY, f64::min);
        d_ends.min(d_corners)
    }

    /// The rectangle moved by a rotation of `angle` about `center`.
    pub fn rotated_about(&self, center: Vector2<f64>, angle_rad: f64) -> Rect {
        let (s, c) = angle_rad.sin_cos();
        let rot = |v: Vector2<f64>| Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y);
        Rect {
            center: center + rot(self.center - center),
            axis: rot(self.axis),
            half: self.half,
        }
    }

    /// Largest distance from `p` to a point of the rectangle (a corner).
    pub fn max_distance_to(&self, p: Vector2<f64>) -> f64 {
        self.corners().iter().map(|c| (c - p).norm()).fold(0.0, f64::max)
    }
}

fn segments_intersect(a: Vector2<f64>, b: Vector2<f64>, c: Vector2<f64>, d: Vector2<f64>) -> bool {
    let cross = |o: Vector2<f64>, p: Vector2<f64>, q: Vector2<f64>| (p - o).x * (q - o).y - (p - o).y * (q - o).x;
    let (d1, d2, d3, d4) = (cross(c, d, a), cross(c, d, b), cross(a, b, c), cross(a, b, d));
    (d1 * d2 <= 0.0) && (d3 * d4 <= 0.0)
}

/// The footprint at configuration `beta` with the link centre at `pos` and heading
/// `heading_rad`, from the robot's layout (no simulation).
pub fn footprint_at(robot: &Robot, beta_rad: f64, pos: Vector2<f64>, heading_rad: f64) -> [Rect; 5] {
    let lay = robot.layout(beta_rad);
    let (s, c) = heading_rad.sin_cos();
    let rot = |v: Vector2<f64>| Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y);
    let body = |p: Vector2<f64>, h: Vector2<f64>| BodyState {
        pos: pos + rot(p),
        angle_rad: heading_rad + h.y.atan2(h.x),
        ..BodyState::default()
    };
    let bodies = [
        body(lay.c1, lay.h1),
        body(lay.c2, lay.h2),
        BodyState {
            pos,
            angle_rad: heading_rad,
            ..BodyState::default()
        },
    ];
    robot_rects(robot, &bodies)
}

/// The five rectangles of the footprint: track 1, arm 1, track 2, arm 2, link; from the
/// bodies' states (module 1, module 2, link).
pub fn robot_rects(robot: &Robot, bodies: &[BodyState; 3]) -> [Rect; 5] {
    let a = robot.arm_m();
    let arm_offset = a - 0.5 * robot.pitch_length_m;
    let track = |s: &BodyState| Rect {
        center: s.pos,
        axis: s.heading(),
        half: Vector2::new(0.5 * robot.track_length_m, 0.5 * robot.track_width_m),
    };
    let arm = |s: &BodyState, side: f64| Rect {
        center: s.pos + side * arm_offset * s.heading(),
        axis: s.heading(),
        half: Vector2::new(0.5 * robot.pitch_length_m, 0.5 * robot.arm_width_m),
    };
    [
        track(&bodies[0]),
        arm(&bodies[0], 1.0),
        track(&bodies[1]),
        arm(&bodies[1], -1.0),
        Rect {
            center: bodies[2].pos,
            axis: bodies[2].heading(),
            half: Vector2::new(0.5 * robot.joint_spacing_m, 0.5 * robot.link_width_m),
        },
    ]
}

/// Innermost and outermost distance of the footprint from `center`: the radii `(r1, r2)`
/// it sweeps when rotating about that point.
pub fn swept_radii(rects: &[Rect], center: Vector2<f64>) -> (f64, f64) {
    let r1 = rects
        .iter()
        .map(|r| r.distance_to(center))
        .fold(f64::INFINITY, f64::min);
    let r2 = rects.iter().map(|r| r.max_distance_to(center)).fold(0.0, f64::max);
    (r1, r2)
}

/// The paper's swept radii (eqs. 20-21) for configuration `beta` and turning radius `r0`
/// of the link centre: `r1 = r0 sin(beta/2) + (d/2) cos(beta/2) - b/2` (eq. 20
/// simplified), `r2 = sqrt(d^2/4 + r0^2) + b/2`.
pub fn paper_swept_radii(robot: &Robot, beta_rad: f64, r0: f64) -> (f64, f64) {
    let (s, c) = (0.5 * beta_rad).sin_cos();
    let (d, b) = (robot.joint_spacing_m, robot.track_width_m);
    (
        r0 * s + 0.5 * d * c.abs() - 0.5 * b,
        (0.25 * d * d + r0 * r0).sqrt() + 0.5 * b,
    )
}

/// Instant centre of rotation of a body, `p + (-v_y, v_x) / omega`; `None` when the yaw
/// rate is below `min_omega_rad_s`.
pub fn instant_center(s: &BodyState, min_omega_rad_s: f64) -> Option<Vector2<f64>> {
    (s.omega_rad_s.abs() >= min_omega_rad_s).then(|| s.pos + Vector2::new(-s.vel.y, s.vel.x) / s.omega_rad_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rect_distances() {
        let r = Rect {
            center: Vector2::new(1.0, 0.0),
            axis: Vector2::new(0.0, 1.0),
            half: Vector2::new(2.0, 0.5),
        };
        // Local x is world y: the rectangle spans x in [0.5, 1.5], y in [-2, 2].
        assert!((r.distance_to(Vector2::new(-0.5, 0.0)) - 1.0).abs() < 1e-12);
        assert_eq!(r.distance_to(Vector2::new(1.0, 1.0)), 0.0);
        assert!((r.distance_to(Vector2::new(2.5, 3.0)) - 2f64.sqrt()).abs() < 1e-12);
        assert!((r.max_distance_to(Vector2::new(0.0, 0.0)) - (1.5f64.powi(2) + 4.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn rect_segment_distance() {
        let r = Rect {
            center: Vector2::zeros(),
            axis: Vector2::new(1.0, 0.0),
            half: Vector2::new(1.0, 0.5),
        };
        assert!((r.distance_to_segment(Vector2::new(-3.0, 1.5), Vector2::new(3.0, 1.5)) - 1.0).abs() < 1e-12);
        assert_eq!(
            r.distance_to_segment(Vector2::new(0.0, -3.0), Vector2::new(0.0, 3.0)),
            0.0
        );
        // A segment pointing at a corner.
        let d = r.distance_to_segment(Vector2::new(2.0, 1.5), Vector2::new(5.0, 4.5));
        assert!((d - 2f64.sqrt()).abs() < 1e-12, "{d}");
    }

    #[test]
    fn instant_center_of_a_rotation() {
        let s = BodyState {
            pos: Vector2::new(1.0, 2.0),
            angle_rad: 0.0,
            vel: Vector2::new(0.0, -2.0),
            omega_rad_s: 2.0,
        };
        // Rotating about (2, 2) counter-clockwise: the body at (1, 2) moves along -y.
        let c = instant_center(&s, 1e-6).unwrap();
        assert!((c - Vector2::new(2.0, 2.0)).norm() < 1e-12);
    }
}
