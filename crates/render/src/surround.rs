//! The surround: snow on the ground outside the domain, so the simulated cover does not end
//! in a slab edge over bare ground.
//!
//! Depth: per column of the domain, the snow resting on the ground (the fill fractions from
//! the ground's top up to the first obstacle voxel, times the voxel edge; the whole column
//! without a solid grid). `D` is the median of the border columns. Outside the domain's xz
//! rectangle the surround surface starts, at the domain's edge, on the simulated snow's own
//! surface there (in a render: the heights where the snow mesh, cut exactly at the edge,
//! meets it, [`EdgeHeights`]; else the 3×3-smoothed border column's depth over the grid's
//! ground top), carries the tiled snow's slope across the edge a few voxels, and eases to the
//! ground plus `D` over [`blend_length`], so the two meet without a step or a crease and the
//! surround settles to a level field. The mesh covers the plane out to `reach` from the
//! domain on a grid whose lines follow the domain's edges exactly and grow geometrically
//! outward; beyond it [`FarPlane`] goes on to the horizon. It is shaded as snow (see
//! [`crate::integrator`]).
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

/// Height of the surface of the snow resting on the ground at `(x, z)` in the blurred field
/// `field` (on `f_spec`, iso-level `threshold`): from `y_cap` (above that snow, below any
/// obstacle over it) down, the first height where the field reaches the level, found in
/// half-voxel steps and refined linearly; `fallback` where it does not down to `y_from` (the
/// ground's top there). This is the surface the snow mesh has there, so the surround meets it
/// without a step.
pub fn snow_top(
    field: &Grid3<f32>,
    f_spec: &GridSpec,
    threshold: f32,
    (x, z): (f32, f32),
    (y_from, y_cap): (f32, f32),
    fallback: f32,
) -> f32 {
    let at = |y: f32| crate::volume::trilinear(field, f_spec, Vec3::new(x, y, z));
    let dy = 0.5 * f_spec.voxel;
    let (mut y, mut v) = (y_cap, at(y_cap));
    if v >= threshold {
        return y_cap;
    }
    while y > y_from {
        let (y1, v1) = (y - dy, at(y - dy));
        if v1 >= threshold {
            return y1 + dy * (v1 - threshold) / (v1 - v).max(1e-6);
        }
        (y, v) = (y1, v1);
    }
    fallback
}

/// The heights at which the snow's surface, cut exactly at the domain's sides
/// ([`crate::cover::clip_to_plan`]), meets each side: the cut mesh's vertices on the four
/// side planes, sorted along each side. The surround's edge takes its heights from here, so
/// the two surfaces share their edge without a crack or a step.
pub struct EdgeHeights {
    lo: glam::Vec2,
    hi: glam::Vec2,
    eps: f32,
    /// Per side (x = lo, x = hi, z = lo, z = hi): (position along the side, height).
    sides: [Vec<(f32, f32)>; 4],
}

impl EdgeHeights {
    /// The vertices of `mesh` that lie on the sides of the plan `lo..hi` (xz).
    pub fn new(mesh: &TriMesh, lo: glam::Vec2, hi: glam::Vec2) -> Self {
        let eps = 1e-5 * (1.0 + (hi - lo).max_element() + lo.abs().max_element());
        let mut sides: [Vec<(f32, f32)>; 4] = Default::default();
        for p in &mesh.positions {
            for (side, (d, along)) in [
                (p.x - lo.x, p.z),
                (hi.x - p.x, p.z),
                (p.z - lo.y, p.x),
                (hi.y - p.z, p.x),
            ]
            .into_iter()
            .enumerate()
            {
                if d.abs() <= eps {
                    sides[side].push((along, p.y));
                }
            }
        }
        for v in &mut sides {
            v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        }
        Self { lo, hi, eps, sides }
    }

    /// The surface's height at a point `(x, z)` on a side, among heights in `y_lo..=y_hi`
    /// (the snow resting on the ground there, not snow on an obstacle above it): linear
    /// between the nearest cut vertices on either side within `window` along it. None off
    /// the sides or where no vertex is near.
    pub fn at(&self, x: f32, z: f32, (y_lo, y_hi): (f32, f32), window: f32) -> Option<f32> {
        let side = [
            ((x - self.lo.x).abs(), z),
            ((self.hi.x - x).abs(), z),
            ((z - self.lo.y).abs(), x),
            ((self.hi.y - z).abs(), x),
        ]
        .into_iter()
        .position(|(d, _)| d <= self.eps)?;
        let s = if side < 2 { z } else { x };
        let v = &self.sides[side];
        let start = v.partition_point(|e| e.0 < s - window);
        let (mut below, mut above) = (None::<(f32, f32)>, None::<(f32, f32)>);
        for &(a, y) in v[start..].iter().take_while(|e| e.0 <= s + window) {
            if !(y_lo..=y_hi).contains(&y) {
                continue;
            }
            // The nearest on each side; at equal distance the higher (the top surface).
            if a <= s && below.is_none_or(|b| a > b.0 || (a == b.0 && y > b.1)) {
                below = Some((a, y));
            }
            if a >= s && above.is_none_or(|b| a < b.0 || (a == b.0 && y > b.1)) {
                above = Some((a, y));
            }
        }
        match (below, above) {
            (Some(b), Some(a)) if a.0 > b.0 => Some(b.1 + (a.1 - b.1) * (s - b.0) / (a.0 - b.0)),
            (Some(b), _) => Some(b.1),
            (_, Some(a)) => Some(a.1),
            _ => None,
        }
    }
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

/// The surround mesh (see the module documentation), or an empty one, its edge heights from
/// the border columns' depths and ground offsets, each smoothed over its 3×3 neighbourhood.
pub fn surround_mesh(
    ground: &Ground,
    spec: &GridSpec,
    depths: &[f32],
    ground_offsets: &[f32],
    d_median: f32,
    reach: f32,
) -> TriMesh {
    let d = spec.dims;
    if depths.len() != d.nx * d.nz || ground_offsets.len() != d.nx * d.nz {
        return TriMesh::default();
    }
    let b = spec.bounds();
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
    let any_snow = d_median > 0.0 || depths.iter().any(|&v| v > 0.0);
    let top =
        |x: f32, z: f32| ground.height_at(x, z) + edge(ground_offsets, x, z) + edge(depths, x, z);
    surround_mesh_with(ground, spec, d_median, reach, any_snow, false, top)
}

/// The surround mesh (see the module documentation), or an empty one: at the domain's edge
/// it starts at `top(x, z)`, the height of the simulated snow's surface at that edge point,
/// with the slope of the tiled snow across the edge, and eases to the ground plus `d_median`
/// over [`blend_length`] (height and slope continuous across the edge). With `skirt`, the
/// first ring of cells inside the domain is added on vertices of its own, a voxel below
/// `top`: tucked under the snow's surface (cut at the edge), it closes cracks between the two
/// tessellations without tilting the surround's normals at the edge.
/// Empty without ground, without snow (`any_snow` false) or for a bad `reach`.
pub fn surround_mesh_with(
    ground: &Ground,
    spec: &GridSpec,
    d_median: f32,
    reach: f32,
    any_snow: bool,
    skirt: bool,
    top: impl Fn(f32, f32) -> f32,
) -> TriMesh {
    let mut mesh = TriMesh::default();
    let d = spec.dims;
    if matches!(ground, Ground::None)
        || d.nx == 0
        || d.nz == 0
        || !(reach.is_finite() && reach > 0.0)
        || !any_snow
    {
        return mesh;
    }
    let b = spec.bounds();
    let step = 2.0 * spec.voxel;
    let (xs, x0, x1) = lines(b.min.x, b.max.x, step, reach);
    let (zs, z0, z1) = lines(b.min.z, b.max.z, step, reach);
    let blend = blend_length(spec);
    let nzl = zs.len();
    // The depth above the ground at a point of the domain; at an edge point, its slope
    // outward (along `u`) is that of the tiled snow: the domain repeats across its sides in
    // the accumulation, so the snow just outside is the snow just inside the opposite side.
    let size = b.max - b.min;
    let wrap = |v: f32, lo: f32, len: f32| lo + (v - lo).rem_euclid(len);
    let depth_at = |x: f32, z: f32| {
        let (x, z) = (
            wrap(x, b.min.x, size.x).clamp(b.min.x, b.max.x),
            wrap(z, b.min.z, size.z).clamp(b.min.z, b.max.z),
        );
        top(x, z) - ground.height_at(x, z)
    };
    let edge_depth = |cx: f32, cz: f32| top(cx, cz) - ground.height_at(cx, cz);
    let delta = 2.0 * spec.voxel;
    // Outward slope at edge point (cx, cz) along u, the mean over the point and its two
    // neighbours along the edge (a steadier slope: no streaks across the surround).
    let outward_slope = |cx: f32, cz: f32, u: glam::Vec2| {
        let along = glam::Vec2::new(-u.y, u.x);
        let mut sum = 0.0;
        for o in [-delta, 0.0, delta] {
            let (ex, ez) = (cx + o * along.x, cz + o * along.y);
            let (ex, ez) = (ex.clamp(b.min.x, b.max.x), ez.clamp(b.min.z, b.max.z));
            let out = depth_at(ex + delta * u.x, ez + delta * u.y);
            sum += (out - edge_depth(ex, ez)) / delta;
        }
        (sum / 3.0).clamp(-1.0, 1.0)
    };
    for &x in &xs {
        for &z in &zs {
            let (cx, cz) = (x.clamp(b.min.x, b.max.x), z.clamp(b.min.z, b.max.z));
            let dist = ((x - cx).powi(2) + (z - cz).powi(2)).sqrt();
            let inside = x > b.min.x && x < b.max.x && z > b.min.z && z < b.max.z;
            let h0 = edge_depth(cx, cz);
            let y = if dist <= 0.0 {
                // On the edge, or the skirt inside: on the snow's surface, the skirt tucked
                // a voxel under it.
                let tuck = if inside { spec.voxel } else { 0.0 };
                ground.height_at(x, z) + h0 - tuck
            } else {
                // Outside: a smoothstep from the edge's depth to the level depth at `blend`,
                // plus the tiled snow's outward slope carried a few voxels, `slope · s
                // e^{−s/ℓ}` (ℓ two voxels): height and slope go on across the edge without
                // a crease, and the slope's term dies out before it can build a ridge.
                let u = glam::Vec2::new(x - cx, z - cz) / dist;
                let slope = outward_slope(cx, cz, u);
                let t = (dist / blend).min(1.0);
                let w = t * t * (3.0 - 2.0 * t);
                let ell = 2.0 * spec.voxel;
                let depth = h0 * (1.0 - w) + d_median * w + slope * dist * (-dist / ell).exp();
                ground.height_at(x, z) + depth.max(0.0)
            };
            mesh.positions.push(Vec3::new(x, y, z));
        }
    }
    let id = |ix: usize, iz: usize| (ix * nzl + iz) as u32;
    // With a skirt, the cells of the first ring inside the domain are kept.
    let (xi0, xi1, zi0, zi1) = if skirt && x1 > x0 + 2 && z1 > z0 + 2 {
        (x0 + 1, x1 - 1, z0 + 1, z1 - 1)
    } else {
        (x0, x1, z0, z1)
    };
    // The surround proper (outside the domain), its normals from its own faces.
    let cell = |ix: usize, iz: usize| {
        [
            [id(ix, iz), id(ix, iz + 1), id(ix + 1, iz)],
            [id(ix + 1, iz), id(ix, iz + 1), id(ix + 1, iz + 1)],
        ]
    };
    let mut skirt_cells = Vec::new();
    for ix in 0..xs.len() - 1 {
        for iz in 0..nzl - 1 {
            // (x, z), (x, z+1), (x+1, z) winds counter-clockwise seen from +y.
            if !(ix >= x0 && ix < x1 && iz >= z0 && iz < z1) {
                mesh.triangles.extend(cell(ix, iz));
            } else if !(ix >= xi0 && ix < xi1 && iz >= zi0 && iz < zi1) {
                skirt_cells.push((ix, iz));
            }
        }
    }
    mesh.compute_normals();
    // The skirt, on vertices of its own so it does not tilt the surround's normals at the
    // edge: each takes the normal of the surround's vertex there (edge vertices) or +y.
    let mut own = std::collections::HashMap::new();
    for (ix, iz) in skirt_cells {
        for t in cell(ix, iz) {
            let t = t.map(|v| {
                *own.entry(v).or_insert_with(|| {
                    let p = mesh.positions[v as usize];
                    let on_edge =
                        !(p.x > b.min.x && p.x < b.max.x && p.z > b.min.z && p.z < b.max.z);
                    let n = if on_edge {
                        mesh.normals[v as usize]
                    } else {
                        Vec3::Y
                    };
                    mesh.positions.push(p);
                    mesh.normals.push(n);
                    (mesh.positions.len() - 1) as u32
                })
            });
            mesh.triangles.push(t);
        }
    }
    mesh
}

/// The snow plane beyond the surround, out to the horizon: the points `p` with `n·p = c`,
/// `n` its unit upward normal; only hits outside the domain's plan count (inside it the
/// ground and the snow are meshes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FarPlane {
    /// Unit upward normal.
    pub n: Vec3,
    /// Offset: `n·p = c` on the plane.
    pub c: f32,
    /// The domain's plan, `(min x, min z)` and `(max x, max z)`.
    pub hole: (glam::Vec2, glam::Vec2),
}

impl FarPlane {
    /// The plane the surround settles to: a plane ground raised by `d_median` (slope and all),
    /// or, over a height field, the level plane through the mean height of the surround's
    /// outermost vertices. None without ground or surround.
    pub fn new(
        ground: &Ground,
        spec: &GridSpec,
        surround: &TriMesh,
        d_median: f32,
    ) -> Option<Self> {
        let b = spec.bounds();
        let hole = (
            glam::Vec2::new(b.min.x, b.min.z),
            glam::Vec2::new(b.max.x, b.max.z),
        );
        let (n, c) = match ground {
            Ground::None => return None,
            _ if surround.is_empty() => return None,
            Ground::Plane { height, slope } => {
                // y − s_x x − s_z z = height + D, normalised.
                let m = Vec3::new(-slope.x, 1.0, -slope.y);
                let len = m.length();
                (m / len, (height + d_median) / len)
            }
            Ground::HeightField(_) => {
                let far = surround
                    .positions
                    .iter()
                    .map(|p| p.x.abs().max(p.z.abs()))
                    .fold(0.0f32, f32::max);
                let ring: Vec<f32> = surround
                    .positions
                    .iter()
                    .filter(|p| p.x.abs().max(p.z.abs()) >= 0.999 * far)
                    .map(|p| p.y)
                    .collect();
                (Vec3::Y, ring.iter().sum::<f32>() / ring.len().max(1) as f32)
            }
        };
        Some(Self { n, c, hole })
    }

    /// Ray parameter of the plane's hit from the front (above) beyond the domain's plan.
    #[inline]
    pub fn hit(&self, o: Vec3, d: Vec3) -> Option<f32> {
        let denom = self.n.dot(d);
        if denom >= 0.0 {
            return None;
        }
        let t = (self.c - self.n.dot(o)) / denom;
        let p = o + t * d;
        let inside = p.x > self.hole.0.x
            && p.x < self.hole.1.x
            && p.z > self.hole.0.y
            && p.z < self.hole.1.y;
        (t > 0.0 && t.is_finite() && !inside).then_some(t)
    }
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
