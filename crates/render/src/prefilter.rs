//! The volume term's shading filtered by pixel footprint: a pyramid of the tiled noise in
//! which each level holds, per texel, the mean density `ρ̄ = ⟨ρ⁺⟩` and the mean
//! density-weighted shading `⟨ρ⁺ S(n_ρ)⟩` of the finer texels it covers, where
//! `S(n) = π f(n, l, h₀) |n·l|` is the march's scattering term (crate::integrator) for the
//! render's sun `l`.
//!
//! Why shading and not the gradient: a mean of gradients has a random direction wherever the
//! noise has detail finer than the texel, so normalising it and shading would keep the full
//! contrast of the finest level at every distance (the classic normal-map filtering problem).
//! The volume's emission per step is `γ ρ Δs S(n_ρ)` (thin step), linear in `ρ S`, so its
//! average over a footprint is exactly the average of `ρ S`: that is what the levels store,
//! box-filtered 2×2×2 level to level (a mip pyramid, periodic like the texture).
//!
//! The sun is fixed for a render, so the diffuse part is exact. The specular lobe depends on
//! the half vector, which changes with the view: filtered levels use `h₀`, the half vector of
//! the camera's axis; level 0 (the unfiltered noise, where the footprint is under a texel)
//! keeps each ray's own. Promises: level 0 is not stored (the march reads the noise itself);
//! level `L` has `n / 2^L` texels per axis, down to 1; each level's mean of `ρ⁺` and of
//! `ρ⁺ S` equals the finest level's (box filtering conserves means).

use glam::Vec3;
use rayon::prelude::*;

use crate::volume::{NoiseVolume, floor_frac};

/// One level: `n³` texels of `(⟨ρ⁺⟩, ⟨ρ⁺ S⟩)`, C order.
#[derive(Clone, Debug)]
struct Level {
    n: usize,
    texels: Vec<[f32; 2]>,
}

/// The pyramid of filtered density and shading over the noise volume (levels 1 and up).
#[derive(Clone, Debug)]
pub struct ShadedPyramid {
    /// Texels per axis of the noise (level 0).
    n0: usize,
    /// Tile edge, m.
    tile_m: f32,
    /// Levels 1, 2, … (index 0 is level 1).
    levels: Vec<Level>,
}

impl ShadedPyramid {
    /// Builds the levels from the noise's texels, shading each texel's iso-density normal
    /// (`−∇ρ/|∇ρ|`, +y where the gradient vanishes) with `shade`.
    pub fn build(noise: &NoiseVolume, shade: impl Fn(Vec3) -> f32 + Sync) -> Self {
        let n0 = noise.n();
        // Level 0 as (ρ⁺, ρ⁺ S), then halve until one texel is left.
        let fine: Vec<[f32; 2]> = (0..n0 * n0 * n0)
            .into_par_iter()
            .map(|idx| {
                let t = noise.texel(idx);
                let rho = t.x.max(0.0);
                let n = Vec3::new(t.y, t.z, t.w).normalize_or(Vec3::Y);
                [rho, rho * shade(n)]
            })
            .collect();
        let mut levels = Vec::new();
        let (mut n, mut src) = (n0, fine);
        while n >= 2 && n % 2 == 0 {
            let m = n / 2;
            let texels: Vec<[f32; 2]> = (0..m * m * m)
                .into_par_iter()
                .map(|idx| {
                    let (i, j, k) = (idx / (m * m), (idx / m) % m, idx % m);
                    let mut acc = [0.0f32; 2];
                    for c in 0..8 {
                        let (a, b, d) = (2 * i + (c >> 2), 2 * j + ((c >> 1) & 1), 2 * k + (c & 1));
                        let t = src[(a * n + b) * n + d];
                        acc[0] += t[0];
                        acc[1] += t[1];
                    }
                    [acc[0] / 8.0, acc[1] / 8.0]
                })
                .collect();
            levels.push(Level {
                n: m,
                texels: texels.clone(),
            });
            (n, src) = (m, texels);
        }
        Self {
            n0,
            tile_m: noise.tile_m(),
            levels,
        }
    }

    /// Levels above 0.
    pub fn depth(&self) -> usize {
        self.levels.len()
    }

    /// Texel edge of level 0, m.
    pub fn texel_m(&self) -> f32 {
        self.tile_m / self.n0 as f32
    }

    /// The level of detail for a footprint of `width` metres: `log2(width / texel)`, at
    /// most the top level (≤ 0: finer than a texel, the noise itself).
    #[inline]
    pub fn lod(&self, width: f32) -> f32 {
        (width / self.texel_m())
            .log2()
            .min(self.levels.len() as f32)
    }

    /// `(⟨ρ⁺⟩, ⟨ρ⁺ S⟩)` of level `level` (1..=depth) at world point `p`, trilinear, periodic.
    /// Texel `I` of level `L` covers level-0 texels `2^L I ..= 2^L (I + 1) − 1`, so its
    /// centre sits at `((I + ½) 2^L − ½)` level-0 texels.
    #[inline]
    pub fn sample(&self, level: usize, p: Vec3) -> (f32, f32) {
        let lv = &self.levels[level - 1];
        let n = lv.n;
        let scale = (1usize << level) as f32;
        let f = (p * (self.n0 as f32 / self.tile_m) + Vec3::splat(0.5)) / scale - Vec3::splat(0.5);
        let (i0, w) = floor_frac(f);
        // n is a power of two (the texture's contract), so wrapping is a mask; rem_euclid
        // keeps any other n right.
        let wrap = |x: i32| {
            if n.is_power_of_two() {
                (x as usize) & (n - 1)
            } else {
                (x as i64).rem_euclid(n as i64) as usize
            }
        };
        let (x0, y0, z0) = (wrap(i0[0]), wrap(i0[1]), wrap(i0[2]));
        let (x1, y1, z1) = (wrap(i0[0] + 1), wrap(i0[1] + 1), wrap(i0[2] + 1));
        let t = |x: usize, y: usize, z: usize| lv.texels[(x * n + y) * n + z];
        let lerp =
            |a: [f32; 2], b: [f32; 2], s: f32| [a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s];
        let c00 = lerp(t(x0, y0, z0), t(x1, y0, z0), w.x);
        let c10 = lerp(t(x0, y1, z0), t(x1, y1, z0), w.x);
        let c01 = lerp(t(x0, y0, z1), t(x1, y0, z1), w.x);
        let c11 = lerp(t(x0, y1, z1), t(x1, y1, z1), w.x);
        let v = lerp(lerp(c00, c10, w.y), lerp(c01, c11, w.y), w.z);
        (v[0], v[1])
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.levels.iter().map(|l| l.texels.len() * 8).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise() -> NoiseVolume {
        let tex = snowscape_texture::NoiseTexture::generate(16, 2.0, 5).unwrap();
        let tiled = snowscape_texture::TiledNoise::new(tex, 0.4).unwrap();
        NoiseVolume::from_tiled(&tiled)
    }

    #[test]
    fn every_level_keeps_the_means_and_the_top_is_one_texel() {
        let v = noise();
        let shade = |n: Vec3| n.dot(Vec3::new(0.3, 0.8, 0.5).normalize()).abs();
        let p = ShadedPyramid::build(&v, shade);
        assert_eq!(p.depth(), 4, "16 → 8 → 4 → 2 → 1");
        let mean = |l: &Level| {
            let k = l.texels.len() as f64;
            (
                l.texels.iter().map(|t| t[0] as f64).sum::<f64>() / k,
                l.texels.iter().map(|t| t[1] as f64).sum::<f64>() / k,
            )
        };
        let top = mean(p.levels.last().unwrap());
        assert!(
            (top.0 - v.mean() as f64).abs() < 1e-5,
            "{top:?} vs {}",
            v.mean()
        );
        for l in &p.levels {
            let m = mean(l);
            assert!((m.0 - top.0).abs() < 1e-5 && (m.1 - top.1).abs() < 1e-5);
        }
        // The top level is constant everywhere (trilinear of one texel).
        let a = p.sample(4, Vec3::new(0.01, 0.2, 0.3));
        let b = p.sample(4, Vec3::new(-3.0, 0.7, 0.05));
        assert!((a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6);
    }

    #[test]
    fn level_one_at_a_texel_centre_is_the_mean_of_its_eight_children() {
        let v = noise();
        let shade = |_n: Vec3| 1.0;
        let p = ShadedPyramid::build(&v, shade);
        let h = 0.4 / 16.0;
        // Level-1 texel (1, 2, 3) covers level-0 texels 2..=3, 4..=5, 6..=7: centre at 2.5 … .
        let c = Vec3::new(2.5, 4.5, 6.5) * h;
        let (rho, rho_s) = p.sample(1, c);
        let mut want = 0.0;
        for a in 2..4 {
            for b in 4..6 {
                for d in 6..8 {
                    want += v.texel((a * 16 + b) * 16 + d).x.max(0.0) / 8.0;
                }
            }
        }
        assert!((rho - want).abs() < 1e-5, "{rho} vs {want}");
        assert!((rho_s - rho).abs() < 1e-6, "S = 1");
        // Periodic: one tile over, the same.
        let (r2, _) = p.sample(1, c + Vec3::new(0.4, -0.4, 0.8));
        assert!((r2 - rho).abs() < 1e-5);
    }
}
