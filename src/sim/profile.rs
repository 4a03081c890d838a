//! Where a simulation's time goes, stage by stage (`ameoba bench`): our own stages timed
//! with the clock, rapier's from its counters (zero unless built with the `profile`
//! feature, which turns on rapier's `profiler`), accumulated over the steps since
//! [`crate::sim::Simulation::enable_profile`].

use std::time::Duration;

use rapier2d::counters::Counters;

/// Time per stage summed over the profiled steps, and the contacts the solver saw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Profile {
    /// Steps profiled.
    pub steps: u64,
    /// Guards, the controller and the joint actuators' PID.
    pub controller: Duration,
    /// The ground model (and, with the implicit integrator, its solve).
    pub ground: Duration,
    /// `PhysicsPipeline::step` as a whole.
    pub rapier: Duration,
    /// The wall contact monitor and the post-step guards.
    pub contacts: Duration,
    /// The energy ledger and the constraint and contact impulse readback.
    pub ledger: Duration,
    /// rapier's stages (its counters): collision detection (broad and narrow phase).
    pub rapier_collision: Duration,
    /// rapier: island construction and constraint collection.
    pub rapier_islands: Duration,
    /// rapier: the constraint solver (velocity solve and position integration).
    pub rapier_solver: Duration,
    /// rapier: continuous collision detection.
    pub rapier_ccd: Duration,
    /// rapier: applying user changes and updating body and collider data.
    pub rapier_update: Duration,
    /// Solver contact points over all steps.
    pub solver_contacts: u64,
}

fn ms(d: f64) -> Duration {
    Duration::from_secs_f64((d * 1e-3).max(0.0))
}

impl Profile {
    /// Adds one step: our stages `[controller, ground, rapier, contacts, ledger]`, rapier's
    /// counters of that step, and its solver contact points.
    pub fn add_step(&mut self, stages: [Duration; 5], counters: &Counters, contacts: usize) {
        self.steps += 1;
        self.controller += stages[0];
        self.ground += stages[1];
        self.rapier += stages[2];
        self.contacts += stages[3];
        self.ledger += stages[4];
        let s = &counters.stages;
        self.rapier_collision += ms(s.collision_detection_time.time_ms());
        self.rapier_islands +=
            ms(s.island_construction_time.time_ms() + s.island_constraints_collection_time.time_ms());
        self.rapier_solver += ms(s.solver_time.time_ms());
        self.rapier_ccd += ms(s.ccd_time.time_ms());
        self.rapier_update += ms(s.update_time.time_ms() + s.user_changes.time_ms());
        self.solver_contacts += contacts as u64;
    }

    /// Our stages and the whole step, summed.
    pub fn total(&self) -> Duration {
        self.controller + self.ground + self.rapier + self.contacts + self.ledger
    }
}
