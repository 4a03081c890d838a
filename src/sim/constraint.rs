//! What rapier's solver applied in a step, read back for the energy ledger: the joint
//! constraint impulses (`ImpulseJoint::impulses` and the limit rows' impulses) and the
//! wall contact impulses (per contact point, normal and friction), as linear and angular
//! impulses on each body, and the totals each body's momentum change implies.
//!
//! A revolute joint's rows, as rapier 0.36 builds them (`joint_constraint_helper.rs`):
//! two locked linear rows along the link's axes (the joint's frame 1; body 1 = the link),
//! `J_k = (e_k, r1 x e_k, r2 x e_k)` with `r1`, `r2` the anchors from each body's centre,
//! then the angular limit row `(0, 1, 1)`; the rows are orthogonalised by modified
//! Gram-Schmidt in the inverse-mass metric, the unbounded rows against the later ones.
//! The impulse `lambda_k` written back is the orthogonalised row's, applied as
//! `+lambda J_k` to the link and `-lambda J_k` to the module. The same Gram-Schmidt on
//! the step's start poses turns the written-back impulses into the world impulses.
//!
//! Contacts (`contact_with_coulomb_friction.rs`): body 1 of a manifold receives
//! `lambda_n d + lambda_t t` at its lever arm `solver_dp1`, with `d = -normal` and
//! `t = (-d.y, d.x)`; body 2 the opposite at `solver_dp2`.
//!
//! Both are checked, every step, against the impulse each body's momentum change implies
//! (`m dv - F dt`, `I domega - tau dt` with our own forces and torques).

use nalgebra::Vector2;
use rapier2d::prelude::*;

use crate::data::state::BodyState;

/// A linear impulse (N s) and an angular impulse about the body's centre (N m s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Impulse {
    /// Linear impulse, world frame (N s).
    pub linear: Vector2<f64>,
    /// Angular impulse about the centre (N m s).
    pub angular: f64,
}

impl Impulse {
    /// The work this impulse does on a body whose velocity goes from `pre` to `post`
    /// over the step: exact for a body whose whole velocity change the impulses make
    /// (`1/2 m (v+^2 - v-^2) = m dv . (v+ + v-)/2`).
    pub fn work_j(&self, pre: &BodyState, post: &BodyState) -> f64 {
        let v = 0.5 * (pre.vel + post.vel);
        let w = 0.5 * (pre.omega_rad_s + post.omega_rad_s);
        self.linear.dot(&v) + self.angular * w
    }

    /// Adds another impulse on the same body.
    pub fn add(&mut self, o: Impulse) {
        self.linear += o.linear;
        self.angular += o.angular;
    }

    /// Magnitude for comparisons: `|linear|` plus `|angular|` over a length (m).
    pub fn size(&self, length_m: f64) -> f64 {
        self.linear.norm() + self.angular.abs() / length_m
    }
}

/// One constraint row: linear part, angular parts on body 1 and body 2.
#[derive(Clone, Copy)]
struct Row {
    lin: Vector2<f64>,
    a1: f64,
    a2: f64,
}

/// The world impulses of a revolute joint on `(link, module)` from the impulses rapier
/// wrote back: `locked` for the two linear rows, `limit` for the angular limit row.
/// Poses at the step's start; `anchors` in body frames (link, module); `inv` the inverse
/// masses and inertias `(1/m_link, 1/I_link, 1/m_module, 1/I_module)`.
pub fn joint_impulses(
    locked: [f64; 2],
    limit: f64,
    link: &BodyState,
    module: &BodyState,
    anchors: (f64, f64),
    inv: (f64, f64, f64, f64),
) -> (Impulse, Impulse) {
    let e0 = link.heading();
    let e1 = Vector2::new(-e0.y, e0.x);
    let r1 = anchors.0 * e0;
    let r2 = anchors.1 * module.heading();
    let (im1, ii1, im2, ii2) = inv;
    let mut rows = [
        Row {
            lin: e0,
            a1: r1.perp(&e0),
            a2: r2.perp(&e0),
        },
        Row {
            lin: e1,
            a1: r1.perp(&e1),
            a2: r2.perp(&e1),
        },
        Row {
            lin: Vector2::zeros(),
            a1: 1.0,
            a2: 1.0,
        },
    ];
    let dot = |a: &Row, b: &Row| (im1 + im2) * a.lin.dot(&b.lin) + ii1 * a.a1 * b.a1 + ii2 * a.a2 * b.a2;
    // Modified Gram-Schmidt; the limit row (bounded impulse) is not removed from others.
    for j in 0..2 {
        let jj = dot(&rows[j], &rows[j]);
        for i in (j + 1)..3 {
            let c = dot(&rows[i], &rows[j]) / jj;
            let rj = rows[j];
            let ri = &mut rows[i];
            ri.lin -= c * rj.lin;
            ri.a1 -= c * rj.a1;
            ri.a2 -= c * rj.a2;
        }
    }
    let mut on_link = Impulse::default();
    let mut on_module = Impulse::default();
    for (row, lambda) in rows.iter().zip([locked[0], locked[1], limit]) {
        on_link.add(Impulse {
            linear: lambda * row.lin,
            angular: lambda * row.a1,
        });
        on_module.add(Impulse {
            linear: -lambda * row.lin,
            angular: -lambda * row.a2,
        });
    }
    (on_link, on_module)
}

/// The impulses a joint's rows applied in the last (sub)step, as rapier wrote them back:
/// the two locked linear rows and the angular limit row.
pub fn written_back(joint: &ImpulseJoint) -> ([f64; 2], f64) {
    let i = joint.impulses;
    (
        [i[0] as f64, i[1] as f64],
        joint.data.limits[JointAxis::AngX as usize].impulse as f64,
    )
}

/// A wall contact's impulse on one robot body, split into its normal and friction parts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactImpulse {
    /// Body index (module 1, module 2, link).
    pub body: usize,
    /// Normal part.
    pub normal: Impulse,
    /// Friction part.
    pub friction: Impulse,
}

/// The contact impulses on the robot's bodies from every manifold between one of the
/// monitor's robot colliders and anything else.
pub fn contact_impulses(
    narrow: &NarrowPhase,
    colliders: &ColliderSet,
    monitor: &crate::sim::contact::ContactMonitor,
    out: &mut Vec<ContactImpulse>,
) {
    out.clear();
    let parts = monitor.parts();
    for (handle, body) in parts.clone() {
        for pair in narrow.contact_pairs_with(handle) {
            let first = pair.collider1 == handle;
            let other = if first { pair.collider2 } else { pair.collider1 };
            // Robot-robot pairs are filtered out by the collision groups; skip them anyway.
            if parts.clone().any(|(h, _)| h == other) || colliders.get(other).is_none() {
                continue;
            }
            for m in pair.manifolds() {
                let d = -Vector2::new(m.data.normal.x as f64, m.data.normal.y as f64);
                let t = Vector2::new(-d.y, d.x);
                for sc in &m.data.solver_contacts {
                    // The id carries a "new contact" flag in its high bits; the solver uses the low byte.
                    let Some(p) = m.points.get(sc.contact_id[0] as u8 as usize) else {
                        continue;
                    };
                    let sign = if first { 1.0 } else { -1.0 };
                    let dp = if first { p.data.solver_dp1 } else { p.data.solver_dp2 };
                    let dp = Vector2::new(dp.x as f64, dp.y as f64);
                    let n = sign * p.data.impulse as f64 * d;
                    let f = sign * p.data.tangent_impulse[0] as f64 * t;
                    out.push(ContactImpulse {
                        body,
                        normal: Impulse {
                            linear: n,
                            angular: dp.perp(&n),
                        },
                        friction: Impulse {
                            linear: f,
                            angular: dp.perp(&f),
                        },
                    });
                }
            }
        }
    }
}
