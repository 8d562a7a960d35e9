//! One part's footprint on the grid, filled column by column.
//!
//! Promise: [`PartColumns::fill_slab`] writes `label` into exactly the voxels of slab `i`
//! whose centres the part contains, visiting only the voxels inside the part's world bounds.

use glam::Vec3;
use snowscape_core::GridSpec;
use snowscape_geometry::PreparedPart;
use std::ops::Range;

/// A prepared part with the index ranges of its world bounds on one grid.
#[derive(Clone, Debug)]
pub struct PartColumns {
    part: PreparedPart,
    /// Voxel index ranges (x, y, z) whose centres may lie inside.
    pub range: [Range<usize>; 3],
}

/// Indices `n` in `0..len` with `lo <= origin + h (n + ½) <= hi`.
fn index_range(lo: f32, hi: f32, origin: f32, h: f32, len: usize) -> Range<usize> {
    let a = ((lo - origin) / h - 0.5).ceil().max(0.0);
    let b = ((hi - origin) / h - 0.5).floor() + 1.0;
    if !(a.is_finite() && b.is_finite()) || b <= a {
        return 0..0;
    }
    // One voxel of slack on each side: the exact test decides.
    (a as usize).saturating_sub(1).min(len)..(b as usize + 1).min(len)
}

impl PartColumns {
    /// The footprint of `part` on `spec`; `None` when its bounds miss the grid.
    pub fn new(part: &PreparedPart, spec: &GridSpec) -> Option<Self> {
        let (b, o, h, d) = (part.bounds, spec.origin, spec.voxel, spec.dims);
        if b.is_empty() {
            return None;
        }
        let range = [
            index_range(b.min.x, b.max.x, o.x, h, d.nx),
            index_range(b.min.y, b.max.y, o.y, h, d.ny),
            index_range(b.min.z, b.max.z, o.z, h, d.nz),
        ];
        if range.iter().any(|r| r.is_empty()) {
            return None;
        }
        Some(Self {
            part: part.clone(),
            range,
        })
    }

    /// Writes `label` into the voxels of slab `i` (`out[j * nz + k]`) inside the part.
    pub fn fill_slab(&self, spec: &GridSpec, i: usize, label: u16, out: &mut [u16]) {
        if !self.range[0].contains(&i) {
            return;
        }
        let nz = spec.dims.nz;
        let h = spec.voxel;
        let x = spec.origin.x + h * (i as f32 + 0.5);
        for j in self.range[1].clone() {
            let y = spec.origin.y + h * (j as f32 + 0.5);
            let row = &mut out[j * nz..(j + 1) * nz];
            for k in self.range[2].clone() {
                let p = Vec3::new(x, y, spec.origin.z + h * (k as f32 + 0.5));
                if self.part.contains(p) {
                    row[k] = label;
                }
            }
        }
    }
}
