//! Many runs: parameter sweeps over any scene field, run in parallel with the most
//! expensive first, one CSV row per run in grid order; shards and their merge; `check`,
//! the scenes' `[expect]` tables judged in parallel and reported for CI.
//!
//! Layer 10 of docs/ARCHITECTURE.md: imports `run`, `output`, `measure`, `sim`, `model`, `spec` and the base.

pub mod bless;
pub mod check;
pub mod csv;
pub mod journal;
pub mod par;
pub mod sweep;
