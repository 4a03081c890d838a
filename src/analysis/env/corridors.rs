//! The corridors episodes are drawn from: a seeded distribution of segment chains with one
//! or more corners (docs/PYTHON.md, "The environment"), and the scene an episode runs.

use std::f64::consts::PI;

use crate::analysis::design::nsga::Rng;
use crate::spec::angle::Angle;
use crate::spec::corridor::{CorridorSpec, Ends, SegmentSpec};
use crate::spec::scene::{ControlKind, ControlSpec, InitialSpec, RobotSpec, SceneSpec};

/// The distribution of corridors, and the robot that drives them.
#[derive(Clone, Debug, PartialEq)]
pub struct CorridorDistribution {
    /// Fewest and most corners, inclusive.
    pub corners: (usize, usize),
    /// Widths, uniform in `[lo, hi]` (m), drawn per segment.
    pub width_m: (f64, f64),
    /// Turn angles' magnitude, uniform in `[lo, hi]` (rad); left or right with equal odds.
    pub turn_rad: (f64, f64),
    /// Length of the first segment, from the closed start to the first corner (m).
    pub first_length_m: f64,
    /// Lengths of the other segments, uniform in `[lo, hi]` (m).
    pub length_m: (f64, f64),
}

impl Default for CorridorDistribution {
    fn default() -> Self {
        Self {
            corners: (1, 3),
            width_m: (0.5, 0.8),
            turn_rad: (PI / 6.0, PI / 2.0),
            first_length_m: 2.0,
            length_m: (2.0, 3.0),
        }
    }
}

impl CorridorDistribution {
    /// The first problem with the ranges, as (field, message).
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let range = |name: &'static str, (lo, hi): (f64, f64), min: f64, max: f64, unit: &str| {
            if lo.is_finite() && hi.is_finite() && min <= lo && lo <= hi && hi <= max {
                Ok(())
            } else {
                Err((name, format!("({lo}, {hi}): allowed {min} <= lo <= hi <= {max} {unit}")))
            }
        };
        if !(1 <= self.corners.0 && self.corners.0 <= self.corners.1 && self.corners.1 <= 8) {
            return Err(("corners", format!("{:?}: allowed 1 <= lo <= hi <= 8", self.corners)));
        }
        range("width_m", self.width_m, 0.2, 5.0, "m")?;
        range("turn_rad", self.turn_rad, 0.0, 0.75 * PI, "rad (0.75 pi)")?;
        range("length_m", self.length_m, 1.0, 20.0, "m")?;
        range(
            "first_length_m",
            (self.first_length_m, self.first_length_m),
            1.5,
            20.0,
            "m",
        )?;
        Ok(())
    }

    /// The segments of one corridor, drawn from `rng`. A chain that would cross itself is
    /// drawn again (the walls' own check decides, at compile), so the caller retries.
    pub fn draw(&self, rng: &mut Rng) -> Vec<SegmentSpec> {
        let uniform = |rng: &mut Rng, (lo, hi): (f64, f64)| lo + (hi - lo) * rng.uniform();
        let n = self.corners.0 + rng.below(self.corners.1 - self.corners.0 + 1);
        let mut segments = vec![SegmentSpec {
            turn: None,
            length_m: round_mm(self.first_length_m),
            width_m: round_mm(uniform(rng, self.width_m)),
        }];
        for _ in 0..n {
            let magnitude = uniform(rng, self.turn_rad);
            let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
            segments.push(SegmentSpec {
                turn: Some(Angle::from_rad(sign * round_to(magnitude, 4))),
                length_m: round_mm(uniform(rng, self.length_m)),
                width_m: round_mm(uniform(rng, self.width_m)),
            });
        }
        segments
    }
}

fn round_to(x: f64, decimals: i32) -> f64 {
    let k = 10f64.powi(decimals);
    (x * k).round() / k
}

fn round_mm(x: f64) -> f64 {
    round_to(x, 3)
}

/// The scene of an episode: `robot` in the corridor of `segments` (closed behind the
/// start, open at the exit), standing in line configuration on the centreline before
/// the first corner, under a placeholder controller the agent's commands replace.
pub fn episode_scene(robot: &RobotSpec, segments: Vec<SegmentSpec>, duration_s: f64) -> SceneSpec {
    let mut spec = SceneSpec::new(
        robot.clone(),
        ControlSpec {
            beta: Some(Angle::from_rad(PI)),
            v_t_m_s: Some(0.0),
            ..ControlSpec::empty(ControlKind::Constant)
        },
    );
    spec.name = Some("episode".into());
    spec.sim.duration_s = Some(duration_s);
    spec.corridor = Some(CorridorSpec {
        ends: Some(Ends::ClosedStart),
        segment: segments,
        ..CorridorSpec::default()
    });
    spec
}

/// Where the robot starts: on the centreline, `half_length_m + 0.05` m past the closed
/// start, heading along the first segment, in line configuration.
pub fn start_pose(half_length_m: f64) -> InitialSpec {
    InitialSpec {
        x_m: Some(half_length_m + 0.05),
        y_m: Some(0.0),
        heading: Some(Angle::from_rad(0.0)),
        beta: Some(Angle::from_rad(PI)),
    }
}
