//! Snow-cover rendering by the seed's equation (26): Phong surface with ice-grain sparkle
//! plus single-scattering volume rendering of the tiled 1/f noise.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod params;

pub use params::{RenderMode, RenderParams};
