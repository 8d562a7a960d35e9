//! Inside tests for triangle meshes by the generalized winding number (Jacobson, Kavan and
//! Sorkine-Hornung 2013), accelerated with the "fast winding number" dipole approximation
//! over a bounding-volume tree (Barill, Dickson, Schmidt, Levin and Jacobson 2018).
//!
//! Promise: `w(q) = (1/4π) Σ_t Ω_t(q)` is 1 inside and 0 outside a closed outward-wound
//! mesh and degrades gracefully where the mesh has holes; a point is inside when
//! `w ≥ 0.5`. [`MeshInside::winding_number`] differs from the exact sum only by the
//! far-field truncation (clusters farther than β times their radius are replaced by a
//! dipole: `Ω ≈ N · (p̃ − q) / |p̃ − q|³`, `N = Σ a_t n_t`, Barill et al. eq. 11, first order).

use glam::{DVec3, Vec3};
use snowscape_core::{Aabb, TriMesh};

/// Triangles per leaf.
const LEAF: usize = 8;
/// Far-field acceptance ratio β: a cluster of radius r is approximated beyond β r.
const BETA: f64 = 2.5;

/// Signed solid angle of triangle `(a, b, c)` seen from `q`, positive when `q` sees its back
/// (the outward side faces away), by Van Oosterom and Strackee (1983).
#[inline]
pub fn solid_angle(a: Vec3, b: Vec3, c: Vec3, q: Vec3) -> f64 {
    let (a, b, c) = ((a - q).as_dvec3(), (b - q).as_dvec3(), (c - q).as_dvec3());
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let det = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * det.atan2(den)
}

/// The exact generalized winding number of `q` with respect to `mesh` (O(n)).
pub fn winding_number_exact(mesh: &TriMesh, q: Vec3) -> f64 {
    let sum: f64 = (0..mesh.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            solid_angle(a, b, c, q)
        })
        .sum();
    sum / (4.0 * std::f64::consts::PI)
}

/// A cluster of triangles with its dipole moment.
#[derive(Clone, Debug)]
struct Node {
    bounds: Aabb,
    /// Area-weighted centre of the cluster.
    center: DVec3,
    /// Radius of the sphere about `center` holding every corner.
    radius: f64,
    /// `Σ a_t n_t` (half the cross products).
    normal: DVec3,
    /// Children (inner node) or `[first, count]` triangle range (leaf).
    kids: [u32; 2],
    leaf: bool,
}

/// A mesh prepared for many inside queries: a tree of triangle clusters with their dipoles.
#[derive(Clone, Debug)]
pub struct MeshInside {
    corners: Vec<[Vec3; 3]>,
    nodes: Vec<Node>,
}

impl MeshInside {
    /// Builds the tree (median splits on the longest axis of centroid bounds).
    pub fn new(mesh: &TriMesh) -> Self {
        let corners: Vec<[Vec3; 3]> = (0..mesh.len()).map(|t| mesh.corners(t)).collect();
        let mut order: Vec<u32> = (0..corners.len() as u32).collect();
        let mut nodes = Vec::new();
        if !corners.is_empty() {
            build(&corners, &mut order, 0, &mut nodes);
        }
        let corners = order.iter().map(|&t| corners[t as usize]).collect();
        Self { corners, nodes }
    }

    /// The (approximate, see the module) winding number of `q`.
    pub fn winding_number(&self, q: Vec3) -> f64 {
        if self.nodes.is_empty() {
            return 0.0;
        }
        let qd = q.as_dvec3();
        let mut sum = 0.0;
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            let d = node.center - qd;
            let dist2 = d.length_squared();
            if dist2 > (BETA * node.radius).powi(2) && !node.bounds.contains(q) {
                // Far field: first-order dipole.
                sum += node.normal.dot(d) / (dist2 * dist2.sqrt());
            } else if node.leaf {
                let [first, count] = node.kids;
                for tri in &self.corners[first as usize..(first + count) as usize] {
                    sum += solid_angle(tri[0], tri[1], tri[2], q);
                }
            } else if top + 2 <= stack.len() {
                stack[top] = node.kids[0];
                stack[top + 1] = node.kids[1];
                top += 2;
            }
        }
        sum / (4.0 * std::f64::consts::PI)
    }

    /// True when `q` is inside (winding number ≥ 0.5).
    #[inline]
    pub fn contains(&self, q: Vec3) -> bool {
        self.winding_number(q) >= 0.5
    }
}

/// Builds the subtree over `order[..]` (triangle ids, starting at `offset` in the final
/// order) and returns its node index.
fn build(corners: &[[Vec3; 3]], order: &mut [u32], offset: u32, nodes: &mut Vec<Node>) -> u32 {
    let id = nodes.len() as u32;
    // Moments of the cluster.
    let mut area_sum = 0.0;
    let mut center = DVec3::ZERO;
    let mut normal = DVec3::ZERO;
    let mut bounds = Aabb::EMPTY;
    let mut cbounds = Aabb::EMPTY;
    for &t in order.iter() {
        let [a, b, c] = corners[t as usize];
        let n = 0.5 * (b - a).as_dvec3().cross((c - a).as_dvec3());
        let area = n.length();
        let centroid = (a + b + c).as_dvec3() / 3.0;
        area_sum += area;
        center += area * centroid;
        normal += n;
        bounds = bounds.grow(a).grow(b).grow(c);
        cbounds = cbounds.grow(centroid.as_vec3());
    }
    center = if area_sum > 0.0 {
        center / area_sum
    } else {
        bounds.center().as_dvec3()
    };
    let radius = order
        .iter()
        .flat_map(|&t| corners[t as usize])
        .map(|p| (p.as_dvec3() - center).length())
        .fold(0.0, f64::max);
    nodes.push(Node {
        bounds,
        center,
        radius,
        normal,
        kids: [offset, order.len() as u32],
        leaf: true,
    });
    if order.len() <= LEAF {
        return id;
    }
    // Median split on the longest centroid axis.
    let axis = cbounds.size().max_position();
    let key = |t: &u32| {
        let [a, b, c] = corners[*t as usize];
        (a + b + c)[axis]
    };
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |x, y| key(x).total_cmp(&key(y)));
    let (left, right) = order.split_at_mut(mid);
    let l = build(corners, left, offset, nodes);
    let r = build(corners, right, offset + mid as u32, nodes);
    let n = &mut nodes[id as usize];
    n.kids = [l, r];
    n.leaf = false;
    id
}
