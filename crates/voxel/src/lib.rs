//! Voxelize a scene's ground and obstacles into the labelled solid grid.
//!
//! Promise: [`voxelize`] labels voxel `(i, j, k)` by its centre `spec.center(i, j, k)`:
//! [`SolidGrid::GROUND`] when the centre lies strictly below the ground surface or the voxel
//! is in the bottom layer (`j = 0`) and there is ground (the floor stands for ground that
//! lies at or below it, so snow never falls out through a floor with ground under it), and
//! `SolidGrid::object_label(n)` when it lies inside object `n` (exact centre-in-shape tests;
//! meshes by the generalized winding number ≥ 0.5). Objects overwrite the ground, and on
//! overlap the **later** object in the list wins. Each part only visits the voxels inside
//! its world bounds, and along each y column the convex primitives are cut analytically
//! (see [`column`]) so only the centres near a boundary are tested. Work is split into
//! x-slabs on rayon; every voxel is decided by its own centre alone, so the result is
//! identical for any number of threads.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod column;

use rayon::prelude::*;
use snowscape_core::{Grid3, GridSpec, MemoryEstimate, Progress, SolidGrid};
use snowscape_geometry::{Ground, Object, PreparedObject};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Voxelizes ground and objects on the grid `spec` (see the crate documentation).
pub fn voxelize(
    ground: &Ground,
    objects: &[Object],
    spec: &GridSpec,
    progress: &dyn Progress,
) -> SolidGrid {
    let dims = spec.dims;
    let prepared: Vec<PreparedObject> = objects.par_iter().map(PreparedObject::new).collect();
    let parts: Vec<(u16, column::PartColumns)> = prepared
        .iter()
        .enumerate()
        .flat_map(|(n, o)| {
            let label = SolidGrid::object_label(n);
            o.parts
                .iter()
                .filter_map(move |p| column::PartColumns::new(p, spec).map(|c| (label, c)))
        })
        .collect();
    let mut labels = Grid3::<u16>::new(dims);
    let slab = dims.ny * dims.nz;
    let done = AtomicUsize::new(0);
    if slab > 0 {
        labels
            .as_mut_slice()
            .par_chunks_mut(slab)
            .enumerate()
            .for_each(|(i, out)| {
                fill_ground_slab(ground, spec, i, out);
                // Parts in object order, so later objects overwrite earlier ones.
                for (label, part) in &parts {
                    part.fill_slab(spec, i, *label, out);
                }
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                if d.is_multiple_of(16) || d == dims.nx {
                    progress.set(d as f32 / dims.nx as f32);
                }
            });
    }
    SolidGrid {
        spec: *spec,
        labels,
    }
}

/// Labels the voxels of slab `i` whose centres lie below the ground, and the bottom layer.
fn fill_ground_slab(ground: &Ground, spec: &GridSpec, i: usize, out: &mut [u16]) {
    if matches!(ground, Ground::None) {
        return;
    }
    let (ny, nz) = (spec.dims.ny, spec.dims.nz);
    for k in 0..nz {
        let c = spec.center(i, 0, k);
        let top = ground.height_at(c.x, c.z);
        // The floor is ground where the ground lies on or below it (at most one voxel
        // higher than the true ground there; the default domain leaves room below).
        if ny > 0 {
            out[k] = SolidGrid::GROUND;
        }
        for j in 0..ny {
            if spec.center(i, j, k).y < top {
                out[j * nz + k] = SolidGrid::GROUND;
            } else {
                break;
            }
        }
    }
}

/// What [`voxelize`] allocates at its peak: the `u16` label grid (the mesh accelerators
/// are small beside it and are not counted).
pub fn estimate_memory(spec: &GridSpec) -> MemoryEstimate {
    let bytes = (spec.dims.len() as u64).saturating_mul(std::mem::size_of::<u16>() as u64);
    MemoryEstimate::new(
        "voxelize: solid label grid",
        bytes,
        "a larger domain.voxel (or a smaller domain)",
    )
}
