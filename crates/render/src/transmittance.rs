//! The light-transmittance grid: how much of the sun's beam reaches each point of the snow.
//!
//! For a directional sun the transmittance `T(x) = exp(−∫_0^∞ σ_t(x + s l) ds)` toward the
//! sun (`l`, unit, toward the sun) obeys `T(x) = T(x + Δs l) · exp(−σ_t(x + Δs l / 2) Δs)`.
//! We store `T` at the centres of a grid of cubic cells and fill it by one sweep of slices
//! along the axis `a` on which `|l|` is largest, starting at the slice nearest the sun: with
//! `Δs = h / |l_a|` the upstream point `x + Δs l` lies exactly in the previous slice's plane,
//! where `T` is interpolated bilinearly (Kajiya & Von Herzen 1984's two-pass idea, as a
//! sweep). Cost O(cells), no ray marching per cell. Light entering through the side faces of
//! the grid is unattenuated.
//!
//! Shadows of obstacles are multiplied in afterwards with one shadow ray per cell where it
//! matters: for every such cell at once ([`TransmittanceGrid::apply_visibility`]), or for each
//! the first time a lookup reads it ([`TransmittanceGrid::defer_visibility`] and
//! [`TransmittanceGrid::sample_with`]; the same values, but only the cells the camera's rays
//! reach cost a ray). Lookups ([`TransmittanceGrid::sample`]) are
//! trilinear; points outside the grid see `T = 1`. Rows of a slice are filled in parallel and
//! each cell is a pure function of the previous slice, so the result does not depend on the
//! number of threads.

use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::GridSpec;
use std::sync::atomic::{AtomicU8, Ordering};

/// Deferred visibility of a cell: nothing to do (or lit), still to find, blocked.
const LIT: u8 = 0;
const PENDING: u8 = 1;
const BLOCKED: u8 = 2;

/// Transmittance toward the sun at cell centres.
#[derive(Debug)]
pub struct TransmittanceGrid {
    /// Placement of the cells (cell `(i, j, k)` centred at `spec.center(i, j, k)`).
    pub spec: GridSpec,
    /// The sweep's axes: slices along `axes[0]`, rows along `axes[1]`, `axes[2]` fastest.
    axes: [usize; 3],
    /// Cells per stored axis (`n[axes[0]]`, ...).
    dims: [usize; 3],
    /// `T` per cell, 0..1, slice by slice in the sweep's axis order (no transpose needed).
    t: Vec<f32>,
    /// Per cell, when visibility is deferred: [`LIT`], [`PENDING`] or [`BLOCKED`].
    deferred: Vec<AtomicU8>,
}

impl Clone for TransmittanceGrid {
    fn clone(&self) -> Self {
        Self {
            spec: self.spec,
            axes: self.axes,
            dims: self.dims,
            t: self.t.clone(),
            deferred: self
                .deferred
                .iter()
                .map(|s| AtomicU8::new(s.load(Ordering::Relaxed)))
                .collect(),
        }
    }
}

impl TransmittanceGrid {
    /// Sweeps the grid `spec` for the unit direction `to_sun` through the extinction field
    /// `sigma_t(x)` (1/m, world position).
    pub fn sweep(spec: GridSpec, to_sun: Vec3, sigma_t: impl Fn(Vec3) -> f32 + Sync) -> Self {
        let d = spec.dims;
        let n = [d.nx, d.ny, d.nz];
        let l = to_sun.normalize_or(Vec3::Y);
        let la = l.abs();
        // Dominant axis a and the two lateral axes b, c.
        let a = if la.x >= la.y && la.x >= la.z {
            0
        } else if la.y >= la.z {
            1
        } else {
            2
        };
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        let l_arr = l.to_array();
        let delta_s = spec.voxel / la[a];
        // Upstream offset in cell units along b and c (exactly ±1 along a).
        let (ub, uc) = (l_arr[b] / la[a], l_arr[c] / la[a]);
        let toward_sun_is_up = l_arr[a] > 0.0;
        let (nb, nc) = (n[b], n[c]);
        let plane = nb * nc;

        // Per axis, the midpoint coordinate of each cell (world units) and, across the slice,
        // the upstream point's bilinear corner and weight: the same arithmetic for every cell
        // of a row or column, done once.
        let origin = spec.origin.to_array();
        let mid_a: Vec<f32> = (0..n[a])
            .map(|s| origin[a] + spec.voxel * ((s as f32 + 0.5) + 0.5 * l_arr[a].signum()))
            .collect();
        let mid_b: Vec<f32> = (0..nb)
            .map(|ib| origin[b] + spec.voxel * ((ib as f32 + 0.5) + 0.5 * ub))
            .collect();
        let mid_c: Vec<f32> = (0..nc)
            .map(|ic| origin[c] + spec.voxel * ((ic as f32 + 0.5) + 0.5 * uc))
            .collect();
        let corner = |i: usize, u: f32| {
            let f = i as f32 + u;
            let f0 = {
                let k = f as i64;
                k - i64::from(f < k as f32)
            };
            (f0, f - f0 as f32)
        };
        // The previous slice padded with 1 (light entering through the sides): corner k of
        // the slice is padded index k + 1, and k lies in -1 ..= n.
        let (pb, pc) = (nb + 3, nc + 3);
        let up_b: Vec<(usize, f32)> = (0..nb)
            .map(|ib| {
                let (k, w) = corner(ib, ub);
                ((k + 1) as usize, w)
            })
            .collect();
        let up_c: Vec<(usize, f32)> = (0..nc)
            .map(|ic| {
                let (k, w) = corner(ic, uc);
                ((k + 1) as usize, w)
            })
            .collect();
        let mut padded = vec![1.0f32; pb * pc];

        let mut t = vec![1.0f32; n[a] * plane];
        for step in 0..n[a] {
            let s = if toward_sun_is_up {
                n[a] - 1 - step
            } else {
                step
            };
            // The previous slice (toward the sun), padded, and this one.
            if step > 0 {
                let q = if toward_sun_is_up { s + 1 } else { s - 1 };
                for ib in 0..nb {
                    padded[(ib + 1) * pc + 1..][..nc]
                        .copy_from_slice(&t[(q * nb + ib) * nc..][..nc]);
                }
            }
            let prev = &padded;
            let cur = &mut t[s * plane..(s + 1) * plane];
            let xa = mid_a[s];
            // Fill slice s from the previous one (rows along b in parallel).
            cur.par_chunks_mut(nc).enumerate().for_each(|(ib, row)| {
                let (b0, wb) = up_b[ib];
                let mut m = [0.0f32; 3];
                m[a] = xa;
                m[b] = mid_b[ib];
                for (ic, out) in row.iter_mut().enumerate() {
                    m[c] = mid_c[ic];
                    let x_mid = Vec3::from_array(m);
                    let t_up = if step == 0 {
                        1.0
                    } else {
                        // Bilinear in the previous slice (corners outside count as 1).
                        let (c0, wc) = up_c[ic];
                        let g = |bb: usize, cc: usize| prev[bb * pc + cc];
                        let top = g(b0, c0) * (1.0 - wc) + g(b0, c0 + 1) * wc;
                        let bot = g(b0 + 1, c0) * (1.0 - wc) + g(b0 + 1, c0 + 1) * wc;
                        top * (1.0 - wb) + bot * wb
                    };
                    let sigma = sigma_t(x_mid).max(0.0);
                    // exp(0) = 1: clear air passes the light on unchanged.
                    *out = if sigma > 0.0 {
                        t_up * (-sigma * delta_s).exp()
                    } else {
                        t_up
                    };
                }
            });
        }
        Self {
            spec,
            axes: [a, b, c],
            dims: [n[a], nb, nc],
            t,
            deferred: Vec::new(),
        }
    }

    /// `T` of cell `(i, j, k)` (grid axes x, y, z).
    pub fn value(&self, i: usize, j: usize, k: usize) -> f32 {
        self.t[self.index(i, j, k)]
    }

    /// Multiplies in the visibility of the sun from each cell centre where `needed(T, x)`
    /// holds: `visible(x)` is false when an obstacle blocks the sun (one shadow ray).
    pub fn apply_visibility(
        &mut self,
        needed: impl Fn(f32, Vec3) -> bool + Sync,
        visible: impl Fn(Vec3) -> bool + Sync,
    ) {
        let blocked = self.cells_where(|v, x| needed(v, x) && !visible(x));
        for at in blocked {
            self.t[at] = 0.0;
        }
    }

    /// As [`TransmittanceGrid::apply_visibility`], but the shadow ray of a cell is cast the
    /// first time [`TransmittanceGrid::sample_with`] reads it.
    pub fn defer_visibility(&mut self, needed: impl Fn(f32, Vec3) -> bool + Sync) {
        let pending = self.cells_where(needed);
        let mut deferred: Vec<AtomicU8> = (0..self.t.len()).map(|_| AtomicU8::new(LIT)).collect();
        for at in pending {
            *deferred[at].get_mut() = PENDING;
        }
        self.deferred = deferred;
    }

    /// Storage indices of the cells with `T > 0` where `pred(T, x)` holds, visited in grid
    /// order (x, y, z), which is the order the predicates read the world in.
    fn cells_where(&self, pred: impl Fn(f32, Vec3) -> bool + Sync) -> Vec<usize> {
        let spec = self.spec;
        let d = spec.dims;
        let t = &self.t;
        let found: Vec<Vec<usize>> = (0..d.nx)
            .into_par_iter()
            .map(|i| {
                let mut out = Vec::new();
                for j in 0..d.ny {
                    for k in 0..d.nz {
                        let at = self.index(i, j, k);
                        let v = t[at];
                        if v > 0.0 && pred(v, spec.center(i, j, k)) {
                            out.push(at);
                        }
                    }
                }
                out
            })
            .collect();
        found.concat()
    }

    /// `T` of storage cell `at`, its deferred visibility found now with `visible` if needed.
    #[inline(always)]
    fn resolved(&self, at: usize, visible: &impl Fn(Vec3) -> bool) -> f32 {
        let v = self.t[at];
        match self.deferred.get(at).map(|s| s.load(Ordering::Relaxed)) {
            Some(BLOCKED) => 0.0,
            Some(PENDING) => {
                let mut c = [0usize; 3];
                let [a, b, cc] = self.axes;
                c[a] = at / (self.dims[1] * self.dims[2]);
                c[b] = (at / self.dims[2]) % self.dims[1];
                c[cc] = at % self.dims[2];
                let lit = visible(self.spec.center(c[0], c[1], c[2]));
                self.deferred[at].store(if lit { LIT } else { BLOCKED }, Ordering::Relaxed);
                if lit { v } else { 0.0 }
            }
            _ => v,
        }
    }

    /// Storage index of cell `(i, j, k)`.
    #[inline]
    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        let c = [i, j, k];
        let [a, b, cc] = self.axes;
        (c[a] * self.dims[1] + c[b]) * self.dims[2] + c[cc]
    }

    /// Trilinear transmittance at a world point (corners outside the grid count as 1); cells
    /// whose visibility is deferred count as lit (see [`TransmittanceGrid::sample_with`]).
    #[inline]
    pub fn sample(&self, p: Vec3) -> f32 {
        // Fully transmitting outside the grid.
        crate::volume::trilinear_coords_or(&self.t, self.dims, self.coords(p), 1.0)
    }

    /// [`TransmittanceGrid::sample`] with deferred visibility: a cell read for the first time
    /// gets its shadow ray now, `visible(x)` being false where an obstacle blocks the sun.
    #[inline]
    pub fn sample_with(&self, p: Vec3, visible: impl Fn(Vec3) -> bool) -> f32 {
        self.sample_cached(p, visible, &mut crate::volume::CornerCache::default())
    }

    /// [`TransmittanceGrid::sample_with`] reusing `cache`'s corners while successive points
    /// stay in one cell (a march along a ray); the same values.
    #[inline]
    pub fn sample_cached(
        &self,
        p: Vec3,
        visible: impl Fn(Vec3) -> bool,
        cache: &mut crate::volume::CornerCache,
    ) -> f32 {
        let f = self.coords(p);
        if let Some(cell) = crate::volume::Cell8::at_coords(self.dims, f) {
            return if self.deferred.is_empty() {
                cache.blend(&cell, |at| self.t[at])
            } else {
                cache.blend(&cell, |at| self.resolved(at, &visible))
            };
        }
        if self.deferred.is_empty() {
            return crate::volume::trilinear_coords_or(&self.t, self.dims, f, 1.0);
        }
        // At the grid's faces: corners outside count as 1.
        crate::volume::trilinear_with(self.dims, f, 1.0, |at| self.resolved(at, &visible))
    }

    /// Continuous cell coordinates of `p` in storage order (cell centres at integers).
    #[inline]
    fn coords(&self, p: Vec3) -> Vec3 {
        let f = (self.spec.to_voxel(p) - Vec3::splat(0.5)).to_array();
        let [a, b, c] = self.axes;
        Vec3::new(f[a], f[b], f[c])
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.t.len() * 4
    }
}

/// The transmittance toward the sun below a level snow surface that goes on without end
/// (the surround's, [`crate::surround`]): the same sweep as the domain's grid, with cells of
/// the same size, over a slab of snow whose surface lies at `y0`, one tile of the periodic
/// noise wide plus, on every side, the lateral run of a sun ray across the slab (so the
/// light that enters the box's sides unattenuated never reaches the central tile). Lookups
/// wrap a point into the central tile and place it at its depth below the surface. So the
/// snow beyond the domain gets its sunlight by the domain's own rule, and the two meet
/// without a step in brightness.
#[derive(Debug)]
pub struct LayerTransmittance {
    grid: TransmittanceGrid,
    /// The central tile's min corner (x, z), m.
    lo: glam::Vec2,
    /// Tile edge, m.
    tile: f32,
    /// Surface height of the slab, m.
    y0: f32,
}

impl LayerTransmittance {
    /// Sweeps a slab `depth` deep below `y0` (cells of edge `h`, extinction
    /// `sigma_t(x)` inside the snow) toward the unit direction `to_sun`; `tile` is the
    /// period of the noise, m.
    pub fn new(
        y0: f32,
        depth: f32,
        h: f32,
        tile: f32,
        to_sun: Vec3,
        sigma_t: impl Fn(Vec3) -> f32 + Sync,
    ) -> Self {
        let l = to_sun.normalize_or(Vec3::Y);
        let thick = depth + 2.0 * h;
        // How far a sun ray runs sideways while it crosses the slab (at least a cell).
        let run = (thick * (1.0 - l.y * l.y).max(0.0).sqrt() / l.y.max(0.05)).clamp(h, 2.0);
        let cells = |len: f32| ((len / h).ceil() as usize).max(1);
        let (n_lat, n_y) = (cells(tile + 2.0 * run), cells(thick + h));
        let origin = Vec3::new(-run, y0 - thick, -run);
        let spec = GridSpec {
            origin,
            voxel: h,
            dims: snowscape_core::Dims::new(n_lat, n_y, n_lat),
        };
        // A soft surface over one cell, as the domain's blurred field gives.
        let grid = TransmittanceGrid::sweep(spec, l, |x| {
            let snow = ((y0 - x.y) / h + 0.5).clamp(0.0, 1.0);
            if snow > 0.0 { snow * sigma_t(x) } else { 0.0 }
        });
        Self {
            grid,
            lo: glam::Vec2::ZERO,
            tile,
            y0,
        }
    }

    /// `T` at the point `p` of a level snow surface's interior, `d` below that surface.
    #[inline]
    pub fn sample(&self, p: Vec3, d: f32) -> f32 {
        let wrap = |v: f32, lo: f32| lo + (v - lo).rem_euclid(self.tile);
        let q = Vec3::new(wrap(p.x, self.lo.x), self.y0 - d, wrap(p.z, self.lo.y));
        self.grid.sample(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::Dims;

    /// exp(−∫σ) from `x` toward the sun to the grid's boundary, by a fine march.
    fn brute_force(spec: &GridSpec, x: Vec3, l: Vec3, sigma: &impl Fn(Vec3) -> f32) -> f32 {
        let bounds = spec.bounds();
        let ray = snowscape_core::Ray::new(x, l);
        let (_, t1) = bounds.hit(&ray, 0.0, f32::INFINITY).unwrap_or((0.0, 0.0));
        let n = 2000;
        let ds = t1 / n as f32;
        let tau: f32 = (0..n)
            .map(|i| sigma(x + l * (i as f32 + 0.5) * ds) * ds)
            .sum();
        (-tau).exp()
    }

    /// The repeated bilinear interpolation smooths shadow edges by about a cell: on a blob
    /// five cells wide the largest error is about 0.06, the mean 0.005.
    #[test]
    fn sweep_matches_brute_force_march() {
        let spec = GridSpec {
            origin: Vec3::new(-0.5, 0.0, -0.5),
            voxel: 0.025,
            dims: Dims::new(40, 24, 40),
        };
        // A smooth snow mound: Gaussian blob of extinction, 40 1/m at the centre.
        let sigma = |p: Vec3| {
            40.0 * (-(p - Vec3::new(0.05, 0.2, -0.05)).length_squared() / (2.0 * 0.12f32.powi(2)))
                .exp()
        };
        for l in [
            Vec3::new(0.3, 0.8, 0.5),
            Vec3::new(-0.9, 0.35, 0.2),
            Vec3::Y,
            Vec3::new(0.1, 0.4, -0.9),
        ] {
            let l = l.normalize();
            let g = TransmittanceGrid::sweep(spec, l, sigma);
            let (mut max_err, mut sum_err, mut n) = (0.0f32, 0.0f32, 0);
            for i in (0..40).step_by(3) {
                for j in (0..24).step_by(3) {
                    for k in (0..40).step_by(3) {
                        let x = spec.center(i, j, k);
                        let e = (g.sample(x) - brute_force(&spec, x, l, &sigma)).abs();
                        max_err = max_err.max(e);
                        sum_err += e;
                        n += 1;
                    }
                }
            }
            // The medium is dense enough to matter: the blob's centre is in deep shadow.
            assert!(g.sample(Vec3::new(0.05, 0.2, -0.05) - 0.1 * l) < 0.2);
            assert!(
                max_err < 0.08 && sum_err / (n as f32) < 0.008,
                "l={l}: max {max_err}, mean {}",
                sum_err / n as f32
            );
        }
    }

    #[test]
    fn visibility_darkens_only_blocked_cells() {
        let spec = GridSpec {
            origin: Vec3::ZERO,
            voxel: 0.1,
            dims: Dims::new(8, 8, 8),
        };
        let mut g = TransmittanceGrid::sweep(spec, Vec3::Y, |_| 0.0);
        assert!(g.t.iter().all(|&t| (t - 1.0).abs() < 1e-6));
        let mut lazy = g.clone();
        g.apply_visibility(|_, _| true, |x| x.x > 0.4);
        assert_eq!(g.sample(Vec3::new(0.15, 0.45, 0.45)), 0.0);
        assert_eq!(g.sample(Vec3::new(0.65, 0.45, 0.45)), 1.0);
        // Deferred: the same values, each cell's ray cast once, only where a lookup reads.
        lazy.defer_visibility(|_, _| true);
        let rays = std::sync::atomic::AtomicUsize::new(0);
        let visible = |x: Vec3| {
            rays.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            x.x > 0.4
        };
        for p in [Vec3::new(0.15, 0.45, 0.45), Vec3::new(0.65, 0.45, 0.45)] {
            assert_eq!(lazy.sample_with(p, visible), g.sample(p));
            assert_eq!(lazy.sample_with(p, visible), g.sample(p));
        }
        assert_eq!(rays.into_inner(), 16, "8 cells per lookup, each cast once");
        let p = Vec3::new(0.41, 0.33, 0.52);
        assert_eq!(lazy.sample_with(p, |x| x.x > 0.4), g.sample(p));
    }
}
