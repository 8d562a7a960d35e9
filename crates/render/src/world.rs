//! What the rays hit: the snow mesh (in a [`LatticeGrid`], no tree to build) and the
//! obstacles (ground included, in a BVH), and the shading frame at a hit.
//!
//! Two structures rather than one merged mesh, so the (possibly large) snow mesh needs no
//! BVH build and a query can ask for obstacles only (the transmittance grid's shadow rays). Promise: the
//! nearest hit over both, a unit shading normal interpolated from the vertex normals (face
//! normal where a mesh has none) and turned toward the incoming ray.

use glam::Vec3;
use snowscape_core::{Material, Ray, TriMesh};
use snowscape_geometry::Bvh;

use crate::lattice::LatticeGrid;

use crate::RenderObject;

/// Which surface a ray hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Surface {
    /// The snow cover.
    Snow,
    /// Obstacle (or ground) number `n` of the input.
    Object(u32),
    /// The snow of the surround, outside the domain ([`crate::surround`]).
    Surround,
}

/// A ray's nearest hit with its shading frame.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    /// Ray parameter.
    pub t: f32,
    /// Hit point.
    pub p: Vec3,
    /// Unit shading normal, on the side the ray came from.
    pub n: Vec3,
    /// Unit geometric normal, on the side the ray came from.
    pub n_g: Vec3,
    /// True when the ray hit the outside (front) of the surface.
    pub front: bool,
    /// What was hit.
    pub what: Surface,
}

/// The snow and obstacle meshes with their ray-casting structures.
pub struct World<'a> {
    snow: &'a TriMesh,
    snow_grid: LatticeGrid,
    objects: TriMesh,
    object_of: Vec<u32>,
    objects_bvh: Bvh,
    surround: TriMesh,
    surround_bvh: Bvh,
    materials: Vec<&'a Material>,
}

impl<'a> World<'a> {
    /// Buckets the snow mesh into the cells of the sample lattice through `anchor` with edge
    /// `h` (for a marching-tetrahedra mesh of a grid: a voxel centre and the voxel edge) and
    /// builds the obstacles' BVH.
    /// `surround` is the snow outside the domain (may be empty).
    pub fn new(
        snow: &'a TriMesh,
        anchor: Vec3,
        h: f32,
        objects: &'a [RenderObject],
        surround: TriMesh,
    ) -> Self {
        let mut merged = TriMesh::default();
        let mut object_of = Vec::new();
        for (n, o) in objects.iter().enumerate() {
            let mut m = o.mesh.clone();
            if m.normals.len() != m.positions.len() {
                m.compute_normals();
            }
            merged.append(&m);
            object_of.extend(std::iter::repeat_n(n as u32, m.triangles.len()));
        }
        let (snow_grid, (objects_bvh, surround_bvh)) = rayon::join(
            || LatticeGrid::build(snow, anchor, h),
            || rayon::join(|| Bvh::build(&merged), || Bvh::build(&surround)),
        );
        let materials = objects.iter().map(|o| &o.material).collect();
        Self {
            snow,
            snow_grid,
            objects: merged,
            object_of,
            objects_bvh,
            surround,
            surround_bvh,
            materials,
        }
    }

    /// Material of obstacle `n`.
    pub fn material(&self, n: u32) -> &Material {
        self.materials[n as usize]
    }

    /// Number of snow triangles.
    pub fn snow_triangles(&self) -> usize {
        self.snow.triangles.len()
    }

    /// Nearest hit in `(t_min, t_max)`.
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<SurfaceHit> {
        let s = self.snow_grid.intersect(ray, t_min, t_max);
        let t_sur_max = s.as_ref().map_or(t_max, |h| h.t);
        let r = self
            .surround_bvh
            .intersect(&self.surround, ray, t_min, t_sur_max);
        let t_obj_max = r.as_ref().map_or(t_sur_max, |h| h.t);
        let o = self
            .objects_bvh
            .intersect(&self.objects, ray, t_min, t_obj_max);
        match (s, o) {
            (_, Some(h)) => Some(self.frame(
                ray,
                &self.objects,
                h.t,
                h.triangle as usize,
                h.u,
                h.v,
                Surface::Object(self.object_of[h.triangle as usize]),
            )),
            (_, None) if r.is_some() => r.map(|h| {
                self.frame(
                    ray,
                    &self.surround,
                    h.t,
                    h.triangle as usize,
                    h.u,
                    h.v,
                    Surface::Surround,
                )
            }),
            (Some(h), None) => Some(self.frame(
                ray,
                self.snow,
                h.t,
                h.triangle as usize,
                h.u,
                h.v,
                Surface::Snow,
            )),
            (None, None) => None,
        }
    }

    /// True when anything lies on the ray in `(t_min, t_max)`.
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.objects_bvh.occluded(&self.objects, ray, t_min, t_max)
            || self.snow_grid.occluded(ray, t_min, t_max)
            || self
                .surround_bvh
                .occluded(&self.surround, ray, t_min, t_max)
    }

    /// Ray parameter of the nearest obstacle (not snow) hit in `(t_min, t_max)`.
    pub fn first_object_hit(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        self.objects_bvh
            .intersect(&self.objects, ray, t_min, t_max)
            .map(|h| h.t)
    }

    /// True when an obstacle (not snow) lies on the ray in `(t_min, t_max)`.
    pub fn occluded_by_objects(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.objects_bvh.occluded(&self.objects, ray, t_min, t_max)
    }

    #[allow(clippy::too_many_arguments)]
    fn frame(
        &self,
        ray: &Ray,
        mesh: &TriMesh,
        t: f32,
        tri: usize,
        u: f32,
        v: f32,
        what: Surface,
    ) -> SurfaceHit {
        let [a, b, c] = mesh.corners(tri);
        let n_face = (b - a).cross(c - a).normalize_or(Vec3::Y);
        let n_s = if mesh.normals.len() == mesh.positions.len() {
            let [ia, ib, ic] = mesh.triangles[tri].map(|i| i as usize);
            ((1.0 - u - v) * mesh.normals[ia] + u * mesh.normals[ib] + v * mesh.normals[ic])
                .normalize_or(n_face)
        } else {
            n_face
        };
        let front = n_face.dot(ray.dir) < 0.0;
        let sign = if front { 1.0 } else { -1.0 };
        let n_g = sign * n_face;
        let mut n = sign * n_s;
        // Keep the shading normal on the geometric side (interpolated normals at silhouettes).
        if n.dot(ray.dir) > 0.0 {
            n = (n - ray.dir * (n.dot(ray.dir) + 1e-3)).normalize_or(n_g);
        }
        SurfaceHit {
            t,
            p: ray.at(t),
            n,
            n_g,
            front,
            what,
        }
    }
}
