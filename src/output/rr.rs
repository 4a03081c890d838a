//! The Rerun SDK names the recordings use, in one place: `re_sdk` (the SDK alone) and the
//! archetypes, components and datatypes of `re_sdk_types`. The `rerun` crate is the same
//! SDK plus, whatever its features, a data-platform client with TLS and a viewer
//! database that writing or streaming a recording does not need (docs/PERFORMANCE.md,
//! "Build"); this module gives the recording code `rerun`'s names without them.

pub use re_sdk::log::TimeColumn;
pub use re_sdk::*;
pub use re_sdk_types::archetypes::*;
pub use re_sdk_types::components::{LineStrip2D, Text, TextLogLevel};
pub use re_sdk_types::datatypes::{Angle, RotationAxisAngle};
pub use re_sdk_types::{archetypes, components, datatypes};
