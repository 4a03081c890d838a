//! Model A's patch sum against the paper's eqs. 2-3, integrated independently here.

use ameoba::data::ground::GroundParams;
use ameoba::sim::ground::{LumpedModel, PatchModel};
use ameoba::spec::scene::GroundKind;
use nalgebra::Vector2;

fn params(n_l: usize, n_b: usize) -> GroundParams {
    GroundParams {
        mu_r: 0.5,
        n_l,
        n_b,
        // Tiny floor: with the belt stopped every element slides at full friction,
        // which is the Coulomb field eq. 3 integrates.
        v_floor_m_s: 1e-7,
        v_eps_m_s: 1e-9,
        ..GroundParams::default()
    }
}

/// Eqs. 2 and 3 for a rotation with omega > 0 about an instant centre; `(a, d)` is the
/// module centre relative to the instant centre, lateral and longitudinal as in the
/// paper's Fig. 3 (track along Y). Midpoint rule on a fine `n x n` grid, away from the
/// kink at the instant centre. Returns `(F_x, F_y, M_r)` in the paper's frame.
fn eq3(a: f64, d: f64, l: f64, b: f64, mu: f64, g: f64, n: usize) -> (f64, f64, f64) {
    let (mut fx, mut fy, mut m) = (0.0, 0.0, 0.0);
    let (dx, dy) = (b / n as f64, l / n as f64);
    let p = mu * g / (b * l);
    for i in 0..n {
        let x = a - 0.5 * b + (i as f64 + 0.5) * dx;
        for j in 0..n {
            let y = d - 0.5 * l + (j as f64 + 0.5) * dy;
            let rho = (x * x + y * y).sqrt();
            fx += y / rho * p * dx * dy;
            fy += -x / rho * p * dx * dy;
            m += (-x * (x - a) - y * (y - d)) / rho * p * dx * dy;
        }
    }
    (fx, fy, m)
}

#[test]
fn patch_sum_matches_eq3_for_pure_rotations() {
    let (l, b, mass) = (0.352, 0.146, 3.5);
    let g = mass * 9.81;
    let model = PatchModel::new(params(20, 4), l, b, g, 3.0 * 9.81);
    let omega = 2.0;
    // Instant centres (body frame: x along the track, y lateral): at the centre, on the
    // track's axis beyond its end, beside the track, inside the patch off-centre.
    for ic in [
        Vector2::new(0.0, 0.0),
        Vector2::new(0.4, 0.0),
        Vector2::new(0.05, 0.6),
        Vector2::new(-0.1, 0.03),
        Vector2::new(0.3, -0.3),
    ] {
        // Rotation about ic: the centre moves with omega x (0 - ic).
        let v_b = Vector2::new(omega * ic.y, -omega * ic.x);
        let (f, tau, _) = model.patch_sum_body(v_b, omega, 0.0);
        // Paper frame (Fig. 3): the body frame turned by +90 degrees, so X = -y_b
        // (lateral), Y = x_b (along the track); a rotation, so moments are unchanged.
        // (A, D) is the centre relative to the instant centre: (-ic) in paper axes.
        let (fx_p, fy_p, m_want) = eq3(ic.y, -ic.x, l, b, 0.5, g, 1200);
        let f_want = Vector2::new(fy_p, -fx_p);
        let scale = 0.5 * g;
        eprintln!(
            "IC {:?}: patch F ({:.4}, {:.4}) M {:.5} | eq.3 F ({:.4}, {:.4}) M {:.5}",
            ic, f.x, f.y, tau, f_want.x, f_want.y, m_want
        );
        assert!((f - f_want).norm() < 0.01 * scale, "force {f:?} vs {f_want:?}");
        // Within 1% of the moment's natural scale, the full friction at the mean lever
        // arm of a spin about the centre (mu G l / 4); that is 1% relative where the
        // moment is large, and keeps near-zero moments (centre far along the axis)
        // from asking for a relative accuracy no quadrature has.
        let m_scale = 0.5 * g * l / 4.0;
        assert!(
            (tau - m_want).abs() < 0.01 * m_want.abs().max(m_scale),
            "moment {tau} vs {m_want}"
        );
    }
}

#[test]
fn lumped_turning_moment_matches_eq3() {
    // Model B's M_g: eq. 3 with the instant centre from the module's own velocity.
    let (l, b, mass) = (0.4, 0.146, 3.5);
    let g = mass * 9.81;
    let mut p = params(40, 8);
    p.kind = GroundKind::Lumped;
    let model = LumpedModel::new(p, l, b, g, 3.0 * 9.81);
    for ic in [Vector2::new(0.0, 0.0), Vector2::new(0.1, 0.5), Vector2::new(0.6, -0.2)] {
        let omega = 1.3;
        let v_b = Vector2::new(omega * ic.y, -omega * ic.x);
        let m = model.turning_moment(v_b, omega);
        let (_, _, m_want) = eq3(ic.y, -ic.x, l, b, 0.5, g, 1200);
        eprintln!("IC {ic:?}: lumped M {m:.5} vs eq.3 {m_want:.5}");
        assert!((m - m_want).abs() < 0.01 * m_want.abs(), "{m} vs {m_want}");
    }
}
