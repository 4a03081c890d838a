//! The energy ledger (MODEL.md section 8): work booked every step from the forces
//! actually applied, against the kinetic energy, so that the identity's residual shows
//! what is not accounted for.

/// Running totals of the energy ledger (MODEL.md section 8), all in joules.
///
/// Identity: `track + joint = (kinetic_now - kinetic_start) + slip + resistance + link`.
/// Each power term is integrated with the trapezoid rule between the velocities before
/// and after the step, for the (constant) forces of the step.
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
        }
    }

    /// Total energy put in by the motors (J).
    pub fn input_j(&self) -> f64 {
        self.track_work_j.iter().sum::<f64>() + self.joint_work_j.iter().sum::<f64>()
    }

    /// Total dissipation (J).
    pub fn dissipated_j(&self) -> f64 {
        self.slip_j + self.track_resistance_j + self.link_resistance_j
    }

    /// `input - delta KE - dissipation` (J): zero for exact integration.
    pub fn residual_j(&self) -> f64 {
        self.input_j() - (self.kinetic_j - self.kinetic_start_j) - self.dissipated_j()
    }

    /// Residual relative to the gross energy flow (the larger of |input| and the
    /// dissipation).
    pub fn relative_residual(&self) -> f64 {
        let scale = self
            .track_work_j
            .iter()
            .chain(&self.joint_work_j)
            .map(|w| w.abs())
            .sum::<f64>()
            .max(self.dissipated_j().abs());
        if scale > 0.0 {
            self.residual_j().abs() / scale
        } else {
            0.0
        }
    }
}
