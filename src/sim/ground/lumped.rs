//! Model B: the paper's lumped equations per module (docs/MODEL.md section 5): traction from
//! the module's mean slip, resistances `R_x`, `R_y` and the turning moment `M_g` of eq. 3.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::{
    Dissipation, GroundModel, LinearWrench, Wrench, link_resistance, link_resistance_linear, patch_elements, tanh_law,
};
use crate::data::ground::GroundParams;
use crate::data::state::BodyState;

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

/// Model B's dissipation measured term by term ([`Dissipation`]): the traction `q` against
/// the mean slip `s`, then `R_x`, `R_y` and `M_g` (`res`) against `v_x`, `v_y` and `omega`.
fn measure(q: Vector2<f64>, s: Vector2<f64>, res: [f64; 3], v_b: Vector2<f64>, omega: f64) -> Dissipation {
    let mut law = Dissipation {
        slip_w: q.norm() * s.norm(),
        ..Dissipation::default()
    };
    law.note("slip", -q.dot(&s));
    law.resistance("rolling", res[0], v_b.x);
    law.resistance("lateral", res[1], v_b.y);
    law.resistance("turning", res[2], omega);
    law
}

/// Model B: the paper's lumped equations (docs/MODEL.md section 5).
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
        let (qx, qy) = if speed > 0.0 {
            let s = speed / v_t_m_s.abs().max(p.v_floor_m_s);
            let mag = p.mu_d * g * (1.0 - (-p.k * s).exp());
            (-mag * sx / speed, -mag * sy / speed)
        } else {
            (0.0, 0.0)
        };
        // Resistances (eq. 18) and the turning moment (eq. 3).
        let rx = -p.mu_x * g * (v_b.x / p.v_eps_m_s).tanh();
        let ry = -p.mu_y * g * (v_b.y / p.v_eps_m_s).tanh();
        let mg = self.turning_moment(v_b, body.omega_rad_s);
        let law = measure(
            Vector2::new(qx, qy),
            Vector2::new(sx, sy),
            [rx, ry, mg],
            v_b,
            body.omega_rad_s,
        );
        Wrench {
            traction_n: qx * h + qy * n,
            traction_torque_nm: 0.0,
            resistance_n: rx * h + ry * n,
            resistance_torque_nm: mg,
            f_long_n: qx,
            v_t_m_s,
            law,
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
        let (q, (a, b, c)) = slip_law(p.mu_d * g, k_vref, u.x - v_t_m_s, u.y);
        w.traction = Vector3::new(q.x, q.y, 0.0);
        w.d_traction = Matrix3::new(a, b, 0.0, b, c, 0.0, 0.0, 0.0, 0.0);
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
        let res = w.resistance;
        w.law = measure(q, Vector2::new(u.x - v_t_m_s, u.y), [res.x, res.y, res.z], u.xy(), u.z);
        w
    }

    fn link_linear(&self, u: Vector3<f64>) -> LinearWrench {
        link_resistance_linear(u, self.link_load_n, self.params.link_mu_y, self.params.v_eps_m_s)
    }
}
