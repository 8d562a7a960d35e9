//! Sky visibility (ambient occlusion) on a coarse grid: how much of the sky a point sees,
//! so the ambient term darkens under the lantern's roof, in trenches and on the snow below
//! overhangs instead of lighting every surface alike.
//!
//! `V(x)` is the cosine-weighted fraction of [`DIRECTIONS`] fixed upward directions (a
//! Fibonacci spiral, Vogel 1979, mapped to the hemisphere by Malley's method, so each carries
//! the same weight) along which nothing lies within `reach`; it is computed at the centres of
//! cubic cells near surfaces (cells whose neighbourhood holds both air and snow-or-solid) and
//! is 1 elsewhere. Lookups are trilinear at `p + c n` (one cell out along the normal), so a
//! surface reads the air in front of it, not the cells inside it.
//!
//! A cell is computed the first time a lookup reads it ([`SkyVisibility::sample`]), so only
//! the cells near surfaces that the camera sees cost rays (about 40 % of those near surfaces
//! for the built-in lantern); [`SkyVisibility::fill`] computes all of them at once.
//! Deterministic: the directions are fixed and every cell is a pure function of the
//! geometry, so which thread computes a cell first (or whether two do) changes nothing.

use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{Dims, Grid3, GridSpec};
use std::sync::atomic::{AtomicU32, Ordering};

/// Rays per cell.
pub const DIRECTIONS: usize = 12;

/// Marks a cell near a surface whose `V` is not computed yet (a NaN pattern no count gives).
const PENDING: u32 = u32::MAX;

/// The sky-visibility grid.
pub struct SkyVisibility {
    /// Cell placement.
    pub spec: GridSpec,
    /// How far a ray looks for an occluder, m.
    reach: f32,
    /// `V` per cell (`f32` bits), 0..1, or [`PENDING`].
    v: Vec<AtomicU32>,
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

/// The cells of edge `cell` over the box of `domain`.
fn cell_spec(domain: &GridSpec, cell: f32) -> GridSpec {
    let n = (domain.size() / cell).ceil().max(Vec3::ONE);
    GridSpec {
        origin: domain.origin,
        voxel: cell,
        dims: Dims::new(n.x as usize, n.y as usize, n.z as usize),
    }
}

impl SkyVisibility {
    /// The grid of cells of edge `cell` over the box of `domain`, with `V` still to compute
    /// where `needed(i, j, k)` says a cell lies near a surface (1 elsewhere); rays look
    /// `reach` far.
    pub fn new(
        domain: &GridSpec,
        cell: f32,
        reach: f32,
        needed: impl Fn(usize, usize, usize) -> bool + Sync,
    ) -> Self {
        let spec = cell_spec(domain, cell);
        let d = spec.dims;
        let v = (0..d.len())
            .into_par_iter()
            .map(|at| {
                let (i, j, k) = (at / (d.ny * d.nz), (at / d.nz) % d.ny, at % d.nz);
                AtomicU32::new(if needed(i, j, k) {
                    PENDING
                } else {
                    1.0f32.to_bits()
                })
            })
            .collect();
        Self { spec, reach, v }
    }

    /// [`SkyVisibility::new`] with every needed cell computed at once;
    /// `occluded(origin, dir, t_max)` is a shadow-ray query.
    pub fn compute(
        domain: &GridSpec,
        cell: f32,
        reach: f32,
        needed: impl Fn(usize, usize, usize) -> bool + Sync,
        occluded: impl Fn(Vec3, Vec3, f32) -> bool + Sync,
    ) -> Self {
        let s = Self::new(domain, cell, reach, needed);
        s.fill(&occluded);
        s
    }

    /// Computes every cell not computed yet.
    pub fn fill(&self, occluded: &(impl Fn(Vec3, Vec3, f32) -> bool + Sync)) {
        (0..self.v.len()).into_par_iter().for_each(|at| {
            self.value(at, occluded);
        });
    }

    /// `V` of cell number `at`, computed now if it is still pending.
    #[inline]
    fn value(&self, at: usize, occluded: &impl Fn(Vec3, Vec3, f32) -> bool) -> f32 {
        let bits = self.v[at].load(Ordering::Relaxed);
        if bits != PENDING {
            return f32::from_bits(bits);
        }
        let d = self.spec.dims;
        let x = self
            .spec
            .center(at / (d.ny * d.nz), (at / d.nz) % d.ny, at % d.nz);
        let open = directions()
            .iter()
            .filter(|&&w| !occluded(x, w, self.reach))
            .count();
        let v = open as f32 / DIRECTIONS as f32;
        self.v[at].store(v.to_bits(), Ordering::Relaxed);
        v
    }

    /// Cells still pending.
    pub fn pending(&self) -> usize {
        self.v
            .iter()
            .filter(|b| b.load(Ordering::Relaxed) == PENDING)
            .count()
    }

    /// `V` seen by a surface at `p` with unit normal `n`; the cells it reads are computed
    /// with `occluded(origin, dir, t_max)` when they are still pending.
    #[inline]
    pub fn sample(&self, p: Vec3, n: Vec3, occluded: impl Fn(Vec3, Vec3, f32) -> bool) -> f32 {
        let x = p + n * self.spec.voxel;
        let d = self.spec.dims;
        let f = self.spec.to_voxel(x) - Vec3::splat(0.5);
        crate::volume::trilinear_with([d.nx, d.ny, d.nz], f, 1.0, |at| self.value(at, &occluded))
    }
}

/// Cells of edge `cell` over `domain` (laid out as in [`SkyVisibility::new`]) that lie
/// near a surface: their 3×3×3 neighbourhood holds a voxel where `matter(i, j, k)` (snow or
/// solid) and one where not. `matter_row(i, j, row)` fills `row` (length `nz`) with
/// `matter` of the voxels `(i, j, 0..nz)`, 1 for matter and 0 for air.
pub fn surface_cells(
    domain: &GridSpec,
    cell: f32,
    matter_row: impl Fn(usize, usize, &mut [u8]) + Sync,
) -> Grid3<bool> {
    let cd = cell_spec(domain, cell).dims;
    let vd = domain.dims;
    let per = (cell / domain.voxel).max(1e-6);
    // The runs of voxels along z that fall in one cell column.
    let ck_of = |k: usize| ((k as f32 / per) as usize).min(cd.nz - 1);
    let mut runs: Vec<(usize, usize, usize)> = Vec::new();
    for k in 0..vd.nz {
        match runs.last_mut() {
            Some((ck, _, end)) if *ck == ck_of(k) => *end = k + 1,
            _ => runs.push((ck_of(k), k, k + 1)),
        }
    }
    // Bits per cell: 1 air seen, 2 matter seen.
    let mut bits = vec![0u8; cd.len()];
    bits.par_chunks_mut(cd.ny * cd.nz)
        .enumerate()
        .for_each(|(ci, plane)| {
            let i0 = (ci as f32 * per) as usize;
            let i1 = (((ci + 1) as f32 * per).ceil() as usize).min(vd.nx);
            let mut row = vec![0u8; vd.nz];
            for i in i0..i1 {
                for j in 0..vd.ny {
                    let cj = ((j as f32 / per) as usize).min(cd.ny - 1);
                    matter_row(i, j, &mut row);
                    let out = &mut plane[cj * cd.nz..][..cd.nz];
                    for &(ck, a, b) in &runs {
                        let run = &row[a..b];
                        let any = run.iter().fold(0u8, |x, &m| x | m);
                        let all = run.iter().fold(1u8, |x, &m| x & m);
                        // 2: matter seen, 1: air seen.
                        out[ck] |= any << 1 | (1 - all);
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
        let s = SkyVisibility::compute(&domain, 0.25, 3.0, |_, _, _| true, roof);
        assert_eq!(s.pending(), 0);
        let never = |_: Vec3, _: Vec3, _: f32| -> bool { unreachable!("all cells computed") };
        let under = s.sample(Vec3::new(-1.2, 0.0, -1.2), Vec3::Y, never);
        let open = s.sample(Vec3::new(1.2, 0.0, 1.2), Vec3::Y, never);
        assert!(under < 0.2 && open > 0.95, "under {under}, open {open}");
        // Computed on demand: the same values, and only the cells a lookup reads.
        let lazy = SkyVisibility::new(&domain, 0.25, 3.0, |_, _, _| true);
        let n = lazy.pending();
        assert_eq!(
            lazy.sample(Vec3::new(-1.2, 0.0, -1.2), Vec3::Y, roof),
            under
        );
        assert_eq!(lazy.pending(), n - 8, "one lookup computes its 8 cells");
        assert_eq!(lazy.sample(Vec3::new(1.2, 0.0, 1.2), Vec3::Y, roof), open);
    }
}
