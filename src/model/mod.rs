//! The compile step: scene spec -> validated, immutable [`Model`].
//!
//! Every check happens here, once: presets are merged, units and ranges checked,
//! inertias defaulted per eq. 19, the time step checked against the stiffness of the
//! ground model and the joint actuators. The simulation never re-checks its inputs.
//! Every error names the file, line and column of the field (or the `--set` that set
//! it), the field, and the allowed range.
//!
//! Layer 4 of docs/ARCHITECTURE.md: imports `data`, `spec`, `error`. A new field's range
//! check goes here; a new ground model's stiffness limit in [`dt_limits`].

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use crate::data::ground::GroundParams;
use crate::data::plan::ControlProgram;
use crate::data::robot::Robot;
use crate::error::InputError;
use crate::spec::scene::{Integrator, SceneSpec};
use crate::spec::source::Source;

mod control;
mod corridor;
mod expect;
mod robot;

use control::compile_control;
use corridor::compile_corridor;
use expect::compile_expect;
use robot::{compile_ground, compile_robot};
pub use robot::{dt_limits, preset, robot_spec_of};

/// Simulation settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SimParams {
    /// How the ground forces and joint actuators are integrated.
    pub integrator: Integrator,
    /// Time step (s).
    pub dt_s: f64,
    /// Number of steps (duration / dt, rounded).
    pub steps: u64,
    /// rapier solver iterations per step (substeps).
    pub solver_iterations: usize,
    /// rapier PGS iterations inside each substep.
    pub pgs_iterations: usize,
    /// Trajectory sample every this many steps.
    pub record_every: u64,
    /// End the run once the controller is `done` and the robot is at rest.
    pub stop_when_done: bool,
    /// End the run at the first wall contact.
    pub stop_at_contact: bool,
}

impl SimParams {
    /// Simulated duration (s).
    pub fn duration_s(&self) -> f64 {
        self.steps as f64 * self.dt_s
    }
}

/// Initial pose of the link module and configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct InitialPose {
    /// Link centre x (m).
    pub x_m: f64,
    /// Link centre y (m).
    pub y_m: f64,
    /// Heading of the link's +x axis (rad).
    pub heading_rad: f64,
    /// Configuration angle (rad).
    pub beta_rad: f64,
}

/// What an expectation compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Steady-turn radius (m).
    RadiusM,
    /// Steady yaw rate (rad/s).
    OmegaRadS,
    /// Mean speed over the fit window (m/s).
    SpeedMS,
    /// Final link x (m).
    FinalXM,
    /// Final link y (m).
    FinalYM,
    /// Final link heading (rad).
    FinalHeadingRad,
    /// Heading change from start to end (rad).
    HeadingChangeRad,
    /// Energy identity relative residual.
    IdentityResidual,
    /// Number of wall contacts.
    Collisions,
    /// Minimum clearance to the walls (m).
    MinClearanceM,
    /// The body that touched a wall first.
    FirstContact,
    /// Motor energy drawn over the run (J).
    ElectricalJ,
    /// The path against a golden trajectory (largest position deviation, m).
    Trajectory,
}

impl Quantity {
    /// The field name in `[expect]`.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::RadiusM => "radius_m",
            Quantity::OmegaRadS => "omega_rad_s",
            Quantity::SpeedMS => "speed_m_s",
            Quantity::FinalXM => "final_x_m",
            Quantity::FinalYM => "final_y_m",
            Quantity::FinalHeadingRad => "final_heading_rad",
            Quantity::HeadingChangeRad => "heading_change_rad",
            Quantity::IdentityResidual => "max_identity_residual",
            Quantity::Collisions => "collision",
            Quantity::MinClearanceM => "min_clearance_m",
            Quantity::FirstContact => "first_contact",
            Quantity::ElectricalJ => "electrical_j",
            Quantity::Trajectory => "trajectory",
        }
    }
}

/// How an expectation judges its quantity.
#[derive(Clone, Debug, PartialEq)]
pub enum Criterion {
    /// `|measured - value| <= tol`.
    Near {
        /// Expected value.
        value: f64,
        /// Allowed deviation (the larger of abs_tol and rel_tol |value|).
        tol: f64,
    },
    /// `measured <= bound`.
    AtMost(f64),
    /// `measured >= bound`.
    AtLeast(f64),
    /// `min <= measured <= max`.
    Within(f64, f64),
    /// The measured name equals this.
    Is(String),
    /// A yes-or-no quantity (did the robot touch a wall) is this.
    Flag(bool),
    /// The whole path within the golden trajectory's tolerances at its times.
    Golden(Box<crate::data::golden::Golden>),
}

/// One compiled expectation.
#[derive(Clone, Debug, PartialEq)]
pub struct Expectation {
    /// What is compared.
    pub quantity: Quantity,
    /// How.
    pub criterion: Criterion,
    /// A design value (`fixed = true`): `--bless` leaves it alone.
    pub fixed: bool,
}

/// A compiled scene: everything a run needs, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Scene name.
    pub name: String,
    /// Path of the scene file.
    pub source_path: PathBuf,
    /// The robot.
    pub robot: Robot,
    /// The ground.
    pub ground: GroundParams,
    /// The controller.
    pub control: ControlProgram,
    /// Simulation settings.
    pub sim: SimParams,
    /// Initial state.
    pub initial: InitialPose,
    /// Steady-turn fit window start (s).
    pub fit_from_s: f64,
    /// Steady-turn fit window end (s).
    pub fit_to_s: f64,
    /// Expectations.
    pub expect: Vec<Expectation>,
    /// Corridor walls, if the scene has a corridor.
    pub corridor: Option<crate::data::corridor::Corridor>,
}

pub(crate) struct Ctx<'a> {
    pub(crate) source: &'a Source,
}

impl Ctx<'_> {
    pub(crate) fn err(&self, field: &str, message: impl Into<String>) -> InputError {
        InputError::Field {
            location: self.source.locate(field),
            field: field.to_owned(),
            message: message.into(),
        }
    }

    /// A finite value in `[lo, hi]` (`open_lo` excludes lo).
    pub(crate) fn range(
        &self,
        field: &str,
        v: f64,
        lo: f64,
        hi: f64,
        open_lo: bool,
        unit: &str,
    ) -> Result<f64, InputError> {
        let ok = v.is_finite() && (if open_lo { v > lo } else { v >= lo }) && v <= hi;
        if ok {
            Ok(v)
        } else {
            let b = if open_lo { "(" } else { "[" };
            Err(self.err(
                field,
                format!("must be a finite number in {b}{lo}, {hi}]{unit}, got {v}"),
            ))
        }
    }

    pub(crate) fn positive(&self, field: &str, v: f64, hi: f64, unit: &str) -> Result<f64, InputError> {
        self.range(field, v, 0.0, hi, true, unit)
    }

    pub(crate) fn required<T>(&self, field: &str, v: Option<T>, hint: &str) -> Result<T, InputError> {
        v.ok_or_else(|| self.err(field, format!("missing; {hint}")))
    }

    /// An error for the first field of `fields` (names under `control.`) that is set.
    pub(crate) fn reject(&self, fields: &[(&str, bool)], message: &str) -> Result<(), InputError> {
        match fields.iter().find(|(_, set)| *set) {
            Some((f, _)) => Err(self.err(&format!("control.{f}"), message)),
            None => Ok(()),
        }
    }

    pub(crate) fn count(&self, field: &str, v: i64, lo: i64, hi: i64) -> Result<usize, InputError> {
        if (lo..=hi).contains(&v) {
            Ok(v as usize)
        } else {
            Err(self.err(field, format!("must be an integer in [{lo}, {hi}], got {v}")))
        }
    }
}

/// Compiles a scene's robot and corridor alone (no controller, no start pose): what a
/// route planner needs before it knows where the robot goes.
pub fn compile_robot_and_corridor(
    spec: &SceneSpec,
    source: &Source,
) -> Result<(crate::data::robot::Robot, Option<crate::data::corridor::Corridor>), InputError> {
    let cx = Ctx { source };
    let scene_dir = source.path.parent().unwrap_or(Path::new("."));
    let robot = compile_robot(&cx, &spec.robot, scene_dir)?;
    let corridor = spec
        .corridor
        .as_ref()
        .map(|c| compile_corridor(&cx, c, &robot, scene_dir))
        .transpose()?;
    Ok((robot, corridor))
}

/// Compiles a scene's ground alone.
pub fn compile_ground_params(spec: &SceneSpec, source: &Source) -> Result<GroundParams, InputError> {
    compile_ground(&Ctx { source }, spec)
}

/// Compiles a parsed scene into a validated model.
pub fn compile(spec: &SceneSpec, source: &Source) -> Result<Model, InputError> {
    let cx = Ctx { source };
    let scene_dir = source.path.parent().unwrap_or(Path::new("."));
    let robot = compile_robot(&cx, &spec.robot, scene_dir)?;
    let ground = compile_ground(&cx, spec)?;
    let corridor = spec
        .corridor
        .as_ref()
        .map(|c| compile_corridor(&cx, c, &robot, scene_dir))
        .transpose()?;
    let (control, initial_beta, default_pose) = compile_control(&cx, spec, &robot, corridor.as_ref(), scene_dir)?;

    let s = &spec.sim;
    let integrator = s.integrator.unwrap_or_default();
    let dt = cx.range(
        "sim.dt_s",
        s.dt_s.unwrap_or(integrator.default_dt_s()),
        0.0,
        0.01,
        true,
        " s",
    )?;
    let duration = cx.positive("sim.duration_s", s.duration_s.unwrap_or(10.0), 1e5, " s")?;
    let steps = (duration / dt).round() as u64;
    if steps == 0 {
        return Err(cx.err(
            "sim.duration_s",
            format!("{duration} s is shorter than one step of {dt} s"),
        ));
    }
    let solver_iterations = cx.count("sim.solver_iterations", s.solver_iterations.unwrap_or(1), 1, 64)?;
    // The implicit solve assumes rapier's joint solve converged (src/sim/implicit.rs):
    // four PGS iterations do, one does not (docs/PERFORMANCE.md).
    let default_pgs = match integrator {
        Integrator::Explicit => 1,
        Integrator::Implicit => 4,
    };
    let pgs_iterations = cx.count("sim.pgs_iterations", s.pgs_iterations.unwrap_or(default_pgs), 1, 64)?;
    let record_every = cx.count("sim.record_every", s.record_every.unwrap_or(10), 1, 1_000_000)? as u64;
    for (what, knob, dt_max) in dt_limits(&robot, &ground, integrator) {
        if dt > dt_max {
            return Err(cx.err(
                "sim.dt_s",
                format!(
                    "{dt} s is too large for the {what}: explicit stability needs dt_s <= {dt_max:.3e} s; \
                     lower sim.dt_s or change {knob}"
                ),
            ));
        }
    }
    let sim = SimParams {
        integrator,
        dt_s: dt,
        steps,
        solver_iterations,
        pgs_iterations,
        record_every,
        stop_when_done: s.stop_when_done.unwrap_or(false),
        stop_at_contact: s.stop_at_contact.unwrap_or(false),
    };
    let duration = sim.duration_s();

    let i = &spec.initial;
    let initial = InitialPose {
        x_m: cx.range(
            "initial.x_m",
            i.x_m.or(default_pose.map(|p| p[0])).unwrap_or(0.0),
            -1e4,
            1e4,
            false,
            " m",
        )?,
        y_m: cx.range(
            "initial.y_m",
            i.y_m.or(default_pose.map(|p| p[1])).unwrap_or(0.0),
            -1e4,
            1e4,
            false,
            " m",
        )?,
        heading_rad: cx.range(
            "initial.heading",
            i.heading.map(|a| a.rad).or(default_pose.map(|p| p[2])).unwrap_or(0.0),
            -4.0 * PI,
            4.0 * PI,
            false,
            " rad",
        )?,
        beta_rad: initial_beta,
    };

    let fit_from = spec.measure.fit_from_s.unwrap_or(0.5 * duration);
    let fit_from = cx.range(
        "measure.fit_from_s",
        fit_from,
        0.0,
        duration,
        false,
        " s (within the run)",
    )?;
    let fit_to = spec.measure.fit_to_s.unwrap_or(duration);
    let fit_to = cx.range(
        "measure.fit_to_s",
        fit_to,
        fit_from,
        duration,
        true,
        " s (after fit_from_s, within the run)",
    )?;

    if let Some(c) = &corridor {
        let pos = nalgebra::Vector2::new(initial.x_m, initial.y_m);
        let rects = crate::data::footprint::footprint_at(&robot, initial.beta_rad, pos, initial.heading_rad);
        let parts = ["module1 track", "module1 arm", "module2 track", "module2 arm", "link"];
        for (rect, part) in rects.iter().zip(parts) {
            // Inside an obstacle of a map no wall crosses the footprint: its corners and
            // centre must lie on passable cells.
            if let Some(m) = &c.map {
                let corners = rect.corners();
                let centre = corners.iter().sum::<nalgebra::Vector2<f64>>() / corners.len() as f64;
                if let Some(p) = corners.iter().chain([&centre]).find(|p| {
                    let (col, row) = m.cell_of(**p);
                    m.is_blocked(col, row)
                }) {
                    // A point off the map is not "a blocked cell of the map": say so, and
                    // name the map's extent instead.
                    let (col, row) = m.cell_of(*p);
                    let off = col < 0 || row < 0 || col >= m.grid.width as i64 || row >= m.grid.height as i64;
                    let (lo, hi) = (
                        m.lattice(0.0, 0.0),
                        m.lattice(m.grid.width as f64, m.grid.height as f64),
                    );
                    let place = if off {
                        format!(
                            "reaches off the map (which spans ({:.3}, {:.3}) to ({:.3}, {:.3}))",
                            lo.x, lo.y, hi.x, hi.y
                        )
                    } else {
                        format!("lies on a blocked cell of the map at ({:.3}, {:.3})", p.x, p.y)
                    };
                    return Err(cx.err(
                        "initial",
                        format!(
                            "the robot's initial footprint ({part}) {place}; move the robot ([initial] x_m, y_m, heading, beta) onto free space"
                        ),
                    ));
                }
            }
            for w in &c.walls {
                if w.points.windows(2).any(|e| rect.distance_to_segment(e[0], e[1]) <= 0.0) {
                    return Err(cx.err(
                        "initial",
                        format!(
                            "the robot's initial footprint ({part}) overlaps `{}`; move the robot ([initial] x_m, y_m, heading, beta) or change the corridor",
                            w.name
                        ),
                    ));
                }
            }
        }
    }
    let expect = compile_expect(&cx, spec, scene_dir)?;
    let name = spec.name.clone().unwrap_or_else(|| {
        source
            .path
            .file_stem()
            .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned())
    });
    Ok(Model {
        name,
        source_path: source.path.clone(),
        robot,
        ground,
        control,
        sim,
        initial,
        fit_from_s: fit_from,
        fit_to_s: fit_to,
        expect,
        corridor,
    })
}

/// Loads, overrides and compiles a scene file in one call.
pub fn load(path: &Path, overrides: &[String]) -> Result<Model, InputError> {
    let (spec, source) = crate::spec::source::load(path, overrides)?;
    compile(&spec, &source)
}

/// Compiles a scene built in code (a typed [`SceneSpec`], never text), with `--set`-style
/// overrides (`path=value`); `name` stands for the file in error messages and is the
/// default scene name (its stem).
pub fn compile_generated(name: &str, spec: &SceneSpec, overrides: &[String]) -> Result<Model, InputError> {
    let source = Source::generated(name, overrides)?;
    let spec = crate::spec::source::apply_overrides(spec, &source)?;
    compile(&spec, &source)
}

/// Compiles scene text that does not come from a file (tests, generated scenes), with
/// `--set`-style overrides (`path=value`).
pub fn from_str(name: &str, text: &str, overrides: &[String]) -> Result<Model, InputError> {
    let mut source = Source::inline(name, text);
    source.overrides = crate::spec::source::parse_overrides(overrides)?;
    let spec = crate::spec::source::parse(&source)?;
    compile(&spec, &source)
}
