//! First hits along the camera's pixel-centre rays, found by projecting the triangles onto
//! the image rather than walking each ray through the lattice or a BVH.
//!
//! Each triangle is clipped to the camera's viewing pyramid (grown by a hair), projected
//! through the pinhole, and, row by row, the pixel centres within its span (grown by a small
//! margin) are tested with the very ray–triangle test the lattice and the BVH use
//! ([`snowscape_geometry::Tri::intersect`], on the ray of [`Camera::ray`]); each pixel keeps
//! its nearest hit. A camera ray's hit point lies in the pyramid and projects onto its own
//! pixel centre, so no hit is missed by the clipping or the spans. Promise: for every pixel,
//! the nearest hit `(triangle, t, u, v)` with `t > 0` of the ray through its centre, as a
//! brute-force test of every triangle finds it (on an exact tie of `t` the smaller triangle
//! index). Deterministic: each pixel's result is the minimum over a fixed set of tests,
//! whatever the thread count.

use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{Camera, Ray, TriMesh};
use snowscape_geometry::{Hit, Tri};

use crate::lattice::floor_i;

/// A clip plane's signed value at a point and the scale of its rounding error.
type PlaneFn = fn(&View, Vec3) -> (f32, f32);

/// Pixels of margin around a projected triangle's spans (rounding of the projection).
const MARGIN: f32 = 1e-2;

/// Nearer of two hits (the smaller triangle index on equal `t`).
#[inline]
fn nearer(a: Option<Hit>, b: Option<Hit>) -> Option<Hit> {
    match (a, b) {
        (Some(x), Some(y)) => Some(if (y.t, y.triangle) < (x.t, x.triangle) {
            y
        } else {
            x
        }),
        (x, None) => x,
        (None, y) => y,
    }
}

/// The rays through the pixel centres, row by row from the top (exactly [`Camera::ray`]).
pub fn pixel_rays(camera: &Camera) -> Vec<Ray> {
    let (w, h) = (camera.width as usize, camera.height as usize);
    (0..w * h)
        .into_par_iter()
        .map(|i| camera.ray((i % w) as f32 + 0.5, (i / w) as f32 + 0.5))
        .collect()
}

/// The camera as the projection sees it.
struct View {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    /// Half-extents of the image plane at unit depth (x, y).
    ax: f32,
    ay: f32,
    w: usize,
    h: usize,
}

impl View {
    fn new(camera: &Camera) -> Self {
        let (right, up, forward) = camera.frame();
        let ay = (0.5 * camera.fov.to_radians()).tan();
        Self {
            eye: camera.position,
            right,
            up,
            forward,
            ax: ay * camera.width as f32 / camera.height as f32,
            ay,
            w: camera.width as usize,
            h: camera.height as usize,
        }
    }

    /// Camera-space coordinates (right, up, forward).
    #[inline]
    fn to_camera(&self, p: Vec3) -> Vec3 {
        let d = p - self.eye;
        Vec3::new(d.dot(self.right), d.dot(self.up), d.dot(self.forward))
    }

    /// The triangle `c` (camera space) clipped to the viewing pyramid grown by a hair:
    /// `|x| ≤ ax z`, `|y| ≤ ay z`. At most 7 corners.
    fn clip(&self, c: [Vec3; 3], out: &mut Vec<Vec3>, scratch: &mut Vec<Vec3>) {
        out.clear();
        out.extend_from_slice(&c);
        // Plane values s(v) ≥ 0 inside: (ax z − x), (ax z + x), (ay z − y), (ay z + y).
        let planes: [PlaneFn; 4] = [
            |v, p| (v.ax * p.z - p.x, v.ax * p.z.abs() + p.x.abs()),
            |v, p| (v.ax * p.z + p.x, v.ax * p.z.abs() + p.x.abs()),
            |v, p| (v.ay * p.z - p.y, v.ay * p.z.abs() + p.y.abs()),
            |v, p| (v.ay * p.z + p.y, v.ay * p.z.abs() + p.y.abs()),
        ];
        for plane in planes {
            if out.is_empty() {
                return;
            }
            scratch.clear();
            let s = |p: Vec3| {
                let (d, mag) = plane(self, p);
                d + 1e-5 * mag
            };
            for i in 0..out.len() {
                let (p, q) = (out[i], out[(i + 1) % out.len()]);
                let (sp, sq) = (s(p), s(q));
                if sp >= 0.0 {
                    scratch.push(p);
                }
                if (sp >= 0.0) != (sq >= 0.0) {
                    let t = sp / (sp - sq);
                    scratch.push(p + (q - p) * t);
                }
            }
            std::mem::swap(out, scratch);
        }
    }
}

/// The nearest hit with `t > 0` of `mesh` along each of `rays` (the camera's pixel-centre
/// rays, as [`pixel_rays`] makes them), or `None` when `rays` do not match the camera.
pub fn primary_hits(mesh: &TriMesh, camera: &Camera, rays: &[Ray]) -> Option<Vec<Option<Hit>>> {
    let view = View::new(camera);
    let (w, h) = (view.w, view.h);
    if rays.len() != w * h || w == 0 || h == 0 || camera.is_degenerate() {
        return None;
    }
    let cam: Vec<Vec3> = mesh
        .positions
        .par_iter()
        .map(|&p| view.to_camera(p))
        .collect();
    let (kx, ky) = (0.5 * w as f32 / view.ax, 0.5 * h as f32 / view.ay);
    let project = |p: &Vec3| {
        [
            p.x / p.z * kx + 0.5 * w as f32,
            0.5 * h as f32 - p.y / p.z * ky,
        ]
    };
    // Image positions of the corners inside the pyramid (NaN marks the others).
    let img: Vec<[f32; 2]> = cam
        .par_iter()
        .map(|p| {
            if p.z > 0.0 && p.x.abs() <= view.ax * p.z && p.y.abs() <= view.ay * p.z {
                project(p)
            } else {
                [f32::NAN; 2]
            }
        })
        .collect();
    let n_tris = mesh.triangles.len();
    let threads = rayon::current_num_threads().max(1);
    let chunk = n_tris.div_ceil(threads).max(1 << 14);
    let buffers: Vec<Vec<Option<Hit>>> = mesh
        .triangles
        .par_chunks(chunk)
        .enumerate()
        .map(|(c, tris)| {
            let mut best: Vec<Option<Hit>> = vec![None; w * h];
            let (mut poly, mut scratch) = (Vec::with_capacity(8), Vec::with_capacity(8));
            let mut px: Vec<[f32; 2]> = Vec::with_capacity(8);
            // Pixel x's centre is x + 0.5: the centres within lo ..= hi (grown by the margin).
            let centres = |lo: f32, hi: f32, n: usize| {
                (
                    (-floor_i(0.5 + MARGIN - lo)).max(0),
                    floor_i(hi - 0.5 + MARGIN).min(n as i32 - 1),
                )
            };
            for (i, t) in tris.iter().enumerate() {
                let [ia, ib, ic] = t.map(|v| img[v as usize]);
                let id = (c * chunk + i) as u32;
                let tri = || {
                    let [a, b, cc] = t.map(|v| mesh.positions[v as usize]);
                    Tri::new(a, b, cc, id)
                };
                let mut test = |tri: &Tri, y: i32, x0: i32, x1: i32| {
                    for x in x0..=x1 {
                        let at = y as usize * w + x as usize;
                        let t_max = best[at].map_or(f32::INFINITY, |h| h.t);
                        if let Some((t, u, v)) = tri.intersect(&rays[at], 0.0, t_max) {
                            best[at] = Some(Hit {
                                t,
                                triangle: id,
                                u,
                                v,
                            });
                        }
                    }
                };
                if !(ia[0].is_nan() || ib[0].is_nan() || ic[0].is_nan()) {
                    // The usual case: wholly in view, and small.
                    let (x0, x1) =
                        centres(ia[0].min(ib[0]).min(ic[0]), ia[0].max(ib[0]).max(ic[0]), w);
                    let (y0, y1) =
                        centres(ia[1].min(ib[1]).min(ic[1]), ia[1].max(ib[1]).max(ic[1]), h);
                    if x0 > x1 || y0 > y1 {
                        continue;
                    }
                    let tri = tri();
                    if y1 - y0 < 2 {
                        for y in y0..=y1 {
                            test(&tri, y, x0, x1);
                        }
                    } else {
                        let p = [ia, ib, ic];
                        for y in y0..=y1 {
                            let (lo, hi) = span(&p, y as f32 + 0.5, MARGIN);
                            let (a, b) = centres(lo, hi, w);
                            test(&tri, y, a, b);
                        }
                    }
                    continue;
                }
                let corners = t.map(|v| cam[v as usize]);
                // Behind the eye or beyond a side of the pyramid: no camera ray meets it.
                let beyond = |f: &dyn Fn(&Vec3) -> f32| corners.iter().all(|p| f(p) < -1e-6);
                if beyond(&|p| p.z)
                    || beyond(&|p| view.ax * p.z.abs() - p.x)
                    || beyond(&|p| view.ax * p.z.abs() + p.x)
                    || beyond(&|p| view.ay * p.z.abs() - p.y)
                    || beyond(&|p| view.ay * p.z.abs() + p.y)
                {
                    continue;
                }
                view.clip(corners, &mut poly, &mut scratch);
                if poly.is_empty() {
                    continue;
                }
                let tri = tri();
                // A corner at the eye (depth 0) spans the whole image.
                if poly.iter().any(|p| p.z <= 1e-12) {
                    for y in 0..h as i32 {
                        test(&tri, y, 0, w as i32 - 1);
                    }
                    continue;
                }
                px.clear();
                px.extend(poly.iter().map(project));
                let (y_lo, y_hi) = px
                    .iter()
                    .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), q| {
                        (a.min(q[1]), b.max(q[1]))
                    });
                let (y0, y1) = centres(y_lo, y_hi, h);
                for y in y0..=y1 {
                    let (lo, hi) = span(&px, y as f32 + 0.5, MARGIN);
                    let (a, b) = centres(lo, hi, w);
                    test(&tri, y, a, b);
                }
            }
            best
        })
        .collect();
    // The nearest over the chunks, per pixel.
    let mut it = buffers.into_iter();
    let mut out = it.next().unwrap_or_else(|| vec![None; w * h]);
    for other in it {
        out.par_iter_mut()
            .zip(other.par_iter())
            .for_each(|(a, &b)| *a = nearer(*a, b));
    }
    Some(out)
}

/// The x-extent of the convex polygon `p` (image positions) within the strip
/// `yc − m ..= yc + m`; empty (`lo > hi`) when it misses the strip.
#[inline]
fn span(p: &[[f32; 2]], yc: f32, m: f32) -> (f32, f32) {
    let (y_a, y_b) = (yc - m, yc + m);
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for i in 0..p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        // The part of edge a–b within the strip.
        let (ya, yb) = (a[1], b[1]);
        let (t0, t1) = if ya == yb {
            if ya < y_a || ya > y_b {
                continue;
            }
            (0.0, 1.0)
        } else {
            let (s0, s1) = ((y_a - ya) / (yb - ya), (y_b - ya) / (yb - ya));
            let (s0, s1) = (s0.min(s1).max(0.0), s0.max(s1).min(1.0));
            if s0 > s1 {
                continue;
            }
            (s0, s1)
        };
        for s in [t0, t1] {
            let x = a[0] + (b[0] - a[0]) * s;
            lo = lo.min(x);
            hi = hi.max(x);
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::LatticeGrid;
    use rand::RngExt;
    use snowscape_core::{Dims, Grid3, GridSpec};

    fn camera(position: Vec3, w: u32, h: u32) -> Camera {
        Camera {
            position,
            look_at: Vec3::new(0.0, 0.1, 0.0),
            up: Vec3::Y,
            fov: 40.0,
            width: w,
            height: h,
        }
    }

    fn brute(mesh: &TriMesh, ray: &Ray) -> Option<f32> {
        (0..mesh.len() as u32)
            .filter_map(|id| Tri::of(mesh, id).intersect(ray, 0.0, f32::INFINITY))
            .map(|(t, _, _)| t)
            .min_by(f32::total_cmp)
    }

    /// A blurred random field's marching-tetrahedra surface: the projected hits are the
    /// lattice's, pixel for pixel, seen from outside and from among the triangles.
    #[test]
    fn same_hits_as_the_lattice_walk() {
        let spec = GridSpec {
            origin: Vec3::new(-0.35, -0.1, -0.3),
            voxel: 0.025,
            dims: Dims::new(28, 16, 24),
        };
        let mut g = Grid3::new(spec.dims);
        let mut rng = snowscape_core::rng::stream(4, "test-field", 0);
        for v in g.as_mut_slice() {
            *v = rng.random::<f32>();
        }
        snowscape_surface::blur_box3(&mut g, 2);
        let mesh = snowscape_surface::marching_tetrahedra(&g, &spec, 0.5).unwrap();
        assert!(mesh.len() > 2000);
        let lattice = LatticeGrid::build(&mesh, spec.origin + Vec3::splat(0.5 * spec.voxel), 0.025);
        for (cam, min_hits) in [
            (camera(Vec3::new(0.6, 0.7, 0.9), 61, 47), 500),
            // Inside the field's box: triangles behind, beside and around the eye.
            (camera(Vec3::new(0.02, 0.05, 0.0), 37, 29), 300),
        ] {
            let rays = pixel_rays(&cam);
            let hits = primary_hits(&mesh, &cam, &rays).unwrap();
            let mut n_hits = 0;
            for (ray, got) in rays.iter().zip(&hits) {
                let want = lattice.intersect(ray, 0.0, f32::INFINITY);
                match (want, got) {
                    (Some(a), Some(b)) => {
                        n_hits += 1;
                        assert_eq!(a.t, b.t, "{ray:?}");
                        if a.triangle == b.triangle {
                            assert_eq!((a.u, a.v), (b.u, b.v));
                        }
                    }
                    (None, None) => {}
                    _ => panic!("lattice {want:?}, projection {got:?} on {ray:?}"),
                }
            }
            assert!(n_hits > min_hits, "{n_hits} hits");
            // Thread count does not matter.
            let one = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap()
                .install(|| primary_hits(&mesh, &cam, &rays).unwrap());
            assert_eq!(one, hits);
        }
    }

    /// Large triangles reaching behind the eye and far to the sides (a ground plane under
    /// the camera, a wall beside it): the same nearest hits as testing every triangle.
    #[test]
    fn large_triangles_around_the_eye() {
        let mut mesh = TriMesh::default();
        let quad = |m: &mut TriMesh, a: Vec3, b: Vec3, c: Vec3, d: Vec3| {
            let n = m.positions.len() as u32;
            m.positions.extend([a, b, c, d]);
            m.triangles.extend([[n, n + 1, n + 2], [n, n + 2, n + 3]]);
        };
        let s = 50.0;
        quad(
            &mut mesh,
            Vec3::new(-s, 0.0, -s),
            Vec3::new(-s, 0.0, s),
            Vec3::new(s, 0.0, s),
            Vec3::new(s, 0.0, -s),
        );
        quad(
            &mut mesh,
            Vec3::new(-0.3, -1.0, -s),
            Vec3::new(-0.3, 3.0, -s),
            Vec3::new(-0.3, 3.0, s),
            Vec3::new(-0.3, -1.0, s),
        );
        let mut rng = snowscape_core::rng::stream(8, "test-soup", 0);
        for _ in 0..300 {
            let c = Vec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - 1.0;
            let n = mesh.positions.len() as u32;
            for _ in 0..3 {
                let d = Vec3::new(rng.random(), rng.random(), rng.random()) - 0.5;
                mesh.positions.push(c + d * 0.6);
            }
            mesh.triangles.push([n, n + 1, n + 2]);
        }
        let cam = camera(Vec3::new(0.4, 0.5, 0.8), 53, 31);
        let rays = pixel_rays(&cam);
        let hits = primary_hits(&mesh, &cam, &rays).unwrap();
        for (ray, got) in rays.iter().zip(&hits) {
            assert_eq!(brute(&mesh, ray), got.map(|h| h.t), "{ray:?}");
        }
        assert!(
            hits.iter().all(|h| h.is_some()),
            "the plane is everywhere below"
        );
    }
}
