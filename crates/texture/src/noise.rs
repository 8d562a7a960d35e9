//! The 1/f-noise 3-D texture of the snow's inside (seed 6.2): a periodic `n³` block of
//! values 0..1 whose power spectrum falls as 1/f^β, made by inverse DFT.
//!
//! Promises:
//! - [`NoiseTexture::generate`] follows the seed's four steps: a frequency-domain array, a
//!   random-phase spectrum with power ∝ 1/f^β (see [`crate::spectrum`]), the inverse DFT, and
//!   normalisation to 0..1 — the smallest texel is exactly 0 and the largest exactly 1.
//! - The block is periodic: texel `(i, j, k)` sits at integer texel coordinates and the
//!   texture repeats every `n` texels along each axis, without a seam (it is a sum of
//!   periodic waves).
//! - [`NoiseTexture::sample`] is trilinear (seed 6.3), exact on fields that are linear over a
//!   cell; [`NoiseTexture::gradient`] interpolates the 3-D Sobel gradient of the texels the
//!   same way (the table is built once, on first use).
//! - The same `(n, β, seed)` gives bit-identical texels for any number of threads.

use crate::error::TextureError;
use crate::{fft3, sobel, spectrum};
use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{Dims, Grid3, MemoryEstimate};
use std::sync::OnceLock;

/// Smallest supported edge, texels.
pub const MIN_SIZE: usize = 4;
/// Largest supported edge, texels (512³ needs about 1.1 GiB while generating).
pub const MAX_SIZE: usize = 512;
/// Largest supported spectral slope β.
pub const MAX_BETA: f32 = 4.0;

/// A periodic `n³` noise texture, C order (z fastest), values 0..1 when generated.
#[derive(Clone)]
pub struct NoiseTexture {
    n: usize,
    data: Vec<f32>,
    /// Sobel gradient per texel, value per texel, built on first use.
    grad: OnceLock<Vec<Vec3>>,
}

impl std::fmt::Debug for NoiseTexture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NoiseTexture")
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

/// Checks `n` and `β` of a noise request.
fn check_request(n: usize, beta: f32) -> Result<(), TextureError> {
    if !(MIN_SIZE..=MAX_SIZE).contains(&n) {
        return Err(TextureError::BadSize {
            found: n,
            min: MIN_SIZE,
            max: MAX_SIZE,
        });
    }
    if !(beta.is_finite() && (0.0..=MAX_BETA).contains(&beta)) {
        return Err(TextureError::BadBeta(beta));
    }
    Ok(())
}

/// Periodic cell of continuous coordinate `x`: lower texel, upper texel (wrapped) and the
/// fraction between them. Never panics (NaN gives a NaN fraction).
#[inline(always)]
fn cell(x: f32, n: usize) -> (usize, usize, f32) {
    let f = x.floor();
    let t = x - f;
    let i0 = (f as i64).rem_euclid(n as i64) as usize;
    let i1 = if i0 + 1 == n { 0 } else { i0 + 1 };
    (i0, i1, t)
}

impl NoiseTexture {
    /// Generates the 1/f^β noise texture of edge `n` (seed 6.2). `n` may be any size in
    /// `4..=512` (powers of two are fastest); `β` in `0..=4` (the seed's 1/f is β = 1,
    /// larger is smoother). Texels span exactly 0..1.
    pub fn generate(n: usize, beta: f32, seed: u64) -> Result<NoiseTexture, TextureError> {
        let (mut data, lo, hi) = raw(n, beta, seed)?;
        normalise_01(&mut data, lo, hi)?;
        Ok(NoiseTexture {
            n,
            data,
            grad: OnceLock::new(),
        })
    }

    /// The field before normalisation: the unscaled inverse DFT (zero mean) of the 1/f^β
    /// spectrum, C order. [`NoiseTexture::generate`] is this mapped affinely onto 0..1.
    pub fn generate_raw(n: usize, beta: f32, seed: u64) -> Result<Vec<f32>, TextureError> {
        Ok(raw(n, beta, seed)?.0)
    }

    /// A texture from given texels (`n³` values, C order, z fastest; any finite values, not
    /// normalised), e.g. one read back from a `.npy` file, or a test field.
    pub fn from_data(n: usize, data: Vec<f32>) -> Result<NoiseTexture, TextureError> {
        if n == 0 || n > MAX_SIZE {
            return Err(TextureError::BadSize {
                found: n,
                min: 1,
                max: MAX_SIZE,
            });
        }
        let expected = n * n * n;
        if data.len() != expected {
            return Err(TextureError::BadLength {
                n,
                expected,
                found: data.len(),
            });
        }
        if let Some((index, &value)) = data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(TextureError::NotFinite { index, value });
        }
        Ok(NoiseTexture {
            n,
            data,
            grad: OnceLock::new(),
        })
    }

    /// A texture from a cubic grid (as read from a `.npy` file).
    pub fn from_grid(grid: Grid3<f32>) -> Result<NoiseTexture, TextureError> {
        let d = grid.dims();
        if d.nx != d.ny || d.ny != d.nz {
            return Err(TextureError::BadLength {
                n: d.nx,
                expected: d.nx.pow(3),
                found: d.len(),
            });
        }
        Self::from_data(d.nx, grid.into_vec())
    }

    /// Peak memory of an `n³` texture: the larger of generating it (half spectrum plus
    /// output) and building its gradient table (texels, two z-filtered copies, the table).
    pub fn memory_estimate(n: usize) -> MemoryEstimate {
        let n3 = (n as u64).pow(3);
        let generate = (n as u64 / 2 + 1) * (n as u64).pow(2) * 8 + n3 * 4;
        let gradient = n3 * (4 + 8 + 12);
        MemoryEstimate::new(
            "noise texture",
            generate.max(gradient),
            "a smaller render.noise_size",
        )
    }

    /// Texels per edge.
    #[inline]
    pub fn n(&self) -> usize {
        self.n
    }

    /// The texels, C order (z fastest).
    #[inline]
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// The texels as an `(n, n, n)` grid, for writing `.npy`.
    pub fn into_grid(self) -> Grid3<f32> {
        let n = self.n;
        Grid3::from_vec(Dims::new(n, n, n), self.data)
            .expect("a NoiseTexture always holds n³ texels")
    }

    /// Texel `(i, j, k)`, indices taken modulo `n`.
    #[inline]
    pub fn texel(&self, i: usize, j: usize, k: usize) -> f32 {
        let n = self.n;
        self.data[((i % n) * n + j % n) * n + k % n]
    }

    /// Periodic trilinear interpolation at continuous texel coordinates `p` (texel
    /// `(i, j, k)` sits at `(i, j, k)`; the texture repeats every `n`).
    #[inline]
    pub fn sample(&self, p: Vec3) -> f32 {
        let n = self.n;
        let (x0, x1, tx) = cell(p.x, n);
        let (y0, y1, ty) = cell(p.y, n);
        let (z0, z1, tz) = cell(p.z, n);
        let d = &self.data;
        let at = |i: usize, j: usize| {
            let r = (i * n + j) * n;
            let (a, b) = (d[r + z0], d[r + z1]);
            a + (b - a) * tz
        };
        let (c00, c01, c10, c11) = (at(x0, y0), at(x0, y1), at(x1, y0), at(x1, y1));
        let c0 = c00 + (c01 - c00) * ty;
        let c1 = c10 + (c11 - c10) * ty;
        c0 + (c1 - c0) * tx
    }

    /// The Sobel gradient table, value per texel, C order (built on first call).
    pub fn gradient_table(&self) -> &[Vec3] {
        self.grad
            .get_or_init(|| sobel::sobel_gradient(self.n, &self.data))
    }

    /// 3-D Sobel gradient at continuous texel coordinates `p`, periodic, trilinearly
    /// interpolated from the texels' gradients; value per texel (a linear ramp `a·x` gives
    /// exactly `a`). The seed's normal is `−gradient / |gradient|`.
    #[inline]
    pub fn gradient(&self, p: Vec3) -> Vec3 {
        let n = self.n;
        let g = self.gradient_table();
        let (x0, x1, tx) = cell(p.x, n);
        let (y0, y1, ty) = cell(p.y, n);
        let (z0, z1, tz) = cell(p.z, n);
        let at = |i: usize, j: usize| {
            let r = (i * n + j) * n;
            g[r + z0].lerp(g[r + z1], tz)
        };
        let c0 = at(x0, y0).lerp(at(x0, y1), ty);
        let c1 = at(x1, y0).lerp(at(x1, y1), ty);
        c0.lerp(c1, tx)
    }

    /// Radially averaged power spectrum of the texels (see
    /// [`crate::spectrum::radial_power_spectrum`]).
    pub fn radial_power_spectrum(&self) -> Vec<f64> {
        spectrum::radial_power_spectrum(&self.data, self.n)
    }
}

/// The unnormalised field with its min and max (seed 6.2, steps 1–3).
fn raw(n: usize, beta: f32, seed: u64) -> Result<(Vec<f32>, f32, f32), TextureError> {
    check_request(n, beta)?;
    let g = spectrum::OneOverF::new(n, beta, seed);
    Ok(fft3::inverse_real_3d(n, |kz, plane| {
        g.fill_plane(kz, plane)
    }))
}

/// Maps `data` (whose min and max are `lo`, `hi`) affinely onto 0..1 in place: min →
/// exactly 0, max → exactly 1 (seed 6.2, step 4).
fn normalise_01(data: &mut [f32], lo: f32, hi: f32) -> Result<(), TextureError> {
    const CHUNK: usize = 1 << 16;
    let range = hi - lo;
    if !(range.is_finite() && range > 0.0) {
        return Err(TextureError::Degenerate);
    }
    // Division (not a reciprocal multiply) so that (hi − lo)/range is exactly 1.
    data.par_chunks_mut(CHUNK)
        .for_each(|c| c.iter_mut().for_each(|v| *v = (*v - lo) / range));
    Ok(())
}
