//! The energy ledger (docs/MODEL.md section 8): work booked every step from the forces
//! actually applied, against the kinetic energy, so that the identity's residual shows
//! what is not accounted for.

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
