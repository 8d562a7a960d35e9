//! Sky visibility (ambient occlusion) on a coarse grid: how much of the sky a point sees,
//! so the ambient term darkens under the lantern's roof, in trenches and on the snow below
//! overhangs instead of lighting every surface alike.
//!
//! `V(x)` is the cosine-weighted fraction of [`DIRECTIONS`] fixed upward directions (a
//! Fibonacci spiral, Vogel 1979, mapped to the hemisphere by Malley's method, so each carries
//! the same weight) along which nothing lies within `reach`; it is computed at the centres of
//! cubic cells near surfaces (cells whose neighbourhood holds both air and snow-or-solid) and
//! is 1 elsewhere. Lookups are trilinear at `p + c n` (one cell out along the normal), so a
//! surface reads the air in front of it, not the cells inside it. Deterministic: the
//! directions are fixed and every cell is a pure function of the geometry.

use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{Dims, Grid3, GridSpec};

/// Rays per cell.
pub const DIRECTIONS: usize = 12;

/// The sky-visibility grid.
pub struct SkyVisibility {
    /// Cell placement.
    pub spec: GridSpec,
    /// `V` per cell, 0..1.
    pub v: Grid3<f32>,
}

/// Fixed cosine-weighted directions over the upper hemisphere (+y).
pub fn directions() -> [Vec3; DIRECTIONS] {
    let golden = std::f32::consts::PI * (3.0 - 5.0f32.sqrt());
    std::array::from_fn(|i| {
        let r = ((i as f32 + 0.5) / DIRECTIONS as f32).sqrt();
        let phi = i as f32 * golden;
        let y = (1.0 - r * r).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), y, r * phi.sin())
    })
}

impl SkyVisibility {
    /// Computes `V` on cells of edge `cell` over the box of `domain` where `needed(i, j, k)`
    /// says a cell lies near a surface; `occluded(origin, dir, t_max)` is a shadow-ray query.
    pub fn compute(
        domain: &GridSpec,
        cell: f32,
        reach: f32,
        needed: impl Fn(&GridSpec, usize, usize, usize) -> bool + Sync,
        occluded: impl Fn(Vec3, Vec3, f32) -> bool + Sync,
    ) -> Self {
        let size = domain.size();
        let n = (size / cell).ceil().max(Vec3::ONE);
        let spec = GridSpec {
            origin: domain.origin,
            voxel: cell,
            dims: Dims::new(n.x as usize, n.y as usize, n.z as usize),
        };
        let dirs = directions();
        let d = spec.dims;
        let mut v = Grid3::filled(d, 1.0f32);
        v.as_mut_slice()
            .par_chunks_mut(d.nz)
            .enumerate()
            .for_each(|(row, out)| {
                let (i, j) = (row / d.ny, row % d.ny);
                for (k, o) in out.iter_mut().enumerate() {
                    if !needed(&spec, i, j, k) {
                        continue;
                    }
                    let x = spec.center(i, j, k);
                    let open = dirs.iter().filter(|&&w| !occluded(x, w, reach)).count();
                    *o = open as f32 / DIRECTIONS as f32;
                }
            });
        Self { spec, v }
    }

    /// `V` seen by a surface at `p` with unit normal `n`.
    #[inline]
    pub fn sample(&self, p: Vec3, n: Vec3) -> f32 {
        let x = p + n * self.spec.voxel;
        let d = self.spec.dims;
        let f = self.spec.to_voxel(x) - Vec3::splat(0.5);
        if !f.is_finite() {
            return 1.0;
        }
        let (i0, w) = crate::volume::floor_frac(f);
        let get = |a: i32, b: i32, c: i32| -> f32 {
            if a < 0 || b < 0 || c < 0 || a >= d.nx as i32 || b >= d.ny as i32 || c >= d.nz as i32 {
                1.0
            } else {
                *self.v.get(a as usize, b as usize, c as usize)
            }
        };
        let (x0, y0, z0) = (i0[0], i0[1], i0[2]);
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let c00 = lerp(get(x0, y0, z0), get(x0 + 1, y0, z0), w.x);
        let c10 = lerp(get(x0, y0 + 1, z0), get(x0 + 1, y0 + 1, z0), w.x);
        let c01 = lerp(get(x0, y0, z0 + 1), get(x0 + 1, y0, z0 + 1), w.x);
        let c11 = lerp(get(x0, y0 + 1, z0 + 1), get(x0 + 1, y0 + 1, z0 + 1), w.x);
        lerp(lerp(c00, c10, w.y), lerp(c01, c11, w.y), w.z)
    }
}

/// Cells of edge `cell` over `domain` (laid out as in [`SkyVisibility::compute`]) that lie
/// near a surface: their 3×3×3 neighbourhood holds a voxel where `matter(i, j, k)` (snow or
/// solid) and one where not.
pub fn surface_cells(
    domain: &GridSpec,
    cell: f32,
    matter: impl Fn(usize, usize, usize) -> bool + Sync,
) -> Grid3<bool> {
    let size = domain.size();
    let n = (size / cell).ceil().max(Vec3::ONE);
    let cd = Dims::new(n.x as usize, n.y as usize, n.z as usize);
    let vd = domain.dims;
    let per = (cell / domain.voxel).max(1e-6);
    // Bits per cell: 1 air seen, 2 matter seen.
    let mut bits = vec![0u8; cd.len()];
    bits.par_chunks_mut(cd.ny * cd.nz)
        .enumerate()
        .for_each(|(ci, plane)| {
            let i0 = (ci as f32 * per) as usize;
            let i1 = (((ci + 1) as f32 * per).ceil() as usize).min(vd.nx);
            for i in i0..i1 {
                for j in 0..vd.ny {
                    let cj = ((j as f32 / per) as usize).min(cd.ny - 1);
                    for k in 0..vd.nz {
                        let ck = ((k as f32 / per) as usize).min(cd.nz - 1);
                        plane[cj * cd.nz + ck] |= if matter(i, j, k) { 2 } else { 1 };
                    }
                }
            }
        });
    let mut out = Grid3::filled(cd, false);
    out.as_mut_slice()
        .par_chunks_mut(cd.nz)
        .enumerate()
        .for_each(|(row, o)| {
            let (i, j) = (row / cd.ny, row % cd.ny);
            for (k, o) in o.iter_mut().enumerate() {
                let mut b = 0u8;
                for a in i.saturating_sub(1)..(i + 2).min(cd.nx) {
                    for c in j.saturating_sub(1)..(j + 2).min(cd.ny) {
                        for e in k.saturating_sub(1)..(k + 2).min(cd.nz) {
                            b |= bits[cd.index(a, c, e)];
                        }
                    }
                }
                *o = b == 3;
            }
        });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_are_upward_unit_and_cosine_weighted() {
        let d = directions();
        let mean_y: f32 = d.iter().map(|w| w.y).sum::<f32>() / DIRECTIONS as f32;
        for w in d {
            assert!((w.length() - 1.0).abs() < 1e-5 && w.y > 0.0);
        }
        // Cosine-weighted: E[cos θ] = 2/3.
        assert!((mean_y - 2.0 / 3.0).abs() < 0.03, "{mean_y}");
    }

    /// Under a roof (a plane at y = 1 over x, z < 0) the sky is hidden; in the open it is not.
    #[test]
    fn a_roof_hides_the_sky() {
        let domain = GridSpec {
            origin: Vec3::splat(-2.0),
            voxel: 0.1,
            dims: Dims::new(40, 40, 40),
        };
        let roof = |o: Vec3, w: Vec3, t_max: f32| {
            let t = (1.0 - o.y) / w.y;
            t > 0.0 && t < t_max && {
                let p = o + w * t;
                p.x < 0.0 && p.z < 0.0
            }
        };
        let s = SkyVisibility::compute(&domain, 0.25, 3.0, |_, _, _, _| true, roof);
        let under = s.sample(Vec3::new(-1.2, 0.0, -1.2), Vec3::Y);
        let open = s.sample(Vec3::new(1.2, 0.0, 1.2), Vec3::Y);
        assert!(under < 0.2 && open > 0.95, "under {under}, open {open}");
    }
}
