//! Wall contacts and clearances: every contact start and end between a robot part and a
//! wall (time, point, penetration), and each body's minimum clearance to the walls over
//! the run, from parry distance queries.
//!
//! Clearance queries are skipped while a bound proves they cannot lower the minimum: a
//! body whose clearance was `c` when last measured, and which has since moved by at most
//! `D` (speed plus yaw rate times its radius, summed over the steps), is at least `c - D`
//! from every wall; only when `c - D` drops below the minimum found so far is it measured
//! again. The minimum is therefore exact at step resolution.

use std::sync::mpsc::{Receiver, channel};

use rapier2d::prelude::*;
use serde::Serialize;

use crate::corridor::Corridor;
use crate::ground::BodyState;
use crate::sim::{BODY_NAMES, ROBOT_GROUP, WALL_GROUP};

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
    max_penetration: f64,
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
    travel: [f64; 3],
    radius: [f64; 3],
}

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
            travel: [0.0; 3],
            radius,
        }
    }

    /// The event handler to pass to the physics step.
    pub fn collector(&self) -> &ChannelEventCollector {
        &self.collector
    }

    /// Current clearance of each body to the walls (exact, m).
    pub fn clearance_now(&self, colliders: &ColliderSet) -> [f64; 3] {
        let mut out = [f64::INFINITY; 3];
        for (h, body, _) in &self.parts {
            let c = &colliders[*h];
            for (w, _) in &self.walls {
                let wc = &colliders[*w];
                if let Ok(d) = parry2d::query::distance(c.position(), c.shape(), wc.position(), wc.shape()) {
                    out[*body] = out[*body].min(d.distance.max(0.0) as f64);
                }
            }
        }
        out
    }

    fn body_clearance(&self, colliders: &ColliderSet, body: usize) -> f64 {
        let mut m = f64::INFINITY;
        for (h, b, _) in &self.parts {
            if *b != body {
                continue;
            }
            let c = &colliders[*h];
            for (w, _) in &self.walls {
                let wc = &colliders[*w];
                if let Ok(d) = parry2d::query::distance(c.position(), c.shape(), wc.position(), wc.shape()) {
                    m = m.min(d.distance.max(0.0) as f64);
                }
            }
        }
        m
    }

    fn part(&self, h: ColliderHandle) -> Option<(usize, &'static str)> {
        self.parts.iter().find(|(p, _, _)| *p == h).map(|(_, b, n)| (*b, *n))
    }

    fn wall_name(&self, h: ColliderHandle) -> Option<&str> {
        self.walls.iter().find(|(w, _)| *w == h).map(|(_, n)| n.as_str())
    }

    fn deepest(
        narrow: &NarrowPhase,
        colliders: &ColliderSet,
        robot: ColliderHandle,
        wall: ColliderHandle,
    ) -> Option<(f64, [f64; 2])> {
        let pair = narrow.contact_pair(robot, wall)?;
        let (_, contact) = pair.find_deepest_contact()?;
        let owner = if pair.collider1 == robot { robot } else { wall };
        let p = colliders[owner].position() * contact.local_p1;
        Some(((-contact.dist).max(0.0) as f64, [p.x as f64, p.y as f64]))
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
        while let Ok(ev) = self.rx.try_recv() {
            let (a, b) = (ev.collider1(), ev.collider2());
            let (robot, wall) = if self.part(a).is_some() { (a, b) } else { (b, a) };
            let (Some((body, part)), Some(wall_name)) = (self.part(robot), self.wall_name(wall).map(str::to_owned))
            else {
                continue;
            };
            if ev.started() {
                let (pen, point) = Self::deepest(narrow, colliders, robot, wall).unwrap_or((0.0, [f64::NAN; 2]));
                self.active.push(Active {
                    robot,
                    wall,
                    max_penetration: pen,
                    last_point: point,
                });
                self.events.push(ContactEvent {
                    kind: ContactKind::Start,
                    time_s,
                    step,
                    body: BODY_NAMES[body],
                    part,
                    wall: wall_name,
                    point_m: point,
                    penetration_m: pen,
                });
            } else if let Some(i) = self.active.iter().position(|c| c.robot == robot && c.wall == wall) {
                let c = self.active.swap_remove(i);
                self.events.push(ContactEvent {
                    kind: ContactKind::End,
                    time_s,
                    step,
                    body: BODY_NAMES[body],
                    part,
                    wall: wall_name,
                    point_m: c.last_point,
                    penetration_m: c.max_penetration,
                });
            }
        }
        for k in 0..self.active.len() {
            let (r, w) = (self.active[k].robot, self.active[k].wall);
            if let Some((pen, point)) = Self::deepest(narrow, colliders, r, w) {
                let c = &mut self.active[k];
                c.max_penetration = c.max_penetration.max(pen);
                c.last_point = point;
            }
        }
        for i in 0..3 {
            let s = &states[i];
            self.travel[i] += (s.vel.norm() + s.omega_rad_s.abs() * self.radius[i]) * dt;
            if self.last[i] - self.travel[i] < self.min[i] {
                let c = self.body_clearance(colliders, i);
                self.last[i] = c;
                self.travel[i] = 0.0;
                self.min[i] = self.min[i].min(c);
            }
        }
    }

    /// Contacts still going on: (body, part, wall).
    pub fn ongoing(&self) -> Vec<(&'static str, &'static str, String)> {
        self.active
            .iter()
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
