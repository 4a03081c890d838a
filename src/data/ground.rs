//! The ground's coefficients and loads (docs/MODEL.md section 5), as the compile step
//! validated them; the force models that use them are in [`crate::sim::ground`].

/// Coefficients and loads of the ground, validated by the compile step.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundParams {
    /// Which model.
    pub kind: crate::spec::scene::GroundKind,
    /// Longitudinal track resistance coefficient.
    pub mu_x: f64,
    /// Lateral resistance coefficient (model B tracks).
    pub mu_y: f64,
    /// Adhesion coefficient.
    pub mu_d: f64,
    /// Slip exponent.
    pub k: f64,
    /// Turning-moment friction coefficient (model B, eq. 3).
    pub mu_r: f64,
    /// Lateral resistance coefficient of the link's wheels.
    pub link_mu_y: f64,
    /// Gravity (m/s^2).
    pub g_m_s2: f64,
    /// Patch elements along the track.
    pub n_l: usize,
    /// Patch elements across the track.
    pub n_b: usize,
    /// Floor of the slip-ratio denominator (m/s).
    pub v_floor_m_s: f64,
    /// Sign regularisation speed (m/s).
    pub v_eps_m_s: f64,
}

impl Default for GroundParams {
    /// Model A with the ground measured in the paper (section 5): `mu_x = 0.2`,
    /// `mu_y = 0.25`, `mu_d = 0.5`, `k = 3.5`; `mu_r` and the link's `mu_y` equal `mu_y`;
    /// a 20 x 4 patch, `v_floor = 0.05 m/s`, `v_eps = 0.01 m/s`, `g = 9.81 m/s^2`.
    fn default() -> Self {
        Self {
            kind: crate::spec::scene::GroundKind::Patch,
            mu_x: 0.2,
            mu_y: 0.25,
            mu_d: 0.5,
            k: 3.5,
            mu_r: 0.25,
            link_mu_y: 0.25,
            g_m_s2: 9.81,
            n_l: 20,
            n_b: 4,
            v_floor_m_s: 0.05,
            v_eps_m_s: 0.01,
        }
    }
}
