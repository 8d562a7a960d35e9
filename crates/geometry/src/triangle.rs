//! One triangle prepared for ray tests, and the Möller–Trumbore intersection: shared by
//! every ray structure (the obstacle BVH, the renderer's snow lattice) so all of them hit
//! exactly the same points.

use glam::Vec3;
use snowscape_core::{Ray, TriMesh};

/// A triangle as first corner plus two edge vectors, with its index in the mesh. Made by
/// [`Tri::new`] (or [`Tri::of`]), the one place its edges are computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tri {
    /// Corner 0.
    v0: Vec3,
    /// Corner 1 − corner 0.
    e1: Vec3,
    /// Corner 2 − corner 0.
    e2: Vec3,
    /// Index of the triangle in its mesh.
    pub id: u32,
}

impl Tri {
    /// The triangle with corners `a`, `b`, `c` (in the mesh's order) and index `id` in its
    /// mesh, prepared for [`Tri::intersect`]: corner `a` and the edges `b − a`, `c − a`.
    #[inline]
    pub fn new(a: Vec3, b: Vec3, c: Vec3, id: u32) -> Tri {
        Tri {
            v0: a,
            e1: b - a,
            e2: c - a,
            id,
        }
    }

    /// Triangle `id` of `mesh`.
    #[inline]
    pub fn of(mesh: &TriMesh, id: u32) -> Tri {
        let [a, b, c] = mesh.corners(id as usize);
        Tri::new(a, b, c, id)
    }

    /// Möller–Trumbore (1997) with inclusive edges, so a ray through a shared edge hits:
    /// `(t, u, v)` with `t_min < t < t_max` and barycentrics of corners 1 and 2.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
        let p = ray.dir.cross(self.e2);
        let det = self.e1.dot(p);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv_det = 1.0 / det;
        let s = ray.origin - self.v0;
        let u = s.dot(p) * inv_det;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let q = s.cross(self.e1);
        let v = ray.dir.dot(q) * inv_det;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let t = self.e2.dot(q) * inv_det;
        (t > t_min && t < t_max).then_some((t, u, v))
    }
}
