//! The snow surface as the energy balance sees it: which voxels are open to the air, their
//! normal and area, and what each sees of the sky, the surroundings and the warm objects.
//!
//! Promise:
//! - a **surface voxel** holds ice and has at least one face-neighbour inside the grid that is
//!   neither solid nor snow, or lies in the top layer (a face onto open sky); faces at the
//!   domain's sides join the surround's snow and are closed;
//! - its **normal** is minus the gradient of the field `φ` (solid 1, snow its fill, air 0)
//!   after two passes of the 3×3×3 box filter, the field whose 0.5 level the renderer draws
//!   (render's default `blur_passes = 2`); with no gradient, the mean of its open faces;
//! - its **area** is its open faces' area divided by `‖n‖₁`: a voxel staircase has
//!   `‖n‖₁` times the area of the plane it steps along, so a plane's area comes out exact;
//! - its rays start on the snow's surface ([`ray_origin`]), not at the voxel's centre;
//! - its **view** ([`View`]): cosine-weighted fractions of its hemisphere seeing sky,
//!   snow (the horizon's too) and solids (weighted by their emissivity), and the view factor
//!   to each warm object, sampled in the cone of the object's bounding sphere (the whole
//!   hemisphere when the voxel is inside that sphere).

use crate::rays::{Hit, Occluders, cone, hemisphere};
use crate::state::Cells;
use crate::{WarmObject, state::warm_index};
use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{SolidGrid, rng};

/// Rays toward each warm object's bounding sphere per surface voxel.
pub const WARM_SAMPLES: usize = 256;
/// Rays over the hemisphere for a surface voxel inside a warm object's bounding sphere.
pub const WARM_HEMISPHERE_SAMPLES: usize = 512;

/// The surface voxels of one step.
#[derive(Clone, Debug, Default)]
pub struct Surface {
    /// Cell ids, in increasing order.
    pub cells: Vec<u32>,
    /// Unit outward normals.
    pub normal: Vec<Vec3>,
    /// True area, m².
    pub area: Vec<f64>,
}

/// What a surface voxel sees (fractions of the projected solid angle π).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct View {
    /// Sky-view fraction.
    pub sky: f32,
    /// Snow, in the domain or around it.
    pub snow: f32,
    /// Solids that are not warm, each weighted by its emissivity.
    pub solid_eps: f32,
    /// View factor to each warm object.
    pub warm: Vec<f32>,
}

/// Derivative weights of the twice box-blurred field along one axis, offsets −3..=3:
/// `(w(a−1) − w(a+1)) / 2` with `w = [1, 2, 3, 2, 1] / 9`.
const DERIV: [f32; 7] = {
    let w = SMOOTH;
    let mut d = [0.0f32; 7];
    let mut a = 0;
    while a < 7 {
        let lo = if a >= 1 { w[a - 1] } else { 0.0 };
        let hi = if a + 1 < 7 { w[a + 1] } else { 0.0 };
        d[a] = (lo - hi) / 2.0;
        a += 1;
    }
    d
};
/// The twice box-blurred field's smoothing weights, offsets −3..=3.
const SMOOTH: [f32; 7] = [
    0.0,
    1.0 / 9.0,
    2.0 / 9.0,
    3.0 / 9.0,
    2.0 / 9.0,
    1.0 / 9.0,
    0.0,
];

impl Surface {
    /// The surface of `cells`, whose field (with the solids) is `field`.
    pub fn find(cells: &Cells, field: &Field) -> Surface {
        let all: Vec<u32> = (0..cells.len() as u32).collect();
        Self::find_among(cells, field, &all)
    }

    /// [`Surface::find`] looking only at the cells `candidates` (in increasing order): the
    /// last step's surface and the neighbours of the voxels that emptied since give the same
    /// surface as looking at every cell, as long as no snow has been added.
    pub fn find_among(cells: &Cells, field: &Field, candidates: &[u32]) -> Surface {
        let d = cells.dims;
        let taps = taps(d);
        let h2 = cells.h * cells.h;
        let found: Vec<(u32, Vec3, f64)> = candidates
            .par_iter()
            .filter_map(|&c| {
                let c = c as usize;
                if !cells.has_snow(c) {
                    return None;
                }
                let (i, j, k) = d.coords(cells.voxel[c] as usize);
                let mut open = Vec3::ZERO;
                let mut faces = 0u32;
                for (di, dj, dk) in NEIGHBOURS {
                    let (ni, nj, nk) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
                    let is_open = if nj >= d.ny as i64 {
                        true
                    } else if ni < 0 || nj < 0 || nk < 0 || ni >= d.nx as i64 || nk >= d.nz as i64 {
                        false
                    } else {
                        field.at(ni, nj, nk) == 0.0
                    };
                    if is_open {
                        faces += 1;
                        open += Vec3::new(di as f32, dj as f32, dk as f32);
                    }
                }
                if faces == 0 {
                    return None;
                }
                let g = field.blurred_gradient(&taps, i, j, k);
                let mut n = -g;
                if n.length_squared() < 1e-12 || n.dot(open) <= 0.0 {
                    n = open;
                }
                let n = n.normalize_or(Vec3::Y);
                let l1 = (n.x.abs() + n.y.abs() + n.z.abs()) as f64;
                Some((c as u32, n, faces as f64 * h2 / l1))
            })
            .collect();
        let mut s = Surface::default();
        for (c, n, a) in found {
            s.cells.push(c);
            s.normal.push(n);
            s.area.push(a);
        }
        s
    }

    /// Number of surface voxels.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// True when there is no surface.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }
}

/// The six face-neighbour offsets.
pub const NEIGHBOURS: [(i64, i64, i64); 6] = [
    (1, 0, 0),
    (-1, 0, 0),
    (0, 1, 0),
    (0, -1, 0),
    (0, 0, 1),
    (0, 0, -1),
];

/// The field `φ` the renderer draws, before its blur: solid 1, snow its fill, air 0.
#[derive(Clone, Debug)]
pub struct Field {
    dims: snowscape_core::Dims,
    phi: Vec<f32>,
}

impl Field {
    /// The field of `cells` among `solid`.
    pub fn new(cells: &Cells, solid: &SolidGrid) -> Field {
        let phi = solid
            .labels
            .as_slice()
            .iter()
            .map(|&l| if l == SolidGrid::AIR { 0.0 } else { 1.0 })
            .collect();
        let mut f = Field {
            dims: cells.dims,
            phi,
        };
        f.update(cells);
        f
    }

    /// Brings the snow's part up to date with the cells' fills.
    pub fn update(&mut self, cells: &Cells) {
        for (&v, &fill) in cells.voxel.iter().zip(&cells.fill) {
            self.phi[v as usize] = fill.clamp(0.0, 1.0) as f32;
        }
    }

    /// `φ` at a voxel, clamped to the grid sideways; 1 below it, 0 above it.
    #[inline]
    fn at(&self, i: i64, j: i64, k: i64) -> f32 {
        let d = self.dims;
        if j < 0 {
            return 1.0;
        }
        if j >= d.ny as i64 {
            return 0.0;
        }
        let i = i.clamp(0, d.nx as i64 - 1) as usize;
        let k = k.clamp(0, d.nz as i64 - 1) as usize;
        self.phi[d.index(i, j as usize, k)]
    }

    /// Gradient (per voxel) of the twice box-blurred `φ` at voxel `(i, j, k)`.
    fn blurred_gradient(&self, taps: &[Tap], i: usize, j: usize, k: usize) -> Vec3 {
        let d = self.dims;
        let (nx, ny, nz) = (d.nx as i64, d.ny as i64, d.nz as i64);
        let (ii, jj, kk) = (i as i64, j as i64, k as i64);
        let mut g = Vec3::ZERO;
        if ii >= 3 && jj >= 3 && kk >= 3 && ii + 3 < nx && jj + 3 < ny && kk + 3 < nz {
            // Inside: plain offsets.
            let base = d.index(i, j, k) as i64;
            for t in taps {
                let v = self.phi[(base + t.offset) as usize];
                if v != 0.0 {
                    g += v * t.weight;
                }
            }
        } else {
            for t in taps {
                let v = self.at(ii + t.di, jj + t.dj, kk + t.dk);
                if v != 0.0 {
                    g += v * t.weight;
                }
            }
        }
        g
    }
}

/// One tap of the blurred gradient: an offset and its weight per axis.
#[derive(Clone, Copy, Debug)]
struct Tap {
    di: i64,
    dj: i64,
    dk: i64,
    offset: i64,
    weight: Vec3,
}

/// The taps with a non-zero weight (offsets −3..=3 on one axis, −2..=2 on the others).
fn taps(d: snowscape_core::Dims) -> Vec<Tap> {
    let mut out = Vec::new();
    for a in 0..7 {
        for b in 0..7 {
            for c in 0..7 {
                let (sa, sb, sc) = (SMOOTH[a], SMOOTH[b], SMOOTH[c]);
                let (da, db, dc) = (DERIV[a], DERIV[b], DERIV[c]);
                let weight = Vec3::new(da * sb * sc, sa * db * sc, sa * sb * dc);
                if weight == Vec3::ZERO {
                    continue;
                }
                let (di, dj, dk) = (a as i64 - 3, b as i64 - 3, c as i64 - 3);
                out.push(Tap {
                    di,
                    dj,
                    dk,
                    offset: (di * d.ny as i64 + dj) * d.nz as i64 + dk,
                    weight,
                });
            }
        }
    }
    out
}

/// How far (voxels) a ray from a surface point ignores what it meets: the voxel staircase
/// right at its start.
pub const RAY_SKIP: f32 = 0.3;

/// Where the rays of the surface voxel `cell` with normal `n` start (voxel coordinates): on
/// the snow's surface, the point where the normal through the voxel's centre leaves the
/// voxel (its top face for level snow), so that rays skimming level snow at a low elevation
/// pass over the neighbours' tops instead of running into their sides.
#[inline]
pub fn ray_origin(cells: &Cells, cell: usize, n: Vec3) -> Vec3 {
    let (i, j, k) = cells.dims.coords(cells.voxel[cell] as usize);
    let centre = Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5);
    let reach = 0.5 / n.abs().max_element().max(1e-3);
    centre + n * (reach + 0.01)
}

/// Bounding spheres (centre and radius, voxel units) of the warm objects' voxels: the
/// centroid of their centres, out to the farthest voxel's far corner.
pub fn warm_spheres(solid: &SolidGrid, warm: &[WarmObject]) -> Vec<(Vec3, f32)> {
    let d = solid.labels.dims();
    let centre = |v: usize| {
        let (i, j, k) = d.coords(v);
        Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5)
    };
    warm.iter()
        .map(|w| {
            let voxels: Vec<usize> = (0..d.len())
                .filter(|&v| solid.labels.as_slice()[v] == w.label)
                .collect();
            if voxels.is_empty() {
                return (Vec3::ZERO, 0.0);
            }
            let sum: glam::DVec3 = voxels.iter().map(|&v| centre(v).as_dvec3()).sum();
            let c = (sum / voxels.len() as f64).as_vec3();
            let r = voxels
                .iter()
                .map(|&v| (centre(v) - c).length())
                .fold(0.0f32, f32::max);
            (c, r + 0.5 * 3f32.sqrt())
        })
        .collect()
}

/// What the surface voxel at `cell` (normal `n`) sees: `sky_samples` hemisphere rays, and
/// per warm object the rays toward its bounding sphere.
#[allow(clippy::too_many_arguments)]
pub fn view(
    occ: &Occluders,
    cells: &Cells,
    cell: usize,
    n: Vec3,
    sky_samples: usize,
    warm: &[WarmObject],
    spheres: &[(Vec3, f32)],
    emissivity: &[f32],
) -> View {
    let p = ray_origin(cells, cell, n);
    let turn =
        (rng::hash01(0, "melt-sky", cells.voxel[cell] as u64) * std::f64::consts::TAU) as f32;
    let skip = RAY_SKIP;
    let w = 1.0 / sky_samples as f32;
    let mut v = View {
        warm: vec![0.0; warm.len()],
        ..Default::default()
    };
    for d in hemisphere(n, sky_samples, turn) {
        match occ.trace(p, d, skip) {
            Hit::Sky => v.sky += w,
            Hit::Horizon | Hit::Snow => v.snow += w,
            Hit::Solid(l) => {
                if warm_index(warm, l).is_none() {
                    v.solid_eps += w * emissivity.get(l as usize).copied().unwrap_or(0.9);
                }
            }
        }
    }
    for (o, (w_obj, &(c, r))) in warm.iter().zip(spheres).enumerate() {
        if r <= 0.0 {
            continue;
        }
        let to = c - p;
        let dist = to.length();
        if dist <= r * 1.02 {
            // Inside the bounding sphere: the share of the cosine-weighted hemisphere.
            let hits = hemisphere(n, WARM_HEMISPHERE_SAMPLES, turn)
                .filter(|&d| {
                    occ.trace_refined(p, d, skip, Some(w_obj.label)) == Hit::Solid(w_obj.label)
                })
                .count();
            v.warm[o] = hits as f32 / WARM_HEMISPHERE_SAMPLES as f32;
            continue;
        }
        let axis = to / dist;
        let sin_max = r / dist;
        // Upper bound of the view factor (a sphere filling the cone, faced squarely).
        if sin_max * sin_max < 1e-6 || n.dot(axis) < -sin_max {
            continue;
        }
        let cos_max = (1.0 - sin_max * sin_max).max(0.0).sqrt();
        let omega = std::f32::consts::TAU * (1.0 - cos_max);
        // Far objects (the cone narrower than about 9°) need fewer rays: their view factor
        // is under 2 % and varies slowly.
        let samples = if sin_max > 0.15 {
            WARM_SAMPLES
        } else {
            WARM_SAMPLES / 4
        };
        let mut f = 0.0f32;
        for d in cone(axis, cos_max, samples, turn) {
            let cos_i = n.dot(d);
            if cos_i > 0.0
                && occ.trace_refined(p, d, skip, Some(w_obj.label)) == Hit::Solid(w_obj.label)
            {
                f += cos_i;
            }
        }
        v.warm[o] = f * omega / (samples as f32 * std::f32::consts::PI);
    }
    v
}
