//! `ameoba`: a physics simulator of the Ameoba-II transformable tracked robot steering in
//! line configuration through narrow spaces (Wang, Ma, Li, Li, Robot 37(2), 2015).
//!
//! Pipeline: scene file ([`scene`]) -> compile ([`model`]) -> rapier2d world
//! ([`sim`]) stepped with a track-ground force model ([`ground`]) and a controller
//! ([`control`]) -> measurements ([`fit`], [`summary`]). Frames and signs follow
//! `MODEL.md` section 2 (see [`robot`]).

#![warn(missing_docs)]

pub mod accuracy;
pub mod angle;
pub mod cli;
pub mod cli_sweep;
pub mod contact;
pub mod control;
pub mod corridor;
pub mod error;
pub mod fit;
pub mod footprint;
pub mod ground;
pub mod interrupt;
pub mod manoeuvre;
pub mod model;
pub mod optimize;
pub mod output;
pub mod par;
pub mod plot;
pub mod record;
pub mod report;
pub mod robot;
pub mod rrd_file;
pub mod safety;
pub mod scene;
pub mod sim;
pub mod summary;
pub mod sweep;
pub mod validate;
