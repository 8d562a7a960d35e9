//! The ice-grain texture as the integrator reads it: `K_s` and the grain's mirror facet,
//! from the texture crate's cellular grain field (seed 6.2's specular 2-D texture of ice
//! grains, made a solid texture so it has no seams).
//!
//! The shading normal of the specular lobe is the grain's own mirror facet, a random
//! direction turned to the outer side of the surface: grains in snow lie every which way, so
//! facets take any orientation over the hemisphere, and each grain flashes only when its
//! facet mirrors the sun into the eye. Sparkles move with sun and view, and appear whatever
//! the angle between sun, surface and eye (a tilt limited around the normal would leave
//! a low sun or a grazing view without any).

use glam::Vec3;
use snowscape_texture::{GrainParams, GrainTexture, TextureError};

use crate::RenderParams;
use crate::integrator::GrainLookup;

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
        Ok(Self {
            tex: GrainTexture::try_new(g, seed)?,
        })
    }
}

impl GrainLookup for Grains {
    #[inline]
    fn lookup(&self, p: Vec3, n: Vec3) -> (f32, Vec3) {
        let g = self.tex.grain_at(p);
        let facet = if g.facet.dot(n) < 0.0 {
            -g.facet
        } else {
            g.facet
        };
        (g.k_s, facet)
    }
}
