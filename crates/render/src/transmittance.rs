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
//! Shadows of obstacles are multiplied in afterwards ([`TransmittanceGrid::apply_visibility`])
//! with one shadow ray per cell where it matters. Lookups ([`TransmittanceGrid::sample`]) are
//! trilinear; points outside the grid see `T = 1`. Rows of a slice are filled in parallel and
//! each cell is a pure function of the previous slice, so the result does not depend on the
//! number of threads.

use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{Grid3, GridSpec};

/// Transmittance toward the sun at cell centres.
#[derive(Clone, Debug)]
pub struct TransmittanceGrid {
    /// Placement of the cells (cell `(i, j, k)` centred at `spec.center(i, j, k)`).
    pub spec: GridSpec,
    /// `T` per cell, 0..1.
    pub t: Grid3<f32>,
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

        let mut t = Grid3::filled(d, 1.0f32);
        let mut prev = vec![1.0f32; nb * nc];
        let mut cur = vec![0.0f32; nb * nc];
        for step in 0..n[a] {
            let s = if toward_sun_is_up {
                n[a] - 1 - step
            } else {
                step
            };
            let first = step == 0;
            // Fill slice s from the previous one (rows along b in parallel).
            cur.par_chunks_mut(nc).enumerate().for_each(|(ib, row)| {
                for (ic, out) in row.iter_mut().enumerate() {
                    let mut cv = [0.0f32; 3];
                    cv[a] = s as f32 + 0.5;
                    cv[b] = ib as f32 + 0.5;
                    cv[c] = ic as f32 + 0.5;
                    let mut mid = cv;
                    mid[a] += 0.5 * l_arr[a].signum();
                    mid[b] += 0.5 * ub;
                    mid[c] += 0.5 * uc;
                    let x_mid = spec.origin + spec.voxel * Vec3::from_array(mid);
                    let t_up = if first {
                        1.0
                    } else {
                        bilinear(&prev, nb, nc, ib as f32 + ub, ic as f32 + uc)
                    };
                    *out = t_up * (-sigma_t(x_mid).max(0.0) * delta_s).exp();
                }
            });
            // Scatter the slice into the grid (C order, z fastest).
            for ib in 0..nb {
                for ic in 0..nc {
                    let mut idx = [0usize; 3];
                    idx[a] = s;
                    idx[b] = ib;
                    idx[c] = ic;
                    *t.get_mut(idx[0], idx[1], idx[2]) = cur[ib * nc + ic];
                }
            }
            std::mem::swap(&mut prev, &mut cur);
        }
        Self { spec, t }
    }

    /// Multiplies in the visibility of the sun from each cell centre where `needed(T, x)`
    /// holds: `visible(x)` is false when an obstacle blocks the sun (one shadow ray).
    pub fn apply_visibility(
        &mut self,
        needed: impl Fn(f32, Vec3) -> bool + Sync,
        visible: impl Fn(Vec3) -> bool + Sync,
    ) {
        let spec = self.spec;
        let d = spec.dims;
        self.t
            .as_mut_slice()
            .par_chunks_mut(d.nz)
            .enumerate()
            .for_each(|(row, ts)| {
                let (i, j) = (row / d.ny, row % d.ny);
                for (k, t) in ts.iter_mut().enumerate() {
                    let x = spec.center(i, j, k);
                    if *t > 0.0 && needed(*t, x) && !visible(x) {
                        *t = 0.0;
                    }
                }
            });
    }

    /// Trilinear transmittance at a world point (corners outside the grid count as 1).
    #[inline]
    pub fn sample(&self, p: Vec3) -> f32 {
        // Fully transmitting outside the grid.
        crate::volume::trilinear_or(&self.t, &self.spec, p, 1.0)
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.t.as_slice().len() * 4
    }
}

/// Bilinear value of a `nb × nc` slice at cell coordinates `(fb, fc)` (cell centres at integer
/// coordinates here); corners outside the slice count as 1.
#[inline]
fn bilinear(slice: &[f32], nb: usize, nc: usize, fb: f32, fc: f32) -> f32 {
    let (b0, c0) = (fb.floor(), fc.floor());
    let (wb, wc) = (fb - b0, fc - c0);
    let (b0, c0) = (b0 as i64, c0 as i64);
    let get = |b: i64, c: i64| -> f32 {
        if b < 0 || c < 0 || b >= nb as i64 || c >= nc as i64 {
            1.0
        } else {
            slice[b as usize * nc + c as usize]
        }
    };
    let top = get(b0, c0) * (1.0 - wc) + get(b0, c0 + 1) * wc;
    let bot = get(b0 + 1, c0) * (1.0 - wc) + get(b0 + 1, c0 + 1) * wc;
    top * (1.0 - wb) + bot * wb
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
        assert!(g.t.as_slice().iter().all(|&t| (t - 1.0).abs() < 1e-6));
        g.apply_visibility(|_, _| true, |x| x.x > 0.4);
        assert_eq!(g.sample(Vec3::new(0.15, 0.45, 0.45)), 0.0);
        assert_eq!(g.sample(Vec3::new(0.65, 0.45, 0.45)), 1.0);
    }
}
