//! Heat conduction inside the snow: `ρc ∂T/∂t = ∇·(k(ρ) ∇T)` on the voxel grid.
//!
//! Promise: finite volumes over the cells that hold ice. Two face-neighbours exchange
//! `G (T_j − T_i)` with conductance per voxel volume `G = k̄ min(f_i, f_j) / h²` (`k̄` the
//! harmonic mean of their Sturm conductivities, the face open in proportion to the lesser
//! fill); faces onto air, solid and the domain's sides carry no heat. Explicit sub-steps, each
//! at most `C_i / Σ_j G_ij` for every cell (`C_i = c_i ice_i`): the new temperature of every
//! cell is then a convex mixture of the old ones, so the scheme is stable and makes no new
//! extremes whatever the step (the positivity bound). A face's exchange is computed the same
//! way from both sides, so the heat content changes only by rounding.

use crate::physics::{C_ICE, conductivity};
use crate::state::{Cells, NONE};
use rayon::prelude::*;

/// A cell's face-neighbour ids ([`NONE`] where there is none) and their conductances.
#[derive(Clone, Debug)]
pub struct Links {
    /// Per cell, six neighbour ids.
    pub next: Vec<[u32; 6]>,
    /// Per cell, six conductances per voxel volume, W/(m³ K) (single precision: the same
    /// value from both sides of a face, so the exchange stays exactly antisymmetric).
    pub g: Vec<[f32; 6]>,
}

impl Links {
    /// Neighbours and conductances of the cells as they are now.
    pub fn new(cells: &Cells) -> Self {
        let (next, g) = (0..cells.len())
            .into_par_iter()
            .map(|c| entry(cells, c))
            .unzip();
        Self { next, g }
    }

    /// Brings the conductances up to date with the cells' fills and densities, and drops the
    /// links to cells that have lost their ice. Snow never appears in a voxel that had none
    /// (except when snow falls: then build anew with [`Links::new`]), so neighbours can only
    /// go: the result equals [`Links::new`]'s, without a single index lookup.
    pub fn update(&mut self, cells: &Cells) {
        let inv_h2 = 1.0 / (cells.h * cells.h);
        let k: Vec<f64> = (0..cells.len())
            .into_par_iter()
            .map(|c| {
                if cells.has_snow(c) {
                    conductivity(cells.density(c))
                } else {
                    0.0
                }
            })
            .collect();
        self.next
            .par_iter_mut()
            .zip(self.g.par_iter_mut())
            .enumerate()
            .for_each(|(c, (next, g))| {
                for f in 0..6 {
                    let n = next[f];
                    if n == NONE {
                        continue;
                    }
                    let nu = n as usize;
                    if !cells.has_snow(c) || !cells.has_snow(nu) {
                        next[f] = NONE;
                        g[f] = 0.0;
                        continue;
                    }
                    g[f] = face_conductance(k[c], k[nu], cells.fill[c], cells.fill[nu], inv_h2);
                }
            });
    }

    /// The longest sub-step that keeps every cell's update a convex mixture, s.
    pub fn stable_step(&self, cells: &Cells) -> f64 {
        (0..cells.len())
            .filter(|&c| cells.has_snow(c))
            .map(|c| {
                let sum: f64 = self.g[c].iter().map(|&g| g as f64).sum();
                if sum > 0.0 {
                    C_ICE * cells.ice[c] / sum
                } else {
                    f64::INFINITY
                }
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// The cell id of the face-neighbour of voxel `(i, j, k)` at offset `(di, dj, dk)`, if any.
#[inline]
fn neighbour(
    cells: &Cells,
    i: usize,
    j: usize,
    k: usize,
    di: i64,
    dj: i64,
    dk: i64,
) -> Option<u32> {
    let d = cells.dims;
    let (ni, nj, nk) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
    if ni < 0 || nj < 0 || nk < 0 || ni >= d.nx as i64 || nj >= d.ny as i64 || nk >= d.nz as i64 {
        return None;
    }
    let n = cells.index[d.index(ni as usize, nj as usize, nk as usize)];
    (n != NONE).then_some(n)
}

/// The conductance per voxel volume of a face between cells of conductivities `ka`, `kb` and
/// fills `fa`, `fb`: the harmonic mean, open in proportion to the lesser fill. Symmetric in
/// its two cells, so a face has one value seen from either side.
#[inline]
fn face_conductance(ka: f64, kb: f64, fa: f64, fb: f64, inv_h2: f64) -> f32 {
    let k_face = if ka + kb > 0.0 {
        2.0 * ka * kb / (ka + kb)
    } else {
        0.0
    };
    (k_face * fa.min(fb) * inv_h2) as f32
}

/// Cell `c`'s neighbour ids and conductances (nothing for a cell without ice).
fn entry(cells: &Cells, c: usize) -> ([u32; 6], [f32; 6]) {
    let mut next = [NONE; 6];
    let mut g = [0.0f32; 6];
    if !cells.has_snow(c) {
        return (next, g);
    }
    let inv_h2 = 1.0 / (cells.h * cells.h);
    let (i, j, k) = cells.dims.coords(cells.voxel[c] as usize);
    let ka = conductivity(cells.density(c));
    for (f, &(di, dj, dk)) in crate::surface::NEIGHBOURS.iter().enumerate() {
        let Some(n) = neighbour(cells, i, j, k, di, dj, dk) else {
            continue;
        };
        if !cells.has_snow(n as usize) {
            continue;
        }
        let kb = conductivity(cells.density(n as usize));
        next[f] = n;
        g[f] = face_conductance(ka, kb, cells.fill[c], cells.fill[n as usize], inv_h2);
    }
    (next, g)
}

/// Conducts heat for `dt` seconds in sub-steps no longer than the stable step; returns the
/// number of sub-steps.
pub fn conduct(cells: &mut Cells, links: &Links, dt: f64) -> u64 {
    let bound = links.stable_step(cells);
    if !bound.is_finite() || dt <= 0.0 {
        return 0;
    }
    let n = (dt / (0.95 * bound)).ceil().max(1.0) as u64;
    let dt_sub = dt / n as f64;
    // Temperatures in single precision (half the memory traffic); each face's term is formed
    // in double from them, exactly the negative of its twin, so heat is conserved to the
    // rounding of the double sums.
    let mut t: Vec<f32> = vec![0.0; cells.len()];
    for _ in 0..n {
        t.par_iter_mut()
            .enumerate()
            .for_each(|(c, t)| *t = cells.temperature(c) as f32);
        let t = &t;
        cells.heat.par_iter_mut().enumerate().for_each(|(c, h)| {
            let mut q = 0.0;
            for f in 0..6 {
                let nb = links.next[c][f];
                if nb != NONE {
                    q += links.g[c][f] as f64 * (t[nb as usize] - t[c]) as f64;
                }
            }
            *h += dt_sub * q;
        });
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::{Dims, Grid3};

    #[test]
    fn the_stable_step_matches_the_sheet() {
        // literature.md 1.3: Δx = 1 cm, ρ = 200, c = 2100, k ≈ 0.1 gives Δt ≲ 70 s with the
        // six-face bound; Sturm's k(200) = 0.065 gives about 108 s.
        let fill = Grid3::filled(Dims::new(5, 5, 5), 1.0f32);
        let cells = Cells::new(&fill, 0.01, 200.0, -5.0, 5e-4);
        let links = Links::new(&cells);
        let dt = links.stable_step(&cells);
        let expected = 0.01f64.powi(2) * 200.0 * C_ICE / (6.0 * conductivity(200.0));
        // The conductances are stored in single precision.
        assert!(
            (dt - expected).abs() < 1e-6 * expected,
            "{dt} vs {expected}"
        );
    }
}
