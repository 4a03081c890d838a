//! Integration tests, all in one binary (every extra test binary links rapier again).

mod bad_input;
mod check;
mod cli;
mod common;
mod corridor;
mod determinism;
mod docs;
mod energy;
mod failure_modes;
mod fuzz_regressions;
mod guards;
mod implicit;
mod interrupt;
mod layers;
mod optimize;
mod outputs;
mod patch;
mod properties;
mod radius;
mod record;
mod schedule;
mod schema;
mod signs;
mod sweep;
mod text;
mod tuning;
