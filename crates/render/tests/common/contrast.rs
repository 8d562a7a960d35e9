//! Fine-scale contrast of a picture by rows (issue 14's measure of distant snow that reads as
//! static noise): grey = mean of R, G, B (8-bit codes); high-pass = grey − Gaussian(σ px);
//! the standard deviation of the high-pass over a band of rows and columns.
//!
//! Shared by the render tests and the `fine_contrast` example (through `#[path]`).
#![allow(dead_code)]

/// Grey levels (0..255, mean of R, G, B) of an sRGB8 picture, row-major.
pub fn grey(rgb: &[u8]) -> Vec<f32> {
    rgb.chunks_exact(3)
        .map(|p| (p[0] as f32 + p[1] as f32 + p[2] as f32) / 3.0)
        .collect()
}

/// `g` blurred by a Gaussian of standard deviation `sigma` pixels (separable, kernel to 3σ,
/// edges clamped).
pub fn gaussian(g: &[f32], w: usize, h: usize, sigma: f32) -> Vec<f32> {
    let r = (3.0 * sigma).ceil() as i64;
    let k: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp())
        .collect();
    let sum: f32 = k.iter().sum();
    let k: Vec<f32> = k.iter().map(|v| v / sum).collect();
    let pass = |src: &[f32], horizontal: bool| -> Vec<f32> {
        let mut out = vec![0.0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut acc = 0.0;
                for (t, &kt) in k.iter().enumerate() {
                    let o = t as i64 - r;
                    let (sx, sy) = if horizontal {
                        ((x as i64 + o).clamp(0, w as i64 - 1) as usize, y)
                    } else {
                        (x, (y as i64 + o).clamp(0, h as i64 - 1) as usize)
                    };
                    acc += kt * src[sy * w + sx];
                }
                out[y * w + x] = acc;
            }
        }
        out
    };
    pass(&pass(g, true), false)
}

/// Standard deviation of `grey − Gaussian(σ = 1.5)` over rows `rows` and columns `cols`.
pub fn fine_contrast(
    grey: &[f32],
    w: usize,
    h: usize,
    rows: std::ops::Range<usize>,
    cols: std::ops::Range<usize>,
) -> f32 {
    let blur = gaussian(grey, w, h, 1.5);
    let mut v = Vec::new();
    for y in rows.start..rows.end.min(h) {
        for x in cols.start..cols.end.min(w) {
            v.push((grey[y * w + x] - blur[y * w + x]) as f64);
        }
    }
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    (v.iter().map(|d| (d - mean) * (d - mean)).sum::<f64>() / n).sqrt() as f32
}

/// The far and near bands for a picture whose horizon lies at row `horizon`: far =
/// from 5 px below the horizon down 12 % of the height, near = the bottom 12 % of rows; both
/// over the left quarter. Returns (far, near) fine contrast.
pub fn far_near(grey: &[f32], w: usize, h: usize, horizon: f32) -> (f32, f32) {
    let band = (0.12 * h as f32).round() as usize;
    let top = (horizon.max(0.0) + 5.0).ceil() as usize;
    let cols = 0..w / 4;
    let far = fine_contrast(grey, w, h, top..top + band, cols.clone());
    let near = fine_contrast(grey, w, h, h - band..h, cols);
    (far, near)
}

/// The row (continuous, from the top) where a pinhole camera sees the horizon: the view
/// direction's pitch `asin(d.y)` against the vertical field of view.
pub fn horizon_row(camera: &snowscape_core::Camera) -> f32 {
    let d = (camera.look_at - camera.position).normalize();
    let pitch = d.y.asin();
    let half = 0.5 * camera.fov.to_radians();
    let h = camera.height as f32;
    0.5 * h * (1.0 + pitch.tan() / half.tan())
}
