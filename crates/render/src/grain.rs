//! Sparkles: the ice grains' mirror glints, filtered to the pixel footprint.
//!
//! The seed (6.2) maps a specular 2-D texture of ice grains onto the surface. Grains are far
//! smaller than a pixel (0.5–2 mm against a 2–6 mm footprint), so point-sampling the grain
//! texture aliases: it flashes wherever a sample happens to land on a grain whose facet
//! mirrors the sun. We evaluate the texture filtered over the footprint instead, as a count
//! of glinting grains (after the discrete-glint idea of Jakob et al. 2014, without their
//! hierarchy):
//!
//! - A fraction `density` of grains (5 % new, 10 % compacted, 20 % granular snow, from the
//!   texture crate's [`GrainParams`]) carries a flat facet, oriented uniformly over the
//!   hemisphere; it glints toward the eye when its normal lies within `δ` of the half vector
//!   `h` (the sun's disc and the facet's flatness: 0.4° new, 0.7° compacted, 1.2° granular,
//!   rounder grains glint over a wider cone), probability `p = 1 − cos δ`.
//! - The surface is cut into cubic cells of edge `c = g 2^L` (grain size `g`, the smallest
//!   power-of-two multiple at least the footprint width), so one cell is about one pixel at any
//!   distance. A cell holds `λ = density (c/g)² p` glinting grains on average; with
//!   probability `P = 1 − e^{−λ}` (a hash of the cell, the level and `h` binned by `2δ`, so
//!   sparkles move with sun and eye and stay fixed to the snow) it glints.
//! - A glinting cell returns `M / P`, where `M = density F / (4 h·l)` is the mean over random
//!   facets of a mirror of reflectance `F` = 0.05 (ice): the expected radiance per pixel is
//!   right at every resolution, and a glint is as bright as a grain's share of the footprint
//!   makes it (white at 1280×720, a few per scene for new snow, more for granular).
//!
//! Deterministic: every decision is a hash of `(seed, level, cell, h bin)`.

use glam::{IVec3, Vec3};
use snowscape_core::rng;
use snowscape_texture::{GrainParams, SnowType, TextureError};

use crate::RenderParams;

/// Reflectance of an ice facet (Fresnel at moderate incidence, n = 1.31).
pub const F_ICE: f32 = 0.05;

/// The grains of a render.
pub struct Grains {
    /// Mean grain diameter, m.
    g: f32,
    /// Fraction of grains that carry a mirror facet.
    density: f32,
    /// Facet tolerance `δ`, radians.
    delta: f32,
    seed: u64,
}

impl Grains {
    /// The grains for `params` (`grain_size` 0 takes the snow type's own) and `seed`.
    pub fn new(params: &RenderParams, seed: u64) -> Result<Self, TextureError> {
        let mut g = GrainParams::for_type(params.snow_type);
        if params.grain_size > 0.0 {
            // Metres to millimetres; the scene checked the range in metres, so a size written
            // as a bound stays in range despite the f32 rounding of the product.
            let (min, max) = snowscape_texture::grain::GRAIN_SIZE_MM;
            g.grain_size_mm = (params.grain_size * 1e3).clamp(min, max);
        }
        let delta_deg: f32 = match params.snow_type {
            SnowType::New => 0.4,
            SnowType::Compacted => 0.7,
            SnowType::Granular => 1.2,
        };
        g.validate()?;
        Ok(Self {
            g: g.grain_size_mm * 1e-3,
            density: g.density,
            delta: delta_deg.to_radians(),
            seed,
        })
    }

    /// Mean specular coverage `K_s` of the surface (the seed's `(1 − K_s)` weight of the
    /// volume term).
    pub fn k_s_mean(&self) -> f32 {
        self.density * F_ICE
    }

    /// Glint radiance per unit sun irradiance at surface point `p` (unit normal `n`, unit
    /// directions `l` to the sun and `v` to the eye), for a pixel footprint of width
    /// `footprint` metres on the surface.
    #[inline]
    pub fn glint(&self, p: Vec3, n: Vec3, l: Vec3, v: Vec3, footprint: f32) -> f32 {
        let h = (l + v).normalize_or_zero();
        let (hl, hn) = (h.dot(l), h.dot(n));
        if hn <= 0.0 || n.dot(l) <= 0.0 || n.dot(v) <= 0.0 || hl <= 1e-3 {
            return 0.0;
        }
        // Cell level: the smallest power-of-two multiple of the grain size ≥ the footprint.
        let ratio = (footprint / self.g).max(1.0);
        let level = ratio.log2().ceil().clamp(0.0, 30.0) as i32;
        let c = self.g * (1u32 << level) as f32;
        let p_facet = 1.0 - self.delta.cos();
        let lambda = self.density * (c / self.g).powi(2) * p_facet;
        let big_p = 1.0 - (-lambda).exp();
        if big_p <= 0.0 {
            return 0.0;
        }
        let cell = (p / c).floor().as_ivec3();
        let hb = (h / (2.0 * self.delta)).floor().as_ivec3();
        let key = |a: IVec3, salt: u64| {
            rng::mix64(
                salt ^ rng::mix64(a.x as u32 as u64)
                    ^ rng::mix64((a.y as u32 as u64) << 21)
                    ^ rng::mix64((a.z as u32 as u64) << 42),
            )
        };
        let index = key(cell, level as u64) ^ key(hb, 0x6862_696e);
        if rng::hash01(self.seed, "render-glint", index) >= big_p as f64 {
            return 0.0;
        }
        let m = self.density * F_ICE / (4.0 * hl);
        (m / big_p).min(1e3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mean glint over many cells matches `M` (energy), the hit rate matches `P`, and
    /// granular snow glints more often than new snow.
    #[test]
    fn glints_are_rare_bright_and_right_on_average() {
        let rate = |snow_type: SnowType| {
            let g = Grains::new(
                &RenderParams {
                    snow_type,
                    ..Default::default()
                },
                5,
            )
            .unwrap();
            let (n, l) = (Vec3::Y, Vec3::new(0.3, 0.6, 0.2).normalize());
            let (mut sum, mut hits) = (0.0f64, 0);
            let trials = 1_600_000;
            for i in 0..trials {
                // Sample points a cell apart, and wobble the eye so h bins change too.
                let p = Vec3::new((i % 1000) as f32, 0.0, (i / 1000) as f32) * 0.0041;
                let v = Vec3::new(-0.3 + 0.001 * (i % 7) as f32, 0.8, -0.1).normalize();
                let r = g.glint(p, n, l, v, 0.003);
                if r > 0.0 {
                    hits += 1;
                    assert!(r > 2.0, "a glint is bright: {r}");
                }
                sum += r as f64;
            }
            let h = (l + Vec3::new(-0.3, 0.8, -0.1).normalize()).normalize();
            let m = g.density * F_ICE / (4.0 * h.dot(l));
            let mean = sum / trials as f64;
            assert!(
                (mean / m as f64 - 1.0).abs() < 0.3,
                "{snow_type:?}: mean {mean} vs M {m} ({hits} glints)"
            );
            hits
        };
        let (new, granular) = (rate(SnowType::New), rate(SnowType::Granular));
        assert!(new > 5 && granular > new, "new {new}, granular {granular}");
    }
}
