//! What a design measures, by simulation through the optimiser: each corner's
//! energy-optimal turn, the narrowest corridor it turns through, its line length and mass.
//! Every simulated answer is cached by robot and question, in memory and in a journal
//! file, so that a rerun, or a run resumed after a kill, simulates nothing twice.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::analysis::design::study::{Measure, Study, StudyCorner};
use crate::analysis::optimize::{Corner, Search, optimize};
use crate::data::robot::Robot;
use crate::error::InputError;
use crate::spec::scene::{GroundKind, RobotSpec};

/// The narrowest-corridor bisection's tolerance: 5 mm or 1% of the width, whichever is
/// larger ([`width_tol_m`]).
pub const WIDTH_TOL_M: f64 = 0.005;
/// The relative part of the bisection's tolerance.
pub const WIDTH_TOL_REL: f64 = 0.01;
/// How far the quick search narrows the bracket before the optimiser's own search takes
/// over (m).
pub const QUICK_BRACKET_M: f64 = 0.02;

/// The bisection's tolerance at width `w_m`: the reported narrowest width `w` passes the
/// optimiser's search, and `w - width_tol_m(w)` does not.
pub fn width_tol_m(w_m: f64) -> f64 {
    WIDTH_TOL_M.max(WIDTH_TOL_REL * w_m)
}
/// The widest corridor the bisection tries (m): a robot that needs more is `None`.
pub const MAX_WIDTH_M: f64 = 3.0;

/// One corner's energy-optimal turn for one robot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CornerResult {
    /// The optimiser's objective (J), `None` if no turn is safe.
    pub total_j: Option<f64>,
    /// Its time, fold start to exit gate (s).
    pub time_s: Option<f64>,
    /// Its configuration angle (rad).
    pub beta_rad: Option<f64>,
}

/// A simulated answer, cached.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind")]
enum Answer {
    Corner(CornerResult),
    Passable { passable: bool },
}

/// The cache of simulated answers: keyed by the robot (every field) and the question.
pub struct Cache {
    map: Mutex<BTreeMap<String, Answer>>,
    journal: Option<Mutex<std::fs::File>>,
    path: Option<PathBuf>,
    /// Answers simulated in this run (not found in the cache).
    pub simulated: std::sync::atomic::AtomicUsize,
    /// A frozen cache answers from what it holds only: a question it has no answer to is
    /// an error (a merge of shards never simulates).
    pub frozen: bool,
}

#[derive(Serialize, Deserialize)]
struct Line {
    key: String,
    answer: Answer,
}

impl Cache {
    /// A cache in memory only.
    pub fn memory() -> Self {
        Self {
            map: Mutex::new(BTreeMap::new()),
            journal: None,
            path: None,
            simulated: 0.into(),
            frozen: false,
        }
    }

    /// A cache journalled to `path` (JSON lines), with what an earlier run left there. A
    /// last line cut short by a kill is ignored.
    pub fn journal(path: &Path) -> Result<Self, InputError> {
        let mut map = BTreeMap::new();
        match crate::spec::source::read_input(path) {
            Ok(text) => {
                for line in text.split_inclusive('\n').filter(|l| l.ends_with('\n')) {
                    if let Ok(l) = serde_json::from_str::<Line>(line.trim_end()) {
                        map.insert(l.key, l.answer);
                    }
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(InputError::Io {
                    path: path.to_owned(),
                    message: format!("cannot read the evaluation cache: {e}"),
                });
            }
        }
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| InputError::Io {
                path: path.to_owned(),
                message: format!("cannot write the evaluation cache: {e}"),
            })?;
        Ok(Self {
            map: Mutex::new(map),
            journal: Some(Mutex::new(file)),
            path: Some(path.to_owned()),
            simulated: 0.into(),
            frozen: false,
        })
    }

    /// Adds the answers of another run's cache file (a shard's) that this one lacks, to
    /// memory and to the journal. Returns how many were added. A last line cut short is
    /// ignored, as when a cache is opened.
    pub fn import(&self, path: &Path) -> Result<usize, InputError> {
        let text = crate::spec::source::read_input(path).map_err(|e| InputError::Io {
            path: path.to_owned(),
            message: format!("cannot read the evaluation cache: {e}"),
        })?;
        let mut added = 0;
        for line in text.split_inclusive('\n').filter(|l| l.ends_with('\n')) {
            let Ok(l) = serde_json::from_str::<Line>(line.trim_end()) else {
                continue;
            };
            let fresh = self.map.lock().map_or(false, |m| !m.contains_key(&l.key));
            if fresh {
                self.store(l.key, l.answer)?;
                added += 1;
            }
        }
        Ok(added)
    }

    fn store(&self, key: String, a: Answer) -> Result<(), InputError> {
        if let Some(j) = &self.journal {
            let line = serde_json::to_string(&Line {
                key: key.clone(),
                answer: a.clone(),
            })
            .unwrap_or_default();
            let mut file = j.lock().map_err(|_| InputError::Io {
                path: self.path.clone().unwrap_or_default(),
                message: "the evaluation cache is poisoned".into(),
            })?;
            writeln!(file, "{line}").map_err(|e| InputError::Io {
                path: self.path.clone().unwrap_or_default(),
                message: format!("cannot write the evaluation cache: {e}"),
            })?;
        }
        if let Ok(mut m) = self.map.lock() {
            m.insert(key, a);
        }
        Ok(())
    }

    /// Answers held.
    pub fn len(&self) -> usize {
        self.map.lock().map_or(0, |m| m.len())
    }

    /// Whether it holds nothing.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn get_or(&self, key: String, f: impl FnOnce() -> Result<Answer, InputError>) -> Result<Answer, InputError> {
        if let Some(a) = self.map.lock().ok().and_then(|m| m.get(&key).cloned()) {
            return Ok(a);
        }
        if self.frozen {
            return Err(InputError::Cli {
                flag: "merge".into(),
                message: format!(
                    "no shard holds the answer to `{}`: a shard is missing or was cut short (run it again with its --shard)",
                    key.rsplit('|').next().unwrap_or(&key)
                ),
            });
        }
        let a = f()?;
        self.simulated.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.store(key, a.clone())?;
        Ok(a)
    }
}

fn key(robot: &RobotSpec, question: &str) -> String {
    format!("{}|{question}", serde_json::to_string(robot).unwrap_or_default())
}

fn corner_of(robot: &RobotSpec, b1_m: f64, b2_m: f64, alpha_rad: f64) -> Corner {
    Corner {
        robot: robot.clone(),
        ground: GroundKind::Patch,
        b1_m,
        b2_m,
        alpha_rad,
        v_t_m_s: 1.0,
        tuning: None,
        sim: None,
    }
}

/// The search that brackets the narrowest width quickly: [`Search::quick`].
pub fn passable_search() -> Search {
    Search::quick()
}

/// Which search judges a width.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Judge {
    /// [`Search::quick`]: brackets the width.
    Quick,
    /// The optimiser's own search ([`Search::default`], as `ameoba optimize` runs it):
    /// decides it.
    Optimiser,
}

/// One corner's energy-optimal turn (the optimiser's default search), cached.
pub fn corner(cache: &Cache, robot: &RobotSpec, c: &StudyCorner) -> Result<CornerResult, InputError> {
    let q = format!("corner {} {} {}", c.b1_m, c.b2_m, c.alpha_rad);
    let a = cache.get_or(key(robot, &q), || {
        let o = optimize(&corner_of(robot, c.b1_m, c.b2_m, c.alpha_rad), &Search::default())?;
        Ok(Answer::Corner(CornerResult {
            total_j: o.best.as_ref().map(|b| b.total_j),
            time_s: o.best.as_ref().map(|b| b.time_s),
            beta_rad: o.best.as_ref().map(|b| b.beta_rad),
        }))
    })?;
    match a {
        Answer::Corner(r) => Ok(r),
        Answer::Passable { .. } => Ok(CornerResult {
            total_j: None,
            time_s: None,
            beta_rad: None,
        }),
    }
}

/// Whether the robot turns through a corridor `b_m` wide (both widths) at `alpha_rad`
/// with no wall contact, by `judge`'s search, cached.
pub fn passable(cache: &Cache, robot: &RobotSpec, b_m: f64, alpha_rad: f64, judge: Judge) -> Result<bool, InputError> {
    let (q, search) = match judge {
        Judge::Quick => (format!("passable {b_m} {alpha_rad}"), passable_search()),
        Judge::Optimiser => (format!("passes-optimiser {b_m} {alpha_rad}"), Search::default()),
    };
    let a = cache.get_or(key(robot, &q), || {
        Ok(Answer::Passable {
            passable: crate::analysis::optimize::passes(&corner_of(robot, b_m, b_m, alpha_rad), &search)?,
        })
    })?;
    Ok(matches!(a, Answer::Passable { passable: true }))
}

/// A width on the 1 mm grid the bisections share between designs.
fn on_grid(w_m: f64) -> f64 {
    (w_m * 1000.0).round() / 1000.0
}

/// The narrowest corridor (both widths) at `alpha_rad` the robot turns through with no
/// wall contact, as the optimiser judges it ([`Judge::Optimiser`], the search `ameoba
/// optimize` runs), to [`width_tol_m`]: the width returned passes, and that width less the
/// tolerance does not.
///
/// The quick search brackets it first (from the robot's own width, never passable, and
/// the first passable of 0.4, 0.8, 1.6 and 3 m, bisected to [`QUICK_BRACKET_M`]). The
/// optimiser's search then moves the bracket until its lower end fails and its upper end
/// passes under that search (the quick search tries fewer betas and offsets, so it can
/// judge either way), and bisects it to the tolerance. Midpoints lie on a 1 mm grid so
/// that designs share cached widths. Assumes a wider corridor is no harder. `None` if
/// even [`MAX_WIDTH_M`] does not pass.
pub fn min_width_m(cache: &Cache, table: &RobotSpec, robot: &Robot, alpha_rad: f64) -> Result<Option<f64>, InputError> {
    let floor = robot.track_width_m.max(robot.link_width_m);
    let pass = |w: f64, judge| passable(cache, table, w, alpha_rad, judge);
    // The quick bracket.
    let mut lo = floor;
    let mut hi = None;
    for w in [0.4, 0.8, 1.6, MAX_WIDTH_M] {
        if w <= lo {
            continue;
        }
        if pass(w, Judge::Quick)? {
            hi = Some(w);
            break;
        }
        lo = w;
    }
    let mut hi = match hi {
        Some(h) => h,
        None if pass(MAX_WIDTH_M, Judge::Optimiser)? => MAX_WIDTH_M,
        None => return Ok(None),
    };
    (lo, hi) = bisect(lo, hi, |_| QUICK_BRACKET_M, |w| pass(w, Judge::Quick))?;
    // The optimiser's bracket: `hi` passes, `lo` fails (or is the robot's own width).
    let step = QUICK_BRACKET_M;
    if pass(hi, Judge::Optimiser)? {
        while lo > floor && pass(lo, Judge::Optimiser)? {
            hi = lo;
            lo = on_grid(lo - step).max(floor);
        }
    } else {
        loop {
            lo = hi;
            hi = on_grid(hi + step);
            if hi > MAX_WIDTH_M {
                return Ok(None);
            }
            if pass(hi, Judge::Optimiser)? {
                break;
            }
        }
    }
    let (_, hi) = bisect(lo, hi, width_tol_m, |w| pass(w, Judge::Optimiser))?;
    Ok(Some(hi))
}

/// Bisects `(lo, hi)`, `lo` failing and `hi` passing, on the 1 mm grid until it is no
/// wider than `tol(hi)`.
fn bisect(
    mut lo: f64,
    mut hi: f64,
    tol: impl Fn(f64) -> f64,
    pass: impl Fn(f64) -> Result<bool, InputError>,
) -> Result<(f64, f64), InputError> {
    while hi - lo > tol(hi) {
        let mid = on_grid(0.5 * (lo + hi));
        if mid <= lo || mid >= hi {
            break;
        }
        if pass(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok((lo, hi))
}

/// The robot's length in line configuration (m): the extent of its footprint at beta = pi
/// along its axis.
pub fn line_length_m(robot: &Robot) -> f64 {
    let rects = crate::data::footprint::footprint_at(robot, PI, nalgebra::Vector2::zeros(), 0.0);
    let xs: Vec<f64> = rects.iter().flat_map(|r| r.corners()).map(|p| p.x).collect();
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    hi - lo
}

/// Everything a study measures of one design.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Measured {
    /// The design's variables.
    pub x: Vec<f64>,
    /// Why no robot exists for it, if none does.
    pub invalid: Option<String>,
    /// Each corner's turn.
    pub corners: Vec<CornerResult>,
    /// Each measure the study names (objectives then constraints), by column; `None`
    /// where it does not exist (an impassable corner, no width up to 3 m).
    pub values: BTreeMap<String, Option<f64>>,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Line length (m).
    pub line_length_m: f64,
}

/// Measures a design.
pub fn measure(study: &Study, cache: &Cache, x: &[f64]) -> Result<Measured, InputError> {
    let (table, robot) = match study.robot(x) {
        Ok(r) => r,
        Err(why) => {
            return Ok(Measured {
                x: x.to_vec(),
                invalid: Some(why),
                corners: Vec::new(),
                values: BTreeMap::new(),
                mass_kg: f64::NAN,
                line_length_m: f64::NAN,
            });
        }
    };
    let needs_corners = study
        .objectives
        .iter()
        .chain(study.constraints.iter().map(|c| &c.objective))
        .any(|o| matches!(o.measure, Measure::TurnEnergy | Measure::TurnTime))
        || !study.corners.is_empty();
    let corners: Vec<CornerResult> = if needs_corners {
        study
            .corners
            .iter()
            .map(|c| corner(cache, &table, c))
            .collect::<Result<_, _>>()?
    } else {
        Vec::new()
    };
    let mass_kg = 2.0 * robot.drive_mass_kg + robot.link_mass_kg;
    let line = line_length_m(&robot);
    let mut values = BTreeMap::new();
    for o in study
        .objectives
        .iter()
        .chain(study.constraints.iter().map(|c| &c.objective))
    {
        let v = match o.measure {
            Measure::MinWidth => min_width_m(cache, &table, &robot, o.alpha_rad)?,
            Measure::TurnEnergy => corners.iter().map(|c| c.total_j).sum::<Option<f64>>(),
            Measure::TurnTime => corners.iter().map(|c| c.time_s).sum::<Option<f64>>(),
            Measure::LineLength => Some(line),
            Measure::Mass => Some(mass_kg),
        };
        values.insert(o.column(), v);
    }
    Ok(Measured {
        x: x.to_vec(),
        invalid: None,
        corners,
        values,
        mass_kg,
        line_length_m: line,
    })
}

impl Measured {
    /// The search's view: objectives minimised (a maximised one negated), and the
    /// violation: 1 per impassable corner or missing value, plus each constraint's excess
    /// relative to its bound; 1000 for a design with no robot.
    pub fn outcome(&self, study: &Study) -> crate::analysis::design::nsga::Outcome {
        if self.invalid.is_some() {
            return crate::analysis::design::nsga::Outcome {
                objectives: vec![f64::INFINITY; study.objectives.len()],
                violation: 1000.0,
            };
        }
        let mut violation = self.corners.iter().filter(|c| c.total_j.is_none()).count() as f64;
        let objectives = study
            .objectives
            .iter()
            .map(|o| match self.values.get(&o.column()).copied().flatten() {
                Some(v) if o.maximise => -v,
                Some(v) => v,
                None => {
                    violation += 1.0;
                    f64::INFINITY
                }
            })
            .collect();
        for c in &study.constraints {
            match self.values.get(&c.objective.column()).copied().flatten() {
                Some(v) => {
                    if let Some(hi) = c.max {
                        violation += ((v - hi) / hi.abs().max(1e-9)).max(0.0);
                    }
                    if let Some(lo) = c.min {
                        violation += ((lo - v) / lo.abs().max(1e-9)).max(0.0);
                    }
                }
                None => violation += 1.0,
            }
        }
        crate::analysis::design::nsga::Outcome { objectives, violation }
    }
}
