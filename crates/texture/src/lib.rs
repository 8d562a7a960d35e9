//! Snow textures of the seed's chapter 6.2: the 1/f-noise 3-D texture that stands for the
//! density variation inside the snow, and the ice-grain specular texture of its surface.
//!
//! - [`NoiseTexture`]: periodic `n³` texels 0..1 with power spectrum ∝ 1/f^β, by inverse
//!   DFT of a random-phase spectrum; trilinear [`NoiseTexture::sample`] and 3-D Sobel
//!   [`NoiseTexture::gradient`]. [`TiledNoise`] repeats it over the world every `tile_m`.
//! - [`GrainTexture`]: ice grains as a cellular solid texture in world units, giving `K_s`
//!   (sparse, very bright spots) and each grain's mirror facet for glints.
//!
//! Both are deterministic functions of their seed (via `snowscape_core::rng`), independent
//! of the number of threads.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod error;
mod fft3;
pub mod grain;
pub mod noise;
mod sobel;
pub mod spectrum;
pub mod tiled;
mod worley;

pub use error::TextureError;
pub use grain::{Grain, GrainParams, GrainTexture, SnowType};
pub use noise::NoiseTexture;
pub use spectrum::{radial_power_spectrum, spectral_slope};
pub use tiled::TiledNoise;
