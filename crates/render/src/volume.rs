//! The snow's interior as the ray marcher sees it: the tiled 1/f-noise density `ρ` with its
//! Sobel gradient (the iso-density normal), and the blurred snow field that says how much of
//! a point is snow.
//!
//! [`NoiseVolume`] packs `(ρ, ∂ρ/∂x, ∂ρ/∂y, ∂ρ/∂z)` per texel, taken once from the texture
//! crate's noise and its 3-D Sobel gradient, so one trilinear fetch of 8 texels gives density
//! and normal together (seed section 6.3: both trilinearly interpolated). The texture repeats
//! every `tile_m` metres along each axis (seed: laid out periodically over the snow).

use glam::{Vec3, Vec4};
use rayon::prelude::*;
use snowscape_core::{Dims, Grid3, GridSpec};

/// The tiled noise density and gradient, world-space lookups.
#[derive(Clone, Debug)]
pub struct NoiseVolume {
    n: usize,
    tile_m: f32,
    /// `(ρ, ∇ρ)` per texel, gradient in 1/m, C order (z fastest).
    texels: Vec<Vec4>,
    /// Mean density over the texels.
    mean: f32,
}

impl NoiseVolume {
    /// Packs an `n³` noise from its value and gradient at each texel (gradient per texel),
    /// tiled every `tile_m` metres. Texel `(i, j, k)` sits at world `(i, j, k) · tile_m / n`
    /// (the texture crate's [`snowscape_texture::TiledNoise`] convention).
    pub fn from_fn(
        n: usize,
        tile_m: f32,
        value_grad: impl Fn(usize, usize, usize) -> (f32, Vec3) + Sync,
    ) -> Self {
        let scale = n as f32 / tile_m; // texels per metre: gradient per texel → per metre
        let texels = (0..n * n * n)
            .into_par_iter()
            .map(|idx| {
                let (i, j, k) = (idx / (n * n), (idx / n) % n, idx % n);
                let (rho, g) = value_grad(i, j, k);
                Vec4::new(rho, g.x * scale, g.y * scale, g.z * scale)
            })
            .collect::<Vec<Vec4>>();
        let mean = (texels.iter().map(|t| t.x.max(0.0) as f64).sum::<f64>()
            / texels.len().max(1) as f64) as f32;
        Self {
            n,
            tile_m,
            texels,
            mean,
        }
    }

    /// Mean density `ρ̄` (negative texels count as 0, as in the march).
    pub fn mean(&self) -> f32 {
        self.mean
    }

    /// Density `ρ` and its gradient (1/m) at a world point, trilinear, periodic.
    #[inline]
    pub fn sample(&self, p: Vec3) -> (f32, Vec3) {
        self.sample_cached(p, &mut NoiseCorners::default())
    }

    /// [`NoiseVolume::sample`] reusing `cache`'s corner texels while successive points stay
    /// between the same texels (a march along a ray); the same values.
    #[inline]
    pub fn sample_cached(&self, p: Vec3, cache: &mut NoiseCorners) -> (f32, Vec3) {
        let n = self.n;
        let f = p * (n as f32 / self.tile_m);
        let (i0, w) = floor_frac(f);
        if cache.at != Some(i0) {
            // n is a power of two (the texture's contract), so wrapping is a mask; the
            // rem_euclid keeps any other n correct.
            let wrap = |x: i32| -> usize {
                if n.is_power_of_two() {
                    (x as usize) & (n - 1)
                } else {
                    (x as i64).rem_euclid(n as i64) as usize
                }
            };
            let (x0, y0, z0) = (wrap(i0[0]), wrap(i0[1]), wrap(i0[2]));
            let (x1, y1, z1) = (wrap(i0[0] + 1), wrap(i0[1] + 1), wrap(i0[2] + 1));
            let t = |x: usize, y: usize, z: usize| self.texels[(x * n + y) * n + z];
            cache.c = [
                t(x0, y0, z0),
                t(x1, y0, z0),
                t(x0, y1, z0),
                t(x1, y1, z0),
                t(x0, y0, z1),
                t(x1, y0, z1),
                t(x0, y1, z1),
                t(x1, y1, z1),
            ];
            cache.at = Some(i0);
        }
        let c = &cache.c;
        let c00 = c[0].lerp(c[1], w.x);
        let c10 = c[2].lerp(c[3], w.x);
        let c01 = c[4].lerp(c[5], w.x);
        let c11 = c[6].lerp(c[7], w.x);
        let v = c00.lerp(c10, w.y).lerp(c01.lerp(c11, w.y), w.z);
        (v.x, Vec3::new(v.y, v.z, v.w))
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.texels.len() * 16
    }

    /// Texels per axis.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Tile edge, m.
    pub fn tile_m(&self) -> f32 {
        self.tile_m
    }

    /// Texel `idx` (C order) as `(ρ, ∂ρ/∂x, ∂ρ/∂y, ∂ρ/∂z)`, gradient in 1/m.
    pub fn texel(&self, idx: usize) -> Vec4 {
        self.texels[idx]
    }

    /// Packs the texture crate's tiled noise and its Sobel gradient table.
    pub fn from_tiled(noise: &snowscape_texture::TiledNoise) -> Self {
        let tex = &noise.texture;
        let (n, data, grad) = (tex.n(), tex.data(), tex.gradient_table());
        Self::from_fn(n, noise.tile_m, |i, j, k| {
            let idx = (i * n + j) * n + k;
            (data[idx], grad[idx])
        })
    }
}

/// The eight texels last read by [`NoiseVolume::sample_cached`] and where they were.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoiseCorners {
    at: Option<[i32; 3]>,
    c: [Vec4; 8],
}

/// The eight corner values last read through a [`Cell8`] and the cell they belong to, so a
/// march whose successive points stay in one cell reads the grid once per cell.
#[derive(Clone, Copy, Debug)]
pub struct CornerCache {
    base: usize,
    c: [f32; 8],
}

impl Default for CornerCache {
    fn default() -> Self {
        Self {
            base: usize::MAX,
            c: [0.0; 8],
        }
    }
}

impl CornerCache {
    /// The trilinear value at `cell`, its corners taken from `corner(index)` when the cell
    /// is not the one cached. The same arithmetic as [`Cell8::lerp`].
    #[inline(always)]
    pub fn blend(&mut self, cell: &Cell8, corner: impl Fn(usize) -> f32) -> f32 {
        if cell.base != self.base {
            self.c = cell.corners().map(corner);
            self.base = cell.base;
        }
        cell.blend(self.c)
    }
}

/// `floor` of each component as integers, and the fraction left (`x − floor x`), without a
/// libm call (the x86-64 baseline has no rounding instruction). Values beyond the `i32`
/// range saturate.
#[inline(always)]
pub fn floor_frac(f: Vec3) -> ([i32; 3], Vec3) {
    let fl = |x: f32| {
        let i = x as i32;
        i - i32::from(x < i as f32)
    };
    let i = [fl(f.x), fl(f.y), fl(f.z)];
    let w = f - Vec3::new(i[0] as f32, i[1] as f32, i[2] as f32);
    (i, w)
}

/// Trilinear value of a voxel grid at a world point (voxel centres per `spec`); outside the
/// grid the field is 0 (no snow).
#[inline]
pub fn trilinear(grid: &Grid3<f32>, spec: &GridSpec, p: Vec3) -> f32 {
    trilinear_or(grid, spec, p, 0.0)
}

/// The eight voxels around a point and its weights, for a grid whose eight corners all lie
/// inside: `base` is the flat index of the lower corner, `w` the fractions along x, y, z.
#[derive(Clone, Copy, Debug)]
pub struct Cell8 {
    base: usize,
    sx: usize,
    sy: usize,
    w: Vec3,
}

impl Cell8 {
    /// The cell of world point `p` on a grid of `dims` placed by `spec` (voxel centres), or
    /// `None` when a corner falls outside the grid (or `p` is not finite).
    #[inline(always)]
    pub fn at(dims: Dims, spec: &GridSpec, p: Vec3) -> Option<Self> {
        Self::at_coords(
            [dims.nx, dims.ny, dims.nz],
            spec.to_voxel(p) - Vec3::splat(0.5),
        )
    }

    /// The cell at continuous coordinates `f` (voxel centres at integers) on a grid of `n`
    /// voxels per axis, C order, or `None` when a corner falls outside (or `f` is not finite).
    #[inline(always)]
    pub fn at_coords(n: [usize; 3], f: Vec3) -> Option<Self> {
        if !f.is_finite() {
            return None;
        }
        let (i0, w) = floor_frac(f);
        let inside = |c: i32, n: usize| c >= 0 && (c as usize) + 1 < n;
        if !(inside(i0[0], n[0]) && inside(i0[1], n[1]) && inside(i0[2], n[2])) {
            return None;
        }
        let (sy, sx) = (n[2], n[1] * n[2]);
        Some(Self {
            base: i0[0] as usize * sx + i0[1] as usize * sy + i0[2] as usize,
            sx,
            sy,
            w,
        })
    }

    /// The trilinear value of `data` (a grid of the cell's dims, C order) at the point.
    #[inline(always)]
    pub fn lerp(&self, data: &[f32]) -> f32 {
        let (b, sx, sy, w) = (self.base, self.sx, self.sy, self.w);
        let c = &data[b..b + sx + sy + 2];
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let c00 = lerp(c[0], c[sx], w.x);
        let c10 = lerp(c[sy], c[sx + sy], w.x);
        let c01 = lerp(c[1], c[sx + 1], w.x);
        let c11 = lerp(c[sy + 1], c[sx + sy + 1], w.x);
        lerp(lerp(c00, c10, w.y), lerp(c01, c11, w.y), w.z)
    }

    /// Flat indices of the eight corners, in the order [`Cell8::blend`] takes their values:
    /// `(dx, dy, dz)` = 000, 100, 010, 110, 001, 101, 011, 111.
    #[inline(always)]
    pub fn corners(&self) -> [usize; 8] {
        let (b, sx, sy) = (self.base, self.sx, self.sy);
        [
            b,
            b + sx,
            b + sy,
            b + sx + sy,
            b + 1,
            b + sx + 1,
            b + sy + 1,
            b + sx + sy + 1,
        ]
    }

    /// The trilinear blend of the corner values `c` (order of [`Cell8::corners`]); the same
    /// arithmetic as [`Cell8::lerp`].
    #[inline(always)]
    pub fn blend(&self, c: [f32; 8]) -> f32 {
        let w = self.w;
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let c00 = lerp(c[0], c[1], w.x);
        let c10 = lerp(c[2], c[3], w.x);
        let c01 = lerp(c[4], c[5], w.x);
        let c11 = lerp(c[6], c[7], w.x);
        lerp(lerp(c00, c10, w.y), lerp(c01, c11, w.y), w.z)
    }
}

/// Trilinear value of a voxel grid at a world point (voxel centres per `spec`), taking
/// `outside` for voxels beyond the grid (and for non-finite points).
#[inline]
pub fn trilinear_or(grid: &Grid3<f32>, spec: &GridSpec, p: Vec3, outside: f32) -> f32 {
    let d = grid.dims();
    trilinear_coords_or(
        grid.as_slice(),
        [d.nx, d.ny, d.nz],
        spec.to_voxel(p) - Vec3::splat(0.5),
        outside,
    )
}

/// Trilinear value of `data` (`n` voxels per axis, C order) at continuous coordinates `f`
/// (voxel centres at integers), taking `outside` for voxels beyond the grid (and for
/// non-finite coordinates).
#[inline]
pub fn trilinear_coords_or(data: &[f32], n: [usize; 3], f: Vec3, outside: f32) -> f32 {
    if let Some(c) = Cell8::at_coords(n, f) {
        return c.lerp(data);
    }
    trilinear_edge(data, n, f, outside)
}

/// [`trilinear_coords_or`] where some corner lies outside the grid (the slow path).
#[inline(never)]
fn trilinear_edge(data: &[f32], n: [usize; 3], f: Vec3, outside: f32) -> f32 {
    trilinear_with(n, f, outside, |at| data[at])
}

/// Trilinear value at continuous coordinates `f` (voxel centres at integers) of a grid of
/// `n` voxels per axis in C order whose voxel at flat index `at` holds `value(at)`, taking
/// `outside` for voxels beyond the grid (and for non-finite coordinates). For grids whose
/// values are read through a function (computed on first use, for instance).
#[inline]
pub fn trilinear_with(n: [usize; 3], f: Vec3, outside: f32, value: impl Fn(usize) -> f32) -> f32 {
    if !f.is_finite() {
        return outside;
    }
    let (i0, w) = floor_frac(f);
    let (x0, y0, z0) = (i0[0] as i64, i0[1] as i64, i0[2] as i64);
    let [nx, ny, nz] = n.map(|v| v as i64);
    if x0 < -1 || y0 < -1 || z0 < -1 || x0 >= nx || y0 >= ny || z0 >= nz {
        return outside;
    }
    let get = |x: i64, y: i64, z: i64| -> f32 {
        if x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz {
            outside
        } else {
            value(((x * ny + y) * nz + z) as usize)
        }
    };
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let c00 = lerp(get(x0, y0, z0), get(x0 + 1, y0, z0), w.x);
    let c10 = lerp(get(x0, y0 + 1, z0), get(x0 + 1, y0 + 1, z0), w.x);
    let c01 = lerp(get(x0, y0, z0 + 1), get(x0 + 1, y0, z0 + 1), w.x);
    let c11 = lerp(get(x0, y0 + 1, z0 + 1), get(x0 + 1, y0 + 1, z0 + 1), w.x);
    lerp(lerp(c00, c10, w.y), lerp(c01, c11, w.y), w.z)
}

/// How much of a point is snow, 0..1, from the blurred field `b` and the iso-level: a ramp
/// of half-width 0.1 around the level, so the transmittance sweep sees the same boundary
/// as the extracted surface, without stair steps.
#[inline]
pub fn snow_fraction(b: f32, threshold: f32) -> f32 {
    ((b - threshold) / 0.2 + 0.5).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::Dims;

    #[test]
    fn noise_lookup_is_periodic_and_interpolates_texels() {
        let n = 8;
        let v = NoiseVolume::from_fn(n, 0.4, |i, j, k| {
            ((i + 2 * j + 3 * k) as f32, Vec3::new(i as f32, 0.0, 0.0))
        });
        let h = 0.4 / n as f32;
        let centre = Vec3::new(2.0, 3.0, 1.0) * h;
        let (r, g) = v.sample(centre);
        assert!((r - (2 + 6 + 3) as f32).abs() < 1e-4);
        assert!((g.x - 2.0 / h).abs() < 1e-3);
        let (r2, _) = v.sample(centre + Vec3::new(0.4, -0.8, 1.2));
        assert!((r - r2).abs() < 1e-3, "periodic");
    }

    #[test]
    fn trilinear_is_exact_on_linear_fields_and_zero_outside() {
        let spec = GridSpec {
            origin: Vec3::new(-1.0, 0.0, 0.0),
            voxel: 0.5,
            dims: Dims::new(6, 5, 4),
        };
        let mut g = Grid3::new(spec.dims);
        for i in 0..6 {
            for j in 0..5 {
                for k in 0..4 {
                    let c = spec.center(i, j, k);
                    *g.get_mut(i, j, k) = c.x + 2.0 * c.y - c.z;
                }
            }
        }
        let p = Vec3::new(0.1, 1.3, 0.9);
        assert!((trilinear(&g, &spec, p) - (p.x + 2.0 * p.y - p.z)).abs() < 1e-5);
        assert_eq!(trilinear(&g, &spec, Vec3::new(-5.0, 1.0, 1.0)), 0.0);
    }
}
