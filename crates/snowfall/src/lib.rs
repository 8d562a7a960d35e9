//! Wind (vortex field), flakes and snow accumulation controlled by two virtual temperatures.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod params;

pub use params::{SnowfallParams, Vortex};
