//! Marching tetrahedra: the iso-surface `f = threshold` of a voxel field by the tetrahedral
//! cell method (Doi & Koide 1991), as chapter 6.2 of the seed asks.
//!
//! Promises:
//! - Samples are the voxel centres; the field is padded by one layer of zeros on every side,
//!   so every surface is closed (it caps at the domain boundary). A point is *inside* when
//!   `f > threshold`; triangles wind counter-clockwise seen from outside, i.e. from the side of
//!   lower values, and normals point there too.
//! - Each cube of the sample lattice is cut into the six tetrahedra around its main diagonal
//!   (same cut in every cube, so no cracks, no ambiguous cases). A vertex sits on a lattice
//!   edge where the linear interpolation of its end values equals the threshold.
//! - Vertices are shared (one per crossed lattice edge). Vertex normals are the normalised
//!   negative gradient of the field (central differences at the lattice points, interpolated
//!   along the edge like the position), so shading is smooth.
//! - Slivers: a lattice point whose crossing edges all carry their vertex within `snap`
//!   (fraction of the edge) of the point is *snapped*: those vertices merge into one vertex at
//!   the point and triangles that collapse are dropped. Only points whose two sides are
//!   each connected around them are snapped, and never two neighbours, so each snap contracts
//!   a disk of the surface to a point and the mesh stays a closed, oriented manifold.
//!   A snapped vertex is off the iso-level by at most `snap * |Δf|` of its edges.
//! - The output (vertex order included) is a function of the input only: the work is split
//!   into fixed slabs of x-layers, each slab keeps edge-vertex caches for two planes, and the
//!   slabs are joined in order; results are bit-identical for any number of threads.
//! - Extra memory beyond the mesh: a few planes of the padded grid per running slab.
//! - With [`TetraOptions::open_bottom`] the padding layer below the grid (`y` below the first
//!   voxel layer) repeats that layer instead of holding zeros, so a body standing on the
//!   grid's floor gets no cap there: the surface is closed everywhere else and open only
//!   along the floor (for a field of snow on solid ground, whose floor is never seen).

use crate::SurfaceError;
use crate::kuhn::{CASES, CUBE_EDGES, DIRS, NEIGHBOURS, SIMPLE};
use glam::{IVec3, Vec3};
use rayon::prelude::*;
use snowscape_core::{Grid3, GridSpec, TriMesh};

/// Default snapping distance, as a fraction of a lattice edge.
pub const DEFAULT_SNAP: f32 = 0.02;

/// Options of [`marching_tetrahedra_with`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TetraOptions {
    /// Snap a lattice point when every vertex on its edges lies within this fraction of the
    /// edge from it (`0 ..= 0.45`); `None` keeps every vertex exactly on the iso-level.
    pub snap: Option<f32>,
    /// Leave the floor open: below the grid the field repeats its bottom layer (not zeros),
    /// so no cap is built along `y = 0` (see the module documentation).
    pub open_bottom: bool,
}

impl Default for TetraOptions {
    fn default() -> Self {
        Self {
            snap: Some(DEFAULT_SNAP),
            open_bottom: false,
        }
    }
}

/// x-layers of cubes per slab: fixed, so the output does not depend on the thread count.
const LAYERS_PER_SLAB: usize = 8;
/// Marks a cache entry as an index into the slab's pending (next-plane) vertices.
const TAG: u32 = 1 << 31;
/// Planes kept by the value ring: the snap test of plane `p` reads planes `p-2 ..= p+2`.
/// Ring sizes are powers of two, so a plane's slot is its number masked.
const VALUE_RING: usize = 8;
const CAND_RING: usize = 4;
const SNAP_RING: usize = 4;

/// The ring slot of plane `p` (any sign) in a ring of `n` (a power of two) entries.
#[inline(always)]
fn slot(p: i64, n: usize) -> usize {
    (p & (n as i64 - 1)) as usize
}

/// The iso-surface `field = threshold` with default options ([`TetraOptions::default`]).
pub fn marching_tetrahedra(
    field: &Grid3<f32>,
    spec: &GridSpec,
    threshold: f32,
) -> Result<TriMesh, SurfaceError> {
    marching_tetrahedra_with(field, spec, threshold, &TetraOptions::default())
}

/// The iso-surface `field = threshold`, in world coordinates given by `spec`.
///
/// Errors when `spec.dims` differs from the field's dims, the threshold or voxel size is not
/// finite (voxel also > 0), `snap` is out of range, or the mesh would exceed 2³¹ vertices.
/// Non-finite field values count as 0.
pub fn marching_tetrahedra_with(
    field: &Grid3<f32>,
    spec: &GridSpec,
    threshold: f32,
    opts: &TetraOptions,
) -> Result<TriMesh, SurfaceError> {
    let d = field.dims();
    if spec.dims != d {
        return Err(SurfaceError::DimsMismatch {
            field: d.as_array(),
            spec: spec.dims.as_array(),
        });
    }
    if !threshold.is_finite() {
        return Err(SurfaceError::Threshold(threshold));
    }
    if !(spec.voxel.is_finite() && spec.voxel > 0.0 && spec.origin.is_finite()) {
        return Err(SurfaceError::Voxel(spec.voxel));
    }
    let snap = match opts.snap {
        None => -1.0,
        Some(s) if (0.0..=0.45).contains(&s) => s,
        Some(s) => return Err(SurfaceError::Snap(s)),
    };
    if d.is_empty() {
        return Ok(TriMesh::default());
    }
    // Range of the padded field, for a quick test of which points may snap.
    let (lo, hi) = field
        .as_slice()
        .par_chunks(1 << 16)
        .map(|c| {
            c.iter()
                .map(|&v| clean(v))
                .fold((0.0f32, 0.0f32), |(a, b), v| (a.min(v), b.max(v)))
        })
        .reduce(|| (0.0, 0.0), |x, y| (x.0.min(y.0), x.1.max(y.1)));
    let lat = Lattice {
        field: field.as_slice(),
        d: [d.nx, d.ny, d.nz],
        n: [d.nx + 2, d.ny + 2, d.nz + 2],
        t: threshold,
        snap,
        range: hi - lo,
        open_bottom: opts.open_bottom,
        origin: spec.origin,
        h: spec.voxel,
    };
    let layers = lat.n[0] - 1;
    let starts: Vec<usize> = (0..layers).step_by(LAYERS_PER_SLAB).collect();
    let slabs: Vec<SlabOut> = starts
        .par_iter()
        // One working state per rayon job, reused from slab to slab: its rings and caches
        // hold only pure functions of a plane (checked by plane number) or entries written
        // before they are read, so reuse changes no result.
        .map_init(
            || Slab::new(&lat),
            |slab, &a| slab.run(a, (a + LAYERS_PER_SLAB).min(layers)),
        )
        .collect::<Result<_, _>>()?;
    // Join the slabs in order: slab s's local index x becomes offset(s) + x (references past
    // its own vertices land on the next slab's first plane, which it shares).
    let total: usize = slabs.iter().map(|s| s.positions.len()).sum();
    if total >= TAG as usize {
        return Err(SurfaceError::TooLarge {
            vertices: total as u64,
        });
    }
    let n_tris: usize = slabs.iter().map(|s| s.triangles.len()).sum();
    let mut mesh = TriMesh {
        positions: Vec::with_capacity(total),
        normals: Vec::with_capacity(total),
        triangles: Vec::with_capacity(n_tris),
    };
    for s in slabs {
        let off = mesh.positions.len() as u32;
        mesh.triangles
            .extend(s.triangles.iter().map(|t| t.map(|x| x + off)));
        mesh.positions.extend_from_slice(&s.positions);
        mesh.normals.extend_from_slice(&s.normals);
    }
    Ok(mesh)
}

/// Non-finite values count as empty.
#[inline(always)]
fn clean(v: f32) -> f32 {
    if v.is_finite() { v } else { 0.0 }
}

/// The padded sample lattice: point `L` (0-based, `n = d + 2` per axis) is voxel `L - 1`.
struct Lattice<'a> {
    field: &'a [f32],
    d: [usize; 3],
    n: [usize; 3],
    t: f32,
    snap: f32,
    range: f32,
    /// The padding row below the grid repeats the grid's bottom row.
    open_bottom: bool,
    origin: Vec3,
    h: f32,
}

impl Lattice<'_> {
    /// World position of lattice coordinates `l` (voxel centre of `l - 1`).
    #[inline]
    fn world(&self, l: Vec3) -> Vec3 {
        self.origin + self.h * (l - Vec3::splat(0.5))
    }
}

/// One padded plane `x = id` of the lattice.
struct Plane {
    id: i64,
    /// Values, `n[1] * n[2]`, z fastest.
    v: Vec<f32>,
    /// 1 where inside (`v > t`).
    ins: Vec<u8>,
    /// Per row `j`: 0 all outside, 1 all inside, 2 mixed.
    row: Vec<u8>,
}

/// Snap candidates of one plane: key = largest vertex fraction (smaller wins), or infinity.
struct Cand {
    id: i64,
    key: Vec<f32>,
    list: Vec<u32>,
}

/// Snapped points of one plane.
struct Snapped {
    id: i64,
    flag: Vec<u8>,
    list: Vec<u32>,
}

/// Vertices being built.
#[derive(Default)]
struct Verts {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
}

impl Verts {
    fn clear(&mut self) {
        self.positions.clear();
        self.normals.clear();
    }
    fn len(&self) -> u32 {
        self.positions.len() as u32
    }
    fn push(&mut self, p: Vec3, n: Vec3) -> u32 {
        self.positions.push(p);
        self.normals.push(n);
        self.positions.len() as u32 - 1
    }
}

/// What one slab hands back: its own vertices and its triangles in slab-local indices.
struct SlabOut {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
}

/// Where a cube edge's vertex index lives.
#[derive(Clone, Copy)]
enum Cache {
    /// In-plane edge of the cube's lower plane.
    Cur,
    /// Edge crossing to the next plane.
    Cross,
    /// In-plane edge of the cube's upper plane.
    Next,
}

/// One slab's working state: plane rings and edge-vertex caches.
struct Slab<'a> {
    lat: &'a Lattice<'a>,
    vals: Vec<Plane>,
    cands: Vec<Cand>,
    snaps: Vec<Snapped>,
    /// Per cube edge: cache, point offset within the plane, slot.
    edge_map: Vec<(Cache, usize, usize)>,
    /// Edge-vertex caches (4 slots per point) of the cube layer's lower and upper planes and
    /// of the edges between them; an entry is always written before it is read.
    cur: Vec<u32>,
    next: Vec<u32>,
    cross: Vec<u32>,
    mixed: Vec<(u32, u8)>,
}

impl<'a> Slab<'a> {
    fn new(lat: &'a Lattice<'a>) -> Self {
        let np = lat.n[1] * lat.n[2];
        let snapping = lat.snap >= 0.0;
        let vals = (0..VALUE_RING)
            .map(|_| Plane {
                id: i64::MIN,
                v: vec![0.0; np],
                ins: vec![0; np],
                row: vec![0; lat.n[1]],
            })
            .collect();
        let cands = (0..CAND_RING)
            .map(|_| Cand {
                id: i64::MIN,
                key: vec![f32::INFINITY; if snapping { np } else { 0 }],
                list: Vec::new(),
            })
            .collect();
        let snaps = (0..SNAP_RING)
            .map(|_| Snapped {
                id: i64::MIN,
                flag: vec![0; np],
                list: Vec::new(),
            })
            .collect();
        let edge_map = CUBE_EDGES
            .iter()
            .map(|e| {
                let off = e.base.y as usize * lat.n[2] + e.base.z as usize;
                let dir = e.dir as usize;
                match (e.base.x, dir) {
                    (0, 0..=2) => (Cache::Cur, off, dir),
                    (0, _) => (Cache::Cross, off, dir - 3),
                    _ => (Cache::Next, off, dir),
                }
            })
            .collect();
        Self {
            lat,
            vals,
            cands,
            snaps,
            edge_map,
            cur: vec![0; np * 4],
            next: vec![0; np * 4],
            cross: vec![0; np * 4],
            mixed: Vec::new(),
        }
    }

    // ----- plane rings -------------------------------------------------------------------

    /// Loads plane `p` (zeros outside the field) into the value ring.
    fn ensure_values(&mut self, p: i64) {
        let slot = slot(p, VALUE_RING);
        if self.vals[slot].id == p {
            return;
        }
        let lat = self.lat;
        let [_, ny1, nz1] = lat.n;
        let [dx, dy, dz] = lat.d;
        let pl = &mut self.vals[slot];
        pl.id = p;
        if p < 1 || p > dx as i64 {
            pl.v.fill(0.0);
        } else {
            // Interior rows from the field; the border stays zero (never written).
            let i = (p - 1) as usize;
            for j in 0..dy {
                let src = &lat.field[(i * dy + j) * dz..][..dz];
                let dst = &mut pl.v[(j + 1) * nz1 + 1..][..dz];
                for (o, &s) in dst.iter_mut().zip(src) {
                    *o = clean(s);
                }
            }
            if lat.open_bottom {
                // Lattice row 0 (below the grid) repeats row 1 (the bottom voxel layer).
                pl.v.copy_within(nz1 + 1..nz1 + 1 + dz, 1);
            }
        }
        let t = lat.t;
        for (b, &v) in pl.ins.iter_mut().zip(&pl.v) {
            *b = (v > t) as u8;
        }
        for j in 0..ny1 {
            let r = &pl.ins[j * nz1..][..nz1];
            let s: usize = r.iter().map(|&b| b as usize).sum();
            pl.row[j] = if s == 0 {
                0
            } else if s == nz1 {
                1
            } else {
                2
            };
        }
    }

    #[inline]
    fn plane(&self, p: i64) -> &Plane {
        let pl = &self.vals[slot(p, VALUE_RING)];
        debug_assert_eq!(pl.id, p);
        pl
    }

    /// Value at lattice point `(p, j, k)`, zero off the lattice in `j`/`k` (below it, the
    /// bottom row when the floor is open).
    #[inline(always)]
    fn val(&self, p: i64, j: i64, k: i64) -> f32 {
        let [_, ny1, nz1] = self.lat.n;
        let j = if self.lat.open_bottom { j.max(0) } else { j };
        if (j as u64) < ny1 as u64 && (k as u64) < nz1 as u64 {
            self.plane(p).v[j as usize * nz1 + k as usize]
        } else {
            0.0
        }
    }

    /// Snap candidates of plane `p` (needs values `p-1 ..= p+1`).
    fn ensure_cand(&mut self, p: i64) {
        let slot = slot(p, CAND_RING);
        if self.cands[slot].id == p || self.lat.snap < 0.0 {
            self.cands[slot].id = p;
            return;
        }
        for q in p - 1..=p + 1 {
            self.ensure_values(q);
        }
        let lat = self.lat;
        let [n0, ny1, nz1] = lat.n;
        let (t, snap) = (lat.t, lat.snap);
        let mut c = std::mem::replace(
            &mut self.cands[slot],
            Cand {
                id: p,
                key: Vec::new(),
                list: Vec::new(),
            },
        );
        for &jk in &c.list {
            c.key[jk as usize] = f32::INFINITY;
        }
        c.list.clear();
        c.id = p;
        if p >= 0 && p < n0 as i64 {
            let planes = [self.plane(p - 1), self.plane(p), self.plane(p + 1)];
            let pl = planes[1];
            let limit = snap * lat.range;
            let simple = &*SIMPLE;
            for j in 0..ny1 {
                // Only rows next to a mixed row can hold points with crossing edges.
                let (j0, j1) = (j.saturating_sub(1), (j + 1).min(ny1 - 1));
                let first = planes[0].row[j0];
                let uniform = first != 2
                    && planes
                        .iter()
                        .all(|q| q.row[j0..=j1].iter().all(|&r| r == first));
                if uniform {
                    continue;
                }
                let interior = j > 0 && j + 1 < ny1;
                let row = &pl.v[j * nz1..][..nz1];
                for (ci, chunk) in row.chunks(16).enumerate() {
                    // Branch-free test of 16 values at a time (vectorises), then the few hits.
                    if !chunk
                        .iter()
                        .fold(false, |a, &v| a | ((v - t).abs() <= limit))
                    {
                        continue;
                    }
                    for k in ci * 16..ci * 16 + chunk.len() {
                        let jk = j * nz1 + k;
                        let v = pl.v[jk];
                        if (v - t).abs() > limit {
                            continue;
                        }
                        let side = v > t;
                        let (mut mask, mut s_max) = (0u16, 0.0f32);
                        for (b, nb) in NEIGHBOURS.iter().enumerate() {
                            let w = if interior && k > 0 && k + 1 < nz1 {
                                planes[(1 + nb.x) as usize].v[(jk as isize
                                    + nb.y as isize * nz1 as isize
                                    + nb.z as isize)
                                    as usize]
                            } else {
                                self.val(
                                    p + nb.x as i64,
                                    j as i64 + nb.y as i64,
                                    k as i64 + nb.z as i64,
                                )
                            };
                            if (w > t) != side {
                                mask |= 1 << b;
                                s_max = s_max.max((t - v) / (w - v));
                            }
                        }
                        if mask != 0 && s_max <= snap && simple[mask as usize] {
                            c.key[jk] = s_max;
                            c.list.push(jk as u32);
                        }
                    }
                }
            }
        }
        self.cands[slot] = c;
    }

    fn cand(&self, p: i64) -> &Cand {
        let c = &self.cands[slot(p, CAND_RING)];
        debug_assert_eq!(c.id, p);
        c
    }

    /// Snapped points of plane `p`: candidates that beat every candidate neighbour (smaller
    /// key, then smaller lattice index), so no two snapped points are neighbours.
    fn ensure_snapped(&mut self, p: i64) {
        let slot = slot(p, SNAP_RING);
        if self.snaps[slot].id == p {
            return;
        }
        for q in p - 1..=p + 1 {
            self.ensure_cand(q);
        }
        let [_, ny1, nz1] = self.lat.n;
        let mut s = std::mem::replace(
            &mut self.snaps[slot],
            Snapped {
                id: p,
                flag: Vec::new(),
                list: Vec::new(),
            },
        );
        for &jk in &s.list {
            s.flag[jk as usize] = 0;
        }
        s.list.clear();
        s.id = p;
        if self.lat.snap >= 0.0 {
            let gid = |p: i64, j: i64, k: i64| (p * ny1 as i64 + j) * nz1 as i64 + k;
            let c = self.cand(p);
            'points: for &jk in &c.list {
                let key = c.key[jk as usize];
                let (j, k) = ((jk as usize / nz1) as i64, (jk as usize % nz1) as i64);
                let me = gid(p, j, k);
                for nb in NEIGHBOURS {
                    let (q, jq, kq) = (p + nb.x as i64, j + nb.y as i64, k + nb.z as i64);
                    if jq < 0 || kq < 0 || jq >= ny1 as i64 || kq >= nz1 as i64 {
                        continue;
                    }
                    let cq = self.cand(q);
                    if cq.key.is_empty() {
                        continue;
                    }
                    let kq_key = cq.key[jq as usize * nz1 + kq as usize];
                    if kq_key < key || (kq_key == key && gid(q, jq, kq) < me) {
                        continue 'points;
                    }
                }
                s.flag[jk as usize] = 1;
                s.list.push(jk);
            }
        }
        self.snaps[slot] = s;
    }

    fn snapped(&self, p: i64) -> &Snapped {
        let s = &self.snaps[slot(p, SNAP_RING)];
        debug_assert_eq!(s.id, p);
        s
    }

    // ----- vertices ----------------------------------------------------------------------

    /// Central-difference gradient at a lattice point (values `p-1 ..= p+1` loaded).
    #[inline]
    fn grad(&self, p: i64, j: i64, k: i64) -> Vec3 {
        let [_, ny1, nz1] = self.lat.n;
        if j > 0 && k > 0 && j + 1 < ny1 as i64 && k + 1 < nz1 as i64 {
            let jk = j as usize * nz1 + k as usize;
            let c = &self.plane(p).v;
            return 0.5
                * Vec3::new(
                    self.plane(p + 1).v[jk] - self.plane(p - 1).v[jk],
                    c[jk + nz1] - c[jk - nz1],
                    c[jk + 1] - c[jk - 1],
                );
        }
        0.5 * Vec3::new(
            self.val(p + 1, j, k) - self.val(p - 1, j, k),
            self.val(p, j + 1, k) - self.val(p, j - 1, k),
            self.val(p, j, k + 1) - self.val(p, j, k - 1),
        )
    }

    /// The vertex on the edge `a -> b` (lattice coordinates) where the field crosses `t`.
    fn edge_vertex(&self, a: IVec3, b: IVec3) -> (Vec3, Vec3) {
        let t = self.lat.t;
        let (ax, bx) = (a.x as i64, b.x as i64);
        let va = self.val(ax, a.y as i64, a.z as i64);
        let vb = self.val(bx, b.y as i64, b.z as i64);
        let s = ((t - va) / (vb - va)).clamp(0.0, 1.0);
        let (fa, fb) = (a.as_vec3(), b.as_vec3());
        let pos = self.lat.world(fa + s * (fb - fa));
        let ga = self.grad(ax, a.y as i64, a.z as i64);
        let gb = self.grad(bx, b.y as i64, b.z as i64);
        // Outward = toward lower values; fall back on the edge direction toward the outside.
        let outward = if va > t { fb - fa } else { fa - fb };
        let n = (-(ga + s * (gb - ga))).normalize_or(outward.normalize());
        (pos, n)
    }

    /// The merged vertex of a snapped lattice point.
    fn point_vertex(&self, a: IVec3) -> (Vec3, Vec3) {
        let (p, j, k) = (a.x as i64, a.y as i64, a.z as i64);
        let g = self.grad(p, j, k);
        let n = if g.length_squared() > 0.0 {
            -g.normalize()
        } else {
            // Fallback: the sum over neighbours of the difference, a coarser gradient.
            let v = self.val(p, j, k);
            let g2: Vec3 = NEIGHBOURS
                .iter()
                .map(|nb| {
                    nb.as_vec3() * (self.val(p + nb.x as i64, j + nb.y as i64, k + nb.z as i64) - v)
                })
                .sum();
            (-g2).normalize_or(Vec3::Y)
        };
        (self.lat.world(a.as_vec3()), n)
    }

    /// Builds the in-plane vertices of plane `q` into `pend` (indices tagged, relative to
    /// `pend`); `table` gets 4 slots per point: edges z, y, yz and the snapped point.
    fn build_plane(&self, q: i64, table: &mut [u32], pend: &mut Verts) {
        let [_, ny1, nz1] = self.lat.n;
        pend.clear();
        let sn = self.snapped(q);
        for &jk in &sn.list {
            let a = IVec3::new(
                q as i32,
                (jk as usize / nz1) as i32,
                (jk as usize % nz1) as i32,
            );
            let (p, n) = self.point_vertex(a);
            table[jk as usize * 4 + 3] = TAG | pend.push(p, n);
        }
        let pl = self.plane(q);
        for j in 0..ny1 - 1 {
            if pl.row[j] != 2 && pl.row[j] == pl.row[j + 1] {
                continue;
            }
            for k in 0..nz1 - 1 {
                let a = j * nz1 + k;
                let ia = pl.ins[a];
                for (slot, b) in [(0usize, a + 1), (1, a + nz1), (2, a + nz1 + 1)] {
                    if pl.ins[b] == ia {
                        continue;
                    }
                    table[a * 4 + slot] = if sn.flag[a] != 0 {
                        table[a * 4 + 3]
                    } else if sn.flag[b] != 0 {
                        table[b * 4 + 3]
                    } else {
                        let pa = IVec3::new(q as i32, j as i32, k as i32);
                        let (p, n) = self.edge_vertex(pa, pa + DIRS[slot]);
                        TAG | pend.push(p, n)
                    };
                }
            }
        }
    }

    /// Mixed cubes of layer `i` (between planes `i` and `i + 1`): point index and pattern.
    fn mixed_cubes(&self, i: i64, out: &mut Vec<(u32, u8)>) {
        let [_, ny1, nz1] = self.lat.n;
        out.clear();
        let (p0, p1) = (self.plane(i), self.plane(i + 1));
        for j in 0..ny1 - 1 {
            let r = [p0.row[j], p1.row[j], p0.row[j + 1], p1.row[j + 1]];
            if r[0] != 2 && r.iter().all(|&x| x == r[0]) {
                continue;
            }
            let (a0, a1) = (&p0.ins[j * nz1..][..nz1], &p1.ins[j * nz1..][..nz1]);
            let (b0, b1) = (
                &p0.ins[(j + 1) * nz1..][..nz1],
                &p1.ins[(j + 1) * nz1..][..nz1],
            );
            // Corner bit c = dx + 2 dy + 4 dz; `col` holds the dz = 0 half of a cube.
            let col = |k: usize| a0[k] | a1[k] << 1 | b0[k] << 2 | b1[k] << 3;
            let mut lo = col(0);
            for k in 0..nz1 - 1 {
                let hi = col(k + 1);
                let code = lo | hi << 4;
                lo = hi;
                if code != 0 && code != 255 {
                    out.push(((j * nz1 + k) as u32, code));
                }
            }
        }
    }

    /// Runs layers `a..b`, owning planes `a..b` (and the last plane when `b` is the end).
    fn run(&mut self, a: usize, b: usize) -> Result<SlabOut, SurfaceError> {
        let lat = self.lat;
        let [n0, _, nz1] = lat.n;
        let mut main = Verts::default();
        let mut pend = Verts::default();
        let mut tris: Vec<[u32; 3]> = Vec::new();
        let mut cur = std::mem::take(&mut self.cur);
        let mut next = std::mem::take(&mut self.next);
        let mut cross = std::mem::take(&mut self.cross);
        let mut mixed = std::mem::take(&mut self.mixed);
        // The slab's first plane.
        let a64 = a as i64;
        self.ensure_snapped(a64);
        for q in a64 - 1..=a64 + 1 {
            self.ensure_values(q);
        }
        self.build_plane(a64, &mut cur, &mut main);
        let mut cur_base = 0u32;
        for i in a..b {
            let i64_ = i as i64;
            self.ensure_snapped(i64_ + 1);
            for q in i64_ - 1..=i64_ + 2 {
                self.ensure_values(q);
            }
            // 1. In-plane vertices of the upper plane (pending).
            self.build_plane(i64_ + 1, &mut next, &mut pend);
            // 2. Vertices on edges crossing to the upper plane, owned by mixed cubes' corner 0.
            self.mixed_cubes(i64_, &mut mixed);
            {
                let (p0, p1) = (self.plane(i64_), self.plane(i64_ + 1));
                let (s0, s1) = (self.snapped(i64_), self.snapped(i64_ + 1));
                for &(jk, _) in &mixed {
                    let jk = jk as usize;
                    let (j, k) = (jk / nz1, jk % nz1);
                    let ia = p0.ins[jk];
                    for slot in 0..4 {
                        let d = DIRS[3 + slot];
                        let bk = (j + d.y as usize) * nz1 + k + d.z as usize;
                        if p1.ins[bk] == ia {
                            continue;
                        }
                        cross[jk * 4 + slot] = if s0.flag[jk] != 0 {
                            cur_base + (cur[jk * 4 + 3] & !TAG)
                        } else if s1.flag[bk] != 0 {
                            next[bk * 4 + 3]
                        } else {
                            let pa = IVec3::new(i as i32, j as i32, k as i32);
                            let (p, n) = self.edge_vertex(pa, pa + d);
                            main.push(p, n)
                        };
                    }
                }
            }
            if main.positions.len() + pend.positions.len() >= TAG as usize {
                (self.cur, self.next, self.cross, self.mixed) = (cur, next, cross, mixed);
                return Err(SurfaceError::TooLarge {
                    vertices: (main.positions.len() + pend.positions.len()) as u64,
                });
            }
            // 3. Triangles of the mixed cubes.
            let pend_off = main.len();
            let resolve = |x: u32, base: u32| if x & TAG != 0 { base + (x & !TAG) } else { x };
            let pos = |v: u32| {
                if v < pend_off {
                    main.positions[v as usize]
                } else {
                    pend.positions[(v - pend_off) as usize]
                }
            };
            let cases = &*CASES;
            for &(jk, code) in &mixed {
                let jk = jk as usize;
                for poly in &cases[code as usize] {
                    let mut v = [0u32; 4];
                    for (slot, &e) in v.iter_mut().zip(&poly.e[..poly.n as usize]) {
                        let (cache, off, s) = self.edge_map[e as usize];
                        let at = (jk + off) * 4 + s;
                        *slot = match cache {
                            Cache::Cur => resolve(cur[at], cur_base),
                            Cache::Cross => resolve(cross[at], pend_off),
                            Cache::Next => resolve(next[at], pend_off),
                        };
                    }
                    let mut emit = |t: [u32; 3]| {
                        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                            tris.push(t);
                        }
                    };
                    if poly.n == 3 {
                        emit([v[0], v[1], v[2]]);
                    } else {
                        // Split the quadrilateral along its shorter diagonal.
                        let d02 = pos(v[0]).distance_squared(pos(v[2]));
                        let d13 = pos(v[1]).distance_squared(pos(v[3]));
                        if d02 <= d13 {
                            emit([v[0], v[1], v[2]]);
                            emit([v[0], v[2], v[3]]);
                        } else {
                            emit([v[0], v[1], v[3]]);
                            emit([v[1], v[2], v[3]]);
                        }
                    }
                }
            }
            // 4. The upper plane's vertices are this slab's, unless the next slab owns them.
            if i + 1 < b || i + 2 == n0 {
                cur_base = main.len();
                main.positions.append(&mut pend.positions);
                main.normals.append(&mut pend.normals);
            }
            std::mem::swap(&mut cur, &mut next);
        }
        (self.cur, self.next, self.cross, self.mixed) = (cur, next, cross, mixed);
        Ok(SlabOut {
            positions: main.positions,
            normals: main.normals,
            triangles: tris,
        })
    }
}
