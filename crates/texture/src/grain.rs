//! The ice-grain specular texture of the snow surface (seed 6.2): sparse, very bright spots
//! where sunlit ice grains mirror the light, giving `K_s` of equation (26).
//!
//! Construction: the grains are the cells of a 3-D cellular (Worley) field in world space
//! ([`crate::worley`]), so the texture is a solid texture restricted to the surface. It
//! depends on the world position only, which makes it seam-free on every polygon and keeps
//! the grain size the same everywhere, whatever the mesh's triangles look like.
//!
//! Each grain gets, from a hash of its cell: whether it sparkles (probability `density`),
//! a peak `K_s` (0.7..1.0) if it does, a small base `K_s` (0.02..0.06) otherwise, and a
//! random mirror-facet orientation ([`Grain::facet`]) for view- and sun-dependent glints.
//! A sparkling grain is bright in a rounded spot about its centre (radius a fraction of the
//! grain radius that grows from new to granular snow) that fades to the base value before
//! the grain boundary, so `K_s` is continuous except for the small base step between grains.
//!
//! Grain size `d` is the stereological mean diameter `d = 1.5 L`, where `L` is the mean
//! linear intercept (mean chord) of the grains along lines through the snow: what a ruler
//! across a photograph of the snow measures, and exact for spheres (mean chord `2d/3`).

use crate::error::TextureError;
use crate::worley;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use snowscape_core::rng::{mix64, stage_key};
pub use snowscape_params::SnowType;

/// Jitter of the grain sites in their lattice cells (0 regular .. 1 anywhere): 0.8 keeps the
/// grains irregular but of similar size, like sorted snow grains.
const JITTER: f64 = 0.8;
/// Mean linear intercept of the Voronoi cells of the jittered lattice, in lattice cells
/// (measured by counting cell changes along 4000 random
/// lines of 100 cells each: 0.7009, ±0.001, from 5.7·10⁵ chords; the same count gives 0.6674
/// for the regular lattice, whose exact value is 2/3), so `d = 1.5 L` = this × 1.5 cells.
const INTERCEPT_PER_CELL: f64 = 0.7009;
/// Smallest and largest grain size accepted, mm.
pub const GRAIN_SIZE_MM: (f32, f32) = (0.05, 20.0);

/// Radius of a sparkling grain's bright spot as a fraction of the grain radius: the spots
/// grow from new to granular snow.
pub fn spot_fraction(snow_type: SnowType) -> f32 {
    match snow_type {
        SnowType::New => 0.45,
        SnowType::Compacted => 0.6,
        SnowType::Granular => 0.8,
    }
}

/// Parameters of the ice-grain texture.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GrainParams {
    /// Mean grain diameter `d = 1.5 ×` mean intercept, millimetres (0.05..=20).
    pub grain_size_mm: f32,
    /// Fraction of grains that sparkle (0..=1).
    pub density: f32,
    /// Kind of snow (sets the spot size; the defaults of the other two fields).
    pub snow_type: SnowType,
}

impl GrainParams {
    /// Defaults per kind of snow. Sizes follow the International Classification for Seasonal
    /// Snow on the Ground (Fierz et al. 2009): new snow fine (0.2–0.5 mm), rounded/compacted
    /// grains medium (0.5–1 mm), melt forms coarse (1–2 mm and more).
    pub fn for_type(snow_type: SnowType) -> GrainParams {
        let (grain_size_mm, density) = match snow_type {
            SnowType::New => (0.5, 0.05),
            SnowType::Compacted => (1.0, 0.10),
            SnowType::Granular => (2.0, 0.20),
        };
        GrainParams {
            grain_size_mm,
            density,
            snow_type,
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), TextureError> {
        let (min, max) = GRAIN_SIZE_MM;
        if !(self.grain_size_mm.is_finite() && (min..=max).contains(&self.grain_size_mm)) {
            return Err(TextureError::BadGrainSize {
                found: self.grain_size_mm,
                min,
                max,
            });
        }
        if !(self.density.is_finite() && (0.0..=1.0).contains(&self.density)) {
            return Err(TextureError::BadDensity(self.density));
        }
        Ok(())
    }
}

impl Default for GrainParams {
    fn default() -> Self {
        GrainParams::for_type(SnowType::New)
    }
}

/// The ice grain at a point of the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grain {
    /// Specular coefficient `K_s` (0..1): mostly small, near 1 in sparkle spots.
    pub k_s: f32,
    /// Unit normal of the grain's mirror facet, uniformly distributed over directions and
    /// fixed per grain (world axes); see [`Grain::facet_normal`] for the normal to shade with.
    pub facet: Vec3,
    /// 0 at the grain centre .. 1 at its boundary (`F1 / (F1 + distance to boundary)`).
    pub edge: f32,
    /// Whether this grain is one of the sparkling fraction.
    pub sparkles: bool,
    /// Centre of the grain, world coordinates (metres).
    pub centre: Vec3,
    /// Identity of the grain (stable for a seed).
    pub id: u64,
}

impl Grain {
    /// The surface normal `n` tilted by this grain's facet: `normalize(n + tilt · f_⊥)` where
    /// `f_⊥` is the facet direction's part across `n` and `tilt` the tangent of the largest
    /// tilt. Shading a Phong lobe with it makes a grain glint only when its facet mirrors the
    /// sun into the eye, so sparkles move with sun and view.
    pub fn facet_normal(&self, n: Vec3, tilt: f32) -> Vec3 {
        let f_perp = self.facet - self.facet.dot(n) * n;
        (n + tilt * f_perp).normalize_or(n)
    }
}

/// The ice-grain texture: a pure function of world position.
#[derive(Clone, Debug)]
pub struct GrainTexture {
    params: GrainParams,
    /// Lattice cell edge, metres.
    cell_m: f64,
    /// Sparkle spot radius, lattice cells.
    spot: f64,
    key: u64,
}

/// `[0, 1)` from 24 bits of a hash.
#[inline(always)]
fn unit(h: u64, shift: u32) -> f32 {
    ((h >> shift) & 0xFF_FFFF) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// 1 − smoothstep(a, b, x).
#[inline(always)]
fn fall(a: f32, b: f32, x: f32) -> f32 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    1.0 - t * t * (3.0 - 2.0 * t)
}

impl GrainTexture {
    /// The texture for `params` and `seed`. Out-of-range parameters are brought into range
    /// (NaN takes the snow type's default); use [`GrainTexture::try_new`] to reject them.
    pub fn new(params: GrainParams, seed: u64) -> GrainTexture {
        let def = GrainParams::for_type(params.snow_type);
        let (min, max) = GRAIN_SIZE_MM;
        let size = if params.grain_size_mm.is_nan() {
            def.grain_size_mm
        } else {
            params.grain_size_mm.clamp(min, max)
        };
        let density = if params.density.is_nan() {
            def.density
        } else {
            params.density.clamp(0.0, 1.0)
        };
        let params = GrainParams {
            grain_size_mm: size,
            density,
            snow_type: params.snow_type,
        };
        let d_m = size as f64 * 1e-3;
        let cell_m = d_m / (1.5 * INTERCEPT_PER_CELL);
        let spot = spot_fraction(params.snow_type) as f64 * 0.5 * d_m / cell_m;
        let key = mix64(seed ^ mix64(stage_key("grain")));
        GrainTexture {
            params,
            cell_m,
            spot,
            key,
        }
    }

    /// Like [`GrainTexture::new`], but an out-of-range parameter is an error.
    pub fn try_new(params: GrainParams, seed: u64) -> Result<GrainTexture, TextureError> {
        params.validate()?;
        Ok(GrainTexture::new(params, seed))
    }

    /// The parameters in use (after range limiting).
    pub fn params(&self) -> &GrainParams {
        &self.params
    }

    /// The grain at world point `p_world` (metres).
    pub fn grain_at(&self, p_world: Vec3) -> Grain {
        let q = p_world.as_dvec3() / self.cell_m;
        let near = worley::nearest(self.key, q, JITTER);
        let h = mix64(near.hash ^ 0xA076_1D64_78BD_642F);
        let sparkles = unit(h, 0) < self.params.density;
        let base = 0.02 + 0.04 * unit(h, 24);
        let peak = 0.7 + 0.3 * unit(h, 40);
        // Facet: uniform on the sphere (Archimedes: z uniform, azimuth uniform).
        let h2 = mix64(h);
        let z = 2.0 * unit(h2, 0) - 1.0;
        let phi = std::f32::consts::TAU * unit(h2, 24);
        let r = (1.0 - z * z).max(0.0).sqrt();
        let facet = Vec3::new(r * phi.cos(), r * phi.sin(), z);
        let edge = (near.f1 / (near.f1 + near.d_edge)).clamp(0.0, 1.0) as f32;
        let k_s = if sparkles {
            // Rounded spot about the centre, faded out before the boundary.
            let rho = (near.f1 / self.spot) as f32;
            let w = fall(0.55, 1.0, rho) * fall(0.8, 1.0, edge);
            base + (peak - base) * w
        } else {
            base
        };
        Grain {
            k_s,
            facet,
            edge,
            sparkles,
            centre: (near.site * self.cell_m).as_vec3(),
            id: near.hash,
        }
    }

    /// Specular coefficient `K_s` (0..1) at surface point `p_world`. `_n` (the surface
    /// normal) is part of the mapping contract of a 2-D texture on a polygon; this solid
    /// texture needs no projection, so the value depends on the position only — which is
    /// what makes it seam-free.
    #[inline]
    pub fn k_s(&self, p_world: Vec3, _n: Vec3) -> f32 {
        self.grain_at(p_world).k_s
    }

    /// Lattice cell edge of the grain field, metres (`d / (1.5 · 0.7009)`).
    pub fn cell_m(&self) -> f32 {
        self.cell_m as f32
    }
}
