//! Small solid grids for the accumulation tests: open ground, plates on posts, a roof, a wall.
#![allow(dead_code)]

use snowscape_core::{Grid3, GridSpec, SolidGrid, Vec3};

/// A grid of `n` voxels of edge `h` with `ground` voxel layers of ground.
pub fn ground(n: [usize; 3], h: f32, ground: usize) -> SolidGrid {
    let spec = GridSpec::from_domain(
        Vec3::ZERO,
        h * Vec3::new(n[0] as f32, n[1] as f32, n[2] as f32),
        h,
    );
    let mut labels = Grid3::new(spec.dims);
    for i in 0..n[0] {
        for j in 0..ground {
            for k in 0..n[2] {
                *labels.get_mut(i, j, k) = SolidGrid::GROUND;
            }
        }
    }
    SolidGrid { spec, labels }
}

/// Fills the voxel box `lo..hi` with object label `label`.
pub fn boxed(s: &mut SolidGrid, lo: [usize; 3], hi: [usize; 3], label: u16) {
    for i in lo[0]..hi[0] {
        for j in lo[1]..hi[1] {
            for k in lo[2]..hi[2] {
                *s.labels.get_mut(i, j, k) = label;
            }
        }
    }
}

/// Snow depth (voxels) per column above `from`.
pub fn column_snow(snow: &Grid3<f32>, i: usize, k: usize, from: usize, to: usize) -> f32 {
    (from..to).map(|j| *snow.get(i, j, k)).sum()
}
