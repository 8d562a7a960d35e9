//! The ice-grain texture as the integrator reads it: `K_s` and the grain's mirror facet,
//! from the texture crate's cellular grain field (seed 6.2's specular 2-D texture of ice
//! grains, made a solid texture so it has no seams).
//!
//! The shading normal of the specular lobe is the surface normal tilted toward the grain's
//! random facet by at most `atan(FACET_TILT)` ≈ 17°: each grain then flashes only when its
//! facet mirrors the sun into the eye, so sparkles move with sun and view.

use glam::Vec3;
use snowscape_texture::{GrainParams, GrainTexture, TextureError};

use crate::RenderParams;
use crate::integrator::GrainLookup;

/// Tangent of the largest facet tilt.
const FACET_TILT: f32 = 0.3;

/// The grain texture of a render.
pub struct Grains {
    tex: GrainTexture,
}

impl Grains {
    /// The grains for `params` (`grain_size` 0 takes the snow type's own) and `seed`.
    pub fn new(params: &RenderParams, seed: u64) -> Result<Self, TextureError> {
        let mut g = GrainParams::for_type(params.snow_type);
        if params.grain_size > 0.0 {
            g.grain_size_mm = params.grain_size * 1e3;
        }
        Ok(Self { tex: GrainTexture::try_new(g, seed)? })
    }
}

impl GrainLookup for Grains {
    #[inline]
    fn lookup(&self, p: Vec3, n: Vec3) -> (f32, Vec3) {
        let g = self.tex.grain_at(p);
        (g.k_s, g.facet_normal(n, FACET_TILT))
    }
}
