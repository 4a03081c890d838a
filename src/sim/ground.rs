//! Track-ground forces (MODEL.md section 5), evaluated every step before the rapier step.
//!
//! Gravity is not simulated in the plane; it sets the normal loads `G = m g`. Two models
//! implement [`GroundModel`]:
//! - [`PatchModel`] (model A, default): the contact patch split into `n_l x n_b`
//!   elements, each with the slip law of eqs. 15-17 applied to its own slip velocity,
//!   plus the longitudinal rolling resistance of eq. 18.
//! - [`LumpedModel`] (model B): the paper's per-module equations: traction from the
//!   module's mean slip, resistances `R_x`, `R_y` and the turning moment `M_g` of eq. 3.
//!
//! The link module (support wheels) gets a lateral resistance only, in both models.
//! Every Coulomb sign is regularised as `tanh(v / v_eps)`.

use nalgebra::Vector2;

use crate::data::ground::GroundParams;
use crate::data::state::BodyState;

/// Forces of the ground on one body over a step, world frame, about the body's centre.
///
/// Split into a traction part (the belt-ground shear: the patch sum, or `Q` of eq. 17)
/// and a resistance part (rolling and lateral resistances, and `M_g` in model B), so the
/// energy ledger can tell track work from dissipation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    /// Traction force (N).
    pub traction_n: Vector2<f64>,
    /// Torque of the traction about the centre (N m).
    pub traction_torque_nm: f64,
    /// Resistance force (N).
    pub resistance_n: Vector2<f64>,
    /// Resistance torque about the centre (N m).
    pub resistance_torque_nm: f64,
    /// Traction component along the track heading, `F_long` (N).
    pub f_long_n: f64,
    /// Belt speed the traction was computed for (m/s).
    pub v_t_m_s: f64,
    /// Power dissipated by the traction (belt-ground slip), `sum_e |f_e . v_s,e|` (W).
    pub slip_power_w: f64,
    /// Power dissipated by the resistances, `-(R . v + M omega)` (W).
    pub resistance_power_w: f64,
}

impl Wrench {
    /// Total force (N).
    pub fn force_n(&self) -> Vector2<f64> {
        self.traction_n + self.resistance_n
    }

    /// Total torque about the centre (N m).
    pub fn torque_nm(&self) -> f64 {
        self.traction_torque_nm + self.resistance_torque_nm
    }

    /// Track motor power `v_t F_long` (W).
    pub fn track_power_w(&self) -> f64 {
        self.v_t_m_s * self.f_long_n
    }

    /// Slip and resistance power this (constant) wrench dissipates if the body moves
    /// with velocity `vel`, `omega` instead of the one it was computed at: the track
    /// power minus the power delivered to the body, `(slip_w, resistance_w)`.
    pub fn dissipation_at(&self, vel: Vector2<f64>, omega_rad_s: f64) -> (f64, f64) {
        let slip = self.track_power_w() - (self.traction_n.dot(&vel) + self.traction_torque_nm * omega_rad_s);
        let res = -(self.resistance_n.dot(&vel) + self.resistance_torque_nm * omega_rad_s);
        (slip, res)
    }
}

/// A track-ground force model, called once per body per step.
pub trait GroundModel: Send + Sync {
    /// Forces on a drive module (mass at its track centre) whose belt runs at `v_t_m_s`.
    fn track(&self, body: &BodyState, v_t_m_s: f64) -> Wrench;

    /// Forces on the link module: lateral resistance of its support wheels only.
    fn link(&self, body: &BodyState) -> Wrench;

    /// Short name (`patch` or `lumped`).
    fn name(&self) -> &'static str;

    /// Per-element forces of a track's contact patch, `(world point, force)`, for
    /// drawing; empty for models without a patch.
    fn element_forces(&self, _body: &BodyState, _v_t_m_s: f64) -> Vec<(Vector2<f64>, Vector2<f64>)> {
        Vec::new()
    }
}

/// Lateral resistance of the link module: `-mu_y m3 g tanh(v_lat / v_eps)`, no
/// longitudinal resistance (eq. 18, `R_3x = 0`).
fn link_resistance(body: &BodyState, load_n: f64, mu_y: f64, v_eps: f64) -> Wrench {
    let h = body.heading();
    let n = Vector2::new(-h.y, h.x);
    let v_lat = body.vel.dot(&n);
    let f = -mu_y * load_n * (v_lat / v_eps).tanh();
    Wrench {
        resistance_n: f * n,
        resistance_power_w: -f * v_lat,
        ..Wrench::default()
    }
}

/// Element centres of an `n_l x n_b` grid over an `l x b` patch centred on the origin
/// (body frame, x along the track).
pub fn patch_elements(l: f64, b: f64, n_l: usize, n_b: usize) -> Vec<Vector2<f64>> {
    let mut out = Vec::with_capacity(n_l * n_b);
    for i in 0..n_l {
        for j in 0..n_b {
            out.push(Vector2::new(
                -0.5 * l + (i as f64 + 0.5) * l / n_l as f64,
                -0.5 * b + (j as f64 + 0.5) * b / n_b as f64,
            ));
        }
    }
    out
}

/// Model A: contact-patch elements (MODEL.md section 5).
#[derive(Clone, Debug)]
pub struct PatchModel {
    params: GroundParams,
    /// Element centres, body frame (m).
    elements: Vec<Vector2<f64>>,
    /// The same centres as two flat arrays (x along the track, y across), for the
    /// per-step sum.
    xs_m: Vec<f64>,
    ys_m: Vec<f64>,
    /// Normal load of one drive module, `G = m g` (N).
    drive_load_n: f64,
    /// Normal load of the link module (N).
    link_load_n: f64,
}

impl PatchModel {
    /// Model A for tracks of length `l`, width `b` and the given module loads.
    pub fn new(params: GroundParams, l: f64, b: f64, drive_load_n: f64, link_load_n: f64) -> Self {
        let elements = patch_elements(l, b, params.n_l, params.n_b);
        Self {
            xs_m: elements.iter().map(|r| r.x).collect(),
            ys_m: elements.iter().map(|r| r.y).collect(),
            params,
            elements,
            drive_load_n,
            link_load_n,
        }
    }

    /// Shear force sum of the patch alone (no rolling resistance), body frame: returns
    /// `(force, torque, dissipated power)` for body-frame velocity `v_b`, yaw rate
    /// `omega` and belt speed `v_t`.
    pub fn patch_sum_body(&self, v_b: Vector2<f64>, omega: f64, v_t: f64) -> (Vector2<f64>, f64, f64) {
        let p = &self.params;
        let pda = p.mu_d * self.drive_load_n / self.elements.len() as f64;
        let inv_vref = 1.0 / v_t.abs().max(p.v_floor_m_s);
        let neg_k = -p.k;
        let (mut fx, mut fy, mut tau, mut diss) = (0.0, 0.0, 0.0, 0.0);
        let base_x = v_b.x - v_t;
        // Four passes per chunk of elements: slip velocities and exponents, the `exp`
        // calls alone (a call clobbers every vector register, so nothing else lives
        // across it), each element's force, torque and power (loops the compiler
        // vectorises), then the sums in element order. Every value is computed by the
        // same operations in the same order as one loop over the elements would, so the
        // result is bit-identical to it; elements with no slip are skipped in the sums.
        const CHUNK: usize = 16;
        let mut sx = [0.0; CHUNK];
        let mut sy = [0.0; CHUNK];
        let mut speed = [0.0; CHUNK];
        let mut e = [0.0; CHUNK];
        let mut t = [0.0; CHUNK];
        let mut d = [0.0; CHUNK];
        for (xs, ys) in self.xs_m.chunks(CHUNK).zip(self.ys_m.chunks(CHUNK)) {
            let m = xs.len();
            let (sx, sy, speed, e, t, d) = (
                &mut sx[..m],
                &mut sy[..m],
                &mut speed[..m],
                &mut e[..m],
                &mut t[..m],
                &mut d[..m],
            );
            for i in 0..m {
                // Slip velocity of the element: body point velocity minus belt speed.
                sx[i] = base_x - omega * ys[i];
                sy[i] = v_b.y + omega * xs[i];
                speed[i] = (sx[i] * sx[i] + sy[i] * sy[i]).sqrt();
                e[i] = neg_k * speed[i] * inv_vref;
            }
            for v in e.iter_mut() {
                *v = v.exp();
            }
            for i in 0..m {
                let mag = pda * (1.0 - e[i]);
                let scale = -mag / speed[i];
                let (ex, ey) = (scale * sx[i], scale * sy[i]);
                sx[i] = ex;
                sy[i] = ey;
                t[i] = xs[i] * ey - ys[i] * ex;
                d[i] = mag * speed[i];
            }
            for i in 0..m {
                if speed[i] <= 0.0 {
                    continue;
                }
                fx += sx[i];
                fy += sy[i];
                tau += t[i];
                diss += d[i];
            }
        }
        (Vector2::new(fx, fy), tau, diss)
    }
}

impl GroundModel for PatchModel {
    fn track(&self, body: &BodyState, v_t_m_s: f64) -> Wrench {
        let h = body.heading();
        let n = Vector2::new(-h.y, h.x);
        let v_b = Vector2::new(body.vel.dot(&h), body.vel.dot(&n));
        let (f_b, tau, slip_power) = self.patch_sum_body(v_b, body.omega_rad_s, v_t_m_s);
        let roll = -self.params.mu_x * self.drive_load_n * (v_b.x / self.params.v_eps_m_s).tanh();
        Wrench {
            traction_n: f_b.x * h + f_b.y * n,
            traction_torque_nm: tau,
            resistance_n: roll * h,
            resistance_torque_nm: 0.0,
            f_long_n: f_b.x,
            v_t_m_s,
            slip_power_w: slip_power,
            resistance_power_w: -roll * v_b.x,
        }
    }

    fn link(&self, body: &BodyState) -> Wrench {
        link_resistance(body, self.link_load_n, self.params.link_mu_y, self.params.v_eps_m_s)
    }

    fn name(&self) -> &'static str {
        "patch"
    }

    fn element_forces(&self, body: &BodyState, v_t_m_s: f64) -> Vec<(Vector2<f64>, Vector2<f64>)> {
        let p = &self.params;
        let h = body.heading();
        let n = Vector2::new(-h.y, h.x);
        let v_b = Vector2::new(body.vel.dot(&h), body.vel.dot(&n));
        let pda = p.mu_d * self.drive_load_n / self.elements.len() as f64;
        let inv_vref = 1.0 / v_t_m_s.abs().max(p.v_floor_m_s);
        self.elements
            .iter()
            .map(|r| {
                let sx = v_b.x - v_t_m_s - body.omega_rad_s * r.y;
                let sy = v_b.y + body.omega_rad_s * r.x;
                let speed = (sx * sx + sy * sy).sqrt();
                let f_b = if speed > 0.0 {
                    let mag = pda * (1.0 - (-p.k * speed * inv_vref).exp());
                    Vector2::new(sx, sy) * (-mag / speed)
                } else {
                    Vector2::zeros()
                };
                (body.pos + r.x * h + r.y * n, f_b.x * h + f_b.y * n)
            })
            .collect()
    }
}

/// Model B: the paper's lumped equations (MODEL.md section 5).
#[derive(Clone, Debug)]
pub struct LumpedModel {
    params: GroundParams,
    /// Quadrature points of eq. 3 over the patch, body frame (m).
    elements: Vec<Vector2<f64>>,
    drive_load_n: f64,
    link_load_n: f64,
}

impl LumpedModel {
    /// Model B for tracks of length `l`, width `b` and the given module loads.
    pub fn new(params: GroundParams, l: f64, b: f64, drive_load_n: f64, link_load_n: f64) -> Self {
        let elements = patch_elements(l, b, params.n_l, params.n_b);
        Self {
            params,
            elements,
            drive_load_n,
            link_load_n,
        }
    }

    /// Turning resistance moment of eq. 3 about the module centre for body-frame
    /// velocity `v_b` and yaw rate `omega`: friction `mu_r p dA` at each patch point
    /// against that point's own velocity (the instant centre taken from the module's
    /// velocity), regularised by `v_eps`.
    pub fn turning_moment(&self, v_b: Vector2<f64>, omega: f64) -> f64 {
        let p = &self.params;
        let pda = p.mu_r * self.drive_load_n / self.elements.len() as f64;
        let eps2 = p.v_eps_m_s * p.v_eps_m_s;
        let mut m = 0.0;
        for r in &self.elements {
            let vx = v_b.x - omega * r.y;
            let vy = v_b.y + omega * r.x;
            let inv = 1.0 / (vx * vx + vy * vy + eps2).sqrt();
            // r x f with f = -pda v / |v|.
            m += -pda * inv * (r.x * vy - r.y * vx);
        }
        m
    }
}

impl GroundModel for LumpedModel {
    fn track(&self, body: &BodyState, v_t_m_s: f64) -> Wrench {
        let p = &self.params;
        let g = self.drive_load_n;
        let h = body.heading();
        let n = Vector2::new(-h.y, h.x);
        let v_b = Vector2::new(body.vel.dot(&h), body.vel.dot(&n));
        // Traction from the mean slip (eqs. 15-17).
        let sx = v_b.x - v_t_m_s;
        let sy = v_b.y;
        let speed = (sx * sx + sy * sy).sqrt();
        let (qx, qy, slip_power) = if speed > 0.0 {
            let s = speed / v_t_m_s.abs().max(p.v_floor_m_s);
            let mag = p.mu_d * g * (1.0 - (-p.k * s).exp());
            (-mag * sx / speed, -mag * sy / speed, mag * speed)
        } else {
            (0.0, 0.0, 0.0)
        };
        // Resistances (eq. 18) and the turning moment (eq. 3).
        let rx = -p.mu_x * g * (v_b.x / p.v_eps_m_s).tanh();
        let ry = -p.mu_y * g * (v_b.y / p.v_eps_m_s).tanh();
        let mg = self.turning_moment(v_b, body.omega_rad_s);
        Wrench {
            traction_n: qx * h + qy * n,
            traction_torque_nm: 0.0,
            resistance_n: rx * h + ry * n,
            resistance_torque_nm: mg,
            f_long_n: qx,
            v_t_m_s,
            slip_power_w: slip_power,
            resistance_power_w: -(rx * v_b.x + ry * v_b.y + mg * body.omega_rad_s),
        }
    }

    fn link(&self, body: &BodyState) -> Wrench {
        link_resistance(body, self.link_load_n, self.params.link_mu_y, self.params.v_eps_m_s)
    }

    fn name(&self) -> &'static str {
        "lumped"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The patch sum as one plain loop over the elements (the form it had before it was
    /// split into passes).
    fn reference_sum(m: &PatchModel, v_b: Vector2<f64>, omega: f64, v_t: f64) -> (Vector2<f64>, f64, f64) {
        let p = &m.params;
        let pda = p.mu_d * m.drive_load_n / m.elements.len() as f64;
        let inv_vref = 1.0 / v_t.abs().max(p.v_floor_m_s);
        let (mut fx, mut fy, mut tau, mut diss) = (0.0, 0.0, 0.0, 0.0);
        for r in &m.elements {
            let sx = v_b.x - v_t - omega * r.y;
            let sy = v_b.y + omega * r.x;
            let speed = (sx * sx + sy * sy).sqrt();
            if speed <= 0.0 {
                continue;
            }
            let mag = pda * (1.0 - (-p.k * speed * inv_vref).exp());
            let scale = -mag / speed;
            let (ex, ey) = (scale * sx, scale * sy);
            fx += ex;
            fy += ey;
            tau += r.x * ey - r.y * ex;
            diss += mag * speed;
        }
        (Vector2::new(fx, fy), tau, diss)
    }

    #[test]
    fn the_patch_sum_in_passes_is_bit_identical_to_one_loop() {
        // A small deterministic generator: the inputs span slip, skid, reversing belts and
        // exact no-slip (v = v_t, omega = 0).
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = |lo: f64, hi: f64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            lo + (hi - lo) * (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for (n_l, n_b) in [(20, 4), (7, 3), (1, 1), (33, 5)] {
            let params = GroundParams {
                n_l,
                n_b,
                ..GroundParams::default()
            };
            let m = PatchModel::new(params, 0.352, 0.146, 3.5 * 9.81, 3.0 * 9.81);
            for case in 0..500 {
                let (v_b, omega, v_t) = if case == 0 {
                    (Vector2::new(0.7, 0.0), 0.0, 0.7)
                } else {
                    (
                        Vector2::new(uniform(-2.0, 2.0), uniform(-1.0, 1.0)),
                        uniform(-4.0, 4.0),
                        uniform(-2.0, 2.0),
                    )
                };
                let (f, tau, diss) = m.patch_sum_body(v_b, omega, v_t);
                let (rf, rtau, rdiss) = reference_sum(&m, v_b, omega, v_t);
                let bits = |x: f64| x.to_bits();
                assert_eq!(
                    [bits(f.x), bits(f.y), bits(tau), bits(diss)],
                    [bits(rf.x), bits(rf.y), bits(rtau), bits(rdiss)],
                    "{n_l} x {n_b}, case {case}: v_b {v_b:?}, omega {omega}, v_t {v_t}"
                );
                if case == 0 {
                    assert_eq!((f.x, f.y, tau, diss), (0.0, 0.0, 0.0, 0.0));
                }
            }
        }
    }
}
