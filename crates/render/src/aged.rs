//! The look of snow the melt has worked on: where the melt stage's grains are coarser than
//! the scene's, the snow draws as wet, coarse melt forms (ざらめ雪).
//!
//! Promise: plain data in ([`RenderInput::grain`](crate::RenderInput), the melt stage's
//! `melt_grain.npy`), no reach into the melt stage. At a surface point the metamorphism
//! `m` (0 = the scene's snow, 1 = melt forms) is read from the grains of the voxels around it
//! (the largest of the eight whose centres surround the point, so a surface drawn between
//! voxel centres still finds its snow): `m = (g − g_scene) / (1 mm − g_scene)`, clamped to
//! 0..1. Melt forms glint as granular snow does (more grains with facets, a wider cone;
//! [`crate::grain`]), and their diffuse albedo is 8 % lower: the visible albedo of snow falls
//! from about 0.97 to 0.90 as the grain radius grows from 0.05 to 1 mm (Warren 1982, Rev.
//! Geophys. 20, fig. 7); liquid water darkens it mainly through the larger grains.

use crate::RenderParams;
use crate::grain::Grains;
use glam::Vec3;
use snowscape_core::{Grid3, GridSpec};
use snowscape_params::SnowType;
use snowscape_texture::{GrainParams, TextureError};

/// Grain diameter at which snow counts as fully turned to melt forms, m.
pub const MELT_FORM_GRAIN: f32 = 1.0e-3;

/// Relative loss of diffuse albedo of melt forms against new snow.
pub const ALBEDO_LOSS: f32 = 0.08;

/// The melt's grains and the coarse snow they turn into.
pub struct Aged<'a> {
    grain: &'a Grid3<f32>,
    spec: GridSpec,
    /// The scene's grain diameter, m.
    base: f32,
    /// Glints of melt forms.
    pub coarse: Grains,
}

impl<'a> Aged<'a> {
    /// The look of the grains `grain` (diameter per voxel of `spec`, m) for a render with
    /// `params` and `seed`.
    pub fn new(
        grain: &'a Grid3<f32>,
        spec: GridSpec,
        params: &RenderParams,
        seed: u64,
    ) -> Result<Self, TextureError> {
        let base = if params.grain_size > 0.0 {
            params.grain_size
        } else {
            GrainParams::for_type(params.snow_type).grain_size_mm * 1e-3
        };
        let coarse_params = RenderParams {
            snow_type: SnowType::Granular,
            grain_size: 0.0,
            ..params.clone()
        };
        Ok(Self {
            grain,
            spec,
            base,
            coarse: Grains::new(&coarse_params, seed ^ 0x6d65_6c74)?,
        })
    }

    /// Metamorphism at world point `p`: 0 the scene's snow .. 1 melt forms.
    #[inline]
    pub fn metamorphism(&self, p: Vec3) -> f32 {
        let q = self.spec.to_voxel(p) - Vec3::splat(0.5);
        let base = q.floor().as_ivec3();
        let mut g = 0.0f32;
        for corner in 0..8 {
            let c = base + glam::IVec3::new(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
            if let Some(&v) = self.grain.get_checked(c) {
                g = g.max(v);
            }
        }
        ((g - self.base) / (MELT_FORM_GRAIN - self.base).max(1e-4)).clamp(0.0, 1.0)
    }
}
