//! What leaves the process: files written under a temporary name and renamed when
//! complete, trajectory CSVs, Rerun recordings and plots. A new recorded entity goes into
//! [`record`].
//!
//! Layer 9 of docs/ARCHITECTURE.md, above the run entry and below `batch` and
//! `analysis` (sweeps write files, the report draws plots).

pub mod figures;
pub mod files;
pub mod map_picture;
pub mod plot;
pub mod record;
pub mod rr;
pub mod rrd_file;
pub mod scaffold;
