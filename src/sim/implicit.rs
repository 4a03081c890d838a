//! The implicit integrator (`sim.integrator = "implicit"`): linearised backward Euler on
//! the stiff forces, solved with the joints' coupling, handed to rapier as the step's
//! forces.
//!
//! rapier's step is semi-implicit Euler: `v+ = v + dt M^-1 (F + constraint impulses)`,
//! then `x+ = x + dt v+`. The explicit integrator holds `F = F(v)` over the step; the
//! ground's slip stiffness, its tanh regularisations and the joint actuators' PD gains
//! make that unstable above a few milliseconds (the compile step's `dt_limits`). Here
//! each step instead hands rapier the force the bodies will feel at the end of the step,
//! to first order:
//!
//! - **Ground.** Each body's ground wrench is a function of its body-frame velocity
//!   `u = (R^T v, omega)`. The force is `R(theta) [f(u_b) + K (u_a - u_b)]`, with `K` the
//!   model's analytic 3 x 3 Jacobian (`GroundModel::track_linear`). Velocities live at
//!   half steps in rapier's scheme (`v` is the velocity over the last step, `v+` over the
//!   next), so the body-frame velocity before the step is `u_b = R(theta - dt omega / 2)^T
//!   v` and after it `u_a = R(theta + dt omega+ / 2)^T v+`, the latter linearised in
//!   `omega+ - omega`. In a steady turn `u_a = u_b`, and the force is the one at
//!   `theta`, midway between the two velocities it turns into each other: the steady
//!   turn is second order in `dt`; transients are first order (backward Euler) and
//!   L-stable in the stiff terms.
//! - **Joint actuators.** The PID's spring and damper act at the end of the step:
//!   `tau = kp (target - q - dt qdot+) + ki I - kd qdot+`, i.e. `tau0 - (kp dt + kd)
//!   (qdot+ - qdot)`, torque-limited (a saturated actuator is a constant torque; the
//!   solve is repeated if the limit is crossed). Our own solve, not rapier's motor: the
//!   PID and its anti-windup stay those of the explicit integrator, the torque is a
//!   number we book exactly (`tau` times the trapezoid joint rate, as before), and the
//!   actuator and ground stiffness are solved in one system (a module's yaw feels both).
//! - **Joint coupling.** The velocity update is solved in the joints' reduced
//!   coordinates `q = (v_link, omega_link, omega_1, omega_2)`: `dv = T dq + g`, where `T`
//!   maps `q` to the bodies' velocities at the start poses and `g` is what rapier's
//!   biased joint solve adds beyond range(T) (the joint's gap over dt and the anchors'
//!   relative velocity at the start poses, which a turn's rotating lever arms create):
//!   `T^T (M - dt J) T dq = T^T (dt F0 - (M - dt J) g)`, 5 x 5. So a module's ground force
//!   responds to the velocity change its joint lets it have. rapier then solves the
//!   joints as always; with 4 PGS iterations (the implicit default) its solve converges
//!   and the bodies' velocity change is `dv` to round-off. The one force not in the solve
//!   is a wall contact: its impulse changes the velocities after the ground force was
//!   fixed.
//!
//!   What the coupling is worth, on the prototype's spin in place at 5 ms (yaw rate
//!   against the explicit 0.25 ms, 4-substep reference, -2.9738 rad/s; measured while
//!   this was built): each body alone (block-diagonal `M - dt J`) -2.9379 (1.2% off);
//!   coupled without `g` the run settles in another state (0.981 m/s against 0.918);
//!   coupled with `g` but rapier's joints at 1 PGS iteration -2.9643; as built -2.9731
//!   (2.4e-4), and -2.9725 at 10 ms.
//! - **rapier's unbiased pass is off** (`num_internal_stabilization_iterations = 0`):
//!   rapier integrates positions with the biased velocity and then, by default, solves
//!   again without bias, so the velocity it keeps is not the one that moved the bodies.
//!   Kept, that pass cost the spin 0.6% of its yaw rate at 5 ms; off, the stored velocity
//!   is the one the solve predicted, and the ledger's trapezoid is exact for it.
//! - **Energy ledger.** The wrench booked is the one applied (`f0 + J dv`), traction and
//!   resistance apart; its remainder at the start velocity and at the end velocity
//!   (`Wrench::dissipation_at`) make the ledger's trapezoid the applied force's work, so
//!   track work minus slip and resistance is the kinetic energy change to round-off. The
//!   law's own dissipation is measured element by element where it was linearised, at
//!   `u_b` (`LinearWrench::law`), beside the remainder of the law's wrench there.

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};

use crate::data::state::BodyState;
use crate::sim::ground::{LinearWrench, Wrench};

/// The joint actuator of one joint, linearised: `tau = tau0 - c (qdot+ - qdot)`,
/// limited to `|tau| <= max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuator {
    /// Torque at the start-of-step rate, with the spring at the end of the step (N m).
    pub tau0_nm: f64,
    /// `kp dt + kd` (N m s / rad).
    pub c_nm_s_rad: f64,
    /// Torque limit (N m).
    pub max_nm: f64,
}

/// The joints: joint `i` joins module `i` at `module_m[i]` (x in its frame) to the link
/// at `link_m[i]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joints {
    /// Anchor x on the link (m).
    pub link_m: [f64; 2],
    /// Anchor x on the module (m).
    pub module_m: [f64; 2],
}

/// What the solve hands to rapier and the ledger.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Applied {
    /// Ground wrenches applied (world frame, module 1, module 2, link).
    pub wrenches: [Wrench; 3],
    /// Joint actuator torques applied (N m).
    pub tau_nm: [f64; 2],
    /// Velocity change the solve predicts, `(v_x, v_y, omega)` per body (world).
    pub dv: [Vector3<f64>; 3],
}

fn rot(a: f64) -> nalgebra::Matrix2<f64> {
    let (s, c) = a.sin_cos();
    nalgebra::Matrix2::new(c, -s, s, c)
}

/// The body-frame velocity a body had over the last step: its world velocity seen from
/// the heading half a step back (`theta - dt omega / 2`).
pub fn velocity_before(b: &BodyState, dt_s: f64) -> Vector3<f64> {
    let v = rot(b.angle_rad - 0.5 * dt_s * b.omega_rad_s).transpose() * b.vel;
    Vector3::new(v.x, v.y, b.omega_rad_s)
}

/// One body's ground force as an affine function of its world velocity change `dv`:
/// `f0 + j dv` (world generalised force), for one part (traction or resistance) of the
/// linearised wrench `(f, k)` evaluated at `velocity_before`.
struct Affine {
    f0: Vector3<f64>,
    j: Matrix3<f64>,
}

/// The linear map from a body's world velocity change to its body-frame velocity after
/// the step minus before (`u_a - u_b = c + l dv`), see the module docs.
fn body_map(b: &BodyState, dt_s: f64) -> (Vector3<f64>, Matrix3<f64>) {
    let ra_t = rot(b.angle_rad + 0.5 * dt_s * b.omega_rad_s).transpose();
    let rb_t = rot(b.angle_rad - 0.5 * dt_s * b.omega_rad_s).transpose();
    let ua = ra_t * b.vel;
    let ub = rb_t * b.vel;
    // d(R(a)^T v)/da = (u_y, -u_x); a moves by dt domega / 2.
    let d_omega = 0.5 * dt_s * Vector2::new(ua.y, -ua.x);
    let c = Vector3::new(ua.x - ub.x, ua.y - ub.y, 0.0);
    let l = Matrix3::new(
        ra_t[(0, 0)],
        ra_t[(0, 1)],
        d_omega.x,
        ra_t[(1, 0)],
        ra_t[(1, 1)],
        d_omega.y,
        0.0,
        0.0,
        1.0,
    );
    (c, l)
}

/// `f` (body frame) in the world frame of a body whose heading rotation is `r`.
fn to_world(r: &nalgebra::Matrix2<f64>, f: Vector3<f64>) -> Vector3<f64> {
    let xy = r * Vector2::new(f.x, f.y);
    Vector3::new(xy.x, xy.y, f.z)
}

fn affine(r: &nalgebra::Matrix2<f64>, map: &(Vector3<f64>, Matrix3<f64>), f: Vector3<f64>, k: &Matrix3<f64>) -> Affine {
    let (c, l) = map;
    let p = Matrix3::new(r[(0, 0)], r[(0, 1)], 0.0, r[(1, 0)], r[(1, 1)], 0.0, 0.0, 0.0, 1.0);
    Affine {
        f0: to_world(r, f + k * c),
        j: p * k * l,
    }
}

/// Solves one step: the ground wrenches `lin` (each evaluated at its body's
/// [`velocity_before`]) and the actuators, for bodies `pre` (module 1, module 2, link)
/// of `(mass, inertia)` `masses`, belt speeds `v_t` (the link's is unused).
pub fn solve(
    pre: &[BodyState; 3],
    masses: &[(f64, f64); 3],
    dt_s: f64,
    lin: &[LinearWrench; 3],
    v_t_m_s: [f64; 2],
    actuators: &[Actuator; 2],
    joints: &Joints,
) -> Applied {
    let maps: [_; 3] = std::array::from_fn(|i| body_map(&pre[i], dt_s));
    let rn: [nalgebra::Matrix2<f64>; 3] = std::array::from_fn(|i| rot(pre[i].angle_rad));
    let parts: [[Affine; 2]; 3] = std::array::from_fn(|i| {
        [
            affine(&rn[i], &maps[i], lin[i].traction, &lin[i].d_traction),
            affine(&rn[i], &maps[i], lin[i].resistance, &lin[i].d_resistance),
        ]
    });

    // Reduced coordinates q = (v_link x, v_link y, omega_link, omega_1, omega_2): module
    // i's velocity is v_link + omega_link perp(r_link_i) - omega_i perp(r_module_i).
    // Per body, its 3 x 5 block of T and its part of g.
    let mut tb = [SMatrix::<f64, 3, 5>::zeros(); 3];
    let mut gb = [Vector3::zeros(); 3];
    for k in 0..3 {
        tb[2][(k, k)] = 1.0;
    }
    for i in 0..2 {
        let r_link = rn[2] * Vector2::new(joints.link_m[i], 0.0);
        let r_mod = rn[i] * Vector2::new(joints.module_m[i], 0.0);
        tb[i][(0, 0)] = 1.0;
        tb[i][(1, 1)] = 1.0;
        tb[i][(0, 2)] = -r_link.y;
        tb[i][(1, 2)] = r_link.x;
        tb[i][(0, 3 + i)] = r_mod.y;
        tb[i][(1, 3 + i)] = -r_mod.x;
        tb[i][(2, 3 + i)] = 1.0;
        // rapier's biased solve (converged: see `pgs_iterations` in world.rs) makes the
        // anchors' relative velocity after the step close the joint's present gap in one
        // step. What that asks beyond range(T), the gap over dt and the anchors' relative
        // velocity at the start poses (the turn's rotating lever arms), is a particular
        // solution `g` put on the module: dv = T dq + g.
        let p = |b: &BodyState, r: Vector2<f64>| b.vel + b.omega_rad_s * Vector2::new(-r.y, r.x);
        let gap = (pre[2].pos + r_link) - (pre[i].pos + r_mod);
        let c = p(&pre[2], r_link) - p(&pre[i], r_mod) + gap / dt_s;
        gb[i].x = c.x;
        gb[i].y = c.y;
    }
    // Per body: B = M - dt J, its force f0 and its particular velocity change g; the
    // reduced system sums T_i^T B_i T_i (block by block: the bodies couple only through
    // T and the actuators).
    let mut reduced0 = SMatrix::<f64, 5, 5>::zeros();
    let mut rhs0 = SVector::<f64, 5>::zeros();
    for i in 0..3 {
        let (m, inertia) = masses[i];
        let mut b = Matrix3::from_diagonal(&Vector3::new(m, m, inertia));
        let mut f = Vector3::zeros();
        for part in &parts[i] {
            b -= dt_s * part.j;
            f += part.f0;
        }
        let tt = tb[i].transpose();
        let bt = b * tb[i];
        reduced0 += tt * bt;
        rhs0 += tt * (dt_s * f - b * gb[i]);
    }

    // Actuators: free until a solve drives one past its limit, then a constant torque. In
    // reduced coordinates the link's and module i's yaw rates are q[2] and q[3 + i], and g
    // has no yaw part, so an actuator adds c (e_{3+i} - e_2)(e_{3+i} - e_2)^T and its
    // torque +-tau to rows 3 + i and 2.
    let mut saturated = actuators.map(|a| a.tau0_nm.abs() >= a.max_nm);
    let mut dq = SVector::<f64, 5>::zeros();
    let mut tau = [0.0; 2];
    for _ in 0..3 {
        let mut a = reduced0;
        let mut rhs = rhs0;
        for (i, act) in actuators.iter().enumerate() {
            let (wi, wl) = (3 + i, 2);
            let t0 = if saturated[i] {
                act.tau0_nm.clamp(-act.max_nm, act.max_nm)
            } else {
                // tau = tau0 - c (domega_i - domega_link), on module i; -tau on the link.
                let c = dt_s * act.c_nm_s_rad;
                a[(wi, wi)] += c;
                a[(wi, wl)] -= c;
                a[(wl, wi)] -= c;
                a[(wl, wl)] += c;
                act.tau0_nm
            };
            rhs[wi] += dt_s * t0;
            rhs[wl] -= dt_s * t0;
        }
        dq = a.lu().solve(&rhs).unwrap_or_else(SVector::zeros);
        let mut crossed = false;
        for (i, act) in actuators.iter().enumerate() {
            tau[i] = if saturated[i] {
                act.tau0_nm.clamp(-act.max_nm, act.max_nm)
            } else {
                act.tau0_nm - act.c_nm_s_rad * (dq[3 + i] - dq[2])
            };
            if !saturated[i] && tau[i].abs() > act.max_nm {
                saturated[i] = true;
                crossed = true;
            }
        }
        if !crossed {
            break;
        }
    }
    let dv: [Vector3<f64>; 3] = std::array::from_fn(|i| tb[i] * dq + gb[i]);
    let tau = std::array::from_fn(|i| {
        let a = &actuators[i];
        tau[i].clamp(-a.max_nm, a.max_nm)
    });

    let wrenches = std::array::from_fn(|i| {
        let tr = parts[i][0].f0 + parts[i][0].j * dv[i];
        let res = parts[i][1].f0 + parts[i][1].j * dv[i];
        let h = Vector2::new(rn[i][(0, 0)], rn[i][(1, 0)]);
        let v_t = if i < 2 { v_t_m_s[i] } else { 0.0 };
        Wrench {
            traction_n: Vector2::new(tr.x, tr.y),
            traction_torque_nm: tr.z,
            resistance_n: Vector2::new(res.x, res.y),
            resistance_torque_nm: res.z,
            f_long_n: tr.x * h.x + tr.y * h.y,
            v_t_m_s: v_t,
            law: lin[i].law,
        }
    });
    Applied {
        wrenches,
        tau_nm: tau,
        dv,
    }
}
