//! `ameoba`: a physics simulator of the Ameoba-II transformable tracked robot steering in
//! line configuration through narrow spaces (Wang, Ma, Li, Li, Robot 37(2), 2015).
//!
//! The crate is layered; each module imports only the ones listed before it
//! (`docs/ARCHITECTURE.md`, enforced by `tests/it/layers.rs`):
//!
//! 1. [`error`], [`interrupt`]: error types and the interrupt flag, used by every layer;
//! 2. [`spec`]: what the user wrote (scene, corridor and sweep files, angles, `--set`);
//! 3. [`data`]: the data of a compiled scene (robot, footprint, corridor shapes, ground
//!    parameters, controller plans, body states);
//! 4. [`model`]: the compile step, spec -> validated, immutable [`model::Model`];
//! 5. [`control`]: the controllers that turn plans and observations into commands;
//! 6. [`sim`]: the rapier world, the step, ground force models, contacts, guards, ledger;
//! 7. [`measure`]: the steady-turn fit and the run summary;
//! 8. [`run`]: the one run entry (simulate, summarise, with an optional observer);
//! 9. [`output`]: atomic files, trajectories, recordings, plots;
//! 10. [`batch`]: sweeps, their scheduling and shards;
//! 11. [`analysis`]: safe-turn geometry, validation, the optimiser, accuracy, the report;
//! 12. [`cli`]: one file per command, flags to library calls and printing.
//!
//! Frames and signs follow `docs/MODEL.md` section 2 (see [`data::robot`]).

#![warn(missing_docs)]

pub mod error;
pub mod interrupt;

pub mod spec;

pub mod data;

pub mod model;

pub mod control;

pub mod sim;

pub mod measure;

pub mod run;

pub mod output;

pub mod batch;

pub mod analysis;

pub mod cli;
