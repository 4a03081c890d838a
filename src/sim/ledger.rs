//! The energy ledger (docs/MODEL.md section 8): work booked every step from the forces
//! actually applied, against the kinetic energy, so that the identity's residual shows
//! what is not accounted for.

/// The ground law's dissipation measured term by term, each step where the law was
/// evaluated ([`crate::sim::ground::Dissipation`], docs/MODEL.md section 8.2), all in
/// joules, beside the remainder of the law's wrench at the same velocity.
///
/// For a law whose forces oppose their slips the measured total equals that remainder to
/// round-off, and no element or term ever has a negative power. The ledger's own
/// dissipation (the trapezoid of the applied wrench's remainder between the step's start
/// and end velocities) differs from the remainder here by the step's discretisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawLedger {
    /// Belt-ground slip of both tracks: `|F_e| |s_e|` per patch element (model B: `|Q| |s|`).
    pub slip_j: f64,
    /// Rolling resistance of both tracks, `|R_x| |v_x|`.
    pub rolling_j: f64,
    /// Lateral resistance of both tracks, `|R_y| |v_y|` (model B).
    pub lateral_j: f64,
    /// Turning resistance moment of both tracks, `|M_g| |omega|` (model B).
    pub turning_j: f64,
    /// Lateral resistance of the link, `|R_y| |v_y|`.
    pub link_j: f64,
    /// The remainder `v_t F_long - (F . v + tau omega)` of the law's wrench, at the same
    /// velocities, all three bodies.
    pub remainder_j: f64,
    /// Smallest signed power `-F . s` of one element or term over the run (W).
    pub min_power_w: f64,
    /// Its term (`slip`, `rolling`, `lateral`, `turning`), body and time.
    pub min_term: &'static str,
    /// Body of the smallest power (`module1`, `module2`, `link`).
    pub min_body: &'static str,
    /// Time of the smallest power (s).
    pub min_time_s: f64,
}

impl Default for LawLedger {
    fn default() -> Self {
        Self {
            slip_j: 0.0,
            rolling_j: 0.0,
            lateral_j: 0.0,
            turning_j: 0.0,
            link_j: 0.0,
            remainder_j: 0.0,
            min_power_w: f64::INFINITY,
            min_term: "",
            min_body: "",
            min_time_s: f64::NAN,
        }
    }
}

impl LawLedger {
    /// Books one body's step: its measured dissipation `d` and its remainder (W) over `dt`.
    pub fn add(&mut self, body: usize, d: &crate::sim::ground::Dissipation, remainder_w: f64, dt_s: f64, time_s: f64) {
        if body < 2 {
            self.slip_j += d.slip_w * dt_s;
            self.rolling_j += d.rolling_w * dt_s;
            self.lateral_j += d.lateral_w * dt_s;
            self.turning_j += d.turning_w * dt_s;
        } else {
            self.link_j += d.total_w() * dt_s;
        }
        self.remainder_j += remainder_w * dt_s;
        if d.min_power_w < self.min_power_w {
            self.min_power_w = d.min_power_w;
            self.min_term = d.min_term;
            self.min_body = ["module1", "module2", "link"][body.min(2)];
            self.min_time_s = time_s;
        }
    }

    /// The measured total (J).
    pub fn measured_j(&self) -> f64 {
        self.slip_j + self.rolling_j + self.lateral_j + self.turning_j + self.link_j
    }

    /// `|measured - remainder| / remainder`: round-off for a law whose forces oppose their
    /// slips; `0` when nothing was dissipated.
    pub fn relative_gap(&self) -> f64 {
        let gap = (self.measured_j() - self.remainder_j).abs();
        if self.remainder_j.abs() > 0.0 {
            gap / self.remainder_j.abs()
        } else {
            gap
        }
    }

    fn since(&self, earlier: &LawLedger) -> LawLedger {
        LawLedger {
            slip_j: self.slip_j - earlier.slip_j,
            rolling_j: self.rolling_j - earlier.rolling_j,
            lateral_j: self.lateral_j - earlier.lateral_j,
            turning_j: self.turning_j - earlier.turning_j,
            link_j: self.link_j - earlier.link_j,
            remainder_j: self.remainder_j - earlier.remainder_j,
            ..*self
        }
    }
}

/// Running totals of the energy ledger (docs/MODEL.md section 8), all in joules.
///
/// Identity: `track + joint + constraint + contact = (kinetic_now - kinetic_start) + slip +
/// resistance + link`. Each power term is integrated with the trapezoid rule between the
/// velocities before and after the step, for the (constant) forces of the step; so are
/// the impulses rapier's solver applied (joint constraints and wall contacts, read back by
/// [`crate::sim::constraint`]), for which the trapezoid is exact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ledger {
    /// Track motor work `integral v_t F_long dt`, per track.
    pub track_work_j: [f64; 2],
    /// Joint actuator work `integral tau q_dot dt`, per joint.
    pub joint_work_j: [f64; 2],
    /// Belt-ground slip dissipation (patch shear, or traction slip in model B).
    pub slip_j: f64,
    /// Track resistances: rolling (and lateral and turning moment in model B).
    pub track_resistance_j: f64,
    /// Link module lateral resistance.
    pub link_resistance_j: f64,
    /// Kinetic energy at the start.
    pub kinetic_start_j: f64,
    /// Kinetic energy now.
    pub kinetic_j: f64,
    /// Positive part of each motor's mechanical work (tracks 1, 2, joints 1, 2): what a
    /// motor without regeneration draws.
    pub motor_positive_work_j: [f64; 4],
    /// Internal drive losses of eq. 28, `integral tau_ci |sigma| dt` over both tracks.
    pub internal_loss_j: f64,
    /// Work of rapier's joint constraint impulses, per joint. Ideal joints do no work:
    /// this is the solver's position correction (and, with several substeps, only the
    /// last substep's impulse is booked).
    pub joint_constraint_work_j: [f64; 2],
    /// Work of the wall contacts' normal impulses.
    pub contact_normal_work_j: f64,
    /// Work of the wall contacts' friction impulses.
    pub contact_friction_work_j: f64,
    /// Largest difference over the run, over bodies and steps, between the impulse a
    /// body's momentum change implies (`m dv - F dt`, `I domega - tau dt`) and the
    /// constraint and contact impulses booked (N s; angular parts over the arm length).
    pub max_impulse_mismatch_n_s: f64,
    /// Largest implied constraint impulse on a body in one step (N s, same measure).
    pub max_constraint_impulse_n_s: f64,
    /// The ground law's dissipation measured where it acts, beside its remainder.
    pub law: LawLedger,
}

impl Ledger {
    /// Energy drawn by the motors (J): positive mechanical work plus internal losses,
    /// over the drive efficiency eta (eq. 25, no regeneration).
    pub fn electrical_j(&self, efficiency: f64) -> f64 {
        (self.motor_positive_work_j.iter().sum::<f64>() + self.internal_loss_j) / efficiency
    }

    /// The change from `earlier` to `self` of every accumulated term.
    pub fn since(&self, earlier: &Ledger) -> Ledger {
        let d2 = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
        let mut m = [0.0; 4];
        for (k, v) in m.iter_mut().enumerate() {
            *v = self.motor_positive_work_j[k] - earlier.motor_positive_work_j[k];
        }
        Ledger {
            track_work_j: d2(self.track_work_j, earlier.track_work_j),
            joint_work_j: d2(self.joint_work_j, earlier.joint_work_j),
            slip_j: self.slip_j - earlier.slip_j,
            track_resistance_j: self.track_resistance_j - earlier.track_resistance_j,
            link_resistance_j: self.link_resistance_j - earlier.link_resistance_j,
            kinetic_start_j: earlier.kinetic_j,
            kinetic_j: self.kinetic_j,
            motor_positive_work_j: m,
            internal_loss_j: self.internal_loss_j - earlier.internal_loss_j,
            joint_constraint_work_j: d2(self.joint_constraint_work_j, earlier.joint_constraint_work_j),
            contact_normal_work_j: self.contact_normal_work_j - earlier.contact_normal_work_j,
            contact_friction_work_j: self.contact_friction_work_j - earlier.contact_friction_work_j,
            max_impulse_mismatch_n_s: self.max_impulse_mismatch_n_s,
            max_constraint_impulse_n_s: self.max_constraint_impulse_n_s,
            law: self.law.since(&earlier.law),
        }
    }

    /// Total energy put in by the motors (J).
    pub fn input_j(&self) -> f64 {
        self.track_work_j.iter().sum::<f64>() + self.joint_work_j.iter().sum::<f64>()
    }

    /// Work of rapier's constraint impulses: joints and wall contacts (J).
    pub fn constraint_work_j(&self) -> f64 {
        self.joint_constraint_work_j.iter().sum::<f64>() + self.contact_normal_work_j + self.contact_friction_work_j
    }

    /// Total dissipation (J).
    pub fn dissipated_j(&self) -> f64 {
        self.slip_j + self.track_resistance_j + self.link_resistance_j
    }

    /// The step's discretisation (J): the ledger's dissipation (the applied wrench's work
    /// over each step) minus the law's remainder where it was evaluated.
    pub fn discretisation_j(&self) -> f64 {
        self.dissipated_j() - self.law.remainder_j
    }

    /// `input + constraint work - delta KE - dissipation` (J): zero when every impulse
    /// that changed a velocity is booked.
    pub fn residual_j(&self) -> f64 {
        self.input_j() + self.constraint_work_j() - (self.kinetic_j - self.kinetic_start_j) - self.dissipated_j()
    }

    /// The residual without the constraint terms, as the ledger closed before they were
    /// booked (J).
    pub fn residual_unbooked_j(&self) -> f64 {
        self.residual_j() - self.constraint_work_j()
    }

    /// Residual relative to the gross energy flow (the larger of |input| and the
    /// dissipation).
    pub fn relative_residual(&self) -> f64 {
        self.relative(self.residual_j())
    }

    /// The residual without the constraint terms, relative to the same scale.
    pub fn relative_residual_unbooked(&self) -> f64 {
        self.relative(self.residual_unbooked_j())
    }

    fn relative(&self, residual_j: f64) -> f64 {
        let scale = self
            .track_work_j
            .iter()
            .chain(&self.joint_work_j)
            .map(|w| w.abs())
            .sum::<f64>()
            .max(self.dissipated_j().abs());
        if scale > 0.0 { residual_j.abs() / scale } else { 0.0 }
    }
}
