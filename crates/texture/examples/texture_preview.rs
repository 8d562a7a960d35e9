//! Writes preview PNGs of the two textures, to look at them:
//! `noise_slice_b{β}.png` (slice z = 0 of a 128³ noise, 2 × 2 tiles, so seams would show) and
//! `grains_{type}.png` (K_s on a 24 mm square of an oblique plane, 0.03 mm per pixel).
//!
//! `cargo run --release -p snowscape-texture --example texture_preview -- [OUT_DIR]`

use glam::Vec3;
use image::{GrayImage, Luma};
use snowscape_texture::{GrainParams, GrainTexture, NoiseTexture, SnowType};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "/tmp".into()));
    for beta in [1.0f32, 2.0, 3.0] {
        let n = 128;
        let t = NoiseTexture::generate(n, beta, 7)?;
        let m = 2 * n;
        let img = GrayImage::from_fn(m as u32, m as u32, |x, y| {
            Luma([(t.texel(x as usize, y as usize, 0) * 255.0).round() as u8])
        });
        img.save(out.join(format!("noise_slice_b{beta}.png")))?;
    }
    for ty in [SnowType::New, SnowType::Compacted, SnowType::Granular] {
        let tex = GrainTexture::new(GrainParams::for_type(ty), 7);
        let n = Vec3::new(0.3, 1.0, 0.2).normalize();
        let u = n.any_orthonormal_vector();
        let v = n.cross(u);
        let px = 0.03e-3;
        let m = 800u32;
        let img = GrayImage::from_fn(m, m, |x, y| {
            let p = Vec3::new(0.1, 0.2, 0.3) + u * (x as f32 * px) + v * (y as f32 * px);
            let g = tex.grain_at(p);
            // K_s as brightness over a faint grain-boundary pattern (edge) for context.
            let v = g.k_s.max(0.12 * (1.0 - g.edge * g.edge));
            Luma([(v.clamp(0.0, 1.0) * 255.0).round() as u8])
        });
        img.save(out.join(format!("grains_{}.png", format!("{ty:?}").to_lowercase())))?;
    }
    Ok(())
}
