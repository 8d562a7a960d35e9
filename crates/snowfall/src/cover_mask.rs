//! What stops a falling flake of the animation: the cover (solid or snow) in the domain, the
//! ground beyond it.
//!
//! Inside the domain the mask is one bit per voxel: blocked when the voxel is solid (label ≠
//! air) or holds more than half a voxel of snow. A time-lapse has several **stages** of the
//! cover, each active from an animation time on (the first also before its time); they are
//! stored as the first stage's bits and, for each later one, the 64-voxel words that changed
//! (the growing snow's new surface layer, a few thousand words), so a thousand stages of a
//! 1 cm grid cost little more than one. Outside the domain the floor is a height field given
//! as a closure (the scene ground's `height_at`) raised by the stage's snow depth there.
//!
//! Promise: [`CoverMask::stop`] tests a flake's whole step, not its end: the segment is
//! walked voxel by voxel (Amanatides & Woo 1987, "A fast voxel traversal algorithm"), every
//! voxel it passes through is tested, so no step tunnels through a 2 cm lantern roof however
//! fast the flake. Below the domain inside its footprint, and below the floor outside it, the
//! flake stops too.

use crate::error::SnowfallError;
use glam::{IVec3, Vec3};
use rayon::prelude::*;
use snowscape_core::{Grid3, GridSpec, SolidGrid};

/// Why a flake stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// It entered a solid voxel (ground or object) of the domain.
    Solid,
    /// It entered a voxel of the domain more than half full of snow.
    Snow,
    /// It went below the floor outside the domain (or below the domain inside its
    /// footprint).
    Floor,
}

/// One stage of the cover: from when, how deep the snow outside is, what changed.
#[derive(Clone, Debug)]
struct CoverStage {
    /// Animation time from which this stage holds, seconds.
    t_from: f32,
    /// Snow depth on the floor outside the domain, metres.
    outside_depth: f32,
    /// The words (index, XOR) that differ from the previous stage (empty for the first).
    delta: Vec<(u32, u64)>,
}

/// The cover as the animation's flakes see it, over the domain and beyond.
pub struct CoverMask<'a> {
    spec: GridSpec,
    /// Ground height outside the domain at (x, z), metres.
    floor: Box<dyn Fn(f32, f32) -> f32 + Sync + 'a>,
    /// Solid bits of the first stage's grid (which kind of hit a voxel is).
    solid: Vec<u64>,
    /// Blocked bits of the first stage.
    first: Vec<u64>,
    /// Blocked bits of the last stage pushed (to make the next delta).
    last: Vec<u64>,
    stages: Vec<CoverStage>,
}

impl std::fmt::Debug for CoverMask<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CoverMask")
            .field("spec", &self.spec)
            .field("stages", &self.stages.len())
            .finish_non_exhaustive()
    }
}

/// The blocked bits of one stage, materialised for stepping (see [`CoverMask::view_at`]).
#[derive(Clone, Debug)]
pub struct CoverView {
    /// The stage these bits are (`None` before any stage was pushed: nothing blocked).
    stage: Option<usize>,
    bits: Vec<u64>,
    outside_depth: f32,
}

impl<'a> CoverMask<'a> {
    /// An empty mask over the domain of `spec` (nothing blocks in it until a stage is
    /// pushed), the floor beyond the domain at `floor(x, z)` metres.
    pub fn new(spec: GridSpec, floor: impl Fn(f32, f32) -> f32 + Sync + 'a) -> Self {
        CoverMask {
            spec,
            floor: Box::new(floor),
            solid: Vec::new(),
            first: Vec::new(),
            last: Vec::new(),
            stages: Vec::new(),
        }
    }

    /// Adds a stage of the cover, active from animation time `t_from` (seconds; stages in
    /// non-decreasing time): `solid`'s solid voxels and those of `snow` (fill fraction per
    /// voxel) over 0.5 block; outside the domain the floor is raised by `outside_depth_m`.
    /// The grids must be on the mask's domain.
    pub fn push_stage(
        &mut self,
        t_from: f32,
        solid: &SolidGrid,
        snow: &Grid3<f32>,
        outside_depth_m: f32,
    ) -> Result<(), SnowfallError> {
        let d = self.spec.dims;
        if solid.spec.dims != d || solid.labels.dims() != d || snow.dims() != d {
            return Err(SnowfallError::Grid(format!(
                "cover stage grids {:?} / {:?} / {:?} do not match the mask's {:?}",
                solid.spec.dims,
                solid.labels.dims(),
                snow.dims(),
                d
            )));
        }
        if !t_from.is_finite() || self.stages.last().is_some_and(|s| t_from < s.t_from) {
            return Err(SnowfallError::Grid(format!(
                "cover stage from t = {t_from} s: stages must come in time order"
            )));
        }
        if !outside_depth_m.is_finite() {
            return Err(SnowfallError::Grid(format!(
                "cover stage outside depth {outside_depth_m} is not finite"
            )));
        }
        let labels = solid.labels.as_slice();
        let fill = snow.as_slice();
        let bits: Vec<u64> = labels
            .par_chunks(64)
            .zip(fill.par_chunks(64))
            .map(|(l, s)| {
                l.iter().zip(s).enumerate().fold(0u64, |w, (i, (&l, &s))| {
                    w | (u64::from(l != SolidGrid::AIR || s > 0.5) << i)
                })
            })
            .collect();
        let delta = if self.stages.is_empty() {
            self.solid = labels
                .par_chunks(64)
                .map(|l| {
                    l.iter()
                        .enumerate()
                        .fold(0u64, |w, (i, &l)| w | (u64::from(l != SolidGrid::AIR) << i))
                })
                .collect();
            self.first = bits.clone();
            Vec::new()
        } else {
            self.last
                .iter()
                .zip(&bits)
                .enumerate()
                .filter(|(_, (a, b))| a != b)
                .map(|(i, (a, b))| (i as u32, a ^ b))
                .collect()
        };
        self.last = bits;
        self.stages.push(CoverStage {
            t_from,
            outside_depth: outside_depth_m,
            delta,
        });
        Ok(())
    }

    /// Stages pushed.
    pub fn stages(&self) -> usize {
        self.stages.len()
    }

    /// The domain the bits cover.
    pub fn spec(&self) -> &GridSpec {
        &self.spec
    }

    /// The stage active at animation time `t`: the last one from at or before `t`, the
    /// first before that; `None` without stages.
    pub fn stage_at(&self, t: f32) -> Option<usize> {
        if self.stages.is_empty() {
            return None;
        }
        Some(
            self.stages
                .partition_point(|s| s.t_from <= t)
                .saturating_sub(1),
        )
    }

    /// The blocked bits at animation time `t`.
    pub fn view_at(&self, t: f32) -> CoverView {
        let mut v = CoverView {
            stage: None,
            bits: vec![0u64; self.spec.dims.len().div_ceil(64)],
            outside_depth: 0.0,
        };
        self.advance(&mut v, t);
        v
    }

    /// Moves `view` on to the stage active at `t` (later than or the same as its own).
    pub fn advance(&self, view: &mut CoverView, t: f32) {
        let Some(target) = self.stage_at(t) else {
            return;
        };
        let from = match view.stage {
            Some(s) if s <= target => s + 1,
            _ => {
                view.bits.copy_from_slice(&self.first);
                1
            }
        };
        for s in &self.stages[from.min(target + 1)..=target] {
            for &(w, x) in &s.delta {
                view.bits[w as usize] ^= x;
            }
        }
        view.stage = Some(target);
        view.outside_depth = self.stages[target].outside_depth;
    }

    /// The floor outside the domain at (x, z) for `view`'s stage: ground plus snow, metres.
    #[inline]
    pub fn floor_at(&self, view: &CoverView, x: f32, z: f32) -> f32 {
        (self.floor)(x, z) + view.outside_depth
    }

    /// True when `p` lies in a blocked voxel of `view`'s stage, or under the domain inside
    /// its footprint, or under the floor outside it.
    pub fn blocked(&self, view: &CoverView, p: Vec3) -> bool {
        let d = self.spec.dims;
        let q = self.spec.to_voxel(p);
        let c = q.floor().as_ivec3();
        let in_footprint = c.x >= 0 && c.z >= 0 && c.x < d.nx as i32 && c.z < d.nz as i32;
        if !in_footprint {
            return p.y < self.floor_at(view, p.x, p.z);
        }
        if c.y < 0 {
            return true;
        }
        d.contains(c) && view.bit(d.index(c.x as usize, c.y as usize, c.z as usize))
    }

    /// Where a flake's step from `a` to `b` (metres) stops in `view`'s stage: the first
    /// blocked voxel of the domain it passes through (every voxel on the segment is
    /// tested), else below the domain inside its footprint or below the floor outside it at
    /// `b`; `None` when it is free.
    pub fn stop(&self, view: &CoverView, a: Vec3, b: Vec3) -> Option<Stop> {
        if let Some(idx) = self.walk(view, a, b) {
            let solid = self.solid[idx >> 6] >> (idx & 63) & 1 != 0;
            return Some(if solid { Stop::Solid } else { Stop::Snow });
        }
        let d = self.spec.dims;
        let q = self.spec.to_voxel(b);
        let in_footprint = q.x >= 0.0 && q.z >= 0.0 && q.x < d.nx as f32 && q.z < d.nz as f32;
        let under = if in_footprint {
            q.y < 0.0
        } else {
            b.y < self.floor_at(view, b.x, b.z)
        };
        under.then_some(Stop::Floor)
    }

    /// The first blocked voxel (C-order index) on the segment a → b, by Amanatides–Woo
    /// over the part of the segment inside the grid.
    fn walk(&self, view: &CoverView, a: Vec3, b: Vec3) -> Option<usize> {
        view.stage?;
        let d = self.spec.dims;
        let n = Vec3::new(d.nx as f32, d.ny as f32, d.nz as f32);
        let qa = self.spec.to_voxel(a);
        let dir = self.spec.to_voxel(b) - qa;
        // Clip the parameter range [0, 1] to the grid's box [0, n) (slabs).
        let (mut t0, mut t1) = (0.0f32, 1.0f32);
        for ax in 0..3 {
            if dir[ax] == 0.0 {
                if !(qa[ax] >= 0.0 && qa[ax] < n[ax]) {
                    return None;
                }
            } else {
                let (ta, tb) = ((0.0 - qa[ax]) / dir[ax], (n[ax] - qa[ax]) / dir[ax]);
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
            }
        }
        if t0 > t1 || t0.is_nan() || t1.is_nan() {
            return None;
        }
        let last = IVec3::new(d.nx as i32 - 1, d.ny as i32 - 1, d.nz as i32 - 1);
        let mut cell = (qa + dir * t0).floor().as_ivec3().clamp(IVec3::ZERO, last);
        let step = IVec3::new(
            dir.x.signum() as i32,
            dir.y.signum() as i32,
            dir.z.signum() as i32,
        );
        // Parameter t at which the segment crosses the cell's next boundary on each axis.
        let next = |ax: usize, c: i32| -> f32 {
            if dir[ax] == 0.0 {
                f32::INFINITY
            } else {
                let edge = if dir[ax] > 0.0 { c + 1 } else { c } as f32;
                (edge - qa[ax]) / dir[ax]
            }
        };
        let mut t_next = Vec3::new(next(0, cell.x), next(1, cell.y), next(2, cell.z));
        let t_delta = Vec3::new(1.0 / dir.x.abs(), 1.0 / dir.y.abs(), 1.0 / dir.z.abs());
        // At most the voxels between the ends, plus the start.
        let budget = ((dir * (t1 - t0)).abs().element_sum() as usize) + 4;
        for _ in 0..budget {
            let idx = d.index(cell.x as usize, cell.y as usize, cell.z as usize);
            if view.bit(idx) {
                return Some(idx);
            }
            let ax = if t_next.x <= t_next.y && t_next.x <= t_next.z {
                0
            } else if t_next.y <= t_next.z {
                1
            } else {
                2
            };
            if t_next[ax] > t1 {
                return None;
            }
            cell[ax] += step[ax];
            if cell[ax] < 0 || cell[ax] > last[ax] {
                return None;
            }
            t_next[ax] += t_delta[ax];
        }
        None
    }

    /// True when `p` is in a blocked voxel, under the domain or under the floor at
    /// animation time `t` (a direct query for checks; stepping uses a [`CoverView`]).
    pub fn blocked_at(&self, t: f32, p: Vec3) -> bool {
        self.blocked(&self.view_at(t), p)
    }
}

impl CoverView {
    #[inline(always)]
    fn bit(&self, idx: usize) -> bool {
        self.bits[idx >> 6] >> (idx & 63) & 1 != 0
    }

    /// Blocked voxels in this view.
    pub fn blocked_voxels(&self) -> u64 {
        self.bits.iter().map(|w| w.count_ones() as u64).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testbed::{fill, ground, in_box};
    use rand::RngExt;

    /// A 0.4 m domain at 1 cm, ground 4 cm deep, a 2 cm slab (a thin roof) at 0.2 m.
    fn roofed() -> SolidGrid {
        let mut s = ground(Vec3::new(0.4, 0.4, 0.4), 0.01, 0.04);
        fill(&mut s, 2, |p| {
            in_box(p, Vec3::new(0.1, 0.2, 0.1), Vec3::new(0.3, 0.22, 0.3))
        });
        s
    }

    #[test]
    fn long_steps_do_not_tunnel_through_a_thin_roof() {
        let solid = roofed();
        let snow = Grid3::new(solid.spec.dims);
        let mut m = CoverMask::new(solid.spec, |_, _| 0.04);
        m.push_stage(0.0, &solid, &snow, 0.0).unwrap();
        let v = m.view_at(0.0);
        let mut r = snowscape_core::rng::stream(1, "test", 0);
        for _ in 0..2000 {
            // Steps of up to 30 cm from above the roof to below it, at any slant.
            let a = Vec3::new(
                0.12 + 0.16 * r.random::<f32>(),
                0.23 + 0.1 * r.random::<f32>(),
                0.12 + 0.16 * r.random::<f32>(),
            );
            let b = Vec3::new(
                0.12 + 0.16 * r.random::<f32>(),
                0.19,
                0.12 + 0.16 * r.random::<f32>(),
            );
            assert_eq!(m.stop(&v, a, b), Some(Stop::Solid), "{a} → {b}");
            // Beside the roof, down to just above the ground: free.
            let c = Vec3::new(0.05, 0.3, 0.05);
            assert_eq!(m.stop(&v, c, c - Vec3::new(0.0, 0.25, 0.0)), None);
            assert_eq!(
                m.stop(&v, c, c - Vec3::new(0.0, 0.27, 0.0)),
                Some(Stop::Solid)
            );
        }
        // Outside the domain: the floor closure.
        let out = Vec3::new(-1.0, 0.5, 0.2);
        assert_eq!(m.stop(&v, out, Vec3::new(-1.0, 0.05, 0.2)), None);
        assert_eq!(
            m.stop(&v, out, Vec3::new(-1.0, 0.03, 0.2)),
            Some(Stop::Floor)
        );
        assert!(
            m.blocked(&v, Vec3::new(0.2, 0.21, 0.2)) && !m.blocked(&v, Vec3::new(0.2, 0.3, 0.2))
        );
    }

    #[test]
    fn stages_switch_at_their_times_and_snow_blocks_over_half_full() {
        let solid = roofed();
        let d = solid.spec.dims;
        let empty = Grid3::new(d);
        let mut snowy = Grid3::new(d);
        // 3 cm of snow on the roof, the top voxel only 0.4 full.
        for i in 10..30 {
            for k in 10..30 {
                *snowy.get_mut(i, 22, k) = 1.0;
                *snowy.get_mut(i, 23, k) = 0.6;
                *snowy.get_mut(i, 24, k) = 0.4;
            }
        }
        let mut m = CoverMask::new(solid.spec, |_, _| 0.04);
        m.push_stage(0.0, &solid, &empty, 0.0).unwrap();
        m.push_stage(2.0, &solid, &snowy, 0.05).unwrap();
        assert!(m.push_stage(1.0, &solid, &snowy, 0.05).is_err());
        assert_eq!(
            (m.stage_at(-5.0), m.stage_at(1.99), m.stage_at(2.0)),
            (Some(0), Some(0), Some(1))
        );
        let p = Vec3::new(0.2, 0.235, 0.2);
        assert!(!m.blocked_at(1.0, p) && m.blocked_at(3.0, p));
        assert!(!m.blocked_at(3.0, Vec3::new(0.2, 0.245, 0.2)));
        let mut v = m.view_at(0.5);
        let a = Vec3::new(0.2, 0.3, 0.2);
        let b = Vec3::new(0.21, 0.231, 0.2);
        assert_eq!(m.stop(&v, a, b), None);
        m.advance(&mut v, 2.5);
        assert_eq!(m.stop(&v, a, b), Some(Stop::Snow));
        assert_eq!(v.blocked_voxels(), m.view_at(2.5).blocked_voxels());
        // The floor outside is raised by the stage's depth.
        let out = Vec3::new(0.6, 0.08, 0.2);
        assert!(!m.blocked(&m.view_at(0.0), out) && m.blocked(&v, out));
    }
}
