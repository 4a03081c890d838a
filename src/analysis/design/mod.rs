//! The designer's question: which robot geometry to build for the corridors it must
//! pass. A design study (its file format in `spec::design`) names the base robot, the
//! robot fields to vary within bounds, the corners to pass and the objectives; the
//! search is a multi-objective evolutionary one ([`nsga`]) whose every candidate is
//! judged by simulation through the optimiser.

pub mod evaluate;
pub mod hypervolume;
pub mod nsga;
pub mod nsga3;
pub mod outputs;
pub mod run;
pub mod sample;
pub mod study;
