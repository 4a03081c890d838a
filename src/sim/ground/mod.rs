//! Track-ground forces (docs/MODEL.md section 5), evaluated every step before the rapier step.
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
//!
//! Here: the wrenches ([`Wrench`], and [`LinearWrench`] with its Jacobian for the implicit
//! integrator), the [`GroundModel`] trait and what both models share (the link's
//! resistance, the patch grid, `tanh` and `exp` helpers); each model in its own file
//! (`patch.rs`, `lumped.rs`).

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::data::state::BodyState;

mod lumped;
mod patch;

pub use lumped::LumpedModel;
pub use patch::PatchModel;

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
    /// The law's dissipation measured term by term where it was evaluated.
    pub law: Dissipation,
}

/// What a ground law dissipates, measured where it acts (docs/MODEL.md section 8.2): each
/// patch element's force magnitude times its own slip speed, `|F_e| |s_e|` (model B: the
/// traction `|Q|` times the mean slip speed), and each resistance term's magnitude times its
/// own velocity (`|R_x| |v_x|`, `|R_y| |v_y|`, `|M_g| |omega|`), at the velocity the law was
/// evaluated at. Beside them, the smallest signed power `-F . s` of any one element or term.
///
/// A law whose every force opposes its own slip has every signed power >= 0, and its
/// measured total equals the remainder `v_t F_long - (F . v + tau omega)` of its wrench at
/// the same velocity; a force turned from the slip direction makes the two differ, a
/// resistance with the wrong sign makes a signed power negative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dissipation {
    /// Belt-ground slip: `sum_e |F_e| |s_e|` (W).
    pub slip_w: f64,
    /// Longitudinal rolling resistance `|R_x| |v_x|` (W).
    pub rolling_w: f64,
    /// Lateral resistance `|R_y| |v_y|` (W): model B's tracks, and the link.
    pub lateral_w: f64,
    /// Turning resistance moment `|M_g| |omega|` (W): model B.
    pub turning_w: f64,
    /// Smallest signed power `-F . s` of one element or term (W); `+inf` with no term.
    pub min_power_w: f64,
    /// The element or term that had it: `slip`, `rolling`, `lateral` or `turning`.
    pub min_term: &'static str,
}

impl Default for Dissipation {
    fn default() -> Self {
        Self {
            slip_w: 0.0,
            rolling_w: 0.0,
            lateral_w: 0.0,
            turning_w: 0.0,
            min_power_w: f64::INFINITY,
            min_term: "",
        }
    }
}

impl Dissipation {
    /// Slip plus every resistance term (W).
    pub fn total_w(&self) -> f64 {
        self.slip_w + self.resistance_w()
    }

    /// The resistance terms (W).
    pub fn resistance_w(&self) -> f64 {
        self.rolling_w + self.lateral_w + self.turning_w
    }

    /// Books the signed power `p` of the term `name`, if it is the smallest so far.
    pub fn note(&mut self, name: &'static str, power_w: f64) {
        if power_w < self.min_power_w {
            self.min_power_w = power_w;
            self.min_term = name;
        }
    }

    /// A resistance force `f` against velocity `v` along one direction: books `|f| |v|`
    /// under `name` and its signed power `-f v`.
    pub fn resistance(&mut self, name: &'static str, f: f64, v: f64) {
        let m = f.abs() * v.abs();
        match name {
            "rolling" => self.rolling_w += m,
            "lateral" => self.lateral_w += m,
            _ => self.turning_w += m,
        }
        self.note(name, -f * v);
    }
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

    /// The remainder: slip and resistance power this (constant) wrench dissipates if the
    /// body moves with velocity `vel`, `omega`: the track power minus the power delivered
    /// to the body, `(slip_w, resistance_w)`. The energy ledger books these; they close
    /// the identity whatever the law (docs/MODEL.md section 8.2).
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
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinearWrench {
    /// Traction (belt-ground shear), body frame.
    pub traction: Vector3<f64>,
    /// Resistances, body frame.
    pub resistance: Vector3<f64>,
    /// `d traction / d u`.
    pub d_traction: Matrix3<f64>,
    /// `d resistance / d u`.
    pub d_resistance: Matrix3<f64>,
    /// The law's dissipation measured term by term at `u` (the velocity it is linearised at).
    pub law: Dissipation,
}

impl LinearWrench {
    /// The remainder at the body-frame velocity `u` this was evaluated at, for belt speed
    /// `v_t`: `(v_t f_x - traction . u, -resistance . u)` (W), as
    /// [`Wrench::dissipation_at`].
    pub fn remainder_at(&self, u: Vector3<f64>, v_t_m_s: f64) -> (f64, f64) {
        (
            v_t_m_s * self.traction.x - self.traction.dot(&u),
            -self.resistance.dot(&u),
        )
    }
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
    w.law.resistance("lateral", f, u.y);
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
    let mut law = Dissipation::default();
    law.resistance("lateral", f, v_lat);
    Wrench {
        resistance_n: f * n,
        law,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::ground::GroundParams;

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
