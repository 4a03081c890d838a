//! Many runs: parameter sweeps over any scene field, run in parallel with the most
//! expensive first, one CSV row per run in grid order; shards and their merge.

pub mod csv;
pub mod journal;
pub mod par;
pub mod sweep;
