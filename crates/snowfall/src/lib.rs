//! Wind (vortex field), flakes and snow accumulation controlled by two virtual temperatures.
//!
//! Chapters 2 and 3 of Muraoka's thesis, reconstructed (docs/design.md section 6):
//!
//! - [`habit`]: cloud temperature → crystal habit, flake size, fall speed, wind coupling;
//! - [`density`]: ground temperature → fresh density, stickiness, repose, overhang;
//! - [`wind`]: the vortex field (mean wind, boundary layer, Lamb–Oseen elements, shedding);
//! - [`wind_grid`]: the field sampled on a coarse grid per frame, flowing around obstacles;
//! - [`drift`]: drifting snow, saltation under the solved wind, drifts and cornices;
//! - [`flow`]: the mean wind solved to a steady state (separation, screens, log profile);
//! - [`flake`]: one flake's equation of motion with implicit drag and flutter;
//! - [`accumulate`]: parcels released, flown and settled into the snow grid;
//! - [`animation`]: the snowfall animation's flakes, born over the camera's [`region`] (a
//!   box turned to the view, [`FlakeRegion`]), flown through the [`animation_wind`] (the
//!   grid for the whole animation, and beyond the domain), stopped by the [`cover_mask`],
//!   handed out frame by frame;
//! - [`snow`]: the stability rules (support, lateral hold, repose, sliding);
//! - [`report`]: the figures for `report.json`;
//! - [`testbed`]: solid grids of test and benchmark scenes (ground, box fills, a plate on a
//!   post, a snow fence) and the bench weather; the benches' lantern is the built-in scene.
//!
//! Entry points: [`accumulate()`] and [`estimate_memory`]; for the animation
//! [`flake_region`] ([`FlakeRegion`]), [`CoverMask`], [`Snowfall`] and
//! [`estimate_animation_memory`].
// Unsafe code only in `wind_grid::prefetch_line`, a cache hint that reads nothing.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod accumulate;
pub mod animation;
pub mod animation_wind;
pub mod checkpoint;
pub mod cover_mask;
pub mod density;
pub mod drift;
pub mod error;
pub mod flake;
pub mod flow;
pub mod habit;
pub mod region;
pub mod report;
pub mod snow;
pub mod testbed;
mod tiling;
mod transport;
pub mod wind;
pub mod wind_grid;

pub use accumulate::{
    Accumulation, Resumable, ResumePoint, Source, accumulate, accumulate_from,
    accumulate_resumable, accumulate_with_snapshots, estimate_memory,
};
pub use animation::{
    AnimationReport, FrameRun, Snowfall, estimate_memory as estimate_animation_memory,
};
pub use animation_wind::AnimationWind;
pub use checkpoint::{AccumulateCheckpoint, RESUMABLE_EVERY};
pub use cover_mask::{CoverMask, CoverView, Stop};
pub use density::SnowRules;
pub use error::SnowfallError;
pub use flake::Flake;
pub use habit::{FlakeType, Habit};
pub use region::{FlakeRegion, flake_region};
pub use report::AccumulateReport;
pub use snow::stability_violations;
/// The stage's parameters, defined in `snowscape-params` so the scene can name them.
pub use snowscape_params::{AnimationParams, SnowfallParams, Vortex, WindPreset};
pub use wind::VortexField;
pub use wind_grid::WindGrid;
