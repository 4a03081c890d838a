//! What the agent observes: where the robot is on the corridor's centreline, and how far
//! the walls are along rays cast off its three bodies (parry ray casts against the same
//! wall colliders the simulation collides with).

use nalgebra::Vector2;
use rapier2d::prelude::*;

use crate::data::corridor::Corridor;
use crate::data::state::BodyState;

/// One centreline segment, with the arc length at its start.
#[derive(Clone, Copy, Debug)]
struct Piece {
    a: Vector2<f64>,
    dir: Vector2<f64>,
    len_m: f64,
    s0_m: f64,
    width_m: f64,
    heading_rad: f64,
}

/// The corridor's centreline as a chain of pieces, measured by arc length.
#[derive(Clone, Debug)]
pub struct Centreline {
    pieces: Vec<Piece>,
    /// Turn angle of each corner (+ = left), corner k between pieces k and k + 1.
    turns_rad: Vec<f64>,
    /// Total length (m).
    pub length_m: f64,
}

/// Where a point is on the centreline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Place {
    /// The piece nearest the point.
    pub piece: usize,
    /// Arc length of the point's projection, clamped to the piece (m).
    pub s_m: f64,
    /// Signed distance from the centreline, + to the left (m).
    pub lateral_m: f64,
}

impl Centreline {
    /// The centreline of a segment-chain corridor.
    pub fn new(c: &Corridor) -> Self {
        let mut s0 = 0.0;
        let pieces = c
            .segments
            .iter()
            .map(|seg| {
                let len = (seg.end - seg.start).norm();
                let p = Piece {
                    a: seg.start,
                    dir: seg.dir(),
                    len_m: len,
                    s0_m: s0,
                    width_m: seg.width_m,
                    heading_rad: seg.heading_rad,
                };
                s0 += len;
                p
            })
            .collect();
        Self {
            pieces,
            turns_rad: c.corners.iter().map(|k| k.alpha_rad).collect(),
            length_m: s0,
        }
    }

    /// The nearest piece to `p` (the later one on a tie, as past a corner), the arc length
    /// of `p`'s projection on it and its side offset.
    pub fn locate(&self, p: Vector2<f64>) -> Place {
        let mut best = (
            f64::INFINITY,
            Place {
                piece: 0,
                s_m: 0.0,
                lateral_m: 0.0,
            },
        );
        for (k, q) in self.pieces.iter().enumerate() {
            let r = p - q.a;
            let along = r.dot(&q.dir).clamp(0.0, q.len_m);
            let foot = q.a + along * q.dir;
            let d = (p - foot).norm();
            if d <= best.0 + 1e-12 {
                let left = Vector2::new(-q.dir.y, q.dir.x);
                best = (
                    d,
                    Place {
                        piece: k,
                        s_m: q.s0_m + along,
                        lateral_m: r.dot(&left),
                    },
                );
            }
        }
        best.1
    }

    /// Width of piece `k` (m).
    pub fn width_m(&self, k: usize) -> f64 {
        self.pieces[k].width_m
    }

    /// Heading of piece `k` (rad).
    pub fn heading_rad(&self, k: usize) -> f64 {
        self.pieces[k].heading_rad
    }

    /// Arc length at the end of piece `k` (m): its corner, or the exit.
    pub fn end_s_m(&self, k: usize) -> f64 {
        self.pieces[k].s0_m + self.pieces[k].len_m
    }

    /// The turn at the end of piece `k` (rad), 0 after the last.
    pub fn turn_after_rad(&self, k: usize) -> f64 {
        self.turns_rad.get(k).copied().unwrap_or(0.0)
    }

    /// Width of the piece after `k` (m), `k`'s own after the last.
    pub fn next_width_m(&self, k: usize) -> f64 {
        self.pieces.get(k + 1).map_or(self.pieces[k].width_m, |p| p.width_m)
    }

    /// Number of pieces.
    pub fn len(&self) -> usize {
        self.pieces.len()
    }

    /// Whether there are no pieces.
    pub fn is_empty(&self) -> bool {
        self.pieces.is_empty()
    }
}

/// Which body a ray starts from: module 1 (behind), module 2 (ahead) or the link.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayOrigin {
    /// Module 1, the rear module in line configuration.
    Rear,
    /// Module 2, the front module.
    Front,
    /// The link.
    Link,
}

/// One ray: the body it starts from and its angle in that body's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// The body at whose centre it starts.
    pub origin: RayOrigin,
    /// Its direction relative to the body's heading (rad, + = left).
    pub angle_rad: f64,
}

/// `n` rays spread evenly around the robot, `-pi + 2 pi (j + 1/2) / n` for ray `j`
/// relative to the heading: those within 60 degrees of straight ahead start at the front
/// module and turn with it, those within 60 degrees of straight behind at the rear
/// module, the rest at the link.
pub fn ray_layout(n: usize) -> Vec<Ray> {
    (0..n)
        .map(|j| {
            let angle = -std::f64::consts::PI + std::f64::consts::TAU * (j as f64 + 0.5) / n as f64;
            let c = angle.cos();
            let origin = if c > 0.5 {
                RayOrigin::Front
            } else if c < -0.5 {
                RayOrigin::Rear
            } else {
                RayOrigin::Link
            };
            Ray {
                origin,
                angle_rad: angle,
            }
        })
        .collect()
}

/// Distance along each ray to the nearest wall, at most `range_m` (m). `walls` are the
/// wall colliders (pose and shape).
pub fn cast_rays(
    rays: &[Ray],
    bodies: &[BodyState; 3],
    walls: &[(Pose, SharedShape)],
    range_m: f64,
    out: &mut Vec<f64>,
) {
    out.clear();
    for ray in rays {
        let body = match ray.origin {
            RayOrigin::Rear => &bodies[0],
            RayOrigin::Front => &bodies[1],
            RayOrigin::Link => &bodies[2],
        };
        let a = body.angle_rad + ray.angle_rad;
        let r = parry2d::query::Ray::new(
            Vector::new(body.pos.x as f32, body.pos.y as f32),
            Vector::new(a.cos() as f32, a.sin() as f32),
        );
        let mut d = range_m as f32;
        for (pose, shape) in walls {
            if let Some(t) = shape.cast_ray(pose, &r, d, true) {
                d = d.min(t);
            }
        }
        out.push(d as f64);
    }
}

/// The wall colliders of a simulation's collider set (those not attached to a body).
pub fn walls_of(colliders: &ColliderSet) -> Vec<(Pose, SharedShape)> {
    colliders
        .iter()
        .filter(|(_, c)| c.parent().is_none())
        .map(|(_, c)| (*c.position(), c.shared_shape().clone()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_split_between_the_bodies() {
        let rays = ray_layout(16);
        let count = |o| rays.iter().filter(|r| r.origin == o).count();
        assert_eq!(
            (count(RayOrigin::Front), count(RayOrigin::Rear), count(RayOrigin::Link)),
            (6, 6, 4)
        );
        // Symmetric about the heading.
        for (a, b) in rays.iter().zip(rays.iter().rev()) {
            assert!((a.angle_rad + b.angle_rad).abs() < 1e-12);
        }
    }
}
