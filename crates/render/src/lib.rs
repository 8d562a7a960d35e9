//! Snow-cover rendering by the seed's equation (26): Lambert surface with ice-grain glints
//! plus single-scattering volume rendering of the tiled 1/f noise.
//!
//! [`render`] takes the snow grid, the obstacles and ground as triangle meshes, a camera and
//! the sun, and returns linear pictures: mode `full` (the whole equation), `polygon` (its
//! surface terms only) or `both` (side by side as in the seed's figure 38). [`to_srgb8`]
//! turns a picture into 8-bit sRGB through a filmic tone curve. The pieces are reusable:
//! [`scatter::FacetShading`] (the flake shading function), [`sky`], [`tonemap`],
//! [`transmittance::TransmittanceGrid`].
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod aerial;
pub mod aged;
pub mod aov;
pub mod cover;
pub mod diffusion;
pub mod error;
pub mod film;
pub mod flake_texture;
pub mod flakes;
pub mod grain;
pub mod integrator;
pub mod lattice;
pub mod prefilter;
pub mod primary;
pub mod render;
pub mod scatter;
pub mod sky;
pub mod skyvis;
pub mod sun_shadow;
pub mod surround;
pub mod tonemap;
pub mod transmittance;
pub mod volume;
pub mod world;

pub use aov::Passes;
pub use error::RenderError;
pub use render::{
    RenderInput, RenderObject, RenderOutput, RenderStats, estimate_memory, render, render_backdrop,
};
pub use scatter::FacetShading;
/// The stage's parameters, defined in `snowscape-params` so the scene can name them.
pub use snowscape_params::{RenderMode, RenderParams, SnowType};
pub use tonemap::to_srgb8;

/// A linear RGB picture (exposed, before the tone curve), top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearImage {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Pixels, row-major from the top-left.
    pub rgb: Vec<[f32; 3]>,
}
