//! What the user wrote: scene, corridor and sweep files, angles in radians or pi
//! multiples, `--set` overrides, and the source locations that let the compile step
//! point at the line of a field it rejects. Nothing here checks ranges or physics; that
//! is [`crate::model`]. A new scene field starts in [`scene`].
//!
//! Layer 2 of docs/ARCHITECTURE.md: imports only `error`.

pub mod angle;
pub mod corridor;
pub mod design;
pub mod measured;
pub mod occupancy;
pub mod reference;
pub mod scene;
pub mod schema;
pub mod source;
pub mod sweep;
