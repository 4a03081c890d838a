//! `[expect]`, compiled: each entry a quantity and the criterion that judges it.

use crate::error::InputError;
use crate::model::Ctx;
use crate::model::{Criterion, Expectation, Quantity};
use crate::spec::scene::{SceneSpec, Tolerance};

pub(super) fn compile_expect(
    cx: &Ctx,
    spec: &SceneSpec,
    scene_dir: &std::path::Path,
) -> Result<Vec<Expectation>, InputError> {
    let Some(e) = &spec.expect else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    let items: [(Quantity, &Option<Tolerance>); 8] = [
        (Quantity::ElectricalJ, &e.electrical_j),
        (Quantity::HeadingChangeRad, &e.heading_change_rad),
        (Quantity::RadiusM, &e.radius_m),
        (Quantity::OmegaRadS, &e.omega_rad_s),
        (Quantity::SpeedMS, &e.speed_m_s),
        (Quantity::FinalXM, &e.final_x_m),
        (Quantity::FinalYM, &e.final_y_m),
        (Quantity::FinalHeadingRad, &e.final_heading_rad),
    ];
    for (q, t) in items {
        let Some(t) = t else { continue };
        let field = format!("expect.{}", q.name());
        let value = cx.range(&format!("{field}.value"), t.value, -1e6, 1e6, false, "")?;
        let rel = t
            .rel_tol
            .map(|r| cx.range(&format!("{field}.rel_tol"), r, 0.0, 10.0, false, ""))
            .transpose()?;
        let abs = t
            .abs_tol
            .map(|a| cx.range(&format!("{field}.abs_tol"), a, 0.0, 1e6, false, ""))
            .transpose()?;
        if rel.is_none() && abs.is_none() {
            return Err(cx.err(&field, "needs rel_tol or abs_tol (or both; the larger bound is used)"));
        }
        let tol = rel.map_or(0.0, |r| r * value.abs()).max(abs.unwrap_or(0.0));
        out.push(Expectation {
            quantity: q,
            criterion: Criterion::Near { value, tol },
            fixed: t.fixed.unwrap_or(false),
        });
    }
    if let Some(m) = e.max_identity_residual {
        let v = cx.positive("expect.max_identity_residual", m, 1.0, " (relative)")?;
        out.push(Expectation {
            quantity: Quantity::IdentityResidual,
            criterion: Criterion::AtMost(v),
            fixed: false,
        });
    }
    let walls_needed = |field: &str| -> Result<(), InputError> {
        if spec.corridor.is_none() {
            Err(cx.err(field, "needs a [corridor]: without walls there is nothing to touch"))
        } else {
            Ok(())
        }
    };
    if let Some(c) = e.collision {
        walls_needed("expect.collision")?;
        out.push(Expectation {
            quantity: Quantity::Collisions,
            criterion: Criterion::Flag(c),
            fixed: false,
        });
    }
    if let Some(b) = &e.first_contact {
        walls_needed("expect.first_contact")?;
        if !crate::data::robot::BODY_NAMES.contains(&b.as_str()) {
            return Err(cx.err(
                "expect.first_contact",
                format!("unknown body `{b}`; allowed: module1, module2, link"),
            ));
        }
        out.push(Expectation {
            quantity: Quantity::FirstContact,
            criterion: Criterion::Is(b.clone()),
            fixed: false,
        });
    }
    if let Some(t) = &e.trajectory {
        let tol_m = cx.positive("expect.trajectory.tol_m", t.tol_m, 100.0, " m")?;
        let tol_rad = cx.positive("expect.trajectory.tol_rad", t.tol_rad, 10.0, " rad")?;
        let path = scene_dir.join(&t.file);
        let text = crate::spec::source::read_input(&path).map_err(|e| {
            cx.err(
                "expect.trajectory.file",
                format!("cannot read golden trajectory {}: {e}", path.display()),
            )
        })?;
        let golden = crate::data::golden::Golden::parse(path.clone(), &text, tol_m, tol_rad)
            .map_err(|m| cx.err("expect.trajectory.file", format!("{}: {m}", path.display())))?;
        out.push(Expectation {
            quantity: Quantity::Trajectory,
            criterion: Criterion::Golden(Box::new(golden)),
            fixed: false,
        });
    }
    if let Some(b) = &e.min_clearance_m {
        walls_needed("expect.min_clearance_m")?;
        let lo = b
            .min
            .map(|v| cx.range("expect.min_clearance_m.min", v, 0.0, 1e3, false, " m"))
            .transpose()?;
        let hi = b
            .max
            .map(|v| cx.range("expect.min_clearance_m.max", v, 0.0, 1e3, false, " m"))
            .transpose()?;
        let criterion = match (lo, hi) {
            (Some(l), Some(h)) if l <= h => Criterion::Within(l, h),
            (Some(_), Some(_)) => return Err(cx.err("expect.min_clearance_m", "min must not exceed max")),
            (Some(l), None) => Criterion::AtLeast(l),
            (None, Some(h)) => Criterion::AtMost(h),
            (None, None) => return Err(cx.err("expect.min_clearance_m", "give min, max or both (m)")),
        };
        out.push(Expectation {
            quantity: Quantity::MinClearanceM,
            criterion,
            fixed: false,
        });
    }
    Ok(out)
}
