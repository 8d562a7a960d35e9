//! The snow cover's surface (seed 6.2 steps 1–4), made so thin snow survives the blur.
//!
//! Blurring the snow grid alone erodes a layer two or three voxels thick from below, by the
//! zeros of the solid it lies on, until no value reaches the iso-level and the layer
//! vanishes. So the field is the snow fill *together with the solid*,
//! `c = max(snow, solid ? 1 : 0)`: a snow layer on a slab is then the top of one thick body
//! and its surface sits where the snow ends. Blur and marching tetrahedra run on `c`; then only
//! the snow's part of the surface is kept: by linearity of the box filter, `c_b = s_b + o_b`
//! (snow and solid never share a voxel), and a triangle is kept where the blurred snow
//! `s_b` makes at least [`SNOW_SHARE`] of `c_b` at its centroid; the bare skins of obstacles
//! and the ground, and the sides of a slab below its snow, are dropped.
//!
//! The field is built on the domain grown by [`margin`] voxels on the four vertical sides,
//! the border columns repeated outward, so the blur does not round the snow off at the
//! domain's edge (the surround of [`crate::surround`] meets it there). Promises: with no
//! solid the surface is that of the seed (snow field alone, edges aside); the field returned
//! is the blurred `c`, which the volume march and the transmittance sweep read.

use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{Dims, Grid3, GridSpec, SolidGrid, TriMesh};

use crate::error::RenderError;
use crate::volume::trilinear;

/// Least share of blurred snow in the blurred field at a kept triangle.
pub const SNOW_SHARE: f32 = 0.3;

/// Voxels added on each vertical side of the domain for `blur_passes` passes.
pub fn margin(blur_passes: u32) -> usize {
    blur_passes as usize + 2
}

/// The snow cover's surface and the field it came from.
pub struct Cover {
    /// Blurred snow ∪ solid field on `spec`.
    pub field: Grid3<f32>,
    /// The grown grid the field lives on.
    pub spec: GridSpec,
    /// The snow's part of the iso-surface, world coordinates.
    pub mesh: TriMesh,
}

/// Builds the field on the grown grid: `f(snow, solid)` per voxel, border columns repeated.
fn grown(
    snow: &Grid3<f32>,
    solid: Option<&SolidGrid>,
    m: usize,
    value: impl Fn(f32, bool) -> f32 + Sync,
) -> Grid3<f32> {
    let d = snow.dims();
    let g = Dims::new(d.nx + 2 * m, d.ny, d.nz + 2 * m);
    let mut out = Grid3::new(g);
    out.as_mut_slice()
        .par_chunks_mut(g.ny * g.nz)
        .enumerate()
        .for_each(|(gi, plane)| {
            let i = gi.saturating_sub(m).min(d.nx - 1);
            for j in 0..g.ny {
                for gk in 0..g.nz {
                    let k = gk.saturating_sub(m).min(d.nz - 1);
                    let s = *snow.get(i, j, k);
                    let s = if s.is_finite() {
                        s.clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let o = solid.is_some_and(|sg| sg.is_solid(i, j, k));
                    plane[j * g.nz + gk] = value(s, o);
                }
            }
        });
    out
}

/// The cover of `snow` (fill fractions on `spec`) resting on `solid` (same grid, if given).
pub fn snow_cover(
    snow: &Grid3<f32>,
    solid: Option<&SolidGrid>,
    spec: &GridSpec,
    blur_passes: u32,
    threshold: f32,
) -> Result<Cover, RenderError> {
    let d = spec.dims;
    if let Some(s) = solid
        && s.labels.dims() != d
    {
        return Err(RenderError::Dims {
            grid: s.labels.dims().as_array(),
            spec: d.as_array(),
        });
    }
    let m = if d.is_empty() { 0 } else { margin(blur_passes) };
    let g_spec = GridSpec {
        origin: spec.origin - Vec3::new(m as f32, 0.0, m as f32) * spec.voxel,
        voxel: spec.voxel,
        dims: Dims::new(d.nx + 2 * m, d.ny, d.nz + 2 * m),
    };
    if d.is_empty() {
        return Ok(Cover {
            field: Grid3::new(g_spec.dims),
            spec: g_spec,
            mesh: TriMesh::default(),
        });
    }
    // c = max(snow, solid), blurred; the surface of snow ∪ solid.
    let mut field = grown(snow, solid, m, |s, o| if o { 1.0 } else { s });
    snowscape_surface::blur_box3(&mut field, blur_passes);
    let mesh = snowscape_surface::marching_tetrahedra(&field, &g_spec, threshold)
        .map_err(|e| RenderError::Surface(e.to_string()))?;
    let mesh = if solid.is_some() {
        // The snow's part: blurred snow alone, compared with the blurred union.
        let mut snow_b = grown(snow, None, m, |s, _| s);
        snowscape_surface::blur_box3(&mut snow_b, blur_passes);
        let keep: Vec<bool> = mesh
            .triangles
            .par_iter()
            .map(|t| {
                let c = t.iter().map(|&v| mesh.positions[v as usize]).sum::<Vec3>() / 3.0;
                let s_b = trilinear(&snow_b, &g_spec, c);
                let c_b = trilinear(&field, &g_spec, c);
                s_b >= SNOW_SHARE * c_b.max(1e-6) && s_b > 0.0
            })
            .collect();
        drop(snow_b);
        keep_triangles(&mesh, &keep)
    } else {
        mesh
    };
    Ok(Cover {
        field,
        spec: g_spec,
        mesh,
    })
}

/// The triangles of `mesh` marked in `keep`, with the vertices they use (order kept).
pub fn keep_triangles(mesh: &TriMesh, keep: &[bool]) -> TriMesh {
    let mut remap = vec![u32::MAX; mesh.positions.len()];
    let mut out = TriMesh::default();
    let has_normals = mesh.normals.len() == mesh.positions.len();
    for (t, _) in mesh.triangles.iter().zip(keep).filter(|(_, k)| **k) {
        let tri = t.map(|v| {
            let v = v as usize;
            if remap[v] == u32::MAX {
                remap[v] = out.positions.len() as u32;
                out.positions.push(mesh.positions[v]);
                if has_normals {
                    out.normals.push(mesh.normals[v]);
                }
            }
            remap[v]
        });
        out.triangles.push(tri);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A slab of solid 4 voxels thick with `depth` voxels of snow on its left half.
    fn slab(depth: f32) -> (Grid3<f32>, SolidGrid, GridSpec) {
        let h = 0.1;
        let spec = GridSpec {
            origin: Vec3::ZERO,
            voxel: h,
            dims: Dims::new(24, 16, 20),
        };
        let mut snow = Grid3::new(spec.dims);
        let mut labels = Grid3::new(spec.dims);
        for i in 0..24 {
            for k in 0..20 {
                for j in 0..4 {
                    *labels.get_mut(i, j, k) = SolidGrid::GROUND;
                }
                if i < 12 {
                    for j in 4..16 {
                        *snow.get_mut(i, j, k) = (depth - (j - 4) as f32).clamp(0.0, 1.0);
                    }
                }
            }
        }
        (snow, SolidGrid { spec, labels }, spec)
    }

    /// A 2-voxel layer on a slab: the surface stands 2 voxels above the slab top (0.4 m) over
    /// the snow, and nothing is left over the bare half beyond the blur's reach. A 1.5-voxel
    /// layer, which the snow field alone loses to the blur, stands 1.5 voxels high.
    #[test]
    fn thin_layer_on_a_slab_survives_and_bare_solid_is_dropped() {
        for depth in [2.0f32, 1.5] {
            let (snow, solid, spec) = slab(depth);
            if depth == 1.5 {
                let alone = snowscape_surface::extract_surface(&snow, &spec, 2, 0.5).unwrap();
                assert!(
                    alone.is_empty(),
                    "snow alone vanishes: {} triangles",
                    alone.len()
                );
            }
            let c = snow_cover(&snow, Some(&solid), &spec, 2, 0.5).unwrap();
            assert!(c.mesh.len() > 200, "{} triangles", c.mesh.len());
            let top = 0.4 + 0.1 * depth;
            let mut over_snow = 0;
            for t in &c.mesh.triangles {
                let p = t
                    .iter()
                    .map(|&v| c.mesh.positions[v as usize])
                    .sum::<Vec3>()
                    / 3.0;
                // Nothing over the bare half far from the snow's edge (x = 1.2 m).
                assert!(p.x < 1.2 + 0.35, "triangle over bare solid at {p}");
                // Nothing below the snow inside the domain (the slab's bottom; its sides lie
                // in the margin, under the surround).
                let inside = p.x > 0.0 && p.x < 2.4 && p.z > 0.0 && p.z < 2.0;
                assert!(
                    !inside || p.y > 0.4 - 0.05,
                    "triangle below the snow at {p}"
                );
                if p.x > 0.3 && p.x < 0.9 && p.z > 0.4 && p.z < 1.6 {
                    over_snow += 1;
                    assert!((p.y - top).abs() < 0.03, "snow top at {} (want {top})", p.y);
                }
            }
            assert!(over_snow > 50);
        }
    }

    /// Without a solid, the domain's edge is not rounded off: a full layer reaches the
    /// boundary at full height.
    #[test]
    fn edges_are_not_eroded() {
        let (snow, _, spec) = slab(6.0);
        let c = snow_cover(&snow, None, &spec, 2, 0.5).unwrap();
        let at_edge = c
            .mesh
            .positions
            .iter()
            .filter(|p| p.x < 0.05 && p.z > 0.5 && p.z < 1.5 && p.y > 0.95)
            .count();
        assert!(
            at_edge > 0,
            "the snow top reaches the domain's edge at full height"
        );
    }
}
