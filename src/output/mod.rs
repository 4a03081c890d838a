//! What leaves the process: files written under a temporary name and renamed when
//! complete, trajectory CSVs, Rerun recordings and plots. A new recorded entity goes into
//! [`record`].

pub mod files;
pub mod plot;
pub mod record;
pub mod rrd_file;
