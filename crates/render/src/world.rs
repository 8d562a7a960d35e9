//! What the rays hit: the snow mesh (in a [`LatticeGrid`], no tree to build) and the
//! obstacles (ground included, in a BVH), and the shading frame at a hit.
//!
//! Two structures rather than one merged mesh, so the (possibly large) snow mesh needs no
//! BVH build and a query can ask for obstacles only (the transmittance grid's shadow rays). Promise: the
//! nearest hit over both, a unit shading normal interpolated from the vertex normals (face
//! normal where a mesh has none) and turned toward the incoming ray.

use glam::{Vec2, Vec3};
use snowscape_core::{Aabb, Camera, Material, Ray, TriMesh};
use snowscape_geometry::{Bvh, Hit};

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

/// The obstacles (ground included) and the surround with their BVHs: everything a ray can
/// hit besides the snow cover, which does not depend on the snow's surface.
pub struct Obstacles<'a> {
    objects: TriMesh,
    object_of: Vec<u32>,
    objects_bvh: Bvh,
    surround: TriMesh,
    surround_bvh: Bvh,
    /// Where the surround cannot be (see [`SurroundBands`]).
    surround_bands: Option<SurroundBands>,
    materials: Vec<&'a Material>,
}

impl<'a> Obstacles<'a> {
    /// Merges the obstacles into one mesh and builds its BVH and the surround's.
    /// `surround` is the snow outside the domain (may be empty); `hole`, if given, is an xz
    /// rectangle (min, max) that no surround triangle enters (the domain's) with the distance
    /// beyond which the surround has settled to its level depth, so rays that keep away from
    /// it skip the surround's BVH.
    pub fn new(
        objects: &'a [RenderObject],
        surround: TriMesh,
        hole: Option<((Vec2, Vec2), f32)>,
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
        let (objects_bvh, surround_bvh) =
            rayon::join(|| Bvh::build(&merged), || Bvh::build(&surround));
        let surround_bands = hole.and_then(|(h, reach)| SurroundBands::new(&surround, h, reach));
        Self {
            objects: merged,
            object_of,
            objects_bvh,
            surround,
            surround_bvh,
            surround_bands,
            materials: objects.iter().map(|o| &o.material).collect(),
        }
    }

    /// Replaces the surround (and its BVH and bands, as in [`Obstacles::new`]).
    pub fn set_surround(&mut self, surround: TriMesh, hole: Option<((Vec2, Vec2), f32)>) {
        self.surround_bvh = Bvh::build(&surround);
        self.surround_bands = hole.and_then(|(h, reach)| SurroundBands::new(&surround, h, reach));
        self.surround = surround;
    }

    /// False when the ray cannot meet the surround in `(t_min, t_max)`.
    #[inline]
    fn may_hit_surround(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        match &self.surround_bands {
            Some(b) => b.may_hit(ray, t_min, t_max),
            None => !self.surround.is_empty(),
        }
    }

    /// True when an obstacle (not snow, not the surround) lies on the ray in `(t_min, t_max)`.
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.objects_bvh.occluded(&self.objects, ray, t_min, t_max)
    }
}

/// First hits along the camera's pixel-centre rays, per ray, found by projection
/// ([`World::primary_hits`]); `None` for a mesh where it does not apply.
pub struct PrimaryHits {
    /// The snow mesh's.
    pub snow: Option<Vec<Option<Hit>>>,
    /// The obstacles'.
    pub objects: Option<Vec<Option<Hit>>>,
    /// The surround's.
    pub surround: Option<Vec<Option<Hit>>>,
}

/// Two boxes the surround's triangles keep out of, for skipping its BVH: the inner
/// triangles (those reaching into the rectangle `mid`) lie outside the rectangle `hole`
/// (the domain's) at heights `inner_y`; the others lie outside `mid` at heights `outer_y`
/// (a thin band where the surround has settled to a level depth). Rectangles are xz
/// (`x, z` in a [`Vec2`]), shrunk by a hair against rounding.
#[derive(Clone, Copy, Debug)]
struct SurroundBands {
    hole: (Vec2, Vec2),
    inner_y: (f32, f32),
    mid: (Vec2, Vec2),
    outer_y: (f32, f32),
}

impl SurroundBands {
    fn new(surround: &TriMesh, hole: (Vec2, Vec2), reach: f32) -> Option<Self> {
        if surround.is_empty() {
            return None;
        }
        let eps = 1e-4 * (1.0 + (hole.1 - hole.0).max_element() + reach);
        let mid = (hole.0 - Vec2::splat(reach), hole.1 + Vec2::splat(reach));
        let (mut inner_y, mut outer_y) = (
            (f32::INFINITY, f32::NEG_INFINITY),
            (f32::INFINITY, f32::NEG_INFINITY),
        );
        for t in 0..surround.len() {
            let b = Aabb::from_points(surround.corners(t));
            let reaches_mid =
                b.max.x > mid.0.x && b.min.x < mid.1.x && b.max.z > mid.0.y && b.min.z < mid.1.y;
            let y = if reaches_mid {
                &mut inner_y
            } else {
                &mut outer_y
            };
            *y = (y.0.min(b.min.y), y.1.max(b.max.y));
        }
        let grow = |(lo, hi): (f32, f32)| (lo - eps, hi + eps);
        let shrink = |(lo, hi): (Vec2, Vec2)| (lo + Vec2::splat(eps), hi - Vec2::splat(eps));
        Some(Self {
            hole: shrink(hole),
            inner_y: grow(inner_y),
            mid: shrink(mid),
            outer_y: grow(outer_y),
        })
    }

    /// False when the ray's part in `(t_min, t_max)` cannot meet the surround.
    #[inline]
    fn may_hit(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        // The part of the ray within a height band stays over a rectangle: both ends over
        // it (the rectangle is convex), or no part at all.
        let stays_over = |(y_lo, y_hi): (f32, f32), (lo, hi): (Vec2, Vec2)| {
            let (oy, dy) = (ray.origin.y, ray.dir.y);
            let (mut a, mut b) = (t_min, t_max);
            if dy != 0.0 {
                let (t0, t1) = ((y_lo - oy) / dy, (y_hi - oy) / dy);
                a = a.max(t0.min(t1));
                b = b.min(t0.max(t1));
            } else if oy < y_lo || oy > y_hi {
                return true;
            }
            // Also true when a or b is NaN.
            if a.partial_cmp(&b).is_none_or(|o| o.is_gt()) {
                return true;
            }
            if !b.is_finite() {
                return false;
            }
            let over = |t: f32| {
                let p = ray.at(t);
                p.x > lo.x && p.x < hi.x && p.z > lo.y && p.z < hi.y
            };
            over(a) && over(b)
        };
        !(stays_over(self.inner_y, self.hole) && stays_over(self.outer_y, self.mid))
    }
}

/// The snow and obstacle meshes with their ray-casting structures.
pub struct World<'a> {
    snow: &'a TriMesh,
    snow_grid: LatticeGrid,
    obstacles: Obstacles<'a>,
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
        let (snow_grid, obstacles) = rayon::join(
            || LatticeGrid::build(snow, anchor, h),
            || Obstacles::new(objects, surround, None),
        );
        Self::from_parts(snow, snow_grid, obstacles)
    }

    /// The world of a snow mesh already bucketed into `snow_grid` and the obstacles.
    pub fn from_parts(snow: &'a TriMesh, snow_grid: LatticeGrid, obstacles: Obstacles<'a>) -> Self {
        Self {
            snow,
            snow_grid,
            obstacles,
        }
    }

    /// Material of obstacle `n`.
    pub fn material(&self, n: u32) -> &Material {
        self.obstacles.materials[n as usize]
    }

    /// Number of snow triangles.
    pub fn snow_triangles(&self) -> usize {
        self.snow.triangles.len()
    }

    /// Nearest hit in `(t_min, t_max)`.
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<SurfaceHit> {
        let s = self.snow_grid.intersect(ray, t_min, t_max);
        self.intersect_known(ray, t_min, t_max, s, None, None)
    }

    /// The first hits of the snow mesh and of the obstacles along the camera's pixel-centre
    /// `rays` (see [`crate::primary`]); `None` for a mesh where the projection does not hold.
    pub fn primary_hits(&self, camera: &Camera, rays: &[Ray]) -> PrimaryHits {
        let ob = &self.obstacles;
        let (snow, (objects, surround)) = rayon::join(
            || crate::primary::primary_hits(self.snow, camera, rays),
            || {
                rayon::join(
                    || crate::primary::primary_hits(&ob.objects, camera, rays),
                    || crate::primary::primary_hits(&ob.surround, camera, rays),
                )
            },
        );
        PrimaryHits {
            snow,
            objects,
            surround,
        }
    }

    /// [`World::intersect`] for the `i`-th ray of [`World::primary_hits`] (any ray when the
    /// hints are `None`): the known first hits stand in for the walks they replace.
    pub fn intersect_primary(&self, ray: &Ray, hits: &PrimaryHits, i: usize) -> Option<SurfaceHit> {
        let s = match &hits.snow {
            Some(h) => h[i],
            None => self.snow_grid.intersect(ray, 0.0, f32::INFINITY),
        };
        let known = |h: &Option<Vec<Option<Hit>>>| h.as_ref().map(|h| h[i]);
        self.intersect_known(
            ray,
            0.0,
            f32::INFINITY,
            s,
            known(&hits.objects),
            known(&hits.surround),
        )
    }

    /// [`World::intersect`] with the snow's nearest hit in `(t_min, t_max)` known, and, when
    /// given, the obstacles' and the surround's nearest hits beyond `t_min` on the whole ray.
    fn intersect_known(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        s: Option<Hit>,
        objects: Option<Option<Hit>>,
        surround: Option<Option<Hit>>,
    ) -> Option<SurfaceHit> {
        let t_sur_max = s.as_ref().map_or(t_max, |h| h.t);
        // With the obstacles' nearest hit known, the surround matters only before it.
        let t_known = objects
            .flatten()
            .filter(|h| h.t > t_min)
            .map_or(t_sur_max, |h| h.t.min(t_sur_max));
        let ob = &self.obstacles;
        let r = match surround {
            Some(r) => r.filter(|h| h.t > t_min && h.t < t_known),
            None if ob.may_hit_surround(ray, t_min, t_known) => {
                ob.surround_bvh.intersect(&ob.surround, ray, t_min, t_known)
            }
            None => None,
        };
        let t_obj_max = r.as_ref().map_or(t_sur_max, |h| h.t);
        let o = match objects {
            Some(o) => o.filter(|h| h.t > t_min && h.t < t_obj_max),
            None => ob.objects_bvh.intersect(&ob.objects, ray, t_min, t_obj_max),
        };
        match (s, o) {
            (_, Some(h)) => Some(self.frame(
                ray,
                &ob.objects,
                h.t,
                h.triangle as usize,
                h.u,
                h.v,
                Surface::Object(ob.object_of[h.triangle as usize]),
            )),
            (_, None) if r.is_some() => r.map(|h| {
                self.frame(
                    ray,
                    &ob.surround,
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
        let ob = &self.obstacles;
        ob.objects_bvh.occluded(&ob.objects, ray, t_min, t_max)
            || self.snow_grid.occluded(ray, t_min, t_max)
            || (ob.may_hit_surround(ray, t_min, t_max)
                && ob.surround_bvh.occluded(&ob.surround, ray, t_min, t_max))
    }

    /// Ray parameter of the nearest obstacle (not snow) hit in `(t_min, t_max)`.
    pub fn first_object_hit(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let ob = &self.obstacles;
        ob.objects_bvh
            .intersect(&ob.objects, ray, t_min, t_max)
            .map(|h| h.t)
    }

    /// The nearest obstacle (not snow) hit in `(t_min, t_max)`: its ray parameter and the
    /// obstacle's index in the input.
    pub fn first_object(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<(f32, u32)> {
        let ob = &self.obstacles;
        ob.objects_bvh
            .intersect(&ob.objects, ray, t_min, t_max)
            .map(|h| (h.t, ob.object_of[h.triangle as usize]))
    }

    /// True when an obstacle (not snow) lies on the ray in `(t_min, t_max)`.
    pub fn occluded_by_objects(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.obstacles.occluded(ray, t_min, t_max)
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
