//! The parameter tables of the snowscape stages, in one place that the scene and every stage
//! can name without depending on each other.
//!
//! - [`snowfall`]: the `[snowfall]` table (two virtual temperatures, depth, wind, vortices),
//!   read by the accumulation stage and the snowfall animation;
//! - [`animation`]: the `[snowfall.animation]` table (duration, flakes, shutter, lens,
//!   time-lapse, camera path), read by the snowfall animation;
//! - [`drift`]: the `[snowfall.drift]` table (how long the wind moves the landed snow, its
//!   threshold, open or tiled sides), read by the accumulation stage;
//! - [`render`]: the `[render]` table (the symbols of the seed's equation (26)), read by the
//!   render stage;
//! - [`melt`]: the `[melt]` table (air, clouds, wind, warm objects, duration), read by the
//!   melt stage;
//! - [`snow_type`]: the kind of snow (new, compacted, granular) that the ice-grain texture and
//!   the renderer look at;
//! - [`solar`]: where the sun stands for a place and a moment (the scene reads `[sun]` with
//!   it; the melt stage moves the sun through its hours with it).
//!
//! Promise: plain data with a default for every key and serde derives that reject unknown
//! keys; each table's `check` records every out-of-range value with its key path, so the
//! scene crate can point at the offending line. Nothing here allocates beyond the tables
//! themselves or depends on a stage crate.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod animation;
pub mod drift;
pub mod melt;
pub mod render;
pub mod snow_type;
pub mod snowfall;
pub mod solar;

pub use animation::{AnimationParams, CameraKey, OrientationData};
pub use drift::{DriftBoundary, DriftParams};
pub use melt::{HeatSource, MeltParams};
pub use render::{RenderMode, RenderParams};
pub use snow_type::SnowType;
pub use snowfall::{SnowfallParams, Vortex, WindPreset};
