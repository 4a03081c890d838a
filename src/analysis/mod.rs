//! What the simulator is for, on top of single runs: the paper's safe-turn geometry
//! ([`safety`]), its validation against simulated manoeuvres ([`validate`]), the
//! energy-optimal turn and Table 2 ([`optimize`]), time-step accuracy ([`accuracy`]) and
//! the reproduction report ([`report`]). Scenes are built here as typed values.
//!
//! Layer 11 of docs/ARCHITECTURE.md: imports every layer but `cli`.

pub mod accuracy;
pub mod bench;
pub mod design;
pub mod drive;
pub mod env;
pub mod fit;
pub mod optimize;
pub mod reach;
pub mod report;
pub mod route;
pub mod safety;
pub mod scenes;
pub mod steady;
pub mod validate;
pub mod widened;
