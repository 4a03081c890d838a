//! Model A: the contact patch split into `n_l x n_b` elements, each with the slip law of
//! eqs. 15-17 at its own slip velocity, plus the track's rolling resistance (docs/MODEL.md
//! section 5).

use nalgebra::{Matrix3, Vector2, Vector3};

use super::{
    Dissipation, GroundModel, LinearWrench, Wrench, exp_nonpositive, link_resistance, link_resistance_linear,
    patch_elements, tanh_law,
};
use crate::data::ground::GroundParams;
use crate::data::state::BodyState;

/// Model A: contact-patch elements (docs/MODEL.md section 5).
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
    /// A doctored law for the energy checks' own tests: every element force turned by
    /// this angle from the slip law's (rad).
    #[cfg(test)]
    pub(crate) turn_force_rad: f64,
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
            #[cfg(test)]
            turn_force_rad: 0.0,
        }
    }

    /// Shear force sum of the patch alone (no rolling resistance), body frame: returns
    /// `(force, torque, dissipation)` for body-frame velocity `v_b`, yaw rate `omega` and
    /// belt speed `v_t`, the dissipation measured element by element ([`Dissipation`]:
    /// `|F_e| |s_e|` summed, and the smallest `-F_e . s_e`).
    pub fn patch_sum_body(&self, v_b: Vector2<f64>, omega: f64, v_t: f64) -> (Vector2<f64>, f64, Dissipation) {
        let p = &self.params;
        let pda = p.mu_d * self.drive_load_n / self.elements.len() as f64;
        let inv_vref = 1.0 / v_t.abs().max(p.v_floor_m_s);
        let neg_k = -p.k;
        let (mut fx, mut fy, mut tau) = (0.0, 0.0, 0.0);
        let (mut law, mut min_power) = (Dissipation::default(), f64::INFINITY);
        let base_x = v_b.x - v_t;
        // Four passes per chunk of elements: slip velocities and exponents, the `exp`
        // calls alone (a call clobbers every vector register, so nothing else lives
        // across it), each element's force, torque and measured power (loops the
        // compiler vectorises), then the sums in element order. Every value is computed
        // by the same operations in the same order as one loop over the elements would,
        // so the result is bit-identical to it; elements with no slip are skipped in the
        // sums.
        const CHUNK: usize = 16;
        let mut sx = [0.0; CHUNK];
        let mut sy = [0.0; CHUNK];
        let mut speed = [0.0; CHUNK];
        let mut e = [0.0; CHUNK];
        let mut t = [0.0; CHUNK];
        let mut d = [0.0; CHUNK];
        let mut pw = [0.0; CHUNK];
        for (xs, ys) in self.xs_m.chunks(CHUNK).zip(self.ys_m.chunks(CHUNK)) {
            let m = xs.len();
            let (sx, sy, speed, e, t, d, pw) = (
                &mut sx[..m],
                &mut sy[..m],
                &mut speed[..m],
                &mut e[..m],
                &mut t[..m],
                &mut d[..m],
                &mut pw[..m],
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
                let (ex, ey) = self.turned(scale * sx[i], scale * sy[i]);
                // Measured from the force and the slip alone, whatever law made the force.
                d[i] = (ex * ex + ey * ey).sqrt() * speed[i];
                pw[i] = -(ex * sx[i] + ey * sy[i]);
                sx[i] = ex;
                sy[i] = ey;
                t[i] = xs[i] * ey - ys[i] * ex;
            }
            for i in 0..m {
                if speed[i] <= 0.0 {
                    continue;
                }
                fx += sx[i];
                fy += sy[i];
                tau += t[i];
                law.slip_w += d[i];
                min_power = min_power.min(pw[i]);
            }
        }
        law.note("slip", min_power);
        (Vector2::new(fx, fy), tau, law)
    }

    /// An element force as the law gives it; in the crate's own tests, turned by
    /// `turn_force_rad` (a doctored law whose force is not opposite the slip).
    #[inline(always)]
    fn turned(&self, fx: f64, fy: f64) -> (f64, f64) {
        #[cfg(test)]
        if self.turn_force_rad != 0.0 {
            let (s, c) = self.turn_force_rad.sin_cos();
            return (c * fx - s * fy, s * fx + c * fy);
        }
        (fx, fy)
    }
}

impl GroundModel for PatchModel {
    fn track(&self, body: &BodyState, v_t_m_s: f64) -> Wrench {
        let h = body.heading();
        let n = Vector2::new(-h.y, h.x);
        let v_b = Vector2::new(body.vel.dot(&h), body.vel.dot(&n));
        let (f_b, tau, mut law) = self.patch_sum_body(v_b, body.omega_rad_s, v_t_m_s);
        let roll = -self.params.mu_x * self.drive_load_n * (v_b.x / self.params.v_eps_m_s).tanh();
        law.resistance("rolling", roll, v_b.x);
        Wrench {
            traction_n: f_b.x * h + f_b.y * n,
            traction_torque_nm: tau,
            resistance_n: roll * h,
            resistance_torque_nm: 0.0,
            f_long_n: f_b.x,
            v_t_m_s,
            law,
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
        let (mut d, mut pw) = ([0.0; CHUNK], [0.0; CHUNK]);
        let base_x = u.x - v_t_m_s;
        let (mut fx, mut fy, mut tau) = (0.0, 0.0, 0.0);
        let (mut jxx, mut jxy, mut jyy, mut jxw, mut jyw, mut jww) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut slip_w, mut min_power) = (0.0, f64::INFINITY);
        for (xs, ys) in self.xs_m.chunks(CHUNK).zip(self.ys_m.chunks(CHUNK)) {
            let m = xs.len();
            let (sx, sy, e, gg, qq) = (&mut sx[..m], &mut sy[..m], &mut e[..m], &mut gg[..m], &mut qq[..m]);
            let (d, pw) = (&mut d[..m], &mut pw[..m]);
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
                let s2 = sx[i] * sx[i] + sy[i] * sy[i];
                let s = s2.sqrt();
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
                let (f_x, f_y) = self.turned(gg[i] * sx[i], gg[i] * sy[i]);
                // Measured from the force and the slip alone (see `patch_sum_body`).
                d[i] = ((f_x * f_x + f_y * f_y) * s2).sqrt();
                pw[i] = -(f_x * sx[i] + f_y * sy[i]);
            }
            for i in 0..m {
                let (x, y) = (xs[i], ys[i]);
                let (g, q) = (gg[i], qq[i]);
                let (f_x, f_y) = self.turned(g * sx[i], g * sy[i]);
                slip_w += d[i];
                min_power = min_power.min(pw[i]);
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
        w.law.slip_w = slip_w;
        w.law.note("slip", min_power);
        let (roll, d_roll) = tanh_law(p.mu_x * self.drive_load_n, u.x, p.v_eps_m_s);
        w.resistance.x = roll;
        w.d_resistance[(0, 0)] = d_roll;
        w.law.resistance("rolling", roll, u.x);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The patch sum as one plain loop over the elements (the form it had before it was
    /// split into passes).
    fn reference_sum(m: &PatchModel, v_b: Vector2<f64>, omega: f64, v_t: f64) -> (Vector2<f64>, f64, f64, f64) {
        let p = &m.params;
        let pda = p.mu_d * m.drive_load_n / m.elements.len() as f64;
        let inv_vref = 1.0 / v_t.abs().max(p.v_floor_m_s);
        let (mut fx, mut fy, mut tau, mut diss, mut min_power) = (0.0, 0.0, 0.0, 0.0, f64::INFINITY);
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
            diss += (ex * ex + ey * ey).sqrt() * speed;
            min_power = min_power.min(-(ex * sx + ey * sy));
        }
        (Vector2::new(fx, fy), tau, diss, min_power)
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
                let (f, tau, law) = m.patch_sum_body(v_b, omega, v_t);
                let (diss, min_power) = (law.slip_w, law.min_power_w);
                let (rf, rtau, rdiss, rmin) = reference_sum(&m, v_b, omega, v_t);
                let bits = |x: f64| x.to_bits();
                assert_eq!(
                    [bits(f.x), bits(f.y), bits(tau), bits(diss), bits(min_power)],
                    [bits(rf.x), bits(rf.y), bits(rtau), bits(rdiss), bits(rmin)],
                    "{n_l} x {n_b}, case {case}: v_b {v_b:?}, omega {omega}, v_t {v_t}"
                );
                if case == 0 {
                    assert_eq!((f.x, f.y, tau, diss, min_power), (0.0, 0.0, 0.0, 0.0, f64::INFINITY));
                }
            }
        }
    }
}
