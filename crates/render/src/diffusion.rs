//! Light carried through the snow pack (`render.translucency`): the sun's light on the
//! snow's surface, once scattered, diffuses through the pack and leaves it nearby, so shadows
//! on snow fill from their lit edges, the faces of a bump or a cap turned from the sun are lit
//! by what enters the faces turned toward it, and thin snow passes light to its far side. Our
//! addition to the seed's equation (26), whose Lambert term `K_d V_sun cos θ` is local.
//!
//! The spread is the diffusion approximation's (Ishimaru 1978; Jensen et al. 2001 for
//! graphics), on a grid of cubic cells of edge `h` over the snow:
//!
//! ```text
//! −∇·(D ∇u) + σ_a u = w E,     −∇·(D ∇v) + σ_a v = w,
//! D = 1 / (3 σ_t),  σ_a = (1 − ω) σ_t,    E_carried = u / v
//! ```
//!
//! `w` marks the surface cells (snow beside air), `E` is the sun's light on the surface there
//! (its visibility times the cos of the cell-scale surface's normal to the sun), σ_t the
//! snow's extinction (`γ ρ̄` times the cell's fill), ω the single-scattering albedo
//! ([`ALBEDO`]). Air cells hold 0, solid cells and the grid's sides reflect. The ratio is a
//! weighted mean of the surface light over the surface within a few diffusion lengths, its
//! weights the diffusion's Green's function: wherever `E` is the same everywhere the carried
//! light is exactly `E` (nothing is gained or lost, whatever the shape), and it departs from
//! the local light only where the local light varies within a diffusion length. Light
//! leaves a multiply scattering medium as from a Lambertian surface, so the carried light is
//! shared among the facets of a cell by their projected area, `max(0, n·n_s)`.
//! Both systems are solved together by Jacobi iteration, each cell a pure function of the
//! previous sweep, so the result does not depend on the thread count.

use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::GridSpec;

/// Single-scattering albedo of the snow's medium for the diffusion, `ω` (isotropic). 0.99:
/// a diffusion length `1/√(3 σ_a σ_t)` of about 5 cm at the renderer's σ_t ≈ 125 /m, within
/// the 1–10 cm e-folding depths of visible light in snow (Warren 1982), and the albedo of the
/// path-traced reference (`scripts/peers/mitsuba_snow.py`).
pub const ALBEDO: f32 = 0.99;

/// Jacobi sweeps (tested to converge on a level slab and a shadow's edge).
const SWEEPS: usize = 64;

/// What a cell of the grid is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    /// Air (and the outside): 0.
    Air,
    /// Snow with this fill (0..1].
    Snow(f32),
    /// An obstacle or the ground: reflects.
    Solid,
}

/// The carried light on the grid.
#[derive(Debug)]
pub struct Diffusion {
    spec: GridSpec,
    /// `(u, v)` per cell.
    uv: Vec<[f32; 2]>,
    /// Snow fill per cell (0 for air and solid): its gradient is the cell-scale surface.
    fill: Vec<f32>,
}

impl Diffusion {
    /// Solves on the cells of `spec`: `cell(i, j, k)` says what each is, `light(x, n_s)` is
    /// the sun's light on the surface at a surface cell's centre `x` whose cell-scale outward
    /// normal is `n_s` (in the units of `V_sun cos θ`), `sigma_t` the extinction of full snow.
    pub fn solve(
        spec: GridSpec,
        cell: impl Fn(usize, usize, usize) -> Cell + Sync,
        light: impl Fn(Vec3, Vec3) -> f32 + Sync,
        sigma_t: f32,
    ) -> Self {
        let d = spec.dims;
        let (nx, ny, nz) = (d.nx, d.ny, d.nz);
        let h = spec.voxel;
        let idx = |i: usize, j: usize, k: usize| (i * ny + j) * nz + k;
        let cells: Vec<Cell> = (0..d.len())
            .into_par_iter()
            .map(|at| cell(at / (ny * nz), (at / nz) % ny, at % nz))
            .collect();
        let fill: Vec<f32> = cells
            .iter()
            .map(|c| match c {
                Cell::Snow(s) => s.clamp(0.0, 1.0),
                _ => 0.0,
            })
            .collect();
        let sigma: Vec<f32> = fill.iter().map(|s| sigma_t * s).collect();
        let neighbours = |i: usize, j: usize, k: usize| {
            [
                (i > 0).then(|| idx(i - 1, j, k)),
                (i + 1 < nx).then(|| idx(i + 1, j, k)),
                (j > 0).then(|| idx(i, j - 1, k)),
                (j + 1 < ny).then(|| idx(i, j + 1, k)),
                (k > 0).then(|| idx(i, j, k - 1)),
                (k + 1 < nz).then(|| idx(i, j, k + 1)),
            ]
        };
        let this = Self {
            spec,
            uv: Vec::new(),
            fill,
        };
        // The sources: surface cells (snow beside air) carry (E, 1), per unit volume h.
        let src: Vec<[f32; 2]> = (0..d.len())
            .into_par_iter()
            .map(|at| {
                let (i, j, k) = (at / (ny * nz), (at / nz) % ny, at % nz);
                if !matches!(cells[at], Cell::Snow(_)) {
                    return [0.0, 0.0];
                }
                let surface = neighbours(i, j, k)
                    .iter()
                    .any(|n| n.is_some_and(|n| cells[n] == Cell::Air));
                if !surface {
                    return [0.0, 0.0];
                }
                let x = spec.center(i, j, k);
                let n_s = this.surface_normal(x).unwrap_or(Vec3::Y);
                [light(x, n_s).max(0.0) / h, 1.0 / h]
            })
            .collect();
        let mut uv = vec![[0.0f32; 2]; d.len()];
        let mut next = vec![[0.0f32; 2]; d.len()];
        for _ in 0..SWEEPS {
            next.par_chunks_mut(ny * nz)
                .enumerate()
                .for_each(|(i, plane)| {
                    for j in 0..ny {
                        for k in 0..nz {
                            let at = idx(i, j, k);
                            let Cell::Snow(_) = cells[at] else {
                                plane[j * nz + k] = [0.0, 0.0];
                                continue;
                            };
                            let d_here = 1.0 / (3.0 * sigma[at].max(1e-6));
                            let mut num = [src[at][0] * h * h, src[at][1] * h * h];
                            let mut den = (1.0 - ALBEDO) * sigma[at] * h * h;
                            for n in neighbours(i, j, k).into_iter().flatten() {
                                match cells[n] {
                                    Cell::Solid => {}
                                    Cell::Air => den += d_here,
                                    Cell::Snow(_) => {
                                        let d_n = 1.0 / (3.0 * sigma[n].max(1e-6));
                                        let d_f = 2.0 * d_here * d_n / (d_here + d_n);
                                        num[0] += d_f * uv[n][0];
                                        num[1] += d_f * uv[n][1];
                                        den += d_f;
                                    }
                                }
                            }
                            plane[j * nz + k] = if den > 0.0 {
                                [num[0] / den, num[1] / den]
                            } else {
                                [0.0, 0.0]
                            };
                        }
                    }
                });
            std::mem::swap(&mut uv, &mut next);
        }
        Self { uv, ..this }
    }

    /// The cell-scale surface's outward normal at `x`, `−∇fill / |∇fill|` (None where the
    /// fill is flat).
    fn surface_normal(&self, x: Vec3) -> Option<Vec3> {
        let d = self.spec.dims;
        let dims = [d.nx, d.ny, d.nz];
        let h = self.spec.voxel;
        let fill = |x: Vec3| {
            let f = self.spec.to_voxel(x) - Vec3::splat(0.5);
            crate::volume::trilinear_coords_or(&self.fill, dims, f, 0.0)
        };
        let grad = Vec3::new(
            fill(x + Vec3::X * h) - fill(x - Vec3::X * h),
            fill(x + Vec3::Y * h) - fill(x - Vec3::Y * h),
            fill(x + Vec3::Z * h) - fill(x - Vec3::Z * h),
        );
        let n = -grad;
        (n.length() > 1e-6).then(|| n.normalize())
    }

    /// The sun's light carried to the surface point `p` (outward unit normal `n`), in the
    /// units of the seed's `V_sun cos θ`, shared by projected area (see the module
    /// documentation); None where no surface cell is near (the caller keeps the local term).
    pub fn irradiance(&self, p: Vec3, n: Vec3) -> Option<f32> {
        let d = self.spec.dims;
        let dims = [d.nx, d.ny, d.nz];
        let n_s = self.surface_normal(p).unwrap_or(n);
        let x = p - n_s * (0.5 * self.spec.voxel);
        let f = self.spec.to_voxel(x) - Vec3::splat(0.5);
        let u = crate::volume::trilinear_with(dims, f, 0.0, |at| self.uv[at][0]);
        let v = crate::volume::trilinear_with(dims, f, 0.0, |at| self.uv[at][1]);
        // v of a lone surface cell is about 1 / (6 D / h² + σ_a) · 1/h; far below it, no
        // surface is near enough to say.
        (v > 1e-6).then(|| (u / v).max(0.0) * n.dot(n_s).max(0.0))
    }

    /// Whether `p` lies over the grid (else the caller keeps the local term).
    pub fn covers(&self, p: Vec3) -> bool {
        let b = self.spec.bounds();
        p.x > b.min.x && p.x < b.max.x && p.z > b.min.z && p.z < b.max.z
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.uv.len() * 8 + self.fill.len() * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::Dims;

    /// A level slab of full snow `depth_cells` deep over a reflecting floor, sun 35° up;
    /// optionally a shadow over the half x < 0.
    fn slab(depth_cells: usize, shadow_half: bool) -> Diffusion {
        let h = 0.02;
        let spec = GridSpec {
            origin: Vec3::new(-0.8, 0.0, -0.8),
            voxel: h,
            dims: Dims::new(80, depth_cells + 3, 80),
        };
        let l = Vec3::new(0.0, 35f32.to_radians().sin(), 35f32.to_radians().cos());
        Diffusion::solve(
            spec,
            |_, j, _| {
                if j < depth_cells {
                    Cell::Snow(1.0)
                } else {
                    Cell::Air
                }
            },
            |x, n_s| {
                let lit = !(shadow_half && x.x < 0.0);
                f32::from(u8::from(lit)) * n_s.dot(l).max(0.0)
            },
            125.0,
        )
    }

    #[test]
    fn open_level_snow_gets_the_seeds_lambert_term() {
        let sol = slab(20, false);
        let p = Vec3::new(0.1, 20.0 * 0.02, 0.05);
        let e = sol.irradiance(p, Vec3::Y).unwrap();
        let want = 35f32.to_radians().sin();
        assert!((e - want).abs() < 0.01 * want, "{e} vs cos θ {want}");
    }

    #[test]
    fn a_shadow_fills_from_its_lit_edge_and_not_far_in() {
        let sol = slab(20, true);
        let y = 20.0 * 0.02;
        let lit = sol.irradiance(Vec3::new(0.4, y, 0.0), Vec3::Y).unwrap();
        let edge = sol.irradiance(Vec3::new(-0.02, y, 0.0), Vec3::Y).unwrap();
        let deep = sol.irradiance(Vec3::new(-0.4, y, 0.0), Vec3::Y).unwrap();
        eprintln!("lit {lit:.3}, 2 cm into the shadow {edge:.3}, 40 cm in {deep:.4}");
        assert!(
            edge > 0.1 * lit && edge < 0.5 * lit,
            "light carried into the shadow's edge"
        );
        assert!(deep < 0.01 * lit, "not far into it");
    }

    #[test]
    fn uniform_light_stays_uniform_on_any_shape() {
        // A bump (a box of snow on the slab): with the same light everywhere, the carried
        // light is that light everywhere, on the top, the sides and the slab around.
        let h = 0.02;
        let spec = GridSpec {
            origin: Vec3::new(-0.4, 0.0, -0.4),
            voxel: h,
            dims: Dims::new(40, 20, 40),
        };
        let sol = Diffusion::solve(
            spec,
            |i, j, k| {
                let bump = (15..25).contains(&i) && (15..25).contains(&k) && j < 12;
                if j < 5 || bump {
                    Cell::Snow(1.0)
                } else {
                    Cell::Air
                }
            },
            |_, _| 0.6,
            125.0,
        );
        for p in [
            Vec3::new(0.0, 12.0 * h, 0.0),
            Vec3::new(0.1, 8.0 * h, 0.0),
            Vec3::new(-0.3, 5.0 * h, 0.2),
        ] {
            let n = if p.y > 11.0 * h {
                Vec3::Y
            } else if p.y > 6.0 * h {
                Vec3::X
            } else {
                Vec3::Y
            };
            let e =
                sol.irradiance(p, n).unwrap() / n.dot(sol.surface_normal(p).unwrap_or(n)).max(1e-3);
            assert!((e - 0.6).abs() < 0.02, "{e} at {p}");
        }
    }
}
