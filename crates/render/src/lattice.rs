//! A uniform-grid ("lattice bucket") ray-casting structure for the snow mesh.
//!
//! Marching tetrahedra puts every triangle inside one cube of its sample lattice (the cells
//! between voxel centres), so bucketing triangles by cell needs no tree: a counting sort by
//! cell key, O(triangles), in parallel. Rays walk the cells in order with a 3-D DDA
//! (Amanatides & Woo 1987), two levels deep: macro cells of [`MACRO`]³ cells, of which only
//! the occupied ones are entered. Empty air is crossed in jumps: each empty macro cell knows
//! its Chebyshev distance `d` (in macro cells) to the nearest occupied one, so the ray leaves
//! the empty cube of `2d − 1` macro cells around it in one step (proximity clouds, Cohen &
//! Sheffer 1994).
//!
//! Promises (for any mesh, not only lattice-aligned ones): a triangle is listed in every cell
//! its bounding box overlaps (one cell when it fits in one, which is the marching-tetrahedra
//! case), so [`LatticeGrid::intersect`] returns the nearest hit with `t_min < t < t_max`
//! exactly as a brute-force test of all triangles would (ties on shared edges may go to
//! either triangle), and [`LatticeGrid::occluded`] says whether any exists. The layout depends
//! only on the mesh and the lattice, never on the thread count.

use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{Ray, TriMesh};
use snowscape_geometry::{Hit, Tri};

/// Cells per edge of a macro cell.
pub const MACRO: i32 = 4;
const MACRO_CELLS: usize = (MACRO * MACRO * MACRO) as usize;
/// Marks an empty macro cell.
const EMPTY: u32 = u32::MAX;
/// Largest jump distance kept, macro cells.
const MAX_SKIP: u32 = 16;
/// Most cells per axis (keeps keys in 64 bits and the macro table small).
const MAX_CELLS_PER_AXIS: i64 = 1 << 16;

/// Triangles bucketed by lattice cell, with an occupancy table of macro cells.
#[derive(Clone, Debug)]
pub struct LatticeGrid {
    /// Min corner of cell (0, 0, 0).
    origin: Vec3,
    /// Cell edge.
    h: f32,
    /// Cells per axis.
    dims: [i32; 3],
    /// Macro cells per axis.
    mdims: [i32; 3],
    /// Per macro cell: its block number in `starts`, or [`EMPTY`].
    slot: Vec<u32>,
    /// Per macro cell: Chebyshev distance to the nearest occupied macro cell (0 occupied,
    /// at most [`MAX_SKIP`]).
    skip: Vec<u8>,
    /// Per occupied macro cell, `MACRO_CELLS + 1` offsets into `tris` (local cell order x, y, z
    /// with z fastest).
    starts: Vec<u32>,
    /// Triangle copies in cell order.
    tris: Vec<Tri>,
}

impl LatticeGrid {
    /// Buckets `mesh` into cubic cells of edge `h` whose corners lie on the lattice through
    /// `anchor` (for marching tetrahedra on a grid spec: `spec.origin + 0.5 h`, a voxel centre).
    pub fn build(mesh: &TriMesh, anchor: Vec3, h: f32) -> Self {
        let Some(cells) = CellBox::around(mesh, anchor, h) else {
            return Self::empty(anchor, h);
        };
        let refs = cell_references(mesh, &cells, h);
        let (m_start, by_macro) = sort_by_macro(refs, cells.n_macro());
        let (slot, blocks) = macro_slots(&m_start);
        let (starts, order) = sort_by_cell(by_macro, &blocks);
        let skip = chebyshev_distance(&slot, cells.mdims);
        let tris = copy_triangles(mesh, &order);
        Self {
            origin: cells.origin,
            h,
            dims: cells.dims,
            mdims: cells.mdims,
            slot,
            skip,
            starts,
            tris,
        }
    }

    /// The grid without cells (no ray hits anything).
    fn empty(anchor: Vec3, h: f32) -> Self {
        Self {
            origin: anchor,
            h: h.max(f32::MIN_POSITIVE),
            dims: [0; 3],
            mdims: [0; 3],
            slot: Vec::new(),
            skip: Vec::new(),
            starts: Vec::new(),
            tris: Vec::new(),
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.slot.len() * 5 + self.starts.len() * 4 + self.tris.len() * std::mem::size_of::<Tri>()
    }

    /// Triangle references (a triangle spanning cells counts once per cell).
    pub fn references(&self) -> usize {
        self.tris.len()
    }

    /// Nearest hit with `t_min < t < t_max`.
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        self.traverse::<false>(ray, t_min, t_max)
    }

    /// True when the ray hits a triangle with `t_min < t < t_max`.
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.traverse::<true>(ray, t_min, t_max).is_some()
    }

    fn traverse<const ANY: bool>(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        if self.tris.is_empty() {
            return None;
        }
        let inv = ray.dir.recip();
        // Clip to the grid's box.
        let size = Vec3::new(
            self.dims[0] as f32,
            self.dims[1] as f32,
            self.dims[2] as f32,
        ) * self.h;
        let t0 = (self.origin - ray.origin) * inv;
        let t1 = (self.origin + size - ray.origin) * inv;
        let t_near = t0.min(t1).max_element().max(t_min);
        let t_far = t0.max(t1).min_element().min(t_max);
        if t_near.is_nan() || t_far.is_nan() || t_near > t_far {
            return None;
        }
        let mut best: Option<Hit> = None;
        let mut t_best = t_max;
        let mh = self.h * MACRO as f32;
        let mhi = [self.mdims[0] - 1, self.mdims[1] - 1, self.mdims[2] - 1];
        let mut outer = Dda::new(self.origin, mh, ray, inv, t_near, [0; 3], mhi);
        loop {
            let (mc, m_enter, m_exit) = outer.current();
            if m_enter > t_far.min(t_best) {
                break;
            }
            let mid = ((mc[0] as usize * self.mdims[1] as usize) + mc[1] as usize)
                * self.mdims[2] as usize
                + mc[2] as usize;
            let s = self.slot[mid];
            if s == EMPTY {
                // Jump out of the empty cube of macro cells around this one.
                let r = self.skip[mid] as i32 - 1;
                if r >= 1 {
                    let t_jump = cube_exit(self.origin, mh, mc, r, ray, inv);
                    if t_jump.is_nan() || t_jump >= t_far.min(t_best) {
                        break;
                    }
                    outer = Dda::new(self.origin, mh, ray, inv, t_jump, [0; 3], mhi);
                    let c = outer.current().0;
                    if (0..3).all(|a| (c[a] - mc[a]).abs() <= r) && !outer.step() {
                        break;
                    }
                    continue;
                }
            } else {
                let base = s as usize * (MACRO_CELLS + 1);
                let lo = mc.map(|v| v * MACRO);
                let hi = [
                    (lo[0] + MACRO - 1).min(self.dims[0] - 1),
                    (lo[1] + MACRO - 1).min(self.dims[1] - 1),
                    (lo[2] + MACRO - 1).min(self.dims[2] - 1),
                ];
                let m_end = m_exit.min(t_far);
                let mut inner = Dda::new(self.origin, self.h, ray, inv, m_enter, lo, hi);
                loop {
                    let (c, c_enter, c_exit) = inner.current();
                    if c_enter > m_end.min(t_best) {
                        break;
                    }
                    let local = (((c[0] - lo[0]) * MACRO + (c[1] - lo[1])) * MACRO + (c[2] - lo[2]))
                        as usize;
                    let (a, b) = (
                        self.starts[base + local] as usize,
                        self.starts[base + local + 1] as usize,
                    );
                    for tri in &self.tris[a..b] {
                        if let Some((t, u, v)) = tri.intersect(ray, t_min, t_best) {
                            t_best = t;
                            best = Some(Hit {
                                t,
                                triangle: tri.id,
                                u,
                                v,
                            });
                            if ANY {
                                return best;
                            }
                        }
                    }
                    // The nearest hit so far lies within this cell: nothing later is nearer.
                    if t_best <= c_exit {
                        return best;
                    }
                    if !inner.step() {
                        break;
                    }
                }
            }
            if t_best <= m_exit || !outer.step() {
                break;
            }
        }
        best
    }
}

/// The box of cells a mesh is bucketed into, and its macro cells.
#[derive(Clone, Copy, Debug)]
struct CellBox {
    /// Min corner of cell (0, 0, 0).
    origin: Vec3,
    /// Cells per axis.
    dims: [i32; 3],
    /// Macro cells per axis.
    mdims: [i32; 3],
}

impl CellBox {
    /// The mesh's bounds snapped outward to the lattice through `anchor` (cell edge `h`),
    /// with a cell to spare on each side; `None` for an empty mesh, a bad `h`, or a box that
    /// is not finite or exceeds [`MAX_CELLS_PER_AXIS`].
    fn around(mesh: &TriMesh, anchor: Vec3, h: f32) -> Option<Self> {
        let b = mesh
            .positions
            .par_chunks(1 << 14)
            .map(|c| snowscape_core::Aabb::from_points(c.iter().copied()))
            .reduce(|| snowscape_core::Aabb::EMPTY, snowscape_core::Aabb::union);
        if mesh.triangles.is_empty() || b.is_empty() || !(h.is_finite() && h > 0.0) {
            return None;
        }
        let lo = ((b.min - anchor) / h).floor() - Vec3::ONE;
        let hi = ((b.max - anchor) / h).floor() + Vec3::splat(2.0);
        let n = hi - lo;
        if !n.is_finite() || n.max_element() > MAX_CELLS_PER_AXIS as f32 {
            return None;
        }
        let dims = [n.x as i32, n.y as i32, n.z as i32];
        Some(Self {
            origin: anchor + lo * h,
            dims,
            mdims: dims.map(|d| (d + MACRO - 1) / MACRO),
        })
    }

    /// Number of macro cells.
    fn n_macro(&self) -> usize {
        self.mdims.iter().map(|&d| d as usize).product::<usize>()
    }

    /// The cell at cell coordinates `c` (in cell edges from `origin`), clamped into the box.
    #[inline]
    fn clamp_cell(&self, c: Vec3) -> [i32; 3] {
        let dims = self.dims;
        [
            floor_i(c.x).clamp(0, dims[0] - 1),
            floor_i(c.y).clamp(0, dims[1] - 1),
            floor_i(c.z).clamp(0, dims[2] - 1),
        ]
    }

    /// The sort key of cell `c`: its macro cell, then its cell within that (local order x,
    /// y, z with z fastest).
    #[inline]
    fn key(&self, c: [i32; 3]) -> u64 {
        // Cell coordinates are ≥ 0, so the macro / local split is a shift and a mask.
        const _: () = assert!(MACRO == 4);
        let mdims = self.mdims;
        let m = c.map(|v| (v >> 2) as u64);
        let l = c.map(|v| (v & 3) as u64);
        let macro_id = (m[0] * mdims[1] as u64 + m[1]) * mdims[2] as u64 + m[2];
        macro_id * MACRO_CELLS as u64 + ((l[0] * 4 + l[1]) * 4 + l[2])
    }
}

/// (cell key, triangle) for every cell of `cells` a triangle's box overlaps (shrunk by a
/// hair so a triangle on a cell face stays in one cell), in triangle order.
fn cell_references(mesh: &TriMesh, cells: &CellBox, h: f32) -> Vec<(u64, u32)> {
    let (origin, inv_h) = (cells.origin, 1.0 / h);
    let eps = 1e-4;
    let per_tri: Vec<Vec<(u64, u32)>> = mesh
        .triangles
        .par_chunks(4096)
        .enumerate()
        .map(|(chunk, tris)| {
            let mut out = Vec::with_capacity(tris.len());
            for (i, t) in tris.iter().enumerate() {
                let id = (chunk * 4096 + i) as u32;
                let [a, bb, c] = t.map(|v| mesh.positions[v as usize]);
                let tmin = (a.min(bb).min(c) - origin) * inv_h + Vec3::splat(eps);
                let tmax = (a.max(bb).max(c) - origin) * inv_h - Vec3::splat(eps);
                if !(tmin.is_finite() && tmax.is_finite()) {
                    continue;
                }
                let c0 = cells.clamp_cell(tmin.min(tmax));
                let c1 = cells.clamp_cell(tmax.max(tmin));
                if c0 == c1 {
                    out.push((cells.key(c0), id));
                    continue;
                }
                for x in c0[0]..=c1[0] {
                    for y in c0[1]..=c1[1] {
                        for z in c0[2]..=c1[2] {
                            out.push((cells.key([x, y, z]), id));
                        }
                    }
                }
            }
            out
        })
        .collect();
    per_tri.concat()
}

/// A stable counting sort of `refs` by macro cell: the `n_macro + 1` offsets of the macro
/// cells' runs, and the references as (local cell, triangle) in macro-cell order (in
/// triangle order within each).
fn sort_by_macro(refs: Vec<(u64, u32)>, n_macro: usize) -> (Vec<u32>, Vec<(u8, u32)>) {
    let mut m_start = vec![0u32; n_macro + 1];
    for r in &refs {
        m_start[(r.0 / MACRO_CELLS as u64) as usize + 1] += 1;
    }
    for m in 0..n_macro {
        m_start[m + 1] += m_start[m];
    }
    let mut by_macro = vec![(0u8, 0u32); refs.len()];
    let mut fill = m_start.clone();
    for &(k, id) in &refs {
        let m = (k / MACRO_CELLS as u64) as usize;
        by_macro[fill[m] as usize] = ((k % MACRO_CELLS as u64) as u8, id);
        fill[m] += 1;
    }
    (m_start, by_macro)
}

/// The macro table from the runs' offsets: per macro cell its block number (its rank among
/// the occupied ones) or [`EMPTY`], and per block its run `a..b` of references.
fn macro_slots(m_start: &[u32]) -> (Vec<u32>, Vec<(usize, usize)>) {
    let n_macro = m_start.len() - 1;
    let mut slot = vec![EMPTY; n_macro];
    let mut blocks: Vec<(usize, usize)> = Vec::new();
    for m in 0..n_macro {
        let (a, b) = (m_start[m] as usize, m_start[m + 1] as usize);
        if a < b {
            slot[m] = blocks.len() as u32;
            blocks.push((a, b));
        }
    }
    (slot, blocks)
}

/// Counts each block's references into its cells (in triangle order, independently of the
/// other blocks, in parallel): per block `MACRO_CELLS + 1` offsets into the triangle order,
/// and the triangle order itself (the triangles' ids in (cell key, triangle) order, as a
/// full sort would leave them).
fn sort_by_cell(by_macro: Vec<(u8, u32)>, blocks: &[(usize, usize)]) -> (Vec<u32>, Vec<u32>) {
    let mut starts = vec![0u32; blocks.len() * (MACRO_CELLS + 1)];
    let mut order = vec![0u32; by_macro.len()];
    let mut parts: Vec<&mut [u32]> = Vec::with_capacity(blocks.len());
    {
        let mut rest = order.as_mut_slice();
        for &(a, b) in blocks {
            let (part, tail) = rest.split_at_mut(b - a);
            parts.push(part);
            rest = tail;
        }
    }
    starts
        .par_chunks_mut(MACRO_CELLS + 1)
        .zip(parts.into_par_iter())
        .zip(blocks.par_iter())
        .for_each(|((cells, part), &(a, b))| {
            for &(local, _) in &by_macro[a..b] {
                cells[local as usize + 1] += 1;
            }
            cells[0] = a as u32;
            for l in 0..MACRO_CELLS {
                cells[l + 1] += cells[l];
            }
            let mut fill = [0u32; MACRO_CELLS];
            for (f, &c) in fill.iter_mut().zip(cells.iter()) {
                *f = c - a as u32;
            }
            for &(local, id) in &by_macro[a..b] {
                part[fill[local as usize] as usize] = id;
                fill[local as usize] += 1;
            }
        });
    (starts, order)
}

/// The triangles of `order` (ids into `mesh`) copied in that order, prepared for ray tests.
fn copy_triangles(mesh: &TriMesh, order: &[u32]) -> Vec<Tri> {
    order.par_iter().map(|&id| Tri::of(mesh, id)).collect()
}

/// Ray parameter where the ray leaves the cube of cells `c − r ..= c + r` (cell edge `h`).
#[inline]
fn cube_exit(origin: Vec3, h: f32, c: [i32; 3], r: i32, ray: &Ray, inv: Vec3) -> f32 {
    let (o, d, iv, org) = (
        ray.origin.to_array(),
        ray.dir.to_array(),
        inv.to_array(),
        origin.to_array(),
    );
    let mut t = f32::INFINITY;
    for a in 0..3 {
        let face = if d[a] > 0.0 {
            c[a] + r + 1
        } else if d[a] < 0.0 {
            c[a] - r
        } else {
            continue;
        };
        t = t.min((org[a] + face as f32 * h - o[a]) * iv[a]);
    }
    t
}

/// Chebyshev distance from each macro cell to the nearest occupied one (slot not
/// [`EMPTY`]), capped at [`MAX_SKIP`]: three 1-D passes, since `max(|dx|, |dy|, |dz|)`
/// separates; each pass looks [`MAX_SKIP`] cells either way, O(cells).
fn chebyshev_distance(slot: &[u32], mdims: [i32; 3]) -> Vec<u8> {
    let [nx, ny, nz] = mdims.map(|v| v as usize);
    let far = MAX_SKIP as u8;
    let w = MAX_SKIP as usize;
    let plane = ny * nz;
    let d: Vec<u8> = slot
        .par_iter()
        .map(|&s| if s == EMPTY { far } else { 0 })
        .collect();
    if d.is_empty() {
        return d;
    }
    // out(x) = min over offsets o (|o| ≤ w) of max(|o|, in(x + o)), for whole rows at once.
    let fold_row = |out: &mut [u8], src: &[u8], o: usize| {
        for (a, &b) in out.iter_mut().zip(src) {
            *a = (*a).min(b.max(o as u8));
        }
    };
    // Along z and then y, within each x-plane.
    let mut d = d;
    d.par_chunks_mut(plane).for_each(|p| {
        let mut tmp = vec![0u8; plane];
        for (src, out) in p.chunks(nz).zip(tmp.chunks_mut(nz)) {
            out.copy_from_slice(src);
            for o in 1..=w.min(nz - 1) {
                fold_row(&mut out[..nz - o], &src[o..], o);
                fold_row(&mut out[o..], &src[..nz - o], o);
            }
        }
        p.copy_from_slice(&tmp);
        for j in 0..ny {
            let out = &mut tmp[j * nz..][..nz];
            out.copy_from_slice(&p[j * nz..][..nz]);
            for o in 1..=w {
                for q in [j.checked_sub(o), (j + o < ny).then_some(j + o)]
                    .into_iter()
                    .flatten()
                {
                    fold_row(out, &p[q * nz..][..nz], o);
                }
            }
        }
        p.copy_from_slice(&tmp);
    });
    // Along x, plane by plane from the planes either side.
    let mut out = d.clone();
    out.par_chunks_mut(plane)
        .enumerate()
        .for_each(|(i, o_plane)| {
            for o in 1..=w {
                for q in [i.checked_sub(o), (i + o < nx).then_some(i + o)]
                    .into_iter()
                    .flatten()
                {
                    fold_row(o_plane, &d[q * plane..][..plane], o);
                }
            }
        });
    out
}

/// `floor` as an integer without a libm call (x86-64 baseline has no rounding instruction),
/// for the cell coordinates here and the pixel spans of [`crate::primary`].
#[inline(always)]
pub(crate) fn floor_i(x: f32) -> i32 {
    let i = x as i32;
    i - i32::from(x < i as f32)
}

/// Amanatides–Woo cell walk over cells `lo ..= hi` of a grid of cell edge `h` at `origin`.
struct Dda {
    cell: [i32; 3],
    step: [i32; 3],
    t_next: [f32; 3],
    t_delta: [f32; 3],
    t_enter: f32,
    lo: [i32; 3],
    hi: [i32; 3],
}

impl Dda {
    #[inline]
    fn new(
        origin: Vec3,
        h: f32,
        ray: &Ray,
        inv: Vec3,
        t_start: f32,
        lo: [i32; 3],
        hi: [i32; 3],
    ) -> Self {
        let p = (ray.at(t_start) - origin) / h;
        let (o, d, iv) = (ray.origin.to_array(), ray.dir.to_array(), inv.to_array());
        let pa = p.to_array();
        let org = origin.to_array();
        let mut cell = [0i32; 3];
        let mut step = [0i32; 3];
        let mut t_next = [f32::INFINITY; 3];
        let mut t_delta = [f32::INFINITY; 3];
        for a in 0..3 {
            let c = if pa[a].is_finite() {
                floor_i(pa[a]).clamp(lo[a], hi[a])
            } else {
                lo[a]
            };
            cell[a] = c;
            if d[a] > 0.0 {
                step[a] = 1;
                t_next[a] = (org[a] + (c + 1) as f32 * h - o[a]) * iv[a];
                t_delta[a] = h * iv[a];
            } else if d[a] < 0.0 {
                step[a] = -1;
                t_next[a] = (org[a] + c as f32 * h - o[a]) * iv[a];
                t_delta[a] = -h * iv[a];
            }
        }
        Self {
            cell,
            step,
            t_next,
            t_delta,
            t_enter: t_start,
            lo,
            hi,
        }
    }

    /// The current cell with its entry and exit ray parameters.
    #[inline]
    fn current(&self) -> ([i32; 3], f32, f32) {
        let t_exit = self.t_next[0].min(self.t_next[1]).min(self.t_next[2]);
        (self.cell, self.t_enter, t_exit)
    }

    /// Moves to the next cell; false when the walk leaves `lo ..= hi`.
    #[inline]
    fn step(&mut self) -> bool {
        let a = if self.t_next[0] <= self.t_next[1] && self.t_next[0] <= self.t_next[2] {
            0
        } else if self.t_next[1] <= self.t_next[2] {
            1
        } else {
            2
        };
        if self.step[a] == 0 {
            return false;
        }
        self.t_enter = self.t_next[a];
        self.cell[a] += self.step[a];
        self.t_next[a] += self.t_delta[a];
        self.cell[a] >= self.lo[a] && self.cell[a] <= self.hi[a]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;
    use snowscape_core::{Dims, Grid3, GridSpec};

    fn brute(mesh: &TriMesh, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let mut best: Option<f32> = None;
        for i in 0..mesh.triangles.len() {
            let tri = Tri::of(mesh, i as u32);
            if let Some((t, _, _)) = tri.intersect(ray, t_min, best.unwrap_or(t_max)) {
                best = Some(t);
            }
        }
        best
    }

    fn random_rays(seed: u64, n: usize, centre: Vec3, r: f32) -> Vec<Ray> {
        let mut rng = snowscape_core::rng::stream(seed, "test-rays", 0);
        (0..n)
            .map(|_| {
                let mut v = || Vec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - 1.0;
                let o = centre + v() * 2.0 * r;
                let target = centre + v() * r;
                Ray::new(o, target - o)
            })
            .collect()
    }

    fn check(mesh: &TriMesh, grid: &LatticeGrid, rays: &[Ray]) {
        let mut hits = 0;
        for ray in rays {
            let a = brute(mesh, ray, 0.0, f32::INFINITY);
            let b = grid.intersect(ray, 0.0, f32::INFINITY).map(|h| h.t);
            match (a, b) {
                (Some(a), Some(b)) => {
                    hits += 1;
                    assert!((a - b).abs() <= 1e-4 * a.max(1.0), "{a} vs {b} on {ray:?}");
                }
                (None, None) => {}
                _ => panic!("brute {a:?}, grid {b:?} on {ray:?}"),
            }
            assert_eq!(a.is_some(), grid.occluded(ray, 0.0, f32::INFINITY));
        }
        assert!(hits > rays.len() / 10, "too few hits to test: {hits}");
    }

    /// A marching-tetrahedra mesh (every triangle in one cell): the grid finds what brute
    /// force finds.
    #[test]
    fn matches_brute_force_on_a_lattice_mesh() {
        let spec = GridSpec {
            origin: Vec3::new(-0.3, 0.1, 0.2),
            voxel: 0.05,
            dims: Dims::new(14, 11, 13),
        };
        let mut g = Grid3::new(spec.dims);
        let mut rng = snowscape_core::rng::stream(3, "test-field", 0);
        for v in g.as_mut_slice() {
            *v = rng.random::<f32>();
        }
        snowscape_surface::blur_box3(&mut g, 1);
        let mesh = snowscape_surface::marching_tetrahedra(&g, &spec, 0.5).unwrap();
        assert!(mesh.len() > 500);
        let grid = LatticeGrid::build(&mesh, spec.origin + Vec3::splat(0.5 * spec.voxel), 0.05);
        assert_eq!(grid.references(), mesh.len(), "one cell per triangle");
        let c = spec.bounds().center();
        check(&mesh, &grid, &random_rays(1, 3000, c, 0.35));
    }

    #[test]
    fn chebyshev_distance_matches_brute_force() {
        let mdims = [7, 5, 9];
        let n = 7 * 5 * 9;
        let mut rng = snowscape_core::rng::stream(9, "test-cheb", 0);
        let slot: Vec<u32> = (0..n)
            .map(|_| if rng.random::<f32>() < 0.03 { 0 } else { EMPTY })
            .collect();
        let d = chebyshev_distance(&slot, mdims);
        let at = |i: usize| [i / 45, (i / 9) % 5, i % 9];
        for (i, &got) in d.iter().enumerate() {
            let p = at(i);
            let want = (0..n)
                .filter(|&j| slot[j] != EMPTY)
                .map(|j| {
                    let q = at(j);
                    (0..3).map(|a| p[a].abs_diff(q[a])).max().unwrap() as u32
                })
                .min()
                .unwrap_or(MAX_SKIP)
                .min(MAX_SKIP);
            assert_eq!(got as u32, want, "cell {p:?}");
        }
    }

    /// Large triangles spanning many cells are listed in each, still exact.
    #[test]
    fn matches_brute_force_on_a_soup() {
        let mut rng = snowscape_core::rng::stream(5, "test-soup", 0);
        let mut mesh = TriMesh::default();
        for i in 0..200u32 {
            let c = Vec3::new(rng.random(), rng.random(), rng.random());
            for _ in 0..3 {
                let d = Vec3::new(rng.random(), rng.random(), rng.random()) - 0.5;
                mesh.positions.push(c + d * 0.4);
            }
            mesh.triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        let grid = LatticeGrid::build(&mesh, Vec3::ZERO, 0.03);
        assert!(grid.references() > mesh.len());
        check(&mesh, &grid, &random_rays(2, 2000, Vec3::splat(0.5), 0.6));
        // t_min / t_max are honoured.
        for ray in random_rays(3, 300, Vec3::splat(0.5), 0.6) {
            let a = brute(&mesh, &ray, 0.3, 0.9);
            let b = grid.intersect(&ray, 0.3, 0.9).map(|h| h.t);
            assert_eq!(a.is_some(), b.is_some());
        }
    }
}
