//! The surround: snow on the ground outside the domain, so the simulated cover does not end
//! in a slab edge over bare ground.
//!
//! Depth: per column of the domain, the snow resting on the ground (the fill fractions from
//! the ground's top up to the first obstacle voxel, times the voxel edge; the whole column
//! without a solid grid). `D` is the median of the border columns. Outside the domain's xz
//! rectangle the surround surface stands at `ground(x, z) + depth(x, z)`, where `depth` starts
//! at the (3×3-smoothed) depth of the nearest border column and eases to `D` over
//! [`blend_length`], so it meets the simulated snow at the edge without a step and settles to a
//! level field. The ground under it likewise starts at the grid's ground top at the border
//! (the voxelized ground lies up to half a voxel off the true surface, and a full voxel above
//! it where the domain's floor stands for the ground) and eases to the true ground over the
//! same length, so the simulated snow and the surround meet without a seam. The mesh covers the plane out to `reach` from the domain on a grid whose lines
//! follow the domain's edges exactly (no piece of the surround lies inside the domain) and
//! grow geometrically outward. It is shaded as snow (see [`crate::integrator`]).
//! Promises: no surround (empty mesh) without ground or when `D` and every border depth is 0.

use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{Grid3, GridSpec, SolidGrid, TriMesh};
use snowscape_geometry::Ground;

/// Snow depth resting on the ground per column, metres, `nx × nz` (x-major).
pub fn column_depths(snow: &Grid3<f32>, solid: Option<&SolidGrid>, spec: &GridSpec) -> Vec<f32> {
    let d = spec.dims;
    let mut out = vec![0.0f32; d.nx * d.nz];
    if d.is_empty() {
        return out;
    }
    // Per column, bottom up: 0 in the ground, 1 in the snow above it, 2 past the first
    // obstacle voxel. Rows of a plane are visited in order (z fastest), each column's sum in
    // the order j = 0, 1, ...
    const GROUND: u8 = 0;
    const SNOW: u8 = 1;
    const DONE: u8 = 2;
    out.par_chunks_mut(d.nz).enumerate().for_each(|(i, sums)| {
        let mut phase = vec![if solid.is_some() { GROUND } else { SNOW }; d.nz];
        for j in 0..d.ny {
            let at = (i * d.ny + j) * d.nz;
            let row = &snow.as_slice()[at..at + d.nz];
            match solid {
                Some(s) => {
                    let labels = &s.labels.as_slice()[at..at + d.nz];
                    for (((ph, sum), &v), &l) in
                        phase.iter_mut().zip(sums.iter_mut()).zip(row).zip(labels)
                    {
                        // Ground → snow at the first air or snow voxel, snow → done at the
                        // first solid one; only voxels in the snow phase count.
                        let is_solid = l != SolidGrid::AIR;
                        *ph = match (*ph, is_solid) {
                            (GROUND, false) => SNOW,
                            (SNOW, true) => DONE,
                            (p, _) => p,
                        };
                        let v = if v.is_finite() {
                            v.clamp(0.0, 1.0)
                        } else {
                            0.0
                        };
                        *sum += if *ph == SNOW { v } else { 0.0 };
                    }
                }
                None => {
                    for (sum, &v) in sums.iter_mut().zip(row) {
                        *sum += if v.is_finite() {
                            v.clamp(0.0, 1.0)
                        } else {
                            0.0
                        };
                    }
                }
            }
        }
        for v in sums.iter_mut() {
            *v *= spec.voxel;
        }
    });
    out
}

/// Per column (`nx × nz`, x-major), how far the solid grid's ground top lies above the true
/// ground surface at the column's centre, metres (0 without a solid grid or where the column
/// has no ground voxel).
pub fn column_ground_offsets(
    solid: Option<&SolidGrid>,
    ground: &Ground,
    spec: &GridSpec,
) -> Vec<f32> {
    let d = spec.dims;
    let mut out = vec![0.0f32; d.nx * d.nz];
    let Some(solid) = solid else {
        return out;
    };
    if matches!(ground, Ground::None) || d.is_empty() {
        return out;
    }
    out.par_chunks_mut(d.nz).enumerate().for_each(|(i, row)| {
        for (k, off) in row.iter_mut().enumerate() {
            let layers = (0..d.ny)
                .take_while(|&j| *solid.labels.get(i, j, k) == SolidGrid::GROUND)
                .count();
            if layers > 0 {
                let c = spec.center(i, 0, k);
                let top = spec.origin.y + spec.voxel * layers as f32;
                *off = top - ground.height_at(c.x, c.z);
            }
        }
    });
    out
}

/// Median depth of the border columns of a `nx × nz` depth map.
pub fn median_border_depth(depths: &[f32], nx: usize, nz: usize) -> f32 {
    if nx == 0 || nz == 0 {
        return 0.0;
    }
    let mut v: Vec<f32> = (0..nx)
        .flat_map(|i| (0..nz).map(move |k| (i, k)))
        .filter(|&(i, k)| i == 0 || k == 0 || i == nx - 1 || k == nz - 1)
        .map(|(i, k)| depths[i * nz + k])
        .collect();
    v.sort_by(f32::total_cmp);
    v[v.len() / 2]
}

/// Distance over which the surround's depth eases from the border's to the median, metres.
pub fn blend_length(spec: &GridSpec) -> f32 {
    let s = spec.size();
    (0.25 * s.x.min(s.z)).max(8.0 * spec.voxel)
}

/// Grid lines from `lo` to `hi` (the domain's extent on one axis, `n` even steps inside) and
/// outward to `reach` beyond each end with steps growing by 1.2 from `step`.
fn lines(lo: f32, hi: f32, step: f32, reach: f32) -> (Vec<f32>, usize, usize) {
    let mut outer = Vec::new();
    let (mut o, mut s) = (0.0f32, step);
    while o < reach {
        o += s;
        s *= 1.2;
        outer.push(o);
    }
    let n = (((hi - lo) / step).ceil() as usize).max(1);
    let mut v: Vec<f32> = outer.iter().rev().map(|o| lo - o).collect();
    let first = v.len();
    v.extend((0..=n).map(|i| lo + (hi - lo) * i as f32 / n as f32));
    let last = v.len() - 1;
    v.extend(outer.iter().map(|o| hi + o));
    (v, first, last)
}

/// The surround mesh (see the module documentation), or an empty one.
pub fn surround_mesh(
    ground: &Ground,
    spec: &GridSpec,
    depths: &[f32],
    ground_offsets: &[f32],
    d_median: f32,
    reach: f32,
) -> TriMesh {
    let mut mesh = TriMesh::default();
    let d = spec.dims;
    if matches!(ground, Ground::None)
        || d.nx == 0
        || d.nz == 0
        || depths.len() != d.nx * d.nz
        || ground_offsets.len() != d.nx * d.nz
        || !(reach.is_finite() && reach > 0.0)
        || (d_median <= 0.0 && depths.iter().all(|&v| v <= 0.0))
    {
        return mesh;
    }
    let b = spec.bounds();
    let step = 2.0 * spec.voxel;
    let (xs, x0, x1) = lines(b.min.x, b.max.x, step, reach);
    let (zs, z0, z1) = lines(b.min.z, b.max.z, step, reach);
    let blend = blend_length(spec);
    // A border value at the nearest domain column, smoothed over its 3×3 neighbourhood.
    let edge = |values: &[f32], x: f32, z: f32| -> f32 {
        let c = spec.voxel_of(Vec3::new(x, b.min.y, z));
        let (ci, ck) = (c.x.clamp(0, d.nx as i32 - 1), c.z.clamp(0, d.nz as i32 - 1));
        let (mut sum, mut n) = (0.0, 0);
        for di in -1..=1 {
            for dk in -1..=1 {
                let (i, k) = (ci + di, ck + dk);
                if i >= 0 && k >= 0 && i < d.nx as i32 && k < d.nz as i32 {
                    sum += values[i as usize * d.nz + k as usize];
                    n += 1;
                }
            }
        }
        sum / n as f32
    };
    let nzl = zs.len();
    for &x in &xs {
        for &z in &zs {
            let (cx, cz) = (x.clamp(b.min.x, b.max.x), z.clamp(b.min.z, b.max.z));
            let dist = ((x - cx).powi(2) + (z - cz).powi(2)).sqrt();
            let w = (dist / blend).clamp(0.0, 1.0);
            let w = w * w * (3.0 - 2.0 * w);
            let depth = edge(depths, cx, cz) * (1.0 - w) + d_median * w;
            let offset = edge(ground_offsets, cx, cz) * (1.0 - w);
            mesh.positions
                .push(Vec3::new(x, ground.height_at(x, z) + offset + depth, z));
        }
    }
    let id = |ix: usize, iz: usize| (ix * nzl + iz) as u32;
    for ix in 0..xs.len() - 1 {
        for iz in 0..nzl - 1 {
            let inside = ix >= x0 && ix < x1 && iz >= z0 && iz < z1;
            if inside {
                continue;
            }
            // (x, z), (x, z+1), (x+1, z) winds counter-clockwise seen from +y.
            mesh.triangles
                .push([id(ix, iz), id(ix, iz + 1), id(ix + 1, iz)]);
            mesh.triangles
                .push([id(ix + 1, iz), id(ix, iz + 1), id(ix + 1, iz + 1)]);
        }
    }
    mesh.compute_normals();
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::Dims;

    /// Height of the mesh vertex nearest `(x, z)` in plan.
    fn nearest_height(m: &TriMesh, x: f32, z: f32) -> f32 {
        m.positions
            .iter()
            .min_by(|a, b| {
                let da = (a.x - x).powi(2) + (a.z - z).powi(2);
                let db = (b.x - x).powi(2) + (b.z - z).powi(2);
                da.total_cmp(&db)
            })
            .unwrap()
            .y
    }

    #[test]
    fn depths_median_and_mesh_meet_the_domain() {
        let spec = GridSpec {
            origin: Vec3::new(-1.0, -0.1, -1.0),
            voxel: 0.1,
            dims: Dims::new(20, 10, 20),
        };
        let mut snow = Grid3::new(spec.dims);
        let mut labels = Grid3::new(spec.dims);
        for i in 0..20 {
            for k in 0..20 {
                *labels.get_mut(i, 0, k) = SolidGrid::GROUND;
                // 3 voxels of snow everywhere, 5 along the x = max border.
                let n = if i == 19 { 5 } else { 3 };
                for j in 1..=n {
                    *snow.get_mut(i, j, k) = 1.0;
                }
                // Snow on an "obstacle" higher up does not count.
                *labels.get_mut(i, 7, k) = 2;
                *snow.get_mut(i, 8, k) = 1.0;
            }
        }
        let solid = SolidGrid { spec, labels };
        let depths = column_depths(&snow, Some(&solid), &spec);
        assert!((depths[0] - 0.3).abs() < 1e-5 && (depths[19 * 20 + 5] - 0.5).abs() < 1e-5);
        let d = median_border_depth(&depths, 20, 20);
        assert!((d - 0.3).abs() < 1e-5, "median {d}");
        let ground = Ground::Plane {
            height: 0.0,
            slope: glam::Vec2::ZERO,
        };
        let offsets = column_ground_offsets(Some(&solid), &ground, &spec);
        assert!(
            offsets.iter().all(|&o| o.abs() < 1e-6),
            "the grid's ground top is at 0"
        );
        let m = surround_mesh(&ground, &spec, &depths, &offsets, d, 50.0);
        assert!(!m.is_empty());
        let b = spec.bounds();
        for t in 0..m.len() {
            let c = m.corners(t).iter().sum::<Vec3>() / 3.0;
            let inside = c.x > b.min.x && c.x < b.max.x && c.z > b.min.z && c.z < b.max.z;
            assert!(!inside, "surround triangle inside the domain at {c}");
            let n = (m.corners(t)[1] - m.corners(t)[0]).cross(m.corners(t)[2] - m.corners(t)[0]);
            assert!(n.y > 0.0, "faces up");
        }
        // At the edge it meets the border's depth; far away it is D.
        let near = |x: f32, z: f32| nearest_height(&m, x, z);
        assert!((near(-1.0, 0.0) - 0.3).abs() < 0.02);
        assert!(
            (near(1.0, 0.0) - 0.4).abs() < 0.02,
            "3×3 mean of 0.3 and 0.5"
        );
        assert!((near(30.0, 5.0) - 0.3).abs() < 1e-4);
        // No ground, no surround.
        assert!(surround_mesh(&Ground::None, &spec, &depths, &offsets, d, 50.0).is_empty());
        // A ground a voxel below the grid's ground top (the floor standing for it): the
        // surround starts a voxel up at the border and comes down to the true ground far out.
        let low = Ground::Plane {
            height: -0.1,
            slope: glam::Vec2::ZERO,
        };
        let offsets = column_ground_offsets(Some(&solid), &low, &spec);
        assert!(offsets.iter().all(|&o| (o - 0.1).abs() < 1e-5));
        let m = surround_mesh(&low, &spec, &depths, &offsets, d, 50.0);
        let near = |x: f32, z: f32| nearest_height(&m, x, z);
        assert!(
            (near(-1.0, 0.0) - 0.3).abs() < 0.02,
            "meets the grid: {}",
            near(-1.0, 0.0)
        );
        assert!((near(30.0, 5.0) - 0.2).abs() < 1e-4, "true ground far out");
    }
}
