//! An independent steady-state solution of the rigid V (docs/MODEL.md sections 2 and 5),
//! to hold the simulation to.
//!
//! In a steady turn the robot is one rigid body turning at a constant yaw rate: in the
//! link frame every velocity is constant, and each body's centre accelerates only
//! centripetally, `a_i = omega z x v_i`. The unknowns are the link centre's velocity
//! `(u, w)` in the link frame and the yaw rate `omega`; the equations are the whole
//! robot's force balance (2) and its moment balance about the link centre (1):
//!
//! ```text
//! sum_i F_i(u, w, omega) - m_i a_i = 0,    sum_i C_i x (F_i - m_i a_i) + M_i = 0,
//! ```
//!
//! with `F_i`, `M_i` the ground's force and moment on body i (the joint torques are
//! internal and cancel; the joint actuators' integral term holds beta exactly, so the V
//! is rigid at the commanded beta). Newton's method with a central-difference Jacobian
//! and a backtracking line search solves them from the no-slip guess.
//!
//! The ground forces are written here again, in the link frame, from docs/MODEL.md: the same
//! discretised model the simulation uses (the `n_l x n_b` patch elements, the tanh and
//! `v_floor` regularisations, model B's lumped terms), but none of its code. Where the
//! two disagree by more than the step's integration error, one of them is wrong.
//!
//! Layer 11 (analysis): imports `data`, `model`, `run` and `measure` below it.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::Serialize;

use crate::data::ground::GroundParams;
use crate::data::plan::Command;
use crate::data::robot::Robot;
use crate::error::{Error, InputError};
use crate::model::Model;
use crate::spec::scene::GroundKind;

/// The steady state of a rigid V.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SteadyState {
    /// Link centre velocity along the link's x axis (J1 -> J2), link frame (m/s).
    pub u_m_s: f64,
    /// Link centre velocity along the link's y axis, link frame (m/s).
    pub w_m_s: f64,
    /// Yaw rate (rad/s; negative = clockwise).
    pub omega_rad_s: f64,
    /// Radius of the link centre's circle, `|v_3| / |omega|` (m); `None` when the robot
    /// does not turn.
    pub radius_m: Option<f64>,
    /// Speed of the link centre (m/s).
    pub speed_m_s: f64,
    /// Turn centre O in the link frame (m); `None` when the robot does not turn.
    pub center_link_m: Option<[f64; 2]>,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Largest residual at the solution: force (N) and moment (N m) balance.
    pub residual: f64,
}

/// Why the solver found no steady state.
#[derive(Debug, Clone, PartialEq)]
pub struct NoSolution {
    /// What went wrong.
    pub reason: String,
}

impl std::fmt::Display for NoSolution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.reason)
    }
}

/// `omega z x r`.
fn spin(omega: f64, r: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-omega * r.y, omega * r.x)
}

/// One body of the rigid V, in the link frame.
struct Part {
    centre: Vector2<f64>,
    heading: Vector2<f64>,
    mass_kg: f64,
    /// Belt speed (drive modules) or `None` (the link).
    belt_m_s: Option<f64>,
}

/// The steady-state problem: the V's parts and the ground.
struct Problem {
    parts: Vec<Part>,
    ground: GroundParams,
    /// Patch element offsets from a module centre, in its own frame (x along the track).
    patch: Vec<(f64, f64)>,
}

impl Problem {
    fn new(robot: &Robot, ground: &GroundParams, cmd: &Command) -> Self {
        let (s, c) = (0.5 * cmd.beta_rad).sin_cos();
        let a = 0.5 * robot.track_length_m + robot.pitch_length_m;
        let hd = 0.5 * robot.joint_spacing_m;
        let parts = vec![
            Part {
                centre: Vector2::new(-hd - a * s, -a * c),
                heading: Vector2::new(s, c),
                mass_kg: robot.drive_mass_kg,
                belt_m_s: Some(cmd.v1t_m_s),
            },
            Part {
                centre: Vector2::new(hd + a * s, -a * c),
                heading: Vector2::new(s, -c),
                mass_kg: robot.drive_mass_kg,
                belt_m_s: Some(cmd.v2t_m_s),
            },
            Part {
                centre: Vector2::zeros(),
                heading: Vector2::new(1.0, 0.0),
                mass_kg: robot.link_mass_kg,
                belt_m_s: None,
            },
        ];
        let (l, b) = (robot.track_length_m, robot.track_width_m);
        let (nl, nb) = (ground.n_l, ground.n_b);
        let mut patch = Vec::with_capacity(nl * nb);
        for i in 0..nl {
            let x = l * ((i as f64 + 0.5) / nl as f64 - 0.5);
            for j in 0..nb {
                patch.push((x, b * ((j as f64 + 0.5) / nb as f64 - 0.5)));
            }
        }
        Problem {
            parts,
            ground: ground.clone(),
            patch,
        }
    }

    /// Ground force (link frame) and moment about the part's own centre.
    fn ground_on(&self, part: &Part, v_link: Vector2<f64>, omega: f64) -> (Vector2<f64>, f64) {
        let g = &self.ground;
        let load = part.mass_kg * g.g_m_s2;
        let h = part.heading;
        let n = Vector2::new(-h.y, h.x);
        let v = v_link + spin(omega, part.centre);
        let sat = |x: f64| (x / g.v_eps_m_s).tanh();
        let Some(vt) = part.belt_m_s else {
            // Support wheels: lateral resistance only.
            return (-g.link_mu_y * load * sat(v.dot(&n)) * n, 0.0);
        };
        let v_ref = vt.abs().max(g.v_floor_m_s);
        let shear = |slip: Vector2<f64>, weight: f64| -> Vector2<f64> {
            let m = slip.norm();
            if m == 0.0 {
                Vector2::zeros()
            } else {
                -g.mu_d * weight * (1.0 - (-g.k * m / v_ref).exp()) * slip / m
            }
        };
        let rolling = -g.mu_x * load * sat(v.dot(&h)) * h;
        match g.kind {
            GroundKind::Patch => {
                let weight = load / self.patch.len() as f64;
                let mut f = rolling;
                let mut moment = 0.0;
                for &(x, y) in &self.patch {
                    let r = x * h + y * n;
                    let fe = shear(v + spin(omega, r) - vt * h, weight);
                    f += fe;
                    moment += r.perp(&fe);
                }
                (f, moment)
            }
            GroundKind::Lumped => {
                let traction = shear(v - vt * h, load);
                let lateral = -g.mu_y * load * sat(v.dot(&n)) * n;
                let weight = g.mu_r * load / self.patch.len() as f64;
                let eps2 = g.v_eps_m_s * g.v_eps_m_s;
                let mut moment = 0.0;
                for &(x, y) in &self.patch {
                    let r = x * h + y * n;
                    let ve = v + spin(omega, r);
                    moment += r.perp(&(-weight * ve / (ve.norm_squared() + eps2).sqrt()));
                }
                (traction + rolling + lateral, moment)
            }
        }
    }

    /// Force balance (N) and moment balance about the link centre (N m).
    fn residual(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let (v_link, omega) = (Vector2::new(x[0], x[1]), x[2]);
        let mut f = Vector2::zeros();
        let mut m = 0.0;
        for part in &self.parts {
            let (fg, mg) = self.ground_on(part, v_link, omega);
            let v = v_link + spin(omega, part.centre);
            let net = fg - part.mass_kg * spin(omega, v);
            f += net;
            m += part.centre.perp(&net) + mg;
        }
        Vector3::new(f.x, f.y, m)
    }

    /// The no-slip guess: least squares of `v_i = v_ti h_i` at both track centres.
    fn guess(&self) -> Vector3<f64> {
        let mut ata = Matrix3::zeros();
        let mut atb = Vector3::zeros();
        for part in self.parts.iter().filter(|p| p.belt_m_s.is_some()) {
            let target = part.belt_m_s.unwrap_or(0.0) * part.heading;
            // v = (u - omega c.y, w + omega c.x)
            let rows = [
                (Vector3::new(1.0, 0.0, -part.centre.y), target.x),
                (Vector3::new(0.0, 1.0, part.centre.x), target.y),
            ];
            for (row, rhs) in rows {
                ata += row * row.transpose();
                atb += row * rhs;
            }
        }
        ata.lu().solve(&atb).unwrap_or_else(Vector3::zeros)
    }
}

/// Solves the steady state of `robot` on `ground` holding the command `cmd`.
pub fn solve(robot: &Robot, ground: &GroundParams, cmd: &Command) -> Result<SteadyState, NoSolution> {
    let p = Problem::new(robot, ground, cmd);
    let norm = |r: &Vector3<f64>| r.amax();
    let mut x = p.guess();
    let mut r = p.residual(&x);
    let load = (2.0 * robot.drive_mass_kg + robot.link_mass_kg) * ground.g_m_s2;
    let tol = 1e-12 * load;
    let mut iterations = 0;
    while norm(&r) > tol {
        if iterations == 200 {
            return Err(NoSolution {
                reason: format!(
                    "Newton's method did not converge in 200 iterations (residual {:.3e})",
                    norm(&r)
                ),
            });
        }
        iterations += 1;
        let mut jac = Matrix3::zeros();
        for k in 0..3 {
            let h = 1e-7 * (1.0 + x[k].abs());
            let mut xp = x;
            let mut xm = x;
            xp[k] += h;
            xm[k] -= h;
            jac.set_column(k, &((p.residual(&xp) - p.residual(&xm)) / (2.0 * h)));
        }
        let Some(dx) = jac.lu().solve(&(-r)) else {
            return Err(NoSolution {
                reason: "singular Jacobian".into(),
            });
        };
        // Backtracking: halve the step until the residual falls.
        let mut t = 1.0;
        loop {
            let xn = x + t * dx;
            let rn = p.residual(&xn);
            if norm(&rn) < norm(&r) || t < 1e-6 {
                x = xn;
                r = rn;
                break;
            }
            t *= 0.5;
        }
        if t < 1e-6 && norm(&r) > 1e3 * tol {
            return Err(NoSolution {
                reason: format!("the line search stalled (residual {:.3e})", norm(&r)),
            });
        }
        if t < 1e-6 {
            break;
        }
    }
    let (u, w, omega) = (x[0], x[1], x[2]);
    let speed = u.hypot(w);
    let turning = omega.abs() > 1e-9 * (1.0 + speed);
    Ok(SteadyState {
        u_m_s: u,
        w_m_s: w,
        omega_rad_s: omega,
        radius_m: turning.then(|| speed / omega.abs()),
        speed_m_s: speed,
        // O = C3 + (z x v) / omega.
        center_link_m: turning.then(|| [-w / omega, u / omega]),
        iterations,
        residual: norm(&r),
    })
}

/// The command a model holds over its whole fit window, when it holds one: constant
/// inputs, or a schedule whose inputs do not change between the window's start and end.
pub fn steady_command(model: &Model) -> Result<Command, InputError> {
    model
        .control
        .constant_over(model.fit_from_s, model.fit_to_s)
        .ok_or_else(|| InputError::Cli {
            flag: "SCENE".into(),
            message: format!(
                "`{}`: the commands are not constant over the fit window [{}, {}] s; a steady state needs \
                 `control.type = \"constant\"` or a schedule that holds its inputs over the window",
                model.source_path.display(),
                model.fit_from_s,
                model.fit_to_s
            ),
        })
}

/// One point compared: the solver's steady state beside the simulation's fit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// Command held.
    pub beta_rad: f64,
    /// Track 1 belt speed (m/s).
    pub v1t_m_s: f64,
    /// Track 2 belt speed (m/s).
    pub v2t_m_s: f64,
    /// The solver's answer.
    pub solver: SteadyState,
    /// Simulated radius of the link centre's circle over the fit window (m).
    pub sim_radius_m: Option<f64>,
    /// Simulated yaw rate over the fit window (rad/s).
    pub sim_omega_rad_s: f64,
    /// Simulated mean speed of the link centre (m/s).
    pub sim_speed_m_s: f64,
    /// `sim / solver - 1` of the radius.
    pub radius_rel: Option<f64>,
    /// `sim / solver - 1` of the yaw rate.
    pub omega_rel: f64,
    /// The kinematic radius r0(beta) (m).
    pub kinematic_r0_m: f64,
}

/// Runs `model` and solves its steady state: the two side by side.
pub fn compare(model: &Model) -> Result<Comparison, Error> {
    let cmd = steady_command(model)?;
    let solver = solve(&model.robot, &model.ground, &cmd).map_err(|e| InputError::Cli {
        flag: "SCENE".into(),
        message: format!("`{}`: no steady state: {e}", model.source_path.display()),
    })?;
    let outcome = crate::run::run_model(model.clone());
    if let Some(e) = outcome.fault {
        return Err(e.into());
    }
    let metrics = crate::measure::fit::turn_metrics(&outcome.run.samples, model.fit_from_s, model.fit_to_s);
    let (sim_r, sim_w, sim_v) =
        metrics.map_or((None, f64::NAN, f64::NAN), |m| (m.radius_m, m.omega_rad_s, m.speed_m_s));
    Ok(Comparison {
        beta_rad: cmd.beta_rad,
        v1t_m_s: cmd.v1t_m_s,
        v2t_m_s: cmd.v2t_m_s,
        radius_rel: match (sim_r, solver.radius_m) {
            (Some(a), Some(b)) => Some(a / b - 1.0),
            _ => None,
        },
        omega_rel: sim_w / solver.omega_rad_s - 1.0,
        sim_radius_m: sim_r,
        sim_omega_rad_s: sim_w,
        sim_speed_m_s: sim_v,
        kinematic_r0_m: model.robot.kinematic_radius_m(cmd.beta_rad),
        solver,
    })
}

/// The comparison as text lines.
pub fn text(c: &Comparison) -> String {
    let opt = |v: Option<f64>, p: usize| v.map_or("-".to_owned(), |v| format!("{v:.p$}"));
    let rel = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:+.2e}"));
    format!(
        "command: beta = {:.4}pi, v1t = {} m/s, v2t = {} m/s (r0 = {} m)\n\
         {:<12} {:>12} {:>14} {:>12}\n\
         {:<12} {:>12} {:>14.6} {:>12.6}\n\
         {:<12} {:>12} {:>14.6} {:>12.6}\n\
         {:<12} {:>12} {:>14} {:>12}\n\
         solver: {} Newton iterations, residual {:.1e}; link-frame velocity u = {:.6} m/s, w = {:.6} m/s\n",
        c.beta_rad / PI,
        c.v1t_m_s,
        c.v2t_m_s,
        opt(Some(c.kinematic_r0_m).filter(|r| r.is_finite()), 4),
        "",
        "radius (m)",
        "yaw (rad/s)",
        "speed (m/s)",
        "solver",
        opt(c.solver.radius_m, 6),
        c.solver.omega_rad_s,
        c.solver.speed_m_s,
        "simulation",
        opt(c.sim_radius_m, 6),
        c.sim_omega_rad_s,
        c.sim_speed_m_s,
        "sim/solver-1",
        rel(c.radius_rel),
        rel(Some(c.omega_rel)),
        rel(Some(c.sim_speed_m_s / c.solver.speed_m_s - 1.0)),
        c.solver.iterations,
        c.solver.residual,
        c.solver.u_m_s,
        c.solver.w_m_s,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::scenes::robot_of;

    #[test]
    fn straight_line_speed_is_the_analytic_slip() {
        // beta = pi, equal belts: no turn, each track's traction balances its rolling
        // resistance, mu_d (1 - exp(-k s / v_t)) = mu_x tanh(v / v_eps), with the slip
        // s = v_t - v the same at every element: solved here by bisection.
        let robot = robot_of(&crate::spec::scene::RobotSpec::preset("prototype"), &[]).unwrap();
        for kind in [GroundKind::Patch, GroundKind::Lumped] {
            let g = GroundParams {
                kind,
                ..GroundParams::default()
            };
            let vt = 0.8;
            let s = solve(
                &robot,
                &g,
                &Command {
                    beta_rad: PI,
                    v1t_m_s: vt,
                    v2t_m_s: vt,
                },
            )
            .unwrap();
            let f = |v: f64| g.mu_d * (1.0 - (-g.k * (vt - v) / vt).exp()) - g.mu_x * (v / g.v_eps_m_s).tanh();
            let (mut lo, mut hi) = (0.0, vt);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if f(mid) > 0.0 { lo = mid } else { hi = mid }
            }
            assert!((s.u_m_s - lo).abs() < 1e-12, "{kind:?}: {} vs {lo}", s.u_m_s);
            assert!(s.w_m_s.abs() < 1e-12 && s.omega_rad_s.abs() < 1e-12, "{s:?}");
            assert_eq!(s.radius_m, None);
        }
    }

    #[test]
    fn the_mirror_v_turns_the_other_way_on_the_same_circle() {
        let robot = robot_of(&crate::spec::scene::RobotSpec::preset("paper-sim"), &[]).unwrap();
        for kind in [GroundKind::Patch, GroundKind::Lumped] {
            let g = GroundParams {
                kind,
                ..GroundParams::default()
            };
            for beta in [0.3, 1.2, 2.5] {
                let a = solve(
                    &robot,
                    &g,
                    &Command {
                        beta_rad: beta,
                        v1t_m_s: 1.0,
                        v2t_m_s: 0.6,
                    },
                )
                .unwrap();
                // The mirror V reflects each module across the link's axis (docs/MODEL.md section 2).
                let b = solve(
                    &robot,
                    &g,
                    &Command {
                        beta_rad: 2.0 * PI - beta,
                        v1t_m_s: 1.0,
                        v2t_m_s: 0.6,
                    },
                )
                .unwrap();
                let (ra, rb) = (a.radius_m.unwrap(), b.radius_m.unwrap());
                assert!((ra - rb).abs() < 1e-9 * ra, "{kind:?} {beta}: {ra} vs {rb}");
                assert!((a.omega_rad_s + b.omega_rad_s).abs() < 1e-9, "{a:?} {b:?}");
                assert!(a.omega_rad_s < 0.0, "a V with beta < pi turns clockwise");
            }
        }
    }

    #[test]
    fn in_the_steady_state_the_ground_does_no_net_work() {
        // Kinetic energy is constant and ideal joints do no work, so the ground's power on
        // the three bodies sums to zero: the belts' input is all dissipated.
        let robot = robot_of(&crate::spec::scene::RobotSpec::preset("paper-sim"), &[]).unwrap();
        for kind in [GroundKind::Patch, GroundKind::Lumped] {
            let g = GroundParams {
                kind,
                ..GroundParams::default()
            };
            let cmd = Command {
                beta_rad: 2.0 * PI / 3.0,
                v1t_m_s: 1.0,
                v2t_m_s: 0.4,
            };
            let s = solve(&robot, &g, &cmd).unwrap();
            let p = Problem::new(&robot, &g, &cmd);
            let v_link = Vector2::new(s.u_m_s, s.w_m_s);
            let (mut net, mut gross) = (0.0, 0.0);
            for part in &p.parts {
                let (f, m) = p.ground_on(part, v_link, s.omega_rad_s);
                let v = v_link + spin(s.omega_rad_s, part.centre);
                net += f.dot(&v) + m * s.omega_rad_s;
                gross += f.dot(&v).abs() + (m * s.omega_rad_s).abs();
            }
            assert!(net.abs() < 1e-9 * gross, "{kind:?}: {net} W net of {gross} W");
        }
    }
}
