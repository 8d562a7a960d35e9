//! The film: every pixel traced at its centre, then pixels at edges or strong contrast traced
//! again with a stratified pattern and averaged (adaptive anti-aliasing).
//!
//! Deterministic: the sub-pixel positions of pixel `p` come from
//! `rng::hash01(seed, "render-aa", p · 64 + s)`, never from a thread's generator, and each
//! pixel is written by exactly one task, so any thread count gives the same picture. There is
//! no Monte Carlo estimate anywhere, so the picture carries no noise.

use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{Camera, Progress, rng};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::aov::{Accum, Passes, Pixel, camera_z};
use crate::integrator::{Integrator, Sample};
use crate::tonemap::filmic;

/// Display step (sRGB, 0..1) between neighbours above which a pixel is supersampled: about
/// 38 codes of 255, a visible edge rather than the snow's own fine texture.
const CONTRAST: f32 = 0.15;

/// Both pictures and how many camera rays they took.
pub struct Film {
    /// Full-method radiance per pixel.
    pub full: Vec<Vec3>,
    /// Polygon-only radiance per pixel.
    pub polygon: Vec<Vec3>,
    /// Distance from the eye to the nearest surface any of the pixel's samples hit, metres
    /// (infinite where every sample saw the sky): nothing behind it shows in any part of
    /// the pixel, so a flake composited behind this depth is hidden.
    pub depth: Vec<f32>,
    /// The passes for compositing, from the same samples ([`crate::aov`]).
    pub passes: Passes,
    /// Camera rays traced.
    pub rays: u64,
    /// Pixels that were supersampled.
    pub refined: u64,
}

/// Display value used to find contrast edges (after exposure, the tone curve and the sRGB
/// transfer, so a step is weighed as the eye sees it on screen).
#[inline]
fn display(c: Vec3, exposure: f32) -> f32 {
    crate::tonemap::srgb_oetf(filmic(crate::sky::luminance(c) * exposure))
}

/// One row of pass 2: full and polygon radiance, depth, the passes, and how many pixels were
/// refined.
type Row = (Vec<Vec3>, Vec<Vec3>, Vec<f32>, Passes, u64);

/// Renders the film with up to `spp` samples in pixels that need them.
pub fn render_film(
    integ: &Integrator,
    camera: &Camera,
    spp: u32,
    exposure: f32,
    seed: u64,
    progress: &dyn Progress,
) -> Film {
    let (w, h) = (camera.width as usize, camera.height as usize);
    // Pass 1 walks tiles of TILE × TILE pixels: neighbouring rays read the same cells of the
    // snow lattice, field, noise and transmittance grids while they are in cache.
    const TILE: usize = 16;
    let (tile_w, tile_h) = (TILE, TILE);
    let (tiles_x, tiles_y) = (w.div_ceil(tile_w), h.div_ceil(tile_h));
    let done = AtomicUsize::new(0);
    let total_units = tiles_x * tiles_y + h;
    let tick = || {
        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
        progress.set(d as f32 / total_units as f32);
    };

    // Pass 1: one sample at each pixel centre; the snow's first hits found by projection
    // where the camera allows it (crate::primary), else by walking each ray.
    let rays = crate::primary::pixel_rays(camera);
    let hits = integ.world.primary_hits(camera, &rays);
    let tiles: Vec<Vec<Sample>> = (0..tiles_x * tiles_y)
        .into_par_iter()
        .map(|t| {
            let (x0, y0) = ((t % tiles_x) * tile_w, (t / tiles_x) * tile_h);
            let mut out = Vec::with_capacity(tile_w * tile_h);
            for y in y0..(y0 + tile_h).min(h) {
                for x in x0..(x0 + tile_w).min(w) {
                    out.push(integ.trace_primary(&rays[y * w + x], &hits, y * w + x));
                }
            }
            tick();
            out
        })
        .collect();
    let mut first = vec![Sample::default(); w * h];
    for (t, samples) in tiles.into_iter().enumerate() {
        let (x0, y0) = ((t % tiles_x) * tile_w, (t / tiles_x) * tile_h);
        let tw = (x0 + tile_w).min(w) - x0;
        for (r, row) in samples.chunks(tw).enumerate() {
            first[(y0 + r) * w + x0..][..tw].copy_from_slice(row);
        }
    }

    // Pass 2: supersample pixels whose 8-neighbourhood changes surface or contrast.
    // Display values of both pictures, once per pixel.
    let disp: Vec<(f32, f32)> = first
        .par_iter()
        .map(|c| (display(c.full, exposure), display(c.polygon, exposure)))
        .collect();
    let needs = |x: usize, y: usize| -> bool {
        let c = &first[y * w + x];
        let (dc, dp) = disp[y * w + x];
        for (ox, oy) in [
            (-1i64, -1i64),
            (0, -1),
            (1, -1),
            (-1, 0),
            (1, 0),
            (-1, 1),
            (0, 1),
            (1, 1),
        ] {
            let (nx, ny) = (x as i64 + ox, y as i64 + oy);
            if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                continue;
            }
            let at = ny as usize * w + nx as usize;
            let (o, (df, dq)) = (&first[at], disp[at]);
            if o.id != c.id || (df - dc).abs() > CONTRAST || (dq - dp).abs() > CONTRAST {
                return true;
            }
        }
        false
    };
    let k = (spp as f32).sqrt().ceil() as u32;
    let forward = camera.frame().2;
    let rows: Vec<Row> = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut full = Vec::with_capacity(w);
            let mut poly = Vec::with_capacity(w);
            let mut depth = Vec::with_capacity(w);
            let mut passes = Passes::with_capacity(w);
            let mut acc = Accum::default();
            let mut refined = 0u64;
            for x in 0..w {
                let c = first[y * w + x];
                let c_z = camera_z(&c, rays[y * w + x].dir, forward);
                if spp <= 1 || !needs(x, y) {
                    full.push(c.full);
                    poly.push(c.polygon);
                    depth.push(c.depth);
                    passes.push(Pixel::single(&c, c_z));
                    continue;
                }
                refined += 1;
                acc.start(c_z);
                let pix = (y * w + x) as u64;
                let (mut f, mut p, mut d) = (Vec3::ZERO, Vec3::ZERO, c.depth);
                for s in 0..spp {
                    // Stratum s of a k×k grid, jittered within the middle half of the stratum.
                    let (sx, sy) = ((s % k) as f32, (s / k) as f32);
                    let jx = 0.25
                        + 0.5 * rng::hash01(seed, "render-aa", pix * 128 + 2 * s as u64) as f32;
                    let jy = 0.25
                        + 0.5 * rng::hash01(seed, "render-aa", pix * 128 + 2 * s as u64 + 1) as f32;
                    let rows_k = spp.div_ceil(k) as f32;
                    let px = x as f32 + (sx + jx) / k as f32;
                    let py = y as f32 + (sy + jy) / rows_k;
                    let ray = camera.ray(px, py);
                    let r = integ.trace(&ray);
                    f += r.full;
                    p += r.polygon;
                    d = d.min(r.depth);
                    acc.add(&r, camera_z(&r, ray.dir, forward));
                }
                full.push(f / spp as f32);
                poly.push(p / spp as f32);
                depth.push(d);
                passes.push(acc.finish());
            }
            tick();
            (full, poly, depth, passes, refined)
        })
        .collect();

    let refined: u64 = rows.iter().map(|r| r.4).sum();
    let mut full = Vec::with_capacity(w * h);
    let mut polygon = Vec::with_capacity(w * h);
    let mut depth = Vec::with_capacity(w * h);
    let mut passes = Passes::with_capacity(w * h);
    for (f, p, d, a, _) in rows {
        full.extend(f);
        polygon.extend(p);
        depth.extend(d);
        passes.append(a);
    }
    Film {
        full,
        polygon,
        depth,
        passes,
        rays: (w * h) as u64 + refined * spp as u64,
        refined,
    }
}
