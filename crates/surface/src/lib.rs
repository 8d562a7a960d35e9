//! Snow surface: the polygon surface of the snow cover, as chapter 6.2 of the seed describes.
//!
//! Pipeline: snow grid (fill fraction 0..1) → [`surface_field`] (clamped to 0..1; a binary
//! grid is exactly the seed's 1.0 / 0.0 array) → [`blur_box3`] (the 3×3×3 box filter, 1 to 3
//! passes) → [`marching_tetrahedra`] at a threshold of about 0.3 to 0.7 (Doi & Koide's
//! tetrahedral cell method) → a closed, consistently oriented [`TriMesh`] in world
//! coordinates with smooth normals. [`extract_surface`] runs the whole chain;
//! [`estimate_memory`] says what it will allocate; [`mesh_stats`] checks a mesh
//! (watertightness, orientation, Euler characteristic, volume).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod blur;
mod field;
mod kuhn;
mod stats;
mod tetra;

pub use blur::blur_box3;
pub use field::surface_field;
pub use stats::{MeshStats, mesh_stats};
pub use tetra::{DEFAULT_SNAP, TetraOptions, marching_tetrahedra, marching_tetrahedra_with};

use snowscape_core::{Dims, Grid3, GridSpec, MemoryEstimate, TriMesh};
use thiserror::Error;

/// Why a surface could not be extracted.
#[derive(Debug, Error, PartialEq)]
pub enum SurfaceError {
    /// The grid spec does not describe the field.
    #[error("the field has dims {field:?} but its grid spec says {spec:?}")]
    DimsMismatch {
        /// Field dims.
        field: [usize; 3],
        /// Spec dims.
        spec: [usize; 3],
    },
    /// The iso-level is not a finite number.
    #[error("render.threshold must be a finite number, got {0}")]
    Threshold(f32),
    /// The voxel size (or origin) is not usable.
    #[error("domain.voxel must be a finite size > 0 (and the origin finite), got {0}")]
    Voxel(f32),
    /// The snapping distance is out of range.
    #[error("snap must lie in 0 ..= 0.45 of an edge, got {0}")]
    Snap(f32),
    /// The mesh would not fit 32-bit indices.
    #[error(
        "the surface would have {vertices} vertices, more than 2^31; use a larger domain.voxel"
    )]
    TooLarge {
        /// Vertices counted so far.
        vertices: u64,
    },
}

/// The whole chain of chapter 6.2: fill fraction → blur (`blur_passes` times) → marching
/// tetrahedra at `threshold`, in world coordinates given by `spec`.
pub fn extract_surface(
    snow: &Grid3<f32>,
    spec: &GridSpec,
    blur_passes: u32,
    threshold: f32,
) -> Result<TriMesh, SurfaceError> {
    if spec.dims != snow.dims() {
        return Err(SurfaceError::DimsMismatch {
            field: snow.dims().as_array(),
            spec: spec.dims.as_array(),
        });
    }
    let mut field = surface_field(snow);
    blur_box3(&mut field, blur_passes);
    marching_tetrahedra(&field, spec, threshold)
}

/// Peak bytes of [`extract_surface`] on a grid of `dims`, beyond the caller's snow grid:
/// the field copy and the blur's one scratch buffer (`blur_passes > 0`), or the field and the
/// mesher's slab planes and the mesh. The mesh is estimated from the area of a snow cover
/// that is a height field over x-z plus the domain's walls, at 8 triangles and 4 vertices
/// per voxel face of that area (the 256³ benchmark terrain-plus-ball, blurred 3 times, has
/// 6.4 and 3.2), so a very convoluted snow shape can need more.
pub fn estimate_memory(dims: Dims, blur_passes: u32, threads: usize) -> MemoryEstimate {
    let cells = dims.len() as u64;
    let field = 4 * cells;
    let scratch = if blur_passes > 0 { 4 * cells } else { 0 };
    let plane = ((dims.ny + 2) * (dims.nz + 2)) as u64;
    // Per running slab: 6 value planes (f32 + u8), 4 candidate planes, 3 snap planes, 3 caches.
    let slab = plane * (6 * 5 + 4 * 4 + 3 + 3 * 16);
    let (nx, ny, nz) = (dims.nx as u64, dims.ny as u64, dims.nz as u64);
    let faces = nx * nz + 2 * (nx * ny + ny * nz);
    let tris = faces * 8;
    let verts = faces * 4;
    let mesh = tris * 12 + verts * 24;
    let bytes = field + scratch.max(slab * threads.max(1) as u64 + mesh);
    MemoryEstimate::new(
        "surface: blurred field, scratch and mesh",
        bytes,
        "a larger domain.voxel",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_estimate_counts_field_scratch_and_mesh() {
        let e = estimate_memory(Dims::new(256, 256, 256), 3, 2);
        // Field + scratch alone are 128 MiB; the 256³ benchmark mesh (2.09 M triangles,
        // 1.04 M vertices) is about 50 MB and the estimate must cover it.
        let mesh_256 = 2_088_584u64 * 12 + 1_044_296 * 24;
        assert!(e.bytes >= (64 << 20) + mesh_256, "{e:?}");
        let e = estimate_memory(Dims::new(512, 512, 512), 3, 16);
        assert!(
            e.bytes < 3 << 30,
            "a 512³ surface must leave room under 4 GiB: {e:?}"
        );
    }
}
