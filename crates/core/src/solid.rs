//! The solid grid: which voxels are ground or obstacle, and which object each belongs to.
//!
//! Label 0 is air, [`SolidGrid::GROUND`] (1) is the ground, and object `n` of the scene
//! (0-based, in file order) is `n + 2`. Labels let later stages find a named object's
//! voxels (a warm lamp radiating onto snow) while `solid.npy` stores only 0/1.

use crate::{Grid3, GridSpec};

/// The voxelized ground and obstacles.
#[derive(Clone, Debug, PartialEq)]
pub struct SolidGrid {
    /// Where the grid sits in the world.
    pub spec: GridSpec,
    /// Per-voxel label: 0 air, 1 ground, `n + 2` object `n`.
    pub labels: Grid3<u16>,
}

impl SolidGrid {
    /// Label of air.
    pub const AIR: u16 = 0;
    /// Label of the ground.
    pub const GROUND: u16 = 1;

    /// The label of scene object `n` (0-based).
    pub const fn object_label(n: usize) -> u16 {
        (n + 2) as u16
    }

    /// True when voxel `(i, j, k)` is ground or obstacle.
    #[inline(always)]
    pub fn is_solid(&self, i: usize, j: usize, k: usize) -> bool {
        *self.labels.get(i, j, k) != Self::AIR
    }

    /// The 0/1 occupancy written to `solid.npy`.
    pub fn occupancy(&self) -> Grid3<u8> {
        self.labels.map(|&l| u8::from(l != Self::AIR))
    }

    /// The voxels each of the scene's `objects` objects fills (`[n]` for object `n`).
    pub fn object_voxels(&self, objects: usize) -> Vec<u64> {
        let mut count = vec![0u64; objects];
        for &l in self.labels.as_slice() {
            if let Some(c) = (l as usize).checked_sub(2).and_then(|n| count.get_mut(n)) {
                *c += 1;
            }
        }
        count
    }

    /// Number of solid voxels.
    pub fn solid_count(&self) -> usize {
        self.labels
            .as_slice()
            .iter()
            .filter(|&&l| l != Self::AIR)
            .count()
    }
}
