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
use snowscape_core::{Aabb, Dims, Grid3, GridSpec, SolidGrid, TriMesh};

use crate::error::RenderError;
use crate::volume::{Cell8, trilinear};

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
    let (src, labels) = (snow.as_slice(), solid.map(|s| s.labels.as_slice()));
    let clean = |s: f32| {
        if s.is_finite() {
            s.clamp(0.0, 1.0)
        } else {
            0.0
        }
    };
    out.as_mut_slice()
        .par_chunks_mut(g.ny * g.nz)
        .enumerate()
        .for_each(|(gi, plane)| {
            let i = gi.saturating_sub(m).min(d.nx - 1);
            for (j, row) in plane.chunks_exact_mut(g.nz).enumerate() {
                let at = (i * d.ny + j) * d.nz;
                let s_row = &src[at..at + d.nz];
                let inner = &mut row[m..m + d.nz];
                match labels {
                    Some(l) => {
                        for ((o, &s), &lab) in inner.iter_mut().zip(s_row).zip(&l[at..at + d.nz]) {
                            *o = value(clean(s), lab != SolidGrid::AIR);
                        }
                    }
                    None => {
                        for (o, &s) in inner.iter_mut().zip(s_row) {
                            *o = value(clean(s), false);
                        }
                    }
                }
                // The border columns repeated outward.
                let (first, last) = (row[m], row[m + d.nz - 1]);
                row[..m].fill(first);
                row[m + d.nz..].fill(last);
            }
        });
    out
}

/// The cover before the snow's part is cut out of the surface: see [`snow_cover_raw`].
pub struct RawCover {
    /// Blurred snow ∪ solid field on `spec`.
    pub field: Grid3<f32>,
    /// The grown grid the field lives on.
    pub spec: GridSpec,
    /// The whole iso-surface of the field, world coordinates.
    pub mesh: TriMesh,
    /// Which triangles of `mesh` are the snow's (all of them when there is no solid).
    pub keep: Option<Vec<bool>>,
}

impl RawCover {
    /// Bounds of the snow's part of the surface (the bounds of [`RawCover::finish`]'s mesh).
    pub fn kept_bounds(&self) -> Aabb {
        let Some(keep) = &self.keep else {
            return self.mesh.bounds();
        };
        let m = &self.mesh;
        m.triangles
            .par_iter()
            .zip(keep.par_iter())
            .filter(|(_, k)| **k)
            .map(|(t, _)| Aabb::from_points(t.iter().map(|&v| m.positions[v as usize])))
            .reduce(|| Aabb::EMPTY, Aabb::union)
    }

    /// The cover: the snow's part of the surface, with the vertices it uses.
    pub fn finish(self) -> Cover {
        Cover {
            field: self.field,
            spec: self.spec,
            mesh: snow_part(self.mesh, self.keep.as_deref()),
        }
    }
}

/// The triangles of `mesh` marked in `keep` (all without a mask), with the vertices they use.
pub fn snow_part(mesh: TriMesh, keep: Option<&[bool]>) -> TriMesh {
    match keep {
        Some(keep) => keep_triangles(&mesh, keep),
        None => mesh,
    }
}

/// `mesh` cut exactly at the vertical sides of the plan `lo..hi` (xz): triangles inside are
/// kept as they are, those outside dropped, and those across a side clipped to it
/// (Sutherland–Hodgman on the four half-planes, the piece fanned into triangles, positions
/// and normals interpolated along the cut edges), so the snow's surface ends on the domain's
/// edge, where the surround begins. Vertices no triangle uses any more are dropped.
pub fn clip_to_plan(mesh: TriMesh, lo: glam::Vec2, hi: glam::Vec2) -> TriMesh {
    clip_kept_to_plan(mesh, None, lo, hi)
}

/// [`clip_to_plan`] of the triangles marked in `keep` only (all without it), in one pass: the
/// snow's part of a surface cut at the plan's sides with a single compaction.
pub fn clip_kept_to_plan(
    mesh: TriMesh,
    keep: Option<&[bool]>,
    lo: glam::Vec2,
    hi: glam::Vec2,
) -> TriMesh {
    let has_normals = mesh.normals.len() == mesh.positions.len();
    // Signed distances inside each of the four half-planes (≥ 0 inside).
    let planes = |p: Vec3| [p.x - lo.x, hi.x - p.x, p.z - lo.y, hi.y - p.z];
    let inside = |p: Vec3| planes(p).iter().all(|&d| d >= 0.0);
    // Per run of triangles (in parallel): the kept ones, and the pieces of those across a side
    // as polygons of (position, normal). Runs are joined in order, so the result does not
    // depend on the thread count.
    type Piece = Vec<(Vec3, Vec3)>;
    const RUN: usize = 1 << 14;
    let runs: Vec<(Vec<[u32; 3]>, Vec<Piece>)> = mesh
        .triangles
        .par_chunks(RUN)
        .enumerate()
        .map(|(r, ts)| {
            let (mut kept, mut pieces) = (Vec::with_capacity(ts.len()), Vec::new());
            for (o, t) in ts.iter().enumerate() {
                if keep.is_some_and(|k| !k.get(r * RUN + o).copied().unwrap_or(false)) {
                    continue;
                }
                let c = t.map(|v| mesh.positions[v as usize]);
                if c.iter().all(|&p| inside(p)) {
                    kept.push(*t);
                    continue;
                }
                // Wholly outside one half-plane: nothing left.
                if (0..4).any(|a| c.iter().all(|&p| planes(p)[a] <= 0.0)) {
                    continue;
                }
                let mut poly: Piece = t
                    .iter()
                    .map(|&v| {
                        let n = if has_normals {
                            mesh.normals[v as usize]
                        } else {
                            Vec3::ZERO
                        };
                        (mesh.positions[v as usize], n)
                    })
                    .collect();
                for a in 0..4 {
                    let mut next = Vec::with_capacity(poly.len() + 1);
                    for i in 0..poly.len() {
                        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
                        let (dp, dq) = (planes(p.0)[a], planes(q.0)[a]);
                        if dp >= 0.0 {
                            next.push(p);
                        }
                        if (dp >= 0.0) != (dq >= 0.0) {
                            let s = dp / (dp - dq);
                            next.push((p.0.lerp(q.0, s), p.1.lerp(q.1, s).normalize_or_zero()));
                        }
                    }
                    poly = next;
                    if poly.len() < 3 {
                        break;
                    }
                }
                if poly.len() >= 3 {
                    pieces.push(poly);
                }
            }
            (kept, pieces)
        })
        .collect();
    let mut out = TriMesh {
        positions: mesh.positions,
        normals: mesh.normals,
        triangles: Vec::with_capacity(mesh.triangles.len()),
    };
    for (kept, pieces) in runs {
        out.triangles.extend(kept);
        for poly in pieces {
            let base = out.positions.len() as u32;
            for &(p, n) in &poly {
                out.positions.push(p);
                if has_normals {
                    out.normals.push(n);
                }
            }
            for i in 1..poly.len() as u32 - 1 {
                out.triangles.push([base, base + i, base + i + 1]);
            }
        }
    }
    let all = vec![true; out.triangles.len()];
    keep_triangles(&out, &all)
}

/// The cover of `snow` (fill fractions on `spec`) resting on `solid` (same grid, if given).
pub fn snow_cover(
    snow: &Grid3<f32>,
    solid: Option<&SolidGrid>,
    spec: &GridSpec,
    blur_passes: u32,
    threshold: f32,
) -> Result<Cover, RenderError> {
    Ok(snow_cover_raw(snow, solid, spec, blur_passes, threshold)?.finish())
}

/// [`snow_cover`] up to the choice of the snow's triangles, not yet cut out (so the caller
/// can overlap the cut, which is serial, with other work).
pub fn snow_cover_raw(
    snow: &Grid3<f32>,
    solid: Option<&SolidGrid>,
    spec: &GridSpec,
    blur_passes: u32,
    threshold: f32,
) -> Result<RawCover, RenderError> {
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
        return Ok(RawCover {
            field: Grid3::new(g_spec.dims),
            spec: g_spec,
            mesh: TriMesh::default(),
            keep: None,
        });
    }
    // c = max(snow, solid), blurred; the surface of snow ∪ solid.
    let mut field = grown(snow, solid, m, |s, o| if o { 1.0 } else { s });
    snowscape_surface::blur_box3(&mut field, blur_passes);
    // On a solid grid the domain's floor is ground: no cap there (it would all be dropped
    // below as bare solid, and is never seen from above the ground).
    let opts = snowscape_surface::TetraOptions {
        open_bottom: solid.is_some(),
        ..Default::default()
    };
    let mesh = snowscape_surface::marching_tetrahedra_with(&field, &g_spec, threshold, &opts)?;
    let keep = solid.map(|_| {
        // The snow's part: blurred snow alone, compared with the blurred union.
        let mut snow_b = grown(snow, None, m, |s, _| s);
        snowscape_surface::blur_box3(&mut snow_b, blur_passes);
        mesh.triangles
            .par_iter()
            .map(|t| {
                let c = t.iter().map(|&v| mesh.positions[v as usize]).sum::<Vec3>() / 3.0;
                let (s_b, c_b) = match Cell8::at(g_spec.dims, &g_spec, c) {
                    Some(cell) => (cell.lerp(snow_b.as_slice()), cell.lerp(field.as_slice())),
                    None => (
                        trilinear(&snow_b, &g_spec, c),
                        trilinear(&field, &g_spec, c),
                    ),
                };
                s_b >= SNOW_SHARE * c_b.max(1e-6) && s_b > 0.0
            })
            .collect()
    });
    Ok(RawCover {
        field,
        spec: g_spec,
        mesh,
        keep,
    })
}

/// The triangles of `mesh` marked in `keep`, with the vertices they use (order kept: the
/// vertices in the order the kept triangles first use them).
///
/// In parallel over fixed runs of triangles: each run lists the vertices it uses in order
/// of first use (marks over just the range of vertex numbers it touches, which for a
/// marching-tetrahedra mesh is its own slab's); a short serial pass keeps each vertex in the
/// first run that uses it and numbers the runs' new vertices one after another, which is
/// exactly the order of a single pass.
pub fn keep_triangles(mesh: &TriMesh, keep: &[bool]) -> TriMesh {
    keep_triangles_in_runs(mesh, keep, 1 << 16)
}

/// [`keep_triangles`] with runs of `run` triangles.
fn keep_triangles_in_runs(mesh: &TriMesh, keep: &[bool], run: usize) -> TriMesh {
    let run = run.max(1);
    let has_normals = mesh.normals.len() == mesh.positions.len();
    let tris = &mesh.triangles[..keep.len().min(mesh.triangles.len())];
    // Per run: the vertices it uses, in order of first use.
    let firsts: Vec<Vec<u32>> = tris
        .par_chunks(run)
        .zip(keep.par_chunks(run))
        .map(|(ts, ks)| {
            let kept = || ts.iter().zip(ks).filter(|(_, k)| **k).map(|(t, _)| t);
            let Some((lo, hi)) = kept()
                .flat_map(|t| t.iter().copied())
                .fold(None, |r: Option<(u32, u32)>, v| {
                    Some(r.map_or((v, v), |(a, b)| (a.min(v), b.max(v))))
                })
            else {
                return Vec::new();
            };
            let mut seen = vec![false; (hi - lo) as usize + 1];
            let mut out = Vec::new();
            for t in kept() {
                for &v in t {
                    let s = &mut seen[(v - lo) as usize];
                    if !*s {
                        *s = true;
                        out.push(v);
                    }
                }
            }
            out
        })
        .collect();
    // Each vertex belongs to the first run that uses it; numbered in run order.
    let mut remap = vec![u32::MAX; mesh.positions.len()];
    let mut order: Vec<u32> = Vec::new();
    for list in &firsts {
        for &v in list {
            let r = &mut remap[v as usize];
            if *r == u32::MAX {
                *r = order.len() as u32;
                order.push(v);
            }
        }
    }
    drop(firsts);
    let positions = order
        .par_iter()
        .map(|&v| mesh.positions[v as usize])
        .collect();
    let normals = if has_normals {
        order
            .par_iter()
            .map(|&v| mesh.normals[v as usize])
            .collect()
    } else {
        Vec::new()
    };
    let triangles = tris
        .par_iter()
        .zip(keep.par_iter())
        .filter(|(_, k)| **k)
        .map(|(t, _)| t.map(|v| remap[v as usize]))
        .collect();
    TriMesh {
        positions,
        normals,
        triangles,
    }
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

    /// The parallel cut equals the single pass: vertices in order of first use.
    #[test]
    fn keep_triangles_matches_a_single_pass() {
        let (snow, solid, spec) = slab(2.0);
        let raw = snow_cover_raw(&snow, Some(&solid), &spec, 2, 0.5).unwrap();
        let mesh = &raw.mesh;
        // A mixed mask: the snow's triangles, and every third of the rest.
        let keep: Vec<bool> = raw
            .keep
            .as_ref()
            .unwrap()
            .iter()
            .enumerate()
            .map(|(i, &k)| k || i % 3 == 0)
            .collect();
        let mut remap = vec![u32::MAX; mesh.positions.len()];
        let mut want = TriMesh::default();
        for (t, _) in mesh.triangles.iter().zip(&keep).filter(|(_, k)| **k) {
            let tri = t.map(|v| {
                let v = v as usize;
                if remap[v] == u32::MAX {
                    remap[v] = want.positions.len() as u32;
                    want.positions.push(mesh.positions[v]);
                    want.normals.push(mesh.normals[v]);
                }
                remap[v]
            });
            want.triangles.push(tri);
        }
        assert!(want.len() > 100);
        for run in [1, 7, 100, 1 << 16] {
            assert_eq!(
                keep_triangles_in_runs(mesh, &keep, run),
                want,
                "runs of {run}"
            );
        }
        assert_eq!(raw.kept_bounds(), raw.finish().mesh.bounds());
    }

    #[test]
    fn clipping_to_the_plan_keeps_the_area_inside_exactly() {
        // A 1 × 1 square (two triangles) over [-0.5, 0.5]², clipped to x ≤ 0.2, z ≥ -0.3.
        let mesh = TriMesh {
            positions: vec![
                Vec3::new(-0.5, 0.0, -0.5),
                Vec3::new(-0.5, 0.0, 0.5),
                Vec3::new(0.5, 0.0, 0.5),
                Vec3::new(0.5, 0.0, -0.5),
                Vec3::new(3.0, 0.0, 3.0),
            ],
            normals: vec![Vec3::Y; 5],
            triangles: vec![[0, 1, 2], [0, 2, 3], [2, 4, 3]],
        };
        let c = clip_to_plan(mesh, glam::Vec2::new(-1.0, -0.3), glam::Vec2::new(0.2, 1.0));
        let area: f32 = (0..c.len())
            .map(|t| {
                let [a, b, d] = c.corners(t);
                0.5 * (b - a).cross(d - a).length()
            })
            .sum();
        assert!((area - 0.7 * 0.8).abs() < 1e-5, "area {area}");
        assert!(
            c.positions
                .iter()
                .all(|p| p.x <= 0.2 + 1e-6 && p.z >= -0.3 - 1e-6)
        );
        assert_eq!(c.normals.len(), c.positions.len());
        assert!(
            !c.positions.contains(&Vec3::new(3.0, 0.0, 3.0)),
            "unused vertex dropped"
        );
        for t in 0..c.len() {
            let [a, b, d] = c.corners(t);
            assert!((b - a).cross(d - a).y > 0.0, "winding kept (these face +y)");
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
