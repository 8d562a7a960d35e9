//! The noise texture tiled periodically over the world (seed 6.2: "laid out periodically to
//! fill the region where snow exists").
//!
//! World point `p` (metres) maps to texel coordinates `fract(p / tile_m) · n`, so one tile of
//! edge `tile_m` holds the whole `n³` block and texel `(0, 0, 0)` sits at the world origin.
//! The fraction is taken in double precision, so points far from the origin keep their
//! sub-texel position.

use crate::error::TextureError;
use crate::noise::NoiseTexture;
use glam::Vec3;

/// A [`NoiseTexture`] repeated every `tile_m` metres along x, y and z.
#[derive(Clone, Debug)]
pub struct TiledNoise {
    /// The periodic block.
    pub texture: NoiseTexture,
    /// Edge of one tile in the world, metres (positive).
    pub tile_m: f32,
}

impl TiledNoise {
    /// Tiles `texture` every `tile_m` metres; `tile_m` must be positive and finite.
    pub fn new(texture: NoiseTexture, tile_m: f32) -> Result<TiledNoise, TextureError> {
        if !(tile_m.is_finite() && tile_m > 0.0) {
            return Err(TextureError::BadTile(tile_m));
        }
        Ok(TiledNoise { texture, tile_m })
    }

    /// Texel coordinates (in `0..n`) of world point `p_world`.
    #[inline]
    pub fn to_texel(&self, p_world: Vec3) -> Vec3 {
        let u = p_world.as_dvec3() / self.tile_m as f64;
        let f = u - u.floor();
        (f * self.texture.n() as f64).as_vec3()
    }

    /// Density ρ (0..1) at world point `p_world`, trilinear.
    #[inline]
    pub fn density(&self, p_world: Vec3) -> f32 {
        self.texture.sample(self.to_texel(p_world))
    }

    /// Sobel gradient of the density at `p_world`, per metre.
    #[inline]
    pub fn gradient_world(&self, p_world: Vec3) -> Vec3 {
        self.texture.gradient(self.to_texel(p_world)) * (self.texture.n() as f32 / self.tile_m)
    }

    /// Texel edge in metres.
    pub fn texel_m(&self) -> f32 {
        self.tile_m / self.texture.n() as f32
    }
}
