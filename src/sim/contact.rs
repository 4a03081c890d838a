//! Wall contacts and clearances: every contact start and end between a robot part and a
//! wall (time, point, penetration), and each body's minimum clearance to the walls over
//! the run, from parry distance queries.
//!
//! Clearance queries are skipped while a bound proves they cannot lower the minimum: a
//! body whose clearance was `c` when last measured, and which has since moved by at most
//! `D` (speed plus yaw rate times its radius, summed over the steps), is at least `c - D`
//! from every wall; only when `c - D` drops below the minimum found so far is it measured
//! again. When it is, the walls come from a grid of buckets round each part, the ring
//! widened until the least distance found lies within it, and a wall whose bounding box
//! lies beyond that distance is not measured (the far walls, mostly). The minimum is
//! therefore exact at step resolution.

use std::sync::mpsc::{Receiver, channel};

use rapier2d::prelude::*;
use serde::Serialize;

use crate::data::corridor::Corridor;
use crate::data::robot::BODY_NAMES;
use crate::data::state::BodyState;
use crate::sim::{ROBOT_GROUP, WALL_GROUP};

/// A pair touches when its deepest contact point is closer than this (m). rapier keeps
/// speculative contact points up to its prediction distance (2 cm) and resting contacts
/// settle within a fraction of a millimetre of zero, on either side.
pub const TOUCH_M: f32 = 1e-3;

/// Start or end of a contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactKind {
    /// The part started touching the wall.
    Start,
    /// The part stopped touching the wall.
    End,
}

/// One contact event.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactEvent {
    /// Start or end.
    pub kind: ContactKind,
    /// Simulated time (s).
    pub time_s: f64,
    /// Step index.
    pub step: u64,
    /// Body (`module1`, `module2`, `link`).
    pub body: &'static str,
    /// Part of the body (`track`, `arm`, `link`).
    pub part: &'static str,
    /// Wall name.
    pub wall: String,
    /// Deepest contact point (world, m).
    pub point_m: [f64; 2],
    /// Penetration depth (m): at the start, the depth then; at the end, the largest depth
    /// during the contact.
    pub penetration_m: f64,
}

impl ContactEvent {
    /// The body and part touching, named once where they are the same: `module2 track`,
    /// `link`.
    pub fn who(&self) -> String {
        if self.body == self.part {
            self.body.to_string()
        } else {
            format!("{} {}", self.body, self.part)
        }
    }

    /// One line for logs: `module2 track touches end cap at (1.999, 0.000) m, penetration 0.00 mm`.
    pub fn describe(&self) -> String {
        match self.kind {
            ContactKind::Start => format!(
                "{} touches {} at ({:.3}, {:.3}) m, penetration {:.2} mm",
                self.who(),
                self.wall,
                self.point_m[0],
                self.point_m[1],
                self.penetration_m * 1e3
            ),
            ContactKind::End => {
                format!(
                    "{} leaves {} (deepest {:.2} mm)",
                    self.who(),
                    self.wall,
                    self.penetration_m * 1e3
                )
            }
        }
    }
}

/// Minimum clearance of each body to the walls over a run (m; 0 when touching).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Clearance {
    /// Module 1 (track and arm).
    pub module1: f64,
    /// Module 2 (track and arm).
    pub module2: f64,
    /// Link module.
    pub link: f64,
    /// The smallest of the three.
    pub overall: f64,
}

struct Active {
    robot: ColliderHandle,
    wall: ColliderHandle,
    touching: bool,
    max_penetration: f64,
    /// Penetration at the last step (0 when not touching).
    pen_now: f64,
    last_point: [f64; 2],
}

/// Watches contacts and clearances; owned by the simulation when it has walls.
pub struct ContactMonitor {
    /// Robot colliders: (handle, body index, part name).
    parts: Vec<(ColliderHandle, usize, &'static str)>,
    /// Wall colliders and names.
    walls: Vec<(ColliderHandle, String)>,
    rx: Receiver<CollisionEvent>,
    collector: ChannelEventCollector,
    active: Vec<Active>,
    /// Contact events so far.
    pub events: Vec<ContactEvent>,
    min: [f64; 3],
    last: [f64; 3],
    /// The body's odometer when `last` was measured.
    last_at: [f64; 3],
    radius: [f64; 3],
    /// Distance each body could have moved since the start (the bound's sum, never reset).
    odometer: [f64; 3],
    /// Scratch for the bucket search (kept to not allocate in the step).
    scratch: Scratch,
    /// Each wall's bounding box (min x, min y, max x, max y; m): the walls do not move.
    wall_boxes: Vec<[f64; 4]>,
    /// The walls by the buckets of a uniform grid their boxes overlap.
    wall_grid: WallGrid,
}

/// Walls bucketed on a uniform grid over their bounding boxes' union: a wall is in
/// every bucket its box overlaps.
#[derive(Debug, Default)]
struct WallGrid {
    /// The grid's lower-left corner (m).
    origin: [f64; 2],
    /// Bucket size (m).
    cell_m: f64,
    /// Buckets across and up.
    n: [usize; 2],
    /// Wall indices per bucket, row by row.
    buckets: Vec<Vec<u32>>,
}

/// The bucket search's lists of wall indices: this ring's, and the ring before's.
#[derive(Clone, Debug, Default)]
struct Scratch {
    ring: Vec<u32>,
    done: Vec<u32>,
    /// This ring's new walls with their boxes' squared distance to the part.
    nearest: Vec<(f64, u32)>,
}

/// Bucket size of [`WallGrid`] (m): about a robot's length.
const WALL_BUCKET_M: f64 = 1.0;

impl WallGrid {
    fn new(boxes: &[[f64; 4]]) -> Self {
        if boxes.is_empty() {
            return Self::default();
        }
        let lo = [0, 1].map(|k| boxes.iter().map(|b| b[k]).fold(f64::INFINITY, f64::min));
        let hi = [2, 3].map(|k| boxes.iter().map(|b| b[k]).fold(f64::NEG_INFINITY, f64::max));
        let n = [0, 1].map(|k| (((hi[k] - lo[k]) / WALL_BUCKET_M).floor() as usize + 1).min(4096));
        let cell_m = ((hi[0] - lo[0]) / n[0] as f64)
            .max((hi[1] - lo[1]) / n[1] as f64)
            .max(WALL_BUCKET_M);
        let mut g = Self {
            origin: lo,
            cell_m,
            n,
            buckets: vec![Vec::new(); n[0] * n[1]],
        };
        for (w, b) in boxes.iter().enumerate() {
            let (c0, r0, c1, r1) = g.range(*b);
            for r in r0..=r1 {
                for c in c0..=c1 {
                    g.buckets[r * g.n[0] + c].push(w as u32);
                }
            }
        }
        g
    }

    /// The buckets a box overlaps, clamped to the grid: (first column, first row, last
    /// column, last row).
    fn range(&self, b: [f64; 4]) -> (usize, usize, usize, usize) {
        let at = |v: f64, k: usize| (((v - self.origin[k]) / self.cell_m).floor().max(0.0) as usize).min(self.n[k] - 1);
        (at(b[0], 0), at(b[1], 1), at(b[2], 0), at(b[3], 1))
    }
}

/// The squared distance between two boxes (min x, min y, max x, max y): its root is a
/// lower bound on the distance between any shapes inside them.
fn box_distance2(a: [f64; 4], b: [f64; 4]) -> f64 {
    let dx = (b[0] - a[2]).max(a[0] - b[2]).max(0.0);
    let dy = (b[1] - a[3]).max(a[1] - b[3]).max(0.0);
    dx * dx + dy * dy
}

fn box_of(c: &Collider) -> [f64; 4] {
    let b = c.compute_aabb();
    [b.mins.x as f64, b.mins.y as f64, b.maxs.x as f64, b.maxs.y as f64]
}

/// A pair is skipped only when its lower bound exceeds the body's minimum so far by this
/// much (m): more than parry's f32 rounding, so a skipped pair cannot be the minimum.
const PAIR_BOUND_MARGIN_M: f64 = 1e-5;

impl ContactMonitor {
    /// Adds the corridor's walls to the collider set and watches the robot's colliders
    /// (`parts`: handle, body index, part name); `radius` bounds each body's extent from
    /// its centre.
    pub fn new(
        corridor: &Corridor,
        colliders: &mut ColliderSet,
        parts: Vec<(ColliderHandle, usize, &'static str)>,
        radius: [f64; 3],
    ) -> Self {
        let groups = InteractionGroups::new(WALL_GROUP, ROBOT_GROUP, InteractionTestMode::And);
        let walls = corridor
            .walls
            .iter()
            .map(|w| {
                let pts: Vec<Vector> = w.points.iter().map(|p| Vector::new(p.x as f32, p.y as f32)).collect();
                let c = ColliderBuilder::polyline(pts, None)
                    .friction(0.3)
                    .collision_groups(groups)
                    .active_events(ActiveEvents::COLLISION_EVENTS)
                    .build();
                (colliders.insert(c), w.name.clone())
            })
            .collect();
        for (h, _, _) in &parts {
            if let Some(c) = colliders.get_mut(*h) {
                c.set_active_events(ActiveEvents::COLLISION_EVENTS);
            }
        }
        let (tx, rx) = channel();
        let (ftx, _frx) = channel();
        let (stx, _srx) = channel();
        Self {
            parts,
            walls,
            rx,
            collector: ChannelEventCollector::new(tx, ftx, stx),
            active: Vec::new(),
            events: Vec::new(),
            min: [f64::INFINITY; 3],
            // Forces a measurement at the first step.
            last: [f64::NEG_INFINITY; 3],
            last_at: [0.0; 3],
            radius,
            odometer: [0.0; 3],
            scratch: Scratch::default(),
            wall_boxes: Vec::new(),
            wall_grid: WallGrid::default(),
        }
        .with_wall_boxes(colliders)
    }

    fn with_wall_boxes(mut self, colliders: &ColliderSet) -> Self {
        self.wall_boxes = self.walls.iter().map(|(w, _)| box_of(&colliders[*w])).collect();
        self.wall_grid = WallGrid::new(&self.wall_boxes);
        self
    }

    /// The event handler to pass to the physics step.
    pub fn collector(&self) -> &ChannelEventCollector {
        &self.collector
    }

    /// Current clearance of each body to the walls (exact, m). The walls in the buckets
    /// round each part are measured, the ring widened until the least distance found is
    /// within it; a wall whose box lies farther than that distance cannot be nearer and is
    /// not measured: on a map of thousands of walls only the few near the robot are.
    pub fn clearance_now(&self, colliders: &ColliderSet) -> [f64; 3] {
        let mut out = [f64::INFINITY; 3];
        let mut scratch = Scratch::default();
        for (h, body, _) in &self.parts {
            out[*body] = out[*body].min(self.part_clearance(colliders, *h, &mut scratch));
        }
        out
    }

    /// The least distance of one part to the walls (exact, m), by the bucket search of
    /// [`Self::clearance_now`]. The walls of a ring are listed, sorted and deduplicated
    /// (a wall lies in every bucket its box overlaps), and those the ring before measured
    /// are skipped: the work is the walls near the part, not every wall of the map. The
    /// rest are measured nearest box first, so the first walls measured bound the others
    /// out; the order they are measured in does not change the least distance.
    fn part_clearance(&self, colliders: &ColliderSet, h: ColliderHandle, scratch: &mut Scratch) -> f64 {
        let mut m = f64::INFINITY;
        if self.walls.is_empty() {
            return m;
        }
        let g = &self.wall_grid;
        let c = &colliders[h];
        let part_box = box_of(c);
        let Scratch { ring, done, nearest } = scratch;
        done.clear();
        let mut reach = g.cell_m;
        loop {
            let b = [
                part_box[0] - reach,
                part_box[1] - reach,
                part_box[2] + reach,
                part_box[3] + reach,
            ];
            let (c0, r0, c1, r1) = g.range(b);
            ring.clear();
            for r in r0..=r1 {
                for col in c0..=c1 {
                    ring.extend_from_slice(&g.buckets[r * g.n[0] + col]);
                }
            }
            ring.sort_unstable();
            ring.dedup();
            // `done` (the ring before, sorted) is a subset of this ring: walk both.
            // `done` (the ring before, sorted) is a subset of this ring: walk both. The
            // walls new to this ring are measured nearest box first, until a box lies
            // beyond the least distance found (its wall, and every one after, is farther).
            nearest.clear();
            let mut j = 0;
            for &w in ring.iter() {
                while j < done.len() && done[j] < w {
                    j += 1;
                }
                if done.get(j) != Some(&w) {
                    nearest.push((box_distance2(part_box, self.wall_boxes[w as usize]), w));
                }
            }
            nearest.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for &(d2, w) in nearest.iter() {
                if d2 > (m + PAIR_BOUND_MARGIN_M).powi(2) {
                    break;
                }
                let wc = &colliders[self.walls[w as usize].0];
                if let Ok(d) = parry2d::query::distance(c.position(), c.shape(), wc.position(), wc.shape()) {
                    m = m.min(d.distance.max(0.0) as f64);
                }
            }
            std::mem::swap(ring, done);
            // Every wall not seen has its box beyond `reach` of the part's.
            let whole = c0 == 0 && r0 == 0 && c1 == g.n[0] - 1 && r1 == g.n[1] - 1;
            if m <= reach || whole {
                return m;
            }
            reach *= 2.0;
        }
    }

    /// The body's clearance: the least distance of its parts to the walls, each by the
    /// bucket search of [`Self::clearance_now`] (exact).
    fn body_clearance(&mut self, colliders: &ColliderSet, body: usize) -> f64 {
        let mut scratch = std::mem::take(&mut self.scratch);
        let m = self
            .parts
            .iter()
            .filter(|(_, b, _)| *b == body)
            .map(|(h, _, _)| self.part_clearance(colliders, *h, &mut scratch))
            .fold(f64::INFINITY, f64::min);
        self.scratch = scratch;
        m
    }

    fn part(&self, h: ColliderHandle) -> Option<(usize, &'static str)> {
        self.parts.iter().find(|(p, _, _)| *p == h).map(|(_, b, n)| (*b, *n))
    }

    fn wall_name(&self, h: ColliderHandle) -> Option<&str> {
        self.walls.iter().find(|(w, _)| *w == h).map(|(_, n)| n.as_str())
    }

    /// Penetration, deepest point and whether the pair touches (closer than
    /// [`TOUCH_M`]), from a parry contact query on the current poses. (The manifolds of
    /// the narrow phase are recycled between steps while bodies move little, so their
    /// distances can be stale.)
    fn deepest(
        _narrow: &NarrowPhase,
        colliders: &ColliderSet,
        robot: ColliderHandle,
        wall: ColliderHandle,
    ) -> Option<(f64, [f64; 2], bool)> {
        let (c, w) = (&colliders[robot], &colliders[wall]);
        match parry2d::query::contact(c.position(), c.shape(), w.position(), w.shape(), TOUCH_M) {
            Ok(Some(k)) => Some((
                (-k.dist).max(0.0) as f64,
                [k.point1.x as f64, k.point1.y as f64],
                k.dist <= TOUCH_M,
            )),
            Ok(None) => Some((0.0, [f64::NAN; 2], false)),
            Err(_) => None,
        }
    }

    fn push_event(&mut self, kind: ContactKind, c: &Active, time_s: f64, step: u64) {
        let Some((body, part)) = self.part(c.robot) else { return };
        let wall = self.wall_name(c.wall).unwrap_or("?").to_owned();
        self.events.push(ContactEvent {
            kind,
            time_s,
            step,
            body: BODY_NAMES[body],
            part,
            wall,
            point_m: c.last_point,
            penetration_m: c.max_penetration,
        });
    }

    /// The robot's colliders and the bodies they belong to.
    pub fn parts(&self) -> impl Iterator<Item = (ColliderHandle, usize)> + Clone + '_ {
        self.parts.iter().map(|(h, b, _)| (*h, *b))
    }

    /// After a physics step: turns collision events into contact records, tracks
    /// penetration of ongoing contacts, and updates the clearance minima.
    pub fn after_step(
        &mut self,
        narrow: &NarrowPhase,
        colliders: &ColliderSet,
        time_s: f64,
        step: u64,
        dt: f64,
        states: &[BodyState; 3],
    ) {
        // rapier reports a pair as soon as a contact point lies within its prediction
        // distance; a contact here is a real touch: the deepest point within TOUCH_M.
        while let Ok(ev) = self.rx.try_recv() {
            let (a, b) = (ev.collider1(), ev.collider2());
            let (robot, wall) = if self.part(a).is_some() { (a, b) } else { (b, a) };
            if self.part(robot).is_none() || self.wall_name(wall).is_none() {
                continue;
            }
            let known = self.active.iter().position(|c| c.robot == robot && c.wall == wall);
            match (ev.started(), known) {
                (true, None) => self.active.push(Active {
                    robot,
                    wall,
                    touching: false,
                    max_penetration: 0.0,
                    pen_now: 0.0,
                    last_point: [f64::NAN; 2],
                }),
                (false, Some(i)) => {
                    let c = self.active.swap_remove(i);
                    if c.touching {
                        self.push_event(ContactKind::End, &c, time_s, step);
                    }
                }
                _ => {}
            }
        }
        for k in 0..self.active.len() {
            let (r, w) = (self.active[k].robot, self.active[k].wall);
            let Some((pen, point, touching)) = Self::deepest(narrow, colliders, r, w) else {
                continue;
            };
            let was = self.active[k].touching;
            {
                let c = &mut self.active[k];
                if touching {
                    c.max_penetration = if was { c.max_penetration.max(pen) } else { pen };
                    c.last_point = point;
                }
                c.pen_now = if touching { pen } else { 0.0 };
                c.touching = touching;
            }
            if touching != was {
                let c = &self.active[k];
                let kind = if touching { ContactKind::Start } else { ContactKind::End };
                let ev = Active {
                    robot: c.robot,
                    wall: c.wall,
                    touching,
                    max_penetration: c.max_penetration,
                    pen_now: c.pen_now,
                    last_point: c.last_point,
                };
                self.push_event(kind, &ev, time_s, step);
            }
        }
        for i in 0..3 {
            let s = &states[i];
            self.odometer[i] += (s.vel.norm() + s.omega_rad_s.abs() * self.radius[i]) * dt;
            if self.last[i] - (self.odometer[i] - self.last_at[i]) < self.min[i] {
                let c = self.body_clearance(colliders, i);
                self.last[i] = c;
                self.last_at[i] = self.odometer[i];
                self.min[i] = self.min[i].min(c);
            }
        }
    }

    /// The deepest penetration of a wall at the last step: (body index, part, depth in m).
    pub fn deepest_now(&self) -> Option<(usize, &'static str, f64)> {
        self.active
            .iter()
            .filter(|c| c.touching)
            .filter_map(|c| self.part(c.robot).map(|(b, p)| (b, p, c.pen_now)))
            .max_by(|a, b| a.2.total_cmp(&b.2))
    }

    /// Contacts still going on: (body, part, wall).
    pub fn ongoing(&self) -> Vec<(&'static str, &'static str, String)> {
        self.active
            .iter()
            .filter(|c| c.touching)
            .filter_map(|c| {
                let (b, p) = self.part(c.robot)?;
                Some((BODY_NAMES[b], p, self.wall_name(c.wall)?.to_owned()))
            })
            .collect()
    }

    /// Minimum clearances so far.
    pub fn min_clearance(&self) -> Clearance {
        let [m1, m2, l] = self.min;
        Clearance {
            module1: m1,
            module2: m2,
            link: l,
            overall: m1.min(m2).min(l),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::corridor::Wall;
    use nalgebra::Vector2;

    /// The bucketed clearance against measuring every wall: 300 short walls scattered
    /// over 40 x 30 m and one long one across them, a box part at 200 poses over and
    /// beyond them; the same distances to f32 rounding.
    #[test]
    fn the_bucketed_clearance_is_the_least_distance_to_every_wall() {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut walls: Vec<Wall> = (0..300)
            .map(|k| {
                let p = Vector2::new(40.0 * rnd(), 30.0 * rnd());
                let q = p + Vector2::new(rnd() - 0.5, rnd() - 0.5);
                Wall {
                    name: format!("wall {k}"),
                    points: vec![p, q, q + Vector2::new(0.2, 0.0)],
                }
            })
            .collect();
        walls.push(Wall {
            name: "long".into(),
            points: vec![Vector2::new(-5.0, 15.0), Vector2::new(45.0, 16.0)],
        });
        let corridor = Corridor {
            walls,
            segments: Vec::new(),
            corners: Vec::new(),
            map: None,
        };
        for _ in 0..200 {
            let at = Vector2::new(60.0 * rnd() - 10.0, 50.0 * rnd() - 10.0);
            let mut colliders = ColliderSet::new();
            let part = colliders.insert(
                ColliderBuilder::cuboid(0.3, 0.1)
                    .translation(rapier2d::math::Vector::new(at.x as f32, at.y as f32))
                    .rotation((6.0 * rnd()) as f32)
                    .build(),
            );
            let monitor = ContactMonitor::new(&corridor, &mut colliders, vec![(part, 0, "track")], [0.4; 3]);
            let fast = monitor.clearance_now(&colliders)[0];
            let c = &colliders[part];
            let all = monitor
                .walls
                .iter()
                .filter_map(|(w, _)| {
                    let wc = &colliders[*w];
                    parry2d::query::distance(c.position(), c.shape(), wc.position(), wc.shape()).ok()
                })
                .map(|d| d.distance.max(0.0) as f64)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(fast, all, "at {at:?}");
        }
    }
}
