//! The summary as the text `ameoba run` prints.

use crate::measure::summary::Summary;

impl Summary {
    /// A short human-readable report.
    pub fn human(&self) -> String {
        use std::f64::consts::PI;
        use std::fmt::Write;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "scene   {} (robot {}, ground {})",
            self.scene, self.robot, self.ground_model
        );
        let _ = writeln!(
            o,
            "sim     {} steps of {} ms ({}) = {:.3} s{}",
            self.sim.steps,
            self.sim.dt_s * 1e3,
            self.sim.integrator,
            self.sim.duration_s,
            if self.sim.partial {
                " (PARTIAL: stopped on an error)"
            } else {
                ""
            }
        );
        match &self.turn {
            Some(t) => {
                let m = &t.metrics;
                let _ = writeln!(
                    o,
                    "window  {:.2}-{:.2} s, beta {:.4}pi, speed {:.3} m/s, yaw rate {:.4} rad/s",
                    m.window_s[0],
                    m.window_s[1],
                    m.beta_rad / PI,
                    m.speed_m_s,
                    m.omega_rad_s
                );
                match (m.radius_m, m.center_m, m.fit_residual_m) {
                    (Some(r), Some(c), Some(res)) => {
                        let _ = writeln!(
                            o,
                            "turn    radius {r:.4} m (kinematic r0 {}), centre ({:.3}, {:.3}) m, fit rms {:.2} mm, v/omega {:.4} m",
                            t.kinematic_r0_m.map_or("-".into(), |r0| format!("{r0:.4} m")),
                            c[0],
                            c[1],
                            res * 1e3,
                            m.radius_v_over_omega_m.unwrap_or(f64::NAN)
                        );
                    }
                    _ => {
                        let why = t.not_steady.clone().unwrap_or_else(|| "straight".into());
                        let _ = writeln!(
                            o,
                            "turn    no steady turn: {why}; no radius or r0 (heading change {:.3e} rad, fit rms {}, centre drift {})",
                            m.heading_change_rad,
                            m.fit_residual_m.map_or("-".into(), |r| format!("{:.2} mm", r * 1e3)),
                            m.center_drift_m.map_or("-".into(), |d| format!("{:.2} mm", d * 1e3))
                        );
                    }
                }
            }
            None => {
                let _ = writeln!(o, "turn    (too few samples in the fit window)");
            }
        }
        let e = &self.energy;
        let _ = writeln!(
            o,
            "energy  track {:.4} J + joints {:.4} J = dKE {:.4} J + dissipated {:.4} J (slip {:.4}, track resistance {:.4}, link {:.4})",
            e.track_work_j,
            e.joint_work_j,
            e.kinetic_delta_j,
            e.dissipated_j,
            e.slip_dissipated_j,
            e.track_resistance_j,
            e.link_resistance_j
        );
        let _ = writeln!(
            o,
            "        + joint constraints {:.3e} J + wall contacts {:.3e} J (normal {:.3e}, friction {:.3e}): rapier's impulses",
            e.joint_constraint_work_j,
            e.contact_normal_work_j + e.contact_friction_work_j,
            e.contact_normal_work_j,
            e.contact_friction_work_j
        );
        let _ = writeln!(
            o,
            "        identity residual {:.3e} (relative), {:.3e} J; {:.3e} without the constraint terms; \
             impulses booked vs momentum change: {:.2e} of {:.2e} N s",
            e.identity_residual,
            e.identity_residual_j,
            e.identity_residual_unbooked,
            e.max_impulse_mismatch_n_s,
            e.max_constraint_impulse_n_s
        );
        let g = &e.law;
        let _ = writeln!(
            o,
            "        measured where it acts: slip {:.4} + rolling {:.4} + lateral {:.4} + turning {:.4} + link {:.4} = {:.4} J \
             against the law's remainder {:.4} J; discretisation {:.3e} J",
            g.slip_j, g.rolling_j, g.lateral_j, g.turning_j, g.link_j, g.measured_j, g.remainder_j, g.discretisation_j
        );
        let _ = writeln!(o, "        ground law {}", g.verdict);
        if let Some(m) = &e.manoeuvre {
            let _ = writeln!(
                o,
                "        manoeuvre: transform {:.3} J (joints {:.3} J) + turn {:.3} J = {:.3} J in {:.2} s; motors drew {:.3} J over the run",
                m.transform_j, m.transform_joint_work_j, m.turn_j, m.total_j, m.time_s, e.electrical_j
            );
        }
        let f = &self.final_pose;
        let _ = writeln!(
            o,
            "final   x {:.4} m, y {:.4} m, heading {:.4} rad, beta {:.4}pi",
            f.x_m,
            f.y_m,
            f.heading_rad,
            f.beta_rad / PI
        );
        if let Some(c) = &self.min_clearance_m {
            let starts: Vec<&crate::sim::contact::ContactEvent> = self.contact_starts().collect();
            let _ = writeln!(
                o,
                "walls   min clearance {:.4} m (module1 {:.4}, module2 {:.4}, link {:.4}); {} contact{}",
                c.overall,
                c.module1,
                c.module2,
                c.link,
                starts.len(),
                if starts.len() == 1 { "" } else { "s" }
            );
            for e in starts.iter().take(5) {
                let _ = writeln!(o, "        t = {:.3} s: {}", e.time_s, e.describe());
            }
        }
        for x in &self.expectations {
            let _ = writeln!(o, "expect  {}: {}", x.describe(), if x.ok { "ok" } else { "FAILED" });
        }
        o
    }
}
