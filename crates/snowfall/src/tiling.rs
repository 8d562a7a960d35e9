//! How the domain's sides join up: the domain tiles the plane, as the snow surround beyond
//! it does in the render.
//!
//! A flake that leaves through a side comes in through the opposite one (see `transport`),
//! and snow settling at a side column has the column across the domain as its neighbour
//! there, so open ground is the same up to the edges whatever the wind. Across a side the
//! tiles join at the ground: a flake comes in raised or lowered by the difference in ground
//! height between the two edge columns. Settling joins two columns across a side only where
//! their ground is level with each other (voxel levels mean the same height in both);
//! elsewhere (sloping ground, a height field) the side is an edge for settling.

use glam::Vec3;
use snowscape_core::{Dims, SolidGrid};

/// The sides' join for one solid grid.
#[derive(Clone, Debug)]
pub(crate) struct Tiling {
    dims: Dims,
    /// Per column (i·nz + k): one above the highest ground voxel (0 = none).
    ground_top: Vec<u16>,
}

impl Tiling {
    /// The tiling of `solid`'s domain.
    pub fn new(solid: &SolidGrid) -> Self {
        let d = solid.spec.dims;
        let ground_top = (0..d.nx * d.nz)
            .map(|c| {
                let (i, k) = (c / d.nz, c % d.nz);
                (0..d.ny)
                    .rev()
                    .find(|&j| *solid.labels.get(i, j, k) == SolidGrid::GROUND)
                    .map_or(0, |j| j as u16 + 1)
            })
            .collect();
        Tiling {
            dims: d,
            ground_top,
        }
    }

    /// The neighbour of column (i, k) at offset (dx, dz) (each −1, 0 or 1) for settling:
    /// inside the grid, or across a side where the ground on both sides is level (and the
    /// grid is at least 3 columns across that way); `None` at an edge.
    #[inline(always)]
    pub fn side(&self, i: usize, k: usize, dx: i64, dz: i64) -> Option<(usize, usize)> {
        let (nx, nz) = (self.dims.nx as i64, self.dims.nz as i64);
        let (a, b) = (i as i64 + dx, k as i64 + dz);
        if a >= 0 && b >= 0 && a < nx && b < nz {
            return Some((a as usize, b as usize));
        }
        if (a != a.rem_euclid(nx) && nx < 3) || (b != b.rem_euclid(nz) && nz < 3) {
            return None;
        }
        let (a, b) = (a.rem_euclid(nx) as usize, b.rem_euclid(nz) as usize);
        let top = |i: usize, k: usize| self.ground_top[i * self.dims.nz + k];
        (top(i, k) == top(a, b)).then_some((a, b))
    }

    /// The shift (voxels) that takes `q`, beside the domain, to the same place in the tile
    /// it is in: by whole domain widths sideways, and up or down by the difference in ground
    /// height between the column it enters and the edge column it left.
    pub fn wrap_shift(&self, q: Vec3) -> Vec3 {
        let (nx, nz) = (self.dims.nx as f32, self.dims.nz as f32);
        let tile = |v: f32, n: f32| (v / n).floor() * n;
        let mut shift = -Vec3::new(tile(q.x, nx), 0.0, tile(q.z, nz));
        let last = Vec3::new(nx - 1e-3, 0.0, nz - 1e-3);
        let q_in = (q + shift).clamp(Vec3::ZERO, last);
        let edge = q.clamp(Vec3::ZERO, last);
        let top = |v: Vec3| self.ground_top[v.x as usize * self.dims.nz + v.z as usize] as f32;
        shift.y = top(q_in) - top(edge);
        shift
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testbed::ground;

    #[test]
    fn sides_join_over_level_ground_and_not_over_a_step() {
        let mut solid = ground(Vec3::new(0.2, 0.1, 0.2), 0.02, 0.04);
        let t = Tiling::new(&solid);
        assert_eq!(t.side(9, 3, 1, 0), Some((0, 3)));
        assert_eq!(t.side(0, 0, -1, -1), Some((9, 9)));
        assert_eq!(t.side(4, 4, 1, 1), Some((5, 5)));
        // Raise the ground along the last row: no join across x there.
        for k in 0..10 {
            *solid.labels.get_mut(9, 2, k) = SolidGrid::GROUND;
        }
        let t = Tiling::new(&solid);
        assert_eq!(t.side(9, 3, 1, 0), None);
        assert_eq!(t.side(9, 3, -1, 0), Some((8, 3)));
        // A flake leaving over the raised row comes in one voxel lower.
        let s = t.wrap_shift(Vec3::new(10.2, 5.0, 3.5));
        assert_eq!(s, Vec3::new(-10.0, -1.0, 0.0));
        let s = t.wrap_shift(Vec3::new(4.0, 5.0, -0.5));
        assert_eq!(s, Vec3::new(0.0, 0.0, 10.0));
    }
}
