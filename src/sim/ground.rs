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

use nalgebra::{Matrix3, Vector2, Vector3};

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

/// A body's ground forces linearised in its body-frame velocity `u = (v_x, v_y, omega)`
/// (x along the body's heading): the generalised forces `(f_x, f_y, tau)` about the
/// body's centre in the body frame, and their Jacobians `d f / d u`, traction and
/// resistance apart so that the energy ledger can keep them apart. The implicit
/// integrator ([`crate::sim::implicit`]) solves the step's velocity update with them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearWrench {
    /// Traction (belt-ground shear), body frame.
    pub traction: Vector3<f64>,
    /// Resistances, body frame.
    pub resistance: Vector3<f64>,
    /// `d traction / d u`.
    pub d_traction: Matrix3<f64>,
    /// `d resistance / d u`.
    pub d_resistance: Matrix3<f64>,
}

impl Default for LinearWrench {
    fn default() -> Self {
        Self {
            traction: Vector3::zeros(),
            resistance: Vector3::zeros(),
            d_traction: Matrix3::zeros(),
            d_resistance: Matrix3::zeros(),
        }
    }
}

/// The slip law `f = -p (1 - exp(-k |s| / v_ref)) s / |s|` of one element (or of a model B
/// track) at slip velocity `(sx, sy)`, with `k_vref = k / v_ref`: the force and its
/// Jacobian `d f / d s` as the symmetric `(a, b, c)` of `[[a, b], [b, c]]`. At `s = 0` the
/// Jacobian is its limit, `-p k / v_ref` times the identity.
fn slip_law(p: f64, k_vref: f64, sx: f64, sy: f64) -> (Vector2<f64>, (f64, f64, f64)) {
    let s = (sx * sx + sy * sy).sqrt();
    let x = k_vref * s;
    if x < 1e-12 {
        let d = -p * k_vref;
        return (Vector2::new(d * sx, d * sy), (d, 0.0, d));
    }
    // (1 - e) / s and its derivative's factor, with expm1 for small slips.
    let one_minus_e = -(-x).exp_m1();
    let g_s = one_minus_e / s;
    let g_prime = k_vref * (1.0 - one_minus_e);
    let (ux, uy) = (sx / s, sy / s);
    let f = Vector2::new(-p * g_s * sx, -p * g_s * sy);
    let a = -p * (g_s * (1.0 - ux * ux) + g_prime * ux * ux);
    let b = -p * (g_prime - g_s) * ux * uy;
    let c = -p * (g_s * (1.0 - uy * uy) + g_prime * uy * uy);
    (f, (a, b, c))
}

/// Adds a patch point's force `f` at `(x, y)` and its Jacobian `[[a, b], [b, c]]` with
/// respect to the point's velocity to a body's generalised force and its Jacobian in
/// `u = (v_x, v_y, omega)`: the point moves with `(v_x - omega y, v_y + omega x)`, so
/// the body sees `T^T f` and `T^T D T` with `T = [[1, 0, -y], [0, 1, x]]`.
fn add_point(
    force: &mut Vector3<f64>,
    jac: &mut Matrix3<f64>,
    (x, y): (f64, f64),
    f: Vector2<f64>,
    (a, b, c): (f64, f64, f64),
) {
    force.x += f.x;
    force.y += f.y;
    force.z += x * f.y - y * f.x;
    let p = -y * a + x * b;
    let q = -y * b + x * c;
    let r = -y * p + x * q;
    jac[(0, 0)] += a;
    jac[(0, 1)] += b;
    jac[(1, 0)] += b;
    jac[(1, 1)] += c;
    jac[(0, 2)] += p;
    jac[(2, 0)] += p;
    jac[(1, 2)] += q;
    jac[(2, 1)] += q;
    jac[(2, 2)] += r;
}

/// `exp(x)` for `x <= 0` in plain arithmetic, so that a loop of them vectorises (libm's
/// `exp` is a call): `2^n exp(r)` with `n` the nearest integer to `x / ln 2` (by the
/// 1.5 2^52 rounding trick, whose bits then hold `n`), `r = x - n ln 2` in two parts
/// (Cody-Waite), and `exp(r)` by its Taylor polynomial to degree 12 (`|r| <= ln2 / 2`:
/// truncation below 2e-16). Within 3 ulp of libm's over [-700, 0] (tested); below -700
/// it returns exp(-700) (1e-304), which `1 - e` cannot tell from zero.
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    const MAGIC: f64 = 6755399441055744.0; // 1.5 * 2^52
    // ln 2 split as fdlibm does: the high part has its low 32 bits zero, so n LN2_HI is
    // exact for |n| < 2^20.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    let x = x.max(-700.0);
    let t = x * std::f64::consts::LOG2_E + MAGIC;
    let n = t - MAGIC;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let mut p = 1.0 / 479_001_600.0;
    for c in [
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = p * r + c;
    }
    // n is the low bits of t (t - MAGIC exactly, |n| < 2^51): 2^n by the exponent field.
    let bits_n = t.to_bits().wrapping_sub(MAGIC.to_bits());
    let scale = f64::from_bits(bits_n.wrapping_add(1023) << 52);
    p * scale
}

/// `-c tanh(v / eps)` and its slope.
fn tanh_law(c: f64, v: f64, eps: f64) -> (f64, f64) {
    let t = (v / eps).tanh();
    (-c * t, -c / eps * (1.0 - t * t))
}

/// Lateral resistance of the link module, linearised.
fn link_resistance_linear(u: Vector3<f64>, load_n: f64, mu_y: f64, v_eps: f64) -> LinearWrench {
    let (f, d) = tanh_law(mu_y * load_n, u.y, v_eps);
    let mut w = LinearWrench::default();
    w.resistance.y = f;
    w.d_resistance[(1, 1)] = d;
    w
}

/// A track-ground force model, called once per body per step.
pub trait GroundModel: Send + Sync {
    /// Forces on a drive module (mass at its track centre) whose belt runs at `v_t_m_s`.
    fn track(&self, body: &BodyState, v_t_m_s: f64) -> Wrench;

    /// Forces on the link module: lateral resistance of its support wheels only.
    fn link(&self, body: &BodyState) -> Wrench;

    /// Short name (`patch` or `lumped`).
    fn name(&self) -> &'static str;

    /// [`GroundModel::track`] in the body frame at body-frame velocity `u`, with its
    /// Jacobian (analytic).
    fn track_linear(&self, u: Vector3<f64>, v_t_m_s: f64) -> LinearWrench;

    /// [`GroundModel::link`] in the body frame, with its Jacobian.
    fn link_linear(&self, u: Vector3<f64>) -> LinearWrench;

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

    fn track_linear(&self, u: Vector3<f64>, v_t_m_s: f64) -> LinearWrench {
        let p = &self.params;
        let pda = p.mu_d * self.drive_load_n / self.elements.len() as f64;
        let k_vref = p.k / v_t_m_s.abs().max(p.v_floor_m_s);
        let mut w = LinearWrench::default();
        // In passes per chunk, as `patch_sum_body`: slips, `exp`, then each element's
        // force and Jacobian (`slip_law` rearranged: with `G = -p g_s` and `q = -p (g' -
        // g_s) / s^2`, `f = G s_vec`, `[[a, b], [b, c]] = G I + q s_vec s_vec^T`; the
        // zero-slip limit by a select), then the sums in element order. No branch and no
        // call in the loops, over slices of the chunk's length: they vectorise.
        const CHUNK: usize = 16;
        let (mut sx, mut sy, mut e, mut gg, mut qq) =
            ([0.0; CHUNK], [0.0; CHUNK], [0.0; CHUNK], [0.0; CHUNK], [0.0; CHUNK]);
        let base_x = u.x - v_t_m_s;
        let (mut fx, mut fy, mut tau) = (0.0, 0.0, 0.0);
        let (mut jxx, mut jxy, mut jyy, mut jxw, mut jyw, mut jww) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for (xs, ys) in self.xs_m.chunks(CHUNK).zip(self.ys_m.chunks(CHUNK)) {
            let m = xs.len();
            let (sx, sy, e, gg, qq) = (&mut sx[..m], &mut sy[..m], &mut e[..m], &mut gg[..m], &mut qq[..m]);
            let ys = &ys[..m];
            for i in 0..m {
                sx[i] = base_x - u.z * ys[i];
                sy[i] = u.y + u.z * xs[i];
                e[i] = -k_vref * (sx[i] * sx[i] + sy[i] * sy[i]).sqrt();
            }
            for v in e.iter_mut() {
                *v = exp_nonpositive(*v);
            }
            for i in 0..m {
                let s = (sx[i] * sx[i] + sy[i] * sy[i]).sqrt();
                let r = 1.0 / s.max(1e-150);
                let x = k_vref * s;
                let g_s = if x < 1e-9 {
                    k_vref * (1.0 - 0.5 * x)
                } else {
                    (1.0 - e[i]) * r
                };
                let g_prime = k_vref * e[i];
                gg[i] = -pda * g_s;
                qq[i] = -pda * (g_prime - g_s) * r * r;
            }
            for i in 0..m {
                let (x, y) = (xs[i], ys[i]);
                let (g, q) = (gg[i], qq[i]);
                let (f_x, f_y) = (g * sx[i], g * sy[i]);
                let a = g + q * sx[i] * sx[i];
                let b = q * sx[i] * sy[i];
                let c = g + q * sy[i] * sy[i];
                let p = -y * a + x * b;
                let pq = -y * b + x * c;
                fx += f_x;
                fy += f_y;
                tau += x * f_y - y * f_x;
                jxx += a;
                jxy += b;
                jyy += c;
                jxw += p;
                jyw += pq;
                jww += -y * p + x * pq;
            }
        }
        w.traction = Vector3::new(fx, fy, tau);
        w.d_traction = Matrix3::new(jxx, jxy, jxw, jxy, jyy, jyw, jxw, jyw, jww);
        let (roll, d_roll) = tanh_law(p.mu_x * self.drive_load_n, u.x, p.v_eps_m_s);
        w.resistance.x = roll;
        w.d_resistance[(0, 0)] = d_roll;
        w
    }

    fn link_linear(&self, u: Vector3<f64>) -> LinearWrench {
        link_resistance_linear(u, self.link_load_n, self.params.link_mu_y, self.params.v_eps_m_s)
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

    fn track_linear(&self, u: Vector3<f64>, v_t_m_s: f64) -> LinearWrench {
        let p = &self.params;
        let g = self.drive_load_n;
        let mut w = LinearWrench::default();
        // Traction from the mean slip: a point force at the centre.
        let k_vref = p.k / v_t_m_s.abs().max(p.v_floor_m_s);
        let (q, d) = slip_law(p.mu_d * g, k_vref, u.x - v_t_m_s, u.y);
        let mut no_torque = Matrix3::zeros();
        add_point(&mut w.traction, &mut no_torque, (0.0, 0.0), q, d);
        w.d_traction = no_torque;
        let (rx, drx) = tanh_law(p.mu_x * g, u.x, p.v_eps_m_s);
        let (ry, dry) = tanh_law(p.mu_y * g, u.y, p.v_eps_m_s);
        w.resistance.x = rx;
        w.resistance.y = ry;
        w.d_resistance[(0, 0)] = drx;
        w.d_resistance[(1, 1)] = dry;
        // The turning moment of eq. 3: only its moment acts, so only the torque row.
        let pda = p.mu_r * g / self.elements.len() as f64;
        let eps2 = p.v_eps_m_s * p.v_eps_m_s;
        for r in &self.elements {
            let (x, y) = (r.x, r.y);
            let vx = u.x - u.z * y;
            let vy = u.y + u.z * x;
            let n2 = vx * vx + vy * vy + eps2;
            let inv = 1.0 / n2.sqrt();
            let inv3 = inv / n2;
            w.resistance.z += -pda * inv * (x * vy - y * vx);
            let a = -pda * (inv - vx * vx * inv3);
            let b = pda * vx * vy * inv3;
            let c = -pda * (inv - vy * vy * inv3);
            let pp = -y * a + x * b;
            let qq = -y * b + x * c;
            w.d_resistance[(2, 0)] += pp;
            w.d_resistance[(2, 1)] += qq;
            w.d_resistance[(2, 2)] += -y * pp + x * qq;
        }
        w
    }

    fn link_linear(&self, u: Vector3<f64>) -> LinearWrench {
        link_resistance_linear(u, self.link_load_n, self.params.link_mu_y, self.params.v_eps_m_s)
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

    /// The body-frame wrench of `track` / `link` at the world state `b`.
    fn body_frame(w: &Wrench, b: &BodyState) -> (Vector3<f64>, Vector3<f64>) {
        let h = b.heading();
        let n = Vector2::new(-h.y, h.x);
        let f = |v: Vector2<f64>, t: f64| Vector3::new(v.dot(&h), v.dot(&n), t);
        (
            f(w.traction_n, w.traction_torque_nm),
            f(w.resistance_n, w.resistance_torque_nm),
        )
    }

    fn models() -> Vec<Box<dyn GroundModel>> {
        let (l, b, g1, g3) = (0.352, 0.146, 3.5 * 9.81, 3.0 * 9.81);
        vec![
            Box::new(PatchModel::new(GroundParams::default(), l, b, g1, g3)),
            Box::new(LumpedModel::new(GroundParams::default(), l, b, g1, g3)),
        ]
    }

    #[test]
    fn the_linearised_wrench_is_the_wrench_in_the_body_frame() {
        for m in models() {
            for (u, v_t) in [
                (Vector3::new(0.7, 0.05, -1.3), 0.8),
                (Vector3::new(-0.2, 0.3, 2.0), -0.5),
                (Vector3::new(0.004, -0.002, 0.01), 0.0),
            ] {
                let angle = 0.7;
                let (s, c) = f64::sin_cos(angle);
                let body = BodyState {
                    pos: Vector2::new(1.0, -2.0),
                    angle_rad: angle,
                    vel: Vector2::new(c * u.x - s * u.y, s * u.x + c * u.y),
                    omega_rad_s: u.z,
                };
                for (lin, w) in [
                    (m.track_linear(u, v_t), m.track(&body, v_t)),
                    (m.link_linear(u), m.link(&body)),
                ] {
                    let (tr, res) = body_frame(&w, &body);
                    assert!(
                        (lin.traction - tr).norm() < 1e-9 * (1.0 + tr.norm()),
                        "{}: {lin:?} vs {tr}",
                        m.name()
                    );
                    assert!(
                        (lin.resistance - res).norm() < 1e-9 * (1.0 + res.norm()),
                        "{}: {lin:?} vs {res}",
                        m.name()
                    );
                }
            }
        }
    }

    /// The analytic Jacobians against central differences of the forces themselves.
    #[test]
    fn the_analytic_jacobians_match_central_differences() {
        for m in models() {
            for (u, v_t) in [
                (Vector3::new(0.7, 0.05, -1.3), 0.8),
                (Vector3::new(-0.2, 0.3, 2.0), -0.5),
                (Vector3::new(0.9, 0.004, -0.02), 1.0),
                (Vector3::new(0.03, -0.02, 0.2), 0.0),
            ] {
                for link in [false, true] {
                    let eval = |u: Vector3<f64>| if link { m.link_linear(u) } else { m.track_linear(u, v_t) };
                    let w = eval(u);
                    for k in 0..3 {
                        let h = 1e-7;
                        let mut up = u;
                        let mut dn = u;
                        up[k] += h;
                        dn[k] -= h;
                        let (wp, wd) = (eval(up), eval(dn));
                        let fd_t = (wp.traction - wd.traction) / (2.0 * h);
                        let fd_r = (wp.resistance - wd.resistance) / (2.0 * h);
                        let scale = 1.0 + w.d_traction.norm() + w.d_resistance.norm();
                        assert!(
                            (w.d_traction.column(k) - fd_t).norm() < 1e-5 * scale,
                            "{} link={link} u={u:?} column {k}: {} vs {fd_t}",
                            m.name(),
                            w.d_traction.column(k)
                        );
                        assert!(
                            (w.d_resistance.column(k) - fd_r).norm() < 1e-5 * scale,
                            "{} link={link} u={u:?} column {k}: {} vs {fd_r}",
                            m.name(),
                            w.d_resistance.column(k)
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_arithmetic_exp_is_within_3_ulp_of_libm() {
        let mut worst = 0.0f64;
        let mut x = 0.0;
        let mut k = 0u64;
        while x > -700.0 {
            let (a, b) = (exp_nonpositive(x), x.exp());
            let ulp = (b.to_bits() as i64 - a.to_bits() as i64).abs() as f64;
            worst = worst.max(ulp);
            assert!(ulp <= 3.0, "x = {x}: {a} vs libm {b} ({ulp} ulp)");
            // Irregular steps, dense near zero where the slip law lives.
            k += 1;
            x -= 1e-6 * (1.0 + (k % 7) as f64) * (1.0 + x.abs());
        }
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert!(exp_nonpositive(-800.0) < 1e-300);
        assert!(worst <= 3.0);
    }
}
