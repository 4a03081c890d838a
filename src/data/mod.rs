//! The data of a compiled scene, low enough for every layer to use: robot geometry and
//! footprints, corridor shapes, ground parameters, controller plans and body states.
//! Plain values and the geometry formulas of docs/MODEL.md; no rapier world, no controller.
//!
//! Layer 3 of docs/ARCHITECTURE.md: imports only `spec` (and `error`).

pub mod corridor;
pub mod footprint;
pub mod golden;
pub mod ground;
pub mod map;
pub mod plan;
pub mod robot;
pub mod state;
