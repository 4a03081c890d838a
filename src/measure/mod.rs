//! Measurements of a run: the steady-turn circle fit and the summary (every field of
//! `ameoba run --json`, the energy ledger's totals, the `[expect]` checks). A new summary
//! field goes into [`summary::Summary`].
//!
//! Layer 7 of docs/ARCHITECTURE.md: imports `sim`, `model`, `data`, `spec` and `error`.

mod expect;
pub mod fit;
pub mod golden;
pub mod summary;
mod text;
