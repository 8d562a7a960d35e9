//! Flight of one snow parcel from its release to the voxel where it first meets solid or snow.
//!
//! A parcel flies as a flake ([`crate::flake`]) through the coarse wind ([`WindGrid`]).
//! Collisions are exact on the fine voxel grid: each step's straight segment is walked voxel
//! by voxel (Amanatides–Woo), so nothing tunnels through a thin object whatever the step.
//!
//! Speed comes from a **clearance map**: the columns are grouped into bricks of `B × B`; each
//! brick column knows a height above which nothing solid or snowy exists within it and its 8
//! neighbours (plus a margin), that is within `B` columns of any of its columns. A step that
//! moves at most `2B` voxels sideways has every point within `B` of its start or its end, so
//! when it starts and ends above both their bricks' clearances it cannot hit anything: it
//! needs no voxel walk, and one that ends lower is walked only below the clearance. Such
//! steps may be long (up to twice the flutter's correlation time, and six wind cells; the
//! wind is read at the step's predicted midpoint, which keeps them second-order accurate:
//! on the built-in lantern with 25 cm of snow, these steps instead of τ_f and four cells
//! change the depth of 16 × 16-column blocks by 1.5 % on average, where another seed
//! changes it by 0.9 %).
//! Near surfaces a step crosses one wind cell (3 voxels in still air) and every voxel on it
//! is tested. The walks read one occupancy bit per voxel through open air ([`Occupancy`]).
//! A step that leaves through a side is walked on from the opposite side
//! ([`crate::tiling`]).
//!
//! The flight records what it relied on ("path"): each voxel it walked through (all empty),
//! and each brick column whose clearance it used (flagged with [`FAR`]). The accumulator uses
//! the path to tell whether snow placed meanwhile would have changed the flight.

use crate::flake::{Flake, FlutterStep, normals3};
use crate::habit::FlakeType;
use crate::tiling::Tiling;
use crate::wind_grid::WindGrid;
use glam::Vec3;
use rand::RngExt;
use rayon::prelude::*;
use snowscape_core::{Dims, GridSpec, SolidGrid, rng::Rng};

/// `v.floor()` for voxel coordinates (well inside ±2³¹), without a call into libm.
#[inline(always)]
fn floor(v: Vec3) -> Vec3 {
    let t = v.as_ivec3().as_vec3();
    t - Vec3::select(t.cmpgt(v), Vec3::ONE, Vec3::ZERO)
}

/// Flag of a path entry that is a brick column (not a voxel).
pub(crate) const FAR: u32 = 1 << 31;
/// Columns per brick side.
pub(crate) const BRICK: usize = 8;
/// Margin of the clearance above the highest material, voxels.
const MARGIN: u16 = 1;
/// Longest far step, in wind cells crossed.
const FAR_CELLS: f32 = 6.0;

/// Heights above which each brick column's neighbourhood is empty.
pub(crate) struct ClearMap {
    pub nbx: usize,
    pub nbz: usize,
    /// Per brick column: clearance height in voxels.
    pub clear: Vec<u16>,
}

impl ClearMap {
    /// Builds the map from the column tops (one above the highest material per column).
    pub fn build(dims: Dims, col_top: &[u16]) -> ClearMap {
        let nbx = dims.nx.div_ceil(BRICK);
        let nbz = dims.nz.div_ceil(BRICK);
        let mut brick_top = vec![0u16; nbx * nbz];
        for i in 0..dims.nx {
            for k in 0..dims.nz {
                let b = (i / BRICK) * nbz + k / BRICK;
                brick_top[b] = brick_top[b].max(col_top[i * dims.nz + k]);
            }
        }
        let mut clear = vec![0u16; nbx * nbz];
        for bx in 0..nbx {
            for bz in 0..nbz {
                let mut t = 0u16;
                for ax in bx.saturating_sub(1)..(bx + 2).min(nbx) {
                    for az in bz.saturating_sub(1)..(bz + 2).min(nbz) {
                        t = t.max(brick_top[ax * nbz + az]);
                    }
                }
                clear[bx * nbz + bz] = t.saturating_add(MARGIN);
            }
        }
        ClearMap { nbx, nbz, clear }
    }

    /// Brick column of voxel column (i, k).
    #[inline(always)]
    pub fn brick_of(&self, i: usize, k: usize) -> usize {
        (i / BRICK) * self.nbz + k / BRICK
    }

    /// The brick columns whose neighbourhood holds column (i, k).
    pub fn around(&self, i: usize, k: usize) -> impl Iterator<Item = usize> + '_ {
        let (bx, bz) = (i / BRICK, k / BRICK);
        (bx.saturating_sub(1)..(bx + 2).min(self.nbx)).flat_map(move |ax| {
            (bz.saturating_sub(1)..(bz + 2).min(self.nbz)).map(move |az| ax * self.nbz + az)
        })
    }
}

/// Where a flight ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Landing {
    /// At this voxel (free, or holding some snow).
    Voxel(u32),
    /// Out of the domain, through `Exit`.
    Escaped(Exit),
}

/// Where an escaped parcel left the domain (the sides join up, so never through them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Exit {
    /// Out through the floor, where no ground is under it.
    Bottom,
    /// Carried up and out over the top (or onto a column filled to the top).
    Top,
    /// Never came down within the step limit, or left the numbers (not finite).
    Lost,
}

/// [`Occupancy::get`] of a solid voxel.
pub(crate) const SOLID: u8 = u8::MAX;

/// What the walks of the flights read: per voxel (C order) [`SOLID`] or the parcels it
/// holds, one byte, and a bit that says whether that byte is non-zero. The bits (1/8 of the
/// bytes, so they stay in cache) are all a walk through open air reads.
#[derive(Clone, Debug)]
pub(crate) struct Occupancy {
    occ: Vec<u8>,
    any: Vec<u64>,
}

impl Occupancy {
    /// The grid of `labels` holding `count` parcels per voxel.
    pub fn new(labels: &[u16], count: &[u8]) -> Self {
        let occ: Vec<u8> = labels
            .par_iter()
            .zip(count)
            .map(|(&l, &c)| if l != SolidGrid::AIR { SOLID } else { c })
            .collect();
        let any = occ
            .par_chunks(64)
            .map(|w| {
                w.iter()
                    .enumerate()
                    .fold(0u64, |b, (i, &o)| b | (u64::from(o != 0) << i))
            })
            .collect();
        Self { occ, any }
    }

    /// Is voxel `idx` solid or holding snow? (One bit read.)
    #[inline(always)]
    pub fn nonempty(&self, idx: usize) -> bool {
        self.any[idx >> 6] >> (idx & 63) & 1 != 0
    }

    /// [`SOLID`] or the parcels voxel `idx` holds.
    #[inline(always)]
    pub fn get(&self, idx: usize) -> u8 {
        if self.any[idx >> 6] >> (idx & 63) & 1 == 0 {
            0
        } else {
            self.occ[idx]
        }
    }

    /// Voxel `idx` (air) now holds `count` parcels (0 after drifting took its last).
    #[inline]
    pub fn set(&mut self, idx: usize, count: u8) {
        self.occ[idx] = count;
        if count > 0 {
            self.any[idx >> 6] |= 1 << (idx & 63);
        } else {
            self.any[idx >> 6] &= !(1 << (idx & 63));
        }
    }

    /// Voxel `idx` as `other` has it.
    #[inline]
    pub fn copy_from(&mut self, other: &Occupancy, idx: usize) {
        self.occ[idx] = other.occ[idx];
        let w = idx >> 6;
        self.any[w] = other.any[w];
    }
}

/// Everything a flight reads.
pub(crate) struct Tracer<'a> {
    pub spec: GridSpec,
    /// 1 / `spec.voxel`.
    pub inv_h: f32,
    /// Solid voxels and the parcels in the others.
    pub occ: &'a Occupancy,
    pub clear: &'a ClearMap,
    /// Brick columns whose clearance is stale (stamped in batch `since` or later), if
    /// re-tracing.
    pub stale: Option<(&'a [u32], u32)>,
    pub wind: Option<&'a WindGrid>,
    pub flake: FlakeType,
    /// Longest step in open air, seconds.
    pub dt_far: f32,
    /// Time after which the wind and flutter are switched off (the parcel falls straight).
    pub t_max: f32,
    /// Parcels per full voxel.
    pub m: u8,
    /// How the domain's sides join.
    pub tiling: &'a Tiling,
}

/// A parcel's start.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Release {
    pub x: Vec3,
    /// Wind time at release, seconds.
    pub t0: f32,
}

enum Walk {
    /// Through without a hit; the last free voxel in the grid it passed, if any.
    Free(Option<u32>),
    Hit(u32),
    Escaped(Exit),
}

impl Tracer<'_> {
    /// Voxel coordinates of `p` (one multiplication: the flights' hottest conversion).
    #[inline(always)]
    fn to_voxel(&self, p: Vec3) -> Vec3 {
        (p - self.spec.origin) * self.inv_h
    }

    /// `x` moved by `shift` voxels into the domain, kept strictly inside its sides
    /// (rounding could leave it on the far face).
    fn wrapped(&self, x: Vec3, shift: Vec3) -> Vec3 {
        let d = self.spec.dims;
        let q = self.to_voxel(x) + shift;
        let last = |n: usize| n as f32 * (1.0 - 1e-6);
        let q = Vec3::new(q.x.clamp(0.0, last(d.nx)), q.y, q.z.clamp(0.0, last(d.nz)));
        self.spec.origin + q * self.spec.voxel
    }

    /// Clearance of brick column `b` in voxels (none while re-tracing if it is stale).
    #[inline(always)]
    fn clearance(&self, b: usize) -> f32 {
        if self.stale.is_some_and(|(s, since)| s[b] >= since) {
            u16::MAX as f32
        } else {
            self.clear.clear[b] as f32
        }
    }

    #[inline(always)]
    fn wind_at(&self, p: Vec3, t: f32) -> Vec3 {
        match self.wind {
            Some(w) if t < self.t_max => w.sample_frame(p, w.frame_at(t)),
            _ => Vec3::ZERO,
        }
    }

    /// Flies one parcel, appending its path to `path`.
    pub fn trace(&self, rel: Release, rng: &mut Rng, path: &mut Vec<u32>) -> Landing {
        let d = self.spec.dims;
        let h = self.spec.voxel;
        let (nx, ny, nz) = (d.nx as f32, d.ny as f32, d.nz as f32);
        let sigma = self.flake.flutter_sigma;
        let a0 = sigma * normals3(rng.random(), rng.random());
        let mut f = Flake::at_rest_in(rel.x, self.wind_at(rel.x, rel.t0), &self.flake, a0);
        let mut t = 0.0f32;
        let cell = self.wind.map(|w| w.spec.voxel).unwrap_or(f32::INFINITY);
        let mut ft = self.flake;
        let far_step = FlutterStep::new(&ft, self.dt_far);
        for _ in 0..1_000_000 {
            let mut q = self.to_voxel(f.x);
            if q.y < 0.0 {
                return Landing::Escaped(Exit::Bottom);
            }
            if q.y > 3.0 * ny + 10.0 {
                return Landing::Escaped(Exit::Top);
            }
            if !(q.x >= 0.0 && q.z >= 0.0 && q.x < nx && q.z < nz) {
                // Beside the domain (a pour released there): into it, as from a tile beside.
                f.x = self.wrapped(f.x, self.tiling.wrap_shift(q));
                q = self.to_voxel(f.x);
                if !(q.x >= 0.0 && q.z >= 0.0 && q.x < nx && q.z < nz) {
                    return Landing::Escaped(Exit::Lost); // not finite
                }
            }
            if t >= self.t_max {
                ft.flutter_sigma = 0.0;
                f.a = Vec3::ZERO;
            }
            let speed = f.v.length().max(0.05);
            let v_h = Vec3::new(f.v.x, 0.0, f.v.z).length();
            // Far mode: above the clearance of this brick column.
            let b = self.clear.brick_of(q.x as usize, q.z as usize);
            let c = self.clearance(b);
            let far_ok = q.y >= c + 1.0;
            let dt = if far_ok {
                let mut dt = self.dt_far.min(FAR_CELLS * cell / speed);
                if v_h > 0.0 {
                    dt = dt.min(1.8 * BRICK as f32 * h / v_h);
                }
                if f.v.y < 0.0 {
                    dt = dt.min(((q.y - c) * h / -f.v.y).max(0.2 * h / speed));
                }
                dt
            } else {
                // Near: one wind cell (3 voxels in still air), every voxel walked.
                if cell.is_finite() {
                    (3.0 * h).max(cell) / speed
                } else {
                    3.0 * h / speed
                }
            };
            // The wind at the step's predicted midpoint (second order in dt, so a far step
            // may span several wind cells).
            let u = self.wind_at(f.x + 0.5 * dt * f.v, rel.t0 + t + 0.5 * dt);
            let xi = if ft.flutter_sigma > 0.0 {
                normals3(rng.random(), rng.random())
            } else {
                Vec3::ZERO
            };
            // The usual far step's flutter coefficients are worked out once per flight.
            if dt == far_step.dt {
                f.step_by(u, &ft, &far_step, xi);
            } else {
                f.step(u, &ft, dt, xi);
            }
            t += dt;
            // The next step's wind, most likely about as far on: ask for it now, so its
            // cells arrive while this step's voxels are walked.
            let t_next = rel.t0 + t + 0.5 * dt;
            if let Some(w) = self.wind.filter(|_| t_next < self.t_max) {
                w.prefetch(f.x + 0.5 * dt * f.v, w.frame_at(t_next));
            }
            let q1 = self.to_voxel(f.x);
            let inside1 = q1.x >= 0.0 && q1.z >= 0.0 && q1.x < nx && q1.z < nz;
            let mut q0 = q;
            if far_ok
                && inside1
                && (q1.x - q.x).abs() <= 2.0 * BRICK as f32
                && (q1.z - q.z).abs() <= 2.0 * BRICK as f32
            {
                // A far step: every point of it lies within a brick of its start or its end
                // column, so nothing above both columns' clearance can be in its way. No
                // voxel walk when it ends above them; the part below walked when it ends lower.
                let b1 = self.clear.brick_of(q1.x as usize, q1.z as usize);
                let c1 = self.clearance(b1);
                let c_max = c.max(c1);
                if q.y >= c_max {
                    for b in [b, b1] {
                        if path.last() != Some(&(FAR | b as u32)) {
                            path.push(FAR | b as u32);
                        }
                    }
                    if q1.y >= c_max {
                        continue;
                    }
                    q0 = q.lerp(q1, (q.y - c_max) / (q.y - q1.y));
                }
            }
            let last = match self.walk(q0, q1, None, path) {
                Walk::Free(last) => last,
                Walk::Hit(v) => return Landing::Voxel(v),
                Walk::Escaped(e) => return Landing::Escaped(e),
            };
            if !inside1 {
                // Out through a side: the rest of the step comes in through the opposite
                // one (the domain tiles the plane, as the snow surround beyond it does); a
                // hit on the first voxel in lands on the last free one out there.
                let shift = self.tiling.wrap_shift(q1);
                match self.walk(q0 + shift, q1 + shift, last, path) {
                    Walk::Free(_) => {}
                    Walk::Hit(v) => return Landing::Voxel(v),
                    Walk::Escaped(e) => return Landing::Escaped(e),
                }
                f.x = self.wrapped(f.x, shift);
            }
        }
        Landing::Escaped(Exit::Lost)
    }

    /// Walks the voxels of the segment a → b (voxel coordinates), recording free ones;
    /// `prev` is the free voxel before `a` when `a` lies beside the grid (a wrapped step).
    fn walk(&self, a: Vec3, b: Vec3, prev: Option<u32>, path: &mut Vec<u32>) -> Walk {
        let d = self.spec.dims;
        let dir = b - a;
        let a_floor = floor(a);
        let mut cell = a_floor.as_ivec3();
        let end = floor(b).as_ivec3();
        let step = dir.signum().as_ivec3();
        let inv = Vec3::new(
            if dir.x != 0.0 {
                1.0 / dir.x.abs()
            } else {
                f32::INFINITY
            },
            if dir.y != 0.0 {
                1.0 / dir.y.abs()
            } else {
                f32::INFINITY
            },
            if dir.z != 0.0 {
                1.0 / dir.z.abs()
            } else {
                f32::INFINITY
            },
        );
        let frac = a - a_floor;
        let first = |f: f32, s: i32| if s > 0 { 1.0 - f } else { f };
        let mut t_max = Vec3::new(
            first(frac.x, step.x) * inv.x,
            first(frac.y, step.y) * inv.y,
            first(frac.z, step.z) * inv.z,
        );
        let mut prev: Option<u32> = if d.contains(cell) {
            Some(d.index(cell.x as usize, cell.y as usize, cell.z as usize) as u32)
        } else {
            prev
        };
        if d.contains(cell) && d.contains(end) {
            // Both ends in the grid, so every voxel between is: no bounds to test, and the
            // index moves by a stride per step (the usual walk).
            let (sx, sy, sz) = ((d.ny * d.nz) as i64, d.nz as i64, 1i64);
            let dx = step.x as i64 * sx;
            let dy = step.y as i64 * sy;
            let dz = step.z as i64 * sz;
            let mut idx = d.index(cell.x as usize, cell.y as usize, cell.z as usize) as i64;
            let n = (end - cell).abs().element_sum();
            for _ in 0..n {
                let t_hit;
                if t_max.x <= t_max.y && t_max.x <= t_max.z {
                    idx += dx;
                    t_hit = t_max.x;
                    t_max.x += inv.x;
                } else if t_max.y <= t_max.z {
                    idx += dy;
                    t_hit = t_max.y;
                    t_max.y += inv.y;
                } else {
                    idx += dz;
                    t_hit = t_max.z;
                    t_max.z += inv.z;
                }
                if t_hit > 1.0 {
                    break;
                }
                let occ = self.occ.get(idx as usize);
                if occ >= self.m {
                    // Solid (SOLID > m) or full of snow; `prev` is the voxel before.
                    return Walk::Hit(prev.unwrap_or(idx as u32));
                }
                if occ > 0 {
                    return Walk::Hit(idx as u32);
                }
                if path.last() != Some(&(idx as u32)) {
                    path.push(idx as u32);
                }
                prev = Some(idx as u32);
            }
            return Walk::Free(prev);
        }
        let mut guard = 0;
        while cell != end && guard < 100_000 {
            guard += 1;
            // Step to the next voxel along the axis whose boundary comes first.
            let t_hit;
            if t_max.x <= t_max.y && t_max.x <= t_max.z {
                cell.x += step.x;
                t_hit = t_max.x;
                t_max.x += inv.x;
            } else if t_max.y <= t_max.z {
                cell.y += step.y;
                t_hit = t_max.y;
                t_max.y += inv.y;
            } else {
                cell.z += step.z;
                t_hit = t_max.z;
                t_max.z += inv.z;
            }
            if t_hit > 1.0 {
                break;
            }
            // Below the bottom: out (beside the grid the wrapped walk goes on instead).
            if cell.y < 0
                && cell.x >= 0
                && cell.z >= 0
                && cell.x < d.nx as i32
                && cell.z < d.nz as i32
            {
                return Walk::Escaped(Exit::Bottom);
            }
            if !d.contains(cell) {
                // Beside the grid the last free voxel stays (the wrapped step goes on from
                // it); above it, a hit comes from the sky.
                if cell.y >= d.ny as i32 {
                    prev = None;
                }
                continue;
            }
            let (x, y, z) = (cell.x as usize, cell.y as usize, cell.z as usize);
            let idx = d.index(x, y, z);
            let occ = self.occ.get(idx);
            if occ >= self.m {
                // Solid (SOLID > m) or full of snow.
                return match prev {
                    Some(p) => Walk::Hit(p),
                    None => self.above_solid(cell),
                };
            }
            if occ > 0 {
                return Walk::Hit(idx as u32);
            }
            if path.last() != Some(&(idx as u32)) {
                path.push(idx as u32);
            }
            prev = Some(idx as u32);
        }
        Walk::Free(prev)
    }

    /// A parcel that hit a solid voxel straight from outside the grid lands on the first
    /// voxel above it that is not solid.
    fn above_solid(&self, mut cell: glam::IVec3) -> Walk {
        let d = self.spec.dims;
        while (cell.y as usize) < d.ny {
            let (x, y, z) = (cell.x as usize, cell.y as usize, cell.z as usize);
            let idx = d.index(x, y, z);
            if self.occ.get(idx) < self.m {
                return Walk::Hit(idx as u32);
            }
            cell.y += 1;
        }
        Walk::Escaped(Exit::Top)
    }
}
