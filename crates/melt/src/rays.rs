//! Rays through the voxel world: what a surface voxel sees toward the sun, the sky, the
//! surroundings and the warm objects.
//!
//! Promise: [`Occluders::trace`] walks the voxels a ray crosses in order (Amanatides & Woo
//! 1987) and reports the first occupied one (an object, the ground, or snow at least half
//! full) or how the ray left the domain: upward into the sky, or at or below the horizon into
//! the snow plane that surrounds the domain. Columns whose occupied voxels lie wholly below the
//! ray are crossed in one step, so rays into open sky cost a few steps. The direction sets
//! ([`hemisphere`], [`cone`]) are fixed spirals: the same rays on every run and thread.

use glam::{IVec3, Vec3};
use snowscape_core::{Dims, Grid3, SolidGrid};

/// Code of an empty voxel.
pub const AIR: u16 = 0;
/// Code of a voxel holding snow (at least half full).
pub const SNOW: u16 = u16::MAX;

/// How a ray ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hit {
    /// Left the domain upward: open sky.
    Sky,
    /// Left the domain at or below the horizon: the snow plane around the domain.
    Horizon,
    /// Hit a solid voxel with this label (1 ground, `n + 2` object `n`).
    Solid(u16),
    /// Hit snow.
    Snow,
}

/// The occupied voxels, and per column the top of its occupied part.
pub struct Occluders {
    dims: Dims,
    code: Vec<u16>,
    /// Per column `(i, k)` (index `i * nz + k`): one above the highest occupied `j`, 0 if none.
    top: Vec<i32>,
    /// Per block of `BLOCK × BLOCK` columns (index `bi * nbz + bk`): the highest of its tops.
    block_top: Vec<i32>,
    nbz: usize,
    /// Per brick of `BRICK³` voxels: true when all of it is air.
    brick_empty: Vec<bool>,
    brick_dims: [usize; 3],
    max_top: i32,
}

/// Voxels per edge of a brick that a ray crosses in one step when it is all air.
const BRICK: i32 = 4;

/// Columns per side of a block that a ray crosses in one step when it passes above them all.
const BLOCK: i32 = 8;

/// `floor` without a call into libm (the default x86-64 target has no rounding instruction).
#[inline(always)]
fn floor_i(x: f32) -> i32 {
    let i = x as i32;
    i - i32::from((i as f32) > x)
}

impl Occluders {
    /// Codes from the solid labels and the snow's fill (snow counts from `fill >= 0.5`).
    pub fn new(solid: &SolidGrid, fill: &Grid3<f32>) -> Self {
        let dims = solid.labels.dims();
        let code: Vec<u16> = solid
            .labels
            .as_slice()
            .iter()
            .zip(fill.as_slice())
            .map(|(&l, &f)| {
                if l != SolidGrid::AIR {
                    l
                } else if f >= 0.5 {
                    SNOW
                } else {
                    AIR
                }
            })
            .collect();
        let mut o = Self {
            dims,
            code,
            top: vec![0; dims.nx * dims.nz],
            block_top: Vec::new(),
            nbz: dims.nz.div_ceil(BLOCK as usize),
            brick_empty: Vec::new(),
            brick_dims: [dims.nx, dims.ny, dims.nz].map(|n| n.div_ceil(BRICK as usize)),
            max_top: 0,
        };
        o.recompute_tops();
        o
    }

    fn recompute_tops(&mut self) {
        // One pass in memory order: the column tops and which bricks hold anything.
        let d = self.dims;
        let [_, by, bz] = self.brick_dims;
        let b = BRICK as usize;
        self.top.iter_mut().for_each(|t| *t = 0);
        self.brick_empty = vec![true; self.brick_dims.iter().product()];
        let mut v = 0;
        for i in 0..d.nx {
            for j in 0..d.ny {
                let brick_row = ((i / b) * by + j / b) * bz;
                let top_row = &mut self.top[i * d.nz..(i + 1) * d.nz];
                for (k, top) in top_row.iter_mut().enumerate() {
                    if self.code[v] != AIR {
                        *top = j as i32 + 1;
                        self.brick_empty[brick_row + k / b] = false;
                    }
                    v += 1;
                }
            }
        }
        self.max_top = self.top.iter().copied().max().unwrap_or(0);
        let nbx = d.nx.div_ceil(BLOCK as usize);
        self.block_top = vec![0; nbx * self.nbz];
        for i in 0..d.nx {
            for k in 0..d.nz {
                let b = (i / BLOCK as usize) * self.nbz + k / BLOCK as usize;
                self.block_top[b] = self.block_top[b].max(self.top[i * d.nz + k]);
            }
        }
    }

    /// Sets the snow code of voxel `idx` from its new fill (solid voxels are left alone).
    /// Call [`Occluders::finish_updates`] after a batch.
    pub fn set_snow(&mut self, idx: usize, fill: f32) {
        let c = &mut self.code[idx];
        if *c == AIR || *c == SNOW {
            *c = if fill >= 0.5 { SNOW } else { AIR };
        }
    }

    /// The code of voxel `idx` (grid index).
    pub fn code_at(&self, idx: usize) -> u16 {
        self.code[idx]
    }

    /// Brings the column tops up to date after [`Occluders::set_snow`] calls.
    pub fn finish_updates(&mut self) {
        self.recompute_tops();
    }

    /// Trilinear interpolation at `q` (voxel coordinates) of "voxel has code `label`".
    fn occupancy(&self, label: u16, q: Vec3) -> f32 {
        let b = q - Vec3::splat(0.5);
        let base = b.floor();
        let f = b - base;
        let base = base.as_ivec3();
        let mut sum = 0.0;
        for corner in 0..8 {
            let o = IVec3::new(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
            if self.at(base + o) == Some(label) {
                let w = |axis: usize, bit: i32| if bit == 1 { f[axis] } else { 1.0 - f[axis] };
                sum += w(0, o.x) * w(1, o.y) * w(2, o.z);
            }
        }
        sum
    }

    /// The code of voxel `c`, `None` outside the grid.
    #[inline]
    fn at(&self, c: IVec3) -> Option<u16> {
        self.dims
            .contains(c)
            .then(|| self.code[self.dims.index(c.x as usize, c.y as usize, c.z as usize)])
    }

    /// Follows the ray from `p` (continuous voxel coordinates) along unit `d`, ignoring
    /// whatever lies closer than `skip` voxels (the voxel the ray starts from), and says how
    /// it ended.
    pub fn trace(&self, p: Vec3, d: Vec3, skip: f32) -> Hit {
        self.trace_refined(p, d, skip, None)
    }

    /// As [`Occluders::trace`], but voxels labelled `smooth` count only where the ray passes
    /// through the part of them where the trilinear interpolation of that label's occupancy
    /// (1 at the centres of its voxels, 0 elsewhere) reaches 0.5: the smooth surface half way
    /// between the voxel centres inside and outside, as the renderer's iso-surface, rather than
    /// the cube staircase, whose outline stands about half a voxel proud and makes a voxelized
    /// sphere subtend 3–5 % too much.
    pub fn trace_refined(&self, p: Vec3, d: Vec3, skip: f32, smooth: Option<u16>) -> Hit {
        let dims = self.dims;
        let escape = if d.y > 1e-6 { Hit::Sky } else { Hit::Horizon };
        let mut c = IVec3::new(floor_i(p.x), floor_i(p.y), floor_i(p.z));
        let step = IVec3::new(
            if d.x > 0.0 { 1 } else { -1 },
            if d.y > 0.0 { 1 } else { -1 },
            if d.z > 0.0 { 1 } else { -1 },
        );
        let inv = Vec3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
        let delta = inv.abs();
        let boundary = |c: i32, p: f32, d: f32, inv: f32| -> f32 {
            if d > 0.0 {
                (c as f32 + 1.0 - p) * inv
            } else if d < 0.0 {
                (c as f32 - p) * inv
            } else {
                f32::INFINITY
            }
        };
        let mut t_max = Vec3::new(
            boundary(c.x, p.x, d.x, inv.x),
            boundary(c.y, p.y, d.y, inv.y),
            boundary(c.z, p.z, d.z, inv.z),
        );
        let mut t = 0.0f32;
        loop {
            if !dims.contains(c) {
                return escape;
            }
            // Above everything there is: open sky.
            if d.y > 1e-6 && c.y >= self.max_top && t >= skip {
                return Hit::Sky;
            }
            // A block of columns whose occupied voxels all lie below the ray: cross it at once.
            if t >= skip && d.x * d.x + d.z * d.z > 1e-12 {
                let (bx, bz) = (c.x.div_euclid(BLOCK), c.z.div_euclid(BLOCK));
                let top = self.block_top[bx as usize * self.nbz + bz as usize] as f32;
                let face = |b: i32, p: f32, d: f32, inv: f32| -> f32 {
                    if d > 0.0 {
                        (((b + 1) * BLOCK) as f32 - p) * inv
                    } else if d < 0.0 {
                        ((b * BLOCK) as f32 - p) * inv
                    } else {
                        f32::INFINITY
                    }
                };
                let (tbx, tbz) = (face(bx, p.x, d.x, inv.x), face(bz, p.z, d.z, inv.z));
                let t_out = tbx.min(tbz);
                let y_in = p.y + d.y * t;
                let y_out = p.y + d.y * t_out;
                if y_in.min(y_out) >= top && t_out > t {
                    // Re-seat every index and boundary on the block's far face.
                    t = t_out;
                    let q = p + d * t;
                    c.x = if tbx <= tbz {
                        if d.x > 0.0 {
                            (bx + 1) * BLOCK
                        } else {
                            bx * BLOCK - 1
                        }
                    } else {
                        floor_i(q.x).clamp(bx * BLOCK, bx * BLOCK + BLOCK - 1)
                    };
                    c.z = if tbz < tbx {
                        if d.z > 0.0 {
                            (bz + 1) * BLOCK
                        } else {
                            bz * BLOCK - 1
                        }
                    } else {
                        floor_i(q.z).clamp(bz * BLOCK, bz * BLOCK + BLOCK - 1)
                    };
                    c.y = floor_i(q.y).clamp(-1, dims.ny as i32);
                    t_max = Vec3::new(
                        boundary(c.x, p.x, d.x, inv.x).max(t),
                        boundary(c.y, p.y, d.y, inv.y).max(t),
                        boundary(c.z, p.z, d.z, inv.z).max(t),
                    );
                    continue;
                }
            }
            // A brick of air: cross it at once.
            if t >= skip {
                let b = IVec3::new(c.x / BRICK, c.y / BRICK, c.z / BRICK);
                let [_, by, bz] = self.brick_dims;
                if self.brick_empty[(b.x as usize * by + b.y as usize) * bz + b.z as usize] {
                    let face = |b: i32, p: f32, d: f32, inv: f32| -> f32 {
                        if d > 0.0 {
                            (((b + 1) * BRICK) as f32 - p) * inv
                        } else if d < 0.0 {
                            ((b * BRICK) as f32 - p) * inv
                        } else {
                            f32::INFINITY
                        }
                    };
                    let e = Vec3::new(
                        face(b.x, p.x, d.x, inv.x),
                        face(b.y, p.y, d.y, inv.y),
                        face(b.z, p.z, d.z, inv.z),
                    );
                    let t_out = e.min_element();
                    if t_out > t && t_out.is_finite() {
                        t = t_out;
                        let q = p + d * t;
                        let exit = if e.x == t_out {
                            0
                        } else if e.y == t_out {
                            1
                        } else {
                            2
                        };
                        let seat = |axis: usize, b: i32, q: f32, d: f32| -> i32 {
                            if axis == exit {
                                if d > 0.0 {
                                    (b + 1) * BRICK
                                } else {
                                    b * BRICK - 1
                                }
                            } else {
                                floor_i(q).clamp(b * BRICK, b * BRICK + BRICK - 1)
                            }
                        };
                        c = IVec3::new(
                            seat(0, b.x, q.x, d.x),
                            seat(1, b.y, q.y, d.y),
                            seat(2, b.z, q.z, d.z),
                        );
                        t_max = Vec3::new(
                            boundary(c.x, p.x, d.x, inv.x).max(t),
                            boundary(c.y, p.y, d.y, inv.y).max(t),
                            boundary(c.z, p.z, d.z, inv.z).max(t),
                        );
                        continue;
                    }
                }
            }
            // A column whose occupied voxels all lie below the ray here: cross it at once.
            let top = self.top[c.x as usize * dims.nz + c.z as usize] as f32;
            let t_out = t_max.x.min(t_max.z);
            let y_in = p.y + d.y * t;
            let y_out = p.y + d.y * t_out.min(1e6);
            if t >= skip && y_in.min(y_out) >= top && t_out.is_finite() {
                t = t_out;
                if t_max.x <= t_max.z {
                    c.x += step.x;
                    t_max.x += delta.x;
                } else {
                    c.z += step.z;
                    t_max.z += delta.z;
                }
                // Re-seat the y index and its boundary at the new parameter.
                let y = p.y + d.y * t;
                c.y = floor_i(y).clamp(-1, dims.ny as i32);
                t_max.y = boundary(c.y, p.y, d.y, inv.y).max(t);
                continue;
            }
            if t >= skip {
                match self.at(c) {
                    Some(AIR) | None => {}
                    Some(SNOW) => return Hit::Snow,
                    Some(l) if Some(l) == smooth => {
                        let t_exit = t_max.x.min(t_max.y).min(t_max.z);
                        if (0..4).any(|s| {
                            let ts = t + (s as f32 + 0.5) * 0.25 * (t_exit - t);
                            self.occupancy(l, p + d * ts) >= 0.5
                        }) {
                            return Hit::Solid(l);
                        }
                    }
                    Some(l) => return Hit::Solid(l),
                }
            }
            // Step to the next voxel along the axis whose boundary comes first.
            if t_max.x <= t_max.y && t_max.x <= t_max.z {
                t = t_max.x;
                c.x += step.x;
                t_max.x += delta.x;
            } else if t_max.y <= t_max.z {
                t = t_max.y;
                c.y += step.y;
                t_max.y += delta.y;
            } else {
                t = t_max.z;
                c.z += step.z;
                t_max.z += delta.z;
            }
        }
    }
}

/// An orthonormal frame `(t, b)` perpendicular to unit `n`.
pub fn frame(n: Vec3) -> (Vec3, Vec3) {
    let a = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    let t = n.cross(a).normalize();
    (t, n.cross(t))
}

const GOLDEN_ANGLE: f32 = 2.399_963_2;

/// `count` directions over the hemisphere around unit `n`, cosine-weighted (each stands for
/// `1 / count` of the hemisphere's projected solid angle π): a Vogel spiral on the unit disc
/// lifted to the hemisphere (Malley's method), turned by `turn` radians.
pub fn hemisphere(n: Vec3, count: usize, turn: f32) -> impl Iterator<Item = Vec3> {
    let (t, b) = frame(n);
    (0..count).map(move |i| {
        let r2 = (i as f32 + 0.5) / count as f32;
        let phi = i as f32 * GOLDEN_ANGLE + turn;
        let r = r2.sqrt();
        let z = (1.0 - r2).max(0.0).sqrt();
        (t * (r * phi.cos()) + b * (r * phi.sin()) + n * z).normalize()
    })
}

/// `count` directions spread evenly in solid angle over the cone around unit `axis` of half
/// angle `acos(cos_max)` (a Vogel spiral on the spherical cap), turned by `turn`.
pub fn cone(axis: Vec3, cos_max: f32, count: usize, turn: f32) -> impl Iterator<Item = Vec3> {
    let (t, b) = frame(axis);
    (0..count).map(move |i| {
        let u = (i as f32 + 0.5) / count as f32;
        let cos_t = 1.0 - u * (1.0 - cos_max);
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let phi = i as f32 * GOLDEN_ANGLE + turn;
        (t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + axis * cos_t).normalize()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::{GridSpec, Vec3};

    fn world(n: usize) -> (SolidGrid, Grid3<f32>) {
        let spec = GridSpec::from_domain(Vec3::ZERO, Vec3::splat(n as f32), 1.0);
        let mut labels = Grid3::new(spec.dims);
        for i in 0..n {
            for k in 0..n {
                *labels.get_mut(i, 0, k) = SolidGrid::GROUND;
            }
        }
        // A post of object 0 at the centre, 6 voxels tall.
        for j in 1..7 {
            *labels.get_mut(n / 2, j, n / 2) = SolidGrid::object_label(0);
        }
        (SolidGrid { spec, labels }, Grid3::new(spec.dims))
    }

    #[test]
    fn rays_find_the_post_the_ground_and_the_sky() {
        let (solid, fill) = world(16);
        let o = Occluders::new(&solid, &fill);
        let p = Vec3::new(2.5, 1.5, 8.5);
        assert_eq!(o.trace(p, Vec3::Y, 0.0), Hit::Sky);
        assert_eq!(o.trace(p, -Vec3::Y, 0.0), Hit::Solid(SolidGrid::GROUND));
        assert_eq!(o.trace(p, Vec3::X, 0.0), Hit::Solid(2));
        assert_eq!(o.trace(p, -Vec3::X, 0.0), Hit::Horizon);
        // Over the post's top, toward +x and slightly up: sky.
        let up = Vec3::new(1.0, 1.2, 0.0).normalize();
        assert_eq!(o.trace(p, up, 0.0), Hit::Sky);
        // Aimed at the post's upper half from afar, rising: the post.
        let d = (Vec3::new(8.5, 5.5, 8.5) - p).normalize();
        assert_eq!(o.trace(p, d, 0.0), Hit::Solid(2));
    }

    #[test]
    fn column_skipping_agrees_with_plain_stepping() {
        // Many random-ish rays over a bumpy field: the same result with and without tops.
        let n = 24;
        let spec = GridSpec::from_domain(Vec3::ZERO, Vec3::splat(n as f32), 1.0);
        let mut labels = Grid3::new(spec.dims);
        for i in 0..n {
            for k in 0..n {
                let h = 1 + ((i * 7 + k * 13) % 9) * ((i / 6 + k / 5) % 2);
                for j in 0..h {
                    *labels.get_mut(i, j, k) = SolidGrid::GROUND;
                }
            }
        }
        let solid = SolidGrid { spec, labels };
        let fill = Grid3::new(spec.dims);
        let fast = Occluders::new(&solid, &fill);
        let mut slow = Occluders::new(&solid, &fill);
        slow.top.iter_mut().for_each(|t| *t = n as i32);
        slow.block_top.iter_mut().for_each(|t| *t = n as i32);
        slow.brick_empty.iter_mut().for_each(|e| *e = false);
        slow.max_top = n as i32;
        let mut differ = 0;
        for (a, d) in hemisphere(Vec3::Y, 400, 0.3).enumerate() {
            let p = Vec3::new(3.3 + (a % 17) as f32, 10.2, 2.7 + (a % 19) as f32);
            for d in [d, Vec3::new(d.x, -d.y * 0.5, d.z).normalize()] {
                if fast.trace(p, d, 0.0) != slow.trace(p, d, 0.0) {
                    differ += 1;
                }
            }
        }
        assert_eq!(differ, 0);
    }

    #[test]
    fn hemisphere_is_cosine_weighted() {
        // Mean of cos θ under cosine weighting is 2/3.
        let m: f32 = hemisphere(Vec3::Y, 4096, 0.0).map(|d| d.y).sum::<f32>() / 4096.0;
        assert!((m - 2.0 / 3.0).abs() < 1e-3, "{m}");
        let c: Vec<_> = cone(Vec3::X, 0.9, 100, 0.0).collect();
        assert!(c.iter().all(|d| d.x >= 0.9 - 1e-5));
    }
}
