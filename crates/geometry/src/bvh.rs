//! A triangle bounding-volume hierarchy for ray casting (the renderer's primary and shadow
//! rays).
//!
//! Build: binned surface-area heuristic (12 bins on each axis, Wald 2007), subtrees built
//! in parallel with `rayon::join`; the tree's shape depends only on the mesh, never on the
//! thread count. Layout: depth-first array (left child follows its parent), triangles
//! copied in leaf order as `(v0, e1, e2)` for cache-friendly Möller–Trumbore tests.
//! Promise: [`Bvh::intersect`] returns the nearest hit with `t_min < t < t_max` (ties on a
//! shared edge may go to either triangle); [`Bvh::occluded`] says whether any exists.

use crate::triangle::Tri;
use glam::Vec3;
use snowscape_core::{Aabb, Ray, TriMesh};

/// Bins per axis for the SAH sweep.
const BINS: usize = 12;
/// Leaves never hold more triangles than this.
const MAX_LEAF: usize = 8;
/// Above this many triangles a subtree is built on another rayon task.
const PAR_MIN: usize = 8192;

/// A ray–triangle hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit point.
    pub t: f32,
    /// Index of the triangle in the mesh.
    pub triangle: u32,
    /// Barycentric weight of corner 1.
    pub u: f32,
    /// Barycentric weight of corner 2.
    pub v: f32,
}

/// A flattened node: inner nodes have `count == 0`, left child at `self + 1`, right child at
/// `offset`; leaves hold triangles `offset .. offset + count` of the leaf order.
#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    offset: u32,
    max: Vec3,
    /// Triangle count (leaf) or 0; bits 30..31 hold the split axis of an inner node.
    count_axis: u32,
}

impl Node {
    #[inline(always)]
    fn count(&self) -> u32 {
        self.count_axis & 0x3FFF_FFFF
    }
    #[inline(always)]
    fn axis(&self) -> usize {
        (self.count_axis >> 30) as usize
    }
}

/// A triangle BVH over one mesh.
#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<Node>,
    tris: Vec<Tri>,
}

/// A triangle reference during the build.
#[derive(Clone, Copy)]
struct Prim {
    bounds: Aabb,
    centroid: Vec3,
    id: u32,
}

/// The build tree before flattening.
enum BuildNode {
    Leaf {
        bounds: Aabb,
        prims: Vec<u32>,
    },
    Inner {
        bounds: Aabb,
        axis: usize,
        kids: Box<[BuildNode; 2]>,
    },
}

fn area(b: &Aabb) -> f32 {
    if b.is_empty() {
        return 0.0;
    }
    let d = b.size();
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

impl Bvh {
    /// Builds the hierarchy over every triangle of `mesh`.
    pub fn build(mesh: &TriMesh) -> Bvh {
        let mut prims: Vec<Prim> = (0..mesh.len())
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                let bounds = Aabb::from_points([a, b, c]);
                Prim {
                    bounds,
                    centroid: bounds.center(),
                    id: t as u32,
                }
            })
            .collect();
        let mut nodes = Vec::with_capacity(2 * prims.len());
        let mut tris = Vec::with_capacity(prims.len());
        if prims.is_empty() {
            return Bvh { nodes, tris };
        }
        let (bounds, cb) = bounds_of(&prims);
        let root = build_rec(&mut prims, bounds, cb);
        flatten(&root, mesh, &mut nodes, &mut tris);
        Bvh { nodes, tris }
    }

    /// Number of nodes (for statistics).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Bounds of the whole mesh.
    pub fn bounds(&self) -> Aabb {
        self.nodes
            .first()
            .map(|n| Aabb::new(n.min, n.max))
            .unwrap_or(Aabb::EMPTY)
    }

    /// The nearest hit of `ray` with `t_min < t < t_max`. `mesh` must be the mesh the BVH
    /// was built from (triangles are stored in the BVH; the mesh is not read).
    pub fn intersect(&self, _mesh: &TriMesh, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        self.traverse::<false>(ray, t_min, t_max)
    }

    /// True when `ray` hits anything with `t_min < t < t_max` (any hit, for shadow rays).
    pub fn occluded(&self, _mesh: &TriMesh, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.traverse::<true>(ray, t_min, t_max).is_some()
    }

    #[inline]
    fn traverse<const ANY: bool>(&self, ray: &Ray, t_min: f32, mut t_max: f32) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = ray.dir.recip();
        let neg = [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0];
        let mut best: Option<Hit> = None;
        let mut stack = [0u32; 64];
        let mut top = 0usize;
        let mut node_id = 0u32;
        loop {
            let node = &self.nodes[node_id as usize];
            if slab(node, ray.origin, inv, t_min, t_max) {
                let count = node.count();
                if count > 0 {
                    for tri in &self.tris[node.offset as usize..(node.offset + count) as usize] {
                        if let Some((t, u, v)) = tri.intersect(ray, t_min, t_max) {
                            t_max = t;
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
                } else {
                    // Visit the near child first: the left one unless the ray runs toward -axis.
                    let (near, far) = if neg[node.axis()] {
                        (node.offset, node_id + 1)
                    } else {
                        (node_id + 1, node.offset)
                    };
                    if top < stack.len() {
                        stack[top] = far;
                        top += 1;
                    }
                    node_id = near;
                    continue;
                }
            }
            if top == 0 {
                break;
            }
            top -= 1;
            node_id = stack[top];
        }
        best
    }
}

/// Ray–box slab test against `[t_min, t_max]`.
#[inline(always)]
fn slab(n: &Node, o: Vec3, inv: Vec3, t_min: f32, t_max: f32) -> bool {
    let t0 = (n.min - o) * inv;
    let t1 = (n.max - o) * inv;
    // `min`/`max` of glam drop NaN from 0 · ∞ in favour of the other operand.
    let t_near = t0.min(t1).max_element().max(t_min);
    let t_far = t0.max(t1).min_element().min(t_max);
    t_near <= t_far
}

/// Bounds and centroid bounds of a set of triangle references.
fn bounds_of(prims: &[Prim]) -> (Aabb, Aabb) {
    prims.iter().fold((Aabb::EMPTY, Aabb::EMPTY), |(b, c), p| {
        (b.union(p.bounds), c.grow(p.centroid))
    })
}

/// Builds the subtree over `prims`, whose bounds and centroid bounds are `bounds`, `cb`.
fn build_rec(prims: &mut [Prim], bounds: Aabb, cb: Aabb) -> BuildNode {
    let leaf = |prims: &[Prim]| BuildNode::Leaf {
        bounds,
        prims: prims.iter().map(|p| p.id).collect(),
    };
    let n = prims.len();
    if n <= 2 {
        return leaf(prims);
    }
    let extent = cb.size();
    let scale = Vec3::select(
        extent.cmpgt(Vec3::ZERO),
        Vec3::splat(BINS as f32) / extent,
        Vec3::ZERO,
    );
    let bin_of =
        |c: Vec3, axis: usize| (((c[axis] - cb.min[axis]) * scale[axis]) as usize).min(BINS - 1);
    // One pass bins every triangle on all three axes: counts, boxes and centroid boxes.
    let mut counts = [[0usize; BINS]; 3];
    let mut boxes = [[Aabb::EMPTY; BINS]; 3];
    let mut cboxes = [[Aabb::EMPTY; BINS]; 3];
    for p in prims.iter() {
        for axis in 0..3 {
            let b = bin_of(p.centroid, axis);
            counts[axis][b] += 1;
            boxes[axis][b] = boxes[axis][b].union(p.bounds);
            cboxes[axis][b] = cboxes[axis][b].grow(p.centroid);
        }
    }
    // SAH sweep per axis: cost N_l A_l + N_r A_r of each bin boundary.
    let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, first bin on the right)
    for axis in 0..3 {
        if extent[axis].is_nan() || extent[axis] <= 0.0 {
            continue;
        }
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0usize; BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for i in (1..BINS).rev() {
            acc = acc.union(boxes[axis][i]);
            cnt += counts[axis][i];
            right_area[i] = area(&acc);
            right_count[i] = cnt;
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for i in 0..BINS - 1 {
            acc = acc.union(boxes[axis][i]);
            cnt += counts[axis][i];
            if cnt == 0 || right_count[i + 1] == 0 {
                continue;
            }
            let cost = cnt as f32 * area(&acc) + right_count[i + 1] as f32 * right_area[i + 1];
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, i + 1));
            }
        }
    }
    let node_area = area(&bounds).max(f32::MIN_POSITIVE);
    let (axis, mid, child_bounds) = match best {
        // Traversal cost 1, intersection cost 1 per triangle.
        Some((cost, axis, bin)) if n > MAX_LEAF || 1.0 + cost / node_area < n as f32 => {
            let mut mid = 0;
            for i in 0..n {
                if bin_of(prims[i].centroid, axis) < bin {
                    prims.swap(i, mid);
                    mid += 1;
                }
            }
            let fold = |r: std::ops::Range<usize>| {
                r.fold((Aabb::EMPTY, Aabb::EMPTY), |(b, c), i| {
                    (b.union(boxes[axis][i]), c.union(cboxes[axis][i]))
                })
            };
            (axis, mid, Some([fold(0..bin), fold(bin..BINS)]))
        }
        Some(_) => return leaf(prims),
        // All centroids coincide: split the list in the middle if it is too long.
        None if n > MAX_LEAF => (extent.max_position(), n / 2, None),
        None => return leaf(prims),
    };
    let (l, r) = prims.split_at_mut(mid);
    let [(bl, cl), (br, cr)] = child_bounds.unwrap_or_else(|| [bounds_of(l), bounds_of(r)]);
    let (a, b) = if n >= PAR_MIN {
        rayon::join(|| build_rec(l, bl, cl), || build_rec(r, br, cr))
    } else {
        (build_rec(l, bl, cl), build_rec(r, br, cr))
    };
    BuildNode::Inner {
        bounds,
        axis,
        kids: Box::new([a, b]),
    }
}

/// Writes the subtree depth-first; returns its node index.
fn flatten(b: &BuildNode, mesh: &TriMesh, nodes: &mut Vec<Node>, tris: &mut Vec<Tri>) -> u32 {
    let id = nodes.len() as u32;
    match b {
        BuildNode::Leaf { bounds, prims } => {
            nodes.push(Node {
                min: bounds.min,
                max: bounds.max,
                offset: tris.len() as u32,
                count_axis: prims.len() as u32,
            });
            for &t in prims {
                tris.push(Tri::of(mesh, t));
            }
        }
        BuildNode::Inner { bounds, axis, kids } => {
            nodes.push(Node {
                min: bounds.min,
                max: bounds.max,
                offset: 0,
                count_axis: (*axis as u32) << 30,
            });
            flatten(&kids[0], mesh, nodes, tris);
            let right = flatten(&kids[1], mesh, nodes, tris);
            nodes[id as usize].offset = right;
        }
    }
    id
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(mesh: &TriMesh, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for t in 0..mesh.len() {
            let tri = Tri::of(mesh, t as u32);
            if let Some((th, u, v)) = tri.intersect(ray, t_min, best.map_or(t_max, |h| h.t)) {
                best = Some(Hit {
                    t: th,
                    triangle: t as u32,
                    u,
                    v,
                });
            }
        }
        best
    }

    /// Random triangles in the unit cube, from a seed.
    fn soup(seed: u64, n: usize) -> TriMesh {
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407)
            | 1;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut m = TriMesh::default();
        for t in 0..n {
            let c = Vec3::new(next(), next(), next());
            for _ in 0..3 {
                m.positions
                    .push(c + 0.1 * Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5));
            }
            let i = 3 * t as u32;
            m.triangles.push([i, i + 1, i + 2]);
        }
        m
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn matches_brute_force(seed in 0u64..1000, n in 1usize..400,
                               o in prop::array::uniform3(-1.0f32..2.0), d in prop::array::uniform3(-1.0f32..1.0)) {
            let mesh = soup(seed, n);
            let bvh = Bvh::build(&mesh);
            let ray = Ray::new(Vec3::from(o), Vec3::from(d));
            prop_assume!(ray.dir.length() > 1e-3);
            let want = brute(&mesh, &ray, 0.0, f32::INFINITY);
            let got = bvh.intersect(&mesh, &ray, 0.0, f32::INFINITY);
            match (want, got) {
                (None, None) => {}
                (Some(w), Some(g)) => prop_assert!((w.t - g.t).abs() <= 1e-5 * w.t.abs().max(1.0), "{w:?} {g:?}"),
                (w, g) => prop_assert!(false, "brute {w:?} bvh {g:?}"),
            }
            prop_assert_eq!(want.is_some(), bvh.occluded(&mesh, &ray, 0.0, f32::INFINITY));
            if let Some(w) = want {
                // Limiting t_max just below the hit must hide it.
                prop_assert_eq!(brute(&mesh, &ray, 0.0, w.t * 0.999).map(|h| h.t), bvh.intersect(&mesh, &ray, 0.0, w.t * 0.999).map(|h| h.t));
            }
        }
    }

    #[test]
    fn barycentrics_locate_the_hit() {
        let mesh = TriMesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![],
            triangles: vec![[0, 1, 2]],
        };
        let bvh = Bvh::build(&mesh);
        let h = bvh
            .intersect(
                &mesh,
                &Ray::new(Vec3::new(0.2, 0.3, 1.0), -Vec3::Z),
                0.0,
                10.0,
            )
            .unwrap();
        assert!((h.t - 1.0).abs() < 1e-6 && (h.u - 0.2).abs() < 1e-6 && (h.v - 0.3).abs() < 1e-6);
        assert!(
            bvh.intersect(
                &mesh,
                &Ray::new(Vec3::new(0.2, 0.3, 1.0), -Vec3::Z),
                0.0,
                0.5
            )
            .is_none()
        );
    }
}
