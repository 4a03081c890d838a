//! Accuracy against cost, widened (issue 17): besides the steady radius at the Fig. 7
//! points, the fold-turn-unfold schedule (final pose and motor energy), a corridor
//! manoeuvre into a wall (time and place of first contact) and the Table 2 winners at
//! B = 0.40, 0.60 and 0.75 m for every alpha (12 cells: the reference's winning
//! manoeuvre re-simulated, its energy and whether it is still safe), each against the
//! explicit integrator at 0.25 ms with 4 substeps.
//!
//! A row is within its bounds when every measure is: radius 0.1%, energies 1%, the same
//! feasibility in all 12 cells, first contact within 10 ms and 5 mm, final position within
//! 5 mm and heading within 5 mrad. The default step of an integrator is the largest one,
//! in 0.5 ms steps, whose row is within (`default_step`); `ameoba accuracy --widened`
//! prints the table and that choice.

use std::f64::consts::PI;

use rayon::prelude::*;

use crate::analysis::accuracy::fig7_betas;
use crate::analysis::optimize::table2::{TABLE2_ALPHAS_RAD, table2_cells};
use crate::analysis::optimize::{Corner, Evaluation, Search, evaluate_at, optimize};
use crate::error::InputError;
use crate::model::compile_generated;
use crate::run::run_model;
use crate::sim::contact::ContactKind;
use crate::spec::angle::Angle;
use crate::spec::corridor::{CorridorSpec, Ends, SegmentSpec};
use crate::spec::scene::{
    ControlKind, ControlSpec, GroundKind, Integrator, MeasureSpec, PhaseSpec, Ramp, RobotSpec, SceneSpec, SimSpec,
};

/// Bound on the steady radius (relative).
pub const RADIUS_REL: f64 = 1e-3;
/// Bound on the energies (relative).
pub const ENERGY_REL: f64 = 1e-2;
/// Bound on the time of first contact (s).
pub const CONTACT_TIME_S: f64 = 0.010;
/// Bound on the place of first contact (m).
pub const CONTACT_PLACE_M: f64 = 0.005;
/// Bound on the final position (m).
pub const POSE_M: f64 = 0.005;
/// Bound on the final heading (rad).
pub const HEADING_RAD: f64 = 0.005;

/// Table 2 widths of the widened table (m).
pub const CELL_WIDTHS_M: [f64; 3] = [0.40, 0.60, 0.75];

/// The simulation settings of one row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    /// Integrator.
    pub integrator: Integrator,
    /// Time step (s).
    pub dt_s: f64,
    /// rapier substeps.
    pub substeps: usize,
    /// PGS iterations (`None`: the integrator's default).
    pub pgs: Option<usize>,
}

/// The reference: the explicit integrator at 0.25 ms with 4 substeps.
pub const REFERENCE: Setup = Setup {
    integrator: Integrator::Explicit,
    dt_s: 0.00025,
    substeps: 4,
    pgs: None,
};

impl Setup {
    fn sim(&self) -> SimSpec {
        SimSpec {
            integrator: Some(self.integrator),
            dt_s: Some(self.dt_s),
            solver_iterations: Some(self.substeps as i64),
            pgs_iterations: self.pgs.map(|p| p as i64),
            ..SimSpec::default()
        }
    }

    fn apply(&self, spec: &mut SceneSpec) {
        spec.sim.take_solver_settings(&self.sim());
        spec.sim.record_every = Some(((0.01 / self.dt_s).round() as i64).max(1));
    }
}

/// What one setup measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Measures {
    /// Steady radius at each Fig. 7 beta (m).
    pub radii_m: Vec<f64>,
    /// Fold-turn-unfold: final `(x, y, heading)` and motor energy (J).
    pub fold_pose: (f64, f64, f64),
    /// Fold-turn-unfold motor energy (eq. 25) (J).
    pub fold_energy_j: f64,
    /// First wall contact of the corridor manoeuvre: time (s) and point (m).
    pub contact: Option<(f64, [f64; 2])>,
    /// The 12 Table 2 cells: the reference winner's eq. 30 energy and its run's motor
    /// energy (J), `None` where it is not safe (where the reference has no winner: the
    /// search's optimum, if any).
    pub cells_j: Vec<Option<(f64, f64)>>,
    /// Wall time of the whole measurement (s).
    pub wall_s: f64,
}

fn fault(what: &str, e: impl std::fmt::Display) -> InputError {
    InputError::Cli {
        flag: "accuracy".into(),
        message: format!("{what}: {e}"),
    }
}

/// The fold-turn-unfold schedule of `scenes/prototype-fold-turn-unfold.toml`, typed.
pub fn fold_turn_unfold_scene() -> SceneSpec {
    let phase = |name: &str, duration_s: f64, beta: Option<f64>, v: Option<f64>, ramp: Option<Ramp>| PhaseSpec {
        name: Some(name.into()),
        duration_s,
        beta: beta.map(Angle::from_rad),
        v_t_m_s: v,
        v1t_m_s: None,
        v2t_m_s: None,
        ramp,
    };
    let control = ControlSpec {
        phase: vec![
            phase("straight", 1.5, Some(PI), Some(1.0), None),
            phase("fold", 1.0, Some(0.6 * PI), None, Some(Ramp::Linear)),
            phase("turn", 2.0, None, None, None),
            phase("unfold", 1.0, Some(PI), None, Some(Ramp::Linear)),
            phase("straight", 1.5, None, None, None),
        ],
        ..ControlSpec::empty(ControlKind::Schedule)
    };
    SceneSpec {
        name: Some("fold-turn-unfold".into()),
        sim: SimSpec {
            duration_s: Some(7.0),
            ..SimSpec::default()
        },
        measure: MeasureSpec {
            fit_from_s: Some(2.6),
            fit_to_s: Some(4.4),
        },
        ..SceneSpec::new(RobotSpec::preset("prototype"), control)
    }
}

/// The corridor manoeuvre into a wall: the fold-turn-unfold schedule in a straight
/// corridor 1.4 m wide (closed behind the robot, which starts 1 m in): the turn's circle
/// (0.70 m radius) meets the right wall at an angle, module 2's track first, at 2.76 s;
/// the run stops there. (A grazing contact, as in `scenes/regression/`, would leave its
/// time or its place along the wall ill-conditioned, whatever the integrator.)
pub fn contact_scene() -> SceneSpec {
    let mut s = fold_turn_unfold_scene();
    s.name = Some("fold-turn-into-wall".into());
    s.initial.x_m = Some(1.0);
    s.sim.stop_at_contact = Some(true);
    s.corridor = Some(CorridorSpec {
        ends: Some(Ends::ClosedStart),
        segment: vec![SegmentSpec {
            turn: None,
            length_m: 6.0,
            width_m: 1.4,
        }],
        ..CorridorSpec::default()
    });
    s
}

fn contact_of(setup: &Setup) -> Result<Option<(f64, [f64; 2])>, InputError> {
    let mut spec = contact_scene();
    setup.apply(&mut spec);
    let o = run_model(compile_generated("fold-turn-into-wall.toml", &spec, &[])?);
    if let Some(f) = o.fault {
        return Err(fault("the corridor manoeuvre", f));
    }
    Ok(o.summary
        .collisions
        .iter()
        .find(|c| c.kind == ContactKind::Start)
        .map(|c| (c.time_s, c.point_m)))
}

/// The Table 2 cells of the widened table: `(B, alpha index)`.
pub fn cells() -> Vec<(f64, usize)> {
    CELL_WIDTHS_M
        .iter()
        .flat_map(|b| (0..TABLE2_ALPHAS_RAD.len()).map(move |k| (*b, k)))
        .collect()
}

/// The corner of one cell, simulated with `setup`.
fn cell_corner(b_m: f64, k: usize, setup: &Setup) -> Corner {
    Corner {
        robot: crate::spec::scene::RobotSpec::preset("prototype"),
        ground: GroundKind::Patch,
        b1_m: b_m,
        b2_m: b_m,
        alpha_rad: TABLE2_ALPHAS_RAD[k],
        v_t_m_s: 1.0,
        tuning: None,
        sim: Some(setup.sim()),
    }
}

/// The reference's winners: the optimiser (default search) at the reference settings, per
/// cell; `None` where no turn is safe.
pub fn winners() -> Result<Vec<Option<Evaluation>>, InputError> {
    let sim = REFERENCE.sim();
    let table = table2_cells(
        &crate::spec::scene::RobotSpec::preset("prototype"),
        GroundKind::Patch,
        1.0,
        None,
        Some(&sim),
        &Search::default(),
        &cells(),
    )?;
    Ok(table.into_iter().map(|c| c.optimum.best).collect())
}

/// Each cell with `setup`: the reference winner re-simulated (its energy, `None` if it is
/// no longer safe); where the reference found no safe turn, the whole search (`None`
/// if it finds none either).
fn cells_of(setup: &Setup, winners: &[Option<Evaluation>]) -> Result<Vec<Option<(f64, f64)>>, InputError> {
    let robot = crate::analysis::scenes::robot_of(&crate::spec::scene::RobotSpec::preset("prototype"), &[])?;
    cells()
        .par_iter()
        .zip(winners)
        .map(|(&(b, k), w)| {
            let corner = cell_corner(b, k, setup);
            Ok(match w {
                Some(w) => {
                    let e = evaluate_at(&robot, &corner, w.fold, w.beta_rad, w.d1_m, w.d2_m, None);
                    e.safe.then_some((e.total_j, e.run_motor_j))
                }
                None => optimize(&corner, &Search::default())?
                    .best
                    .map(|b| (b.total_j, b.run_motor_j)),
            })
        })
        .collect()
}

/// Measures every row of the widened table for one setup (the parts in parallel), the
/// Table 2 cells at the reference's `winners`.
pub fn measure(setup: &Setup, winners: &[Option<Evaluation>]) -> Result<Measures, InputError> {
    let t = std::time::Instant::now();
    let radii: Vec<Result<f64, InputError>> = fig7_betas()
        .par_iter()
        .map(|b| {
            let mut spec = crate::analysis::accuracy::scene(*b, None, GroundKind::Patch);
            setup.apply(&mut spec);
            let o = run_model(compile_generated("fig7-point.toml", &spec, &[])?);
            if let Some(f) = o.fault {
                return Err(fault(&format!("Fig. 7 at beta = {b}"), f));
            }
            Ok(o.summary.turn.and_then(|t| t.metrics.radius_m).unwrap_or(f64::NAN))
        })
        .collect();
    let radii_m = radii.into_iter().collect::<Result<Vec<_>, _>>()?;
    let mut fold = fold_turn_unfold_scene();
    setup.apply(&mut fold);
    let o = run_model(compile_generated("fold-turn-unfold.toml", &fold, &[])?);
    if let Some(f) = o.fault {
        return Err(fault("fold-turn-unfold", f));
    }
    let f = &o.summary.final_pose;
    let fold_pose = (f.x_m, f.y_m, f.heading_rad);
    let fold_energy_j = o.summary.energy.electrical_j;
    let contact = contact_of(setup)?;
    let cells_j = cells_of(setup, winners)?;
    Ok(Measures {
        radii_m,
        fold_pose,
        fold_energy_j,
        contact,
        cells_j,
        wall_s: t.elapsed().as_secs_f64(),
    })
}

/// One row: a setup's errors against the reference, and whether each is within bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The setup.
    pub setup: Setup,
    /// Largest relative radius error over the Fig. 7 points.
    pub radius_rel: f64,
    /// Final position error of the fold-turn-unfold (m).
    pub pose_m: f64,
    /// Final heading error (rad).
    pub heading_rad: f64,
    /// Relative motor energy error of the fold-turn-unfold.
    pub fold_energy_rel: f64,
    /// First contact: time (s) and place (m) errors; `None` when one side has no contact.
    pub contact: Option<(f64, f64)>,
    /// Largest relative error of the winners' run motor energy over the cells feasible on
    /// both sides.
    pub cells_energy_rel: f64,
    /// The same for their eq. 30 energy (fold start to exit gate, docs/MODEL.md section
    /// 8.3), bounded like the other energies.
    pub cells_objective_rel: f64,
    /// Cells whose feasibility matches the reference (of 12).
    pub cells_same: usize,
    /// Cells.
    pub cells: usize,
    /// Wall time of the setup's measurement (s).
    pub wall_s: f64,
    /// The measures beyond their bounds, by name (empty: within).
    pub beyond: Vec<&'static str>,
}

impl Row {
    /// Every measure within its bound.
    pub fn within(&self) -> bool {
        self.beyond.is_empty()
    }
}

/// Compares `m` (measured with `setup`) with the reference measures.
pub fn compare(setup: Setup, reference: &Measures, m: &Measures) -> Row {
    let radius_rel = m
        .radii_m
        .iter()
        .zip(&reference.radii_m)
        .map(|(r, q)| (r / q - 1.0).abs())
        .fold(0.0, |a: f64, b| if b.is_nan() { f64::INFINITY } else { a.max(b) });
    let (x, y, h) = m.fold_pose;
    let (rx, ry, rh) = reference.fold_pose;
    let pose_m = (x - rx).hypot(y - ry);
    let heading_rad = (h - rh).abs();
    let fold_energy_rel = (m.fold_energy_j / reference.fold_energy_j - 1.0).abs();
    let contact = match (m.contact, reference.contact) {
        (Some((t, p)), Some((rt, rp))) => Some(((t - rt).abs(), (p[0] - rp[0]).hypot(p[1] - rp[1]))),
        _ => None,
    };
    let mut cells_same = 0;
    let mut cells_energy_rel = 0.0f64;
    let mut cells_objective_rel = 0.0f64;
    for (a, b) in m.cells_j.iter().zip(&reference.cells_j) {
        if a.is_some() == b.is_some() {
            cells_same += 1;
        }
        if let (Some(a), Some(b)) = (a, b) {
            cells_objective_rel = cells_objective_rel.max((a.0 / b.0 - 1.0).abs());
            cells_energy_rel = cells_energy_rel.max((a.1 / b.1 - 1.0).abs());
        }
    }
    let cells = reference.cells_j.len();
    let mut beyond = Vec::new();
    for (ok, name) in [
        (radius_rel <= RADIUS_REL, "radius"),
        (pose_m <= POSE_M, "final position"),
        (heading_rad <= HEADING_RAD, "final heading"),
        (fold_energy_rel <= ENERGY_REL, "fold energy"),
        (contact.is_some_and(|(dt, _)| dt <= CONTACT_TIME_S), "contact time"),
        (contact.is_some_and(|(_, dx)| dx <= CONTACT_PLACE_M), "contact place"),
        (cells_same == cells, "cell feasibility"),
        (cells_energy_rel <= ENERGY_REL, "cell energy"),
        (cells_objective_rel <= ENERGY_REL, "eq. 30 energy"),
    ] {
        if !ok {
            beyond.push(name);
        }
    }
    Row {
        setup,
        radius_rel,
        pose_m,
        heading_rad,
        fold_energy_rel,
        contact,
        cells_energy_rel,
        cells_objective_rel,
        cells_same,
        cells,
        wall_s: m.wall_s,
        beyond,
    }
}

/// The largest step of `integrator`, among rows on a 0.5 ms grid, whose row and every
/// smaller step's row are within bounds (s); `None` if the smallest is not.
pub fn largest_within(rows: &[Row], integrator: Integrator) -> Option<f64> {
    let mut steps: Vec<&Row> = rows
        .iter()
        .filter(|r| r.setup.integrator == integrator && r.setup.substeps == 1 && r.setup.pgs.is_none())
        .filter(|r| ((r.setup.dt_s / 0.0005).round() * 0.0005 - r.setup.dt_s).abs() < 1e-9)
        .collect();
    steps.sort_by(|a, b| a.setup.dt_s.total_cmp(&b.setup.dt_s));
    let mut best = None;
    for r in steps {
        if !r.within() {
            break;
        }
        best = Some(r.setup.dt_s);
    }
    best
}

/// Whether `dt_s` divides 100 ms: scene times written to 0.1 s (phase lengths, fit
/// windows, durations, golden samples, 50 Hz recording frames) then land on steps.
pub fn divides_a_tenth(dt_s: f64) -> bool {
    let n = 0.1 / dt_s;
    (n - n.round()).abs() < 1e-9
}

/// The default step: the largest step at or below [`largest_within`] that
/// [`divides_a_tenth`] (s). A step that does not would move every phase switch, fit
/// window and sample of a scene off its written time by up to half a step.
pub fn default_step(rows: &[Row], integrator: Integrator) -> Option<f64> {
    let top = largest_within(rows, integrator)?;
    let mut k = (top / 0.0005 + 1e-9).floor() as i64;
    while k > 0 {
        let dt = k as f64 * 0.0005;
        if divides_a_tenth(dt) {
            return Some(dt);
        }
        k -= 1;
    }
    None
}

/// The table as Markdown, the chosen default marked.
pub fn markdown(rows: &[Row], default: Option<(Integrator, f64)>) -> String {
    let mut s = String::from(
        "| integrator | dt (ms) | substeps | PGS | radius | final position | final heading | fold energy | \
         first contact time / place | cell energy | cell feasibility | eq. 30 energy | verdict | |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let st = r.setup;
        let mark = match default {
            Some((i, dt)) if i == st.integrator && (dt - st.dt_s).abs() < 1e-12 && st.substeps == 1 => "default",
            _ => "",
        };
        let contact = r.contact.map_or("no contact".to_owned(), |(dt, dx)| {
            format!("{:.1} ms / {:.1} mm", dt * 1e3, dx * 1e3)
        });
        let verdict = if r.within() {
            "within".to_owned()
        } else {
            format!("beyond: {}", r.beyond.join(", "))
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.3}% | {:.2} mm | {:.2} mrad | {:.2}% | {contact} | {:.2}% | {}/{} | {:.2}% | {verdict} | {mark} |\n",
            st.integrator.name(),
            crate::analysis::scenes::round_to(st.dt_s * 1e3, 3),
            st.substeps,
            st.pgs.map_or("default".to_owned(), |p| p.to_string()),
            100.0 * r.radius_rel,
            1e3 * r.pose_m,
            1e3 * r.heading_rad,
            100.0 * r.fold_energy_rel,
            100.0 * r.cells_energy_rel,
            r.cells_same,
            r.cells,
            100.0 * r.cells_objective_rel,
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference() -> Measures {
        Measures {
            radii_m: vec![0.34, 0.38, 0.43],
            fold_pose: (-0.018, -0.0085, -3.914),
            fold_energy_j: 116.19,
            contact: Some((2.76375, [3.1085, -0.6992])),
            cells_j: vec![Some((21.2, 79.6)), None, Some((38.3, 90.1))],
            wall_s: 1.0,
        }
    }

    fn setup(dt_s: f64) -> Setup {
        Setup {
            integrator: Integrator::Implicit,
            dt_s,
            substeps: 1,
            pgs: None,
        }
    }

    #[test]
    fn each_bound_flips_the_verdict_on_doctored_measures() {
        let r = reference();
        let same = compare(setup(0.005), &r, &r);
        assert!(same.within(), "{:?}", same.beyond);
        let doctor = |f: &dyn Fn(&mut Measures)| {
            let mut m = reference();
            f(&mut m);
            compare(setup(0.005), &r, &m).beyond
        };
        // Just inside each bound: still within.
        assert!(doctor(&|m| m.radii_m[1] *= 1.0 + 0.99 * RADIUS_REL).is_empty());
        assert!(doctor(&|m| m.contact = Some((2.76375 + 0.0099, [3.1085, -0.6992]))).is_empty());
        assert!(doctor(&|m| m.cells_j[2] = Some((38.3 * 1.0099, 90.1 * 1.0099))).is_empty());
        // Just outside: the named measure flips.
        assert_eq!(doctor(&|m| m.radii_m[1] *= 1.0 + 1.01 * RADIUS_REL), ["radius"]);
        assert_eq!(doctor(&|m| m.fold_pose.0 += 0.0051), ["final position"]);
        assert_eq!(doctor(&|m| m.fold_pose.2 -= 0.0051), ["final heading"]);
        assert_eq!(doctor(&|m| m.fold_energy_j *= 1.011), ["fold energy"]);
        assert_eq!(
            doctor(&|m| m.contact = Some((2.76375 + 0.0101, [3.1085, -0.6992]))),
            ["contact time"]
        );
        assert_eq!(
            doctor(&|m| m.contact = Some((2.76375, [3.1085 + 0.0051, -0.6992]))),
            ["contact place"]
        );
        assert_eq!(doctor(&|m| m.contact = None), ["contact time", "contact place"]);
        assert_eq!(doctor(&|m| m.cells_j[1] = Some((30.0, 80.0))), ["cell feasibility"]);
        assert_eq!(doctor(&|m| m.cells_j[0] = Some((21.2, 79.6 * 1.011))), ["cell energy"]);
        // The eq. 30 energy is bounded like the others.
        assert_eq!(
            doctor(&|m| m.cells_j[0] = Some((21.2 * 1.011, 79.6))),
            ["eq. 30 energy"]
        );
        assert_eq!(doctor(&|m| m.radii_m[0] = f64::NAN), ["radius"]);
    }

    #[test]
    fn the_default_is_the_largest_step_before_the_first_one_beyond_that_divides_a_tenth() {
        let r = reference();
        let mut far = reference();
        far.radii_m[0] *= 1.01;
        let rows: Vec<Row> = [(0.001, &r), (0.0015, &r), (0.002, &far), (0.0025, &r), (0.0033, &r)]
            .iter()
            .map(|(dt, m)| compare(setup(*dt), &r, m))
            .collect();
        assert_eq!(largest_within(&rows, Integrator::Implicit), Some(0.0015));
        // 1.5 ms does not divide 0.1 s; 1 ms does.
        assert_eq!(default_step(&rows, Integrator::Implicit), Some(0.001));
        assert_eq!(default_step(&rows, Integrator::Explicit), None);
        let all_within: Vec<Row> = [0.001, 0.0015, 0.0025, 0.0085]
            .iter()
            .map(|dt| compare(setup(*dt), &r, &r))
            .collect();
        assert_eq!(largest_within(&all_within, Integrator::Implicit), Some(0.0085));
        assert_eq!(default_step(&all_within, Integrator::Implicit), Some(0.005));
        assert!(divides_a_tenth(0.0025) && divides_a_tenth(0.005) && !divides_a_tenth(0.0085));
    }
}
