//! Triangle meshes of shapes and objects for rendering.
//!
//! Promise: every primitive's tessellation is closed (after welding coincident positions,
//! each edge is shared by exactly two triangles) and wound counter-clockwise seen from
//! outside, with unit vertex normals: analytic and smooth on curved surfaces, split
//! (duplicated vertices) at creases such as a cylinder's rim. `max_edge` bounds the chord
//! length along curved directions (at least 8 segments around, at most 1024); flat faces are
//! not subdivided. Meshes keep their triangles and get normals smoothed within 30°.

use crate::transform::normal_matrix;
use crate::{Lathe, Object, Shape};
use glam::{Quat, Vec2, Vec3};
use snowscape_core::TriMesh;
use std::collections::HashMap;
use std::f32::consts::{PI, TAU};

/// Normals of meshes are averaged over faces within this angle (degrees).
const CREASE_DEG: f32 = 30.0;

/// Segments around a circle of radius `r` so that chords are at most `max_edge`.
fn segments(r: f32, max_edge: f32) -> usize {
    let n = (TAU * r / max_edge.max(1e-6)).ceil();
    if n.is_finite() {
        (n as usize).clamp(8, 1024)
    } else {
        8
    }
}

/// Accumulates vertices and triangles.
#[derive(Default)]
struct Builder {
    mesh: TriMesh,
}

impl Builder {
    fn vert(&mut self, p: Vec3, n: Vec3) -> u32 {
        self.mesh.positions.push(p);
        self.mesh.normals.push(n.normalize_or(Vec3::Y));
        (self.mesh.positions.len() - 1) as u32
    }

    fn tri(&mut self, a: u32, b: u32, c: u32) {
        self.mesh.triangles.push([a, b, c]);
    }

    /// A flat convex polygon (counter-clockwise from outside) with its face normal.
    fn polygon(&mut self, pts: &[Vec3]) {
        let n = (pts[1] - pts[0]).cross(pts[2] - pts[0]);
        let ids: Vec<u32> = pts.iter().map(|&p| self.vert(p, n)).collect();
        for i in 2..ids.len() {
            self.tri(ids[0], ids[i - 1], ids[i]);
        }
    }

    /// Revolves a profile strip of `(r, y)` points with unit profile normals `(n_r, n_y)`
    /// about the +y axis. The strip must run with the solid on its left (the profile polygon
    /// counter-clockwise in (r, y)). Round with `segs` segments, or a regular polygon of
    /// `sides` (corners at the profile radius, first on +x) with flat faces.
    fn revolve(&mut self, strip: &[(Vec2, Vec2)], sweep: Sweep) {
        if strip.len() < 2 {
            return;
        }
        // Columns: (angle of the column, angle for normals) per face side.
        let (cols, polygonal): (Vec<(f32, f32)>, Option<usize>) = match sweep {
            Sweep::Round(n) => (
                (0..=n)
                    .map(|i| (TAU * i as f32 / n as f32, TAU * i as f32 / n as f32))
                    .collect(),
                None,
            ),
            Sweep::Polygon(n) => {
                let mut c = Vec::with_capacity(2 * n);
                for k in 0..n {
                    let mid = TAU * (k as f32 + 0.5) / n as f32;
                    c.push((TAU * k as f32 / n as f32, mid));
                    c.push((TAU * (k + 1) as f32 / n as f32, mid));
                }
                (c, Some(n))
            }
        };
        let cos_half = polygonal.map_or(1.0, |n| (PI / n as f32).cos());
        let point = |q: Vec2, theta: f32| Vec3::new(q.x * theta.cos(), q.y, q.x * theta.sin());
        let normal =
            |n: Vec2, phi: f32| Vec3::new(n.x * phi.cos(), n.y * cos_half, n.x * phi.sin());
        // Column pairs forming each segment of the sweep.
        let pairs: Vec<(usize, usize)> = match polygonal {
            None => (0..cols.len() - 1).map(|i| (i, i + 1)).collect(),
            Some(n) => (0..n).map(|k| (2 * k, 2 * k + 1)).collect(),
        };
        for w in strip.windows(2) {
            let ((p0, n0), (p1, n1)) = (w[0], w[1]);
            if p0.x <= 0.0 && p1.x <= 0.0 {
                continue;
            }
            for &(a, b) in &pairs {
                let ((ta, pa), (tb, pb)) = (cols[a], cols[b]);
                // Angle for vertices on the axis: the middle of the segment.
                let tm = 0.5 * (ta + tb);
                let pm = if polygonal.is_some() { pa } else { tm };
                if p0.x <= 0.0 {
                    let pole = self.vert(point(p0, tm), normal(n0, pm));
                    let (v1a, v1b) = (
                        self.vert(point(p1, ta), normal(n1, pa)),
                        self.vert(point(p1, tb), normal(n1, pb)),
                    );
                    self.tri(pole, v1a, v1b);
                } else if p1.x <= 0.0 {
                    let (v0a, v0b) = (
                        self.vert(point(p0, ta), normal(n0, pa)),
                        self.vert(point(p0, tb), normal(n0, pb)),
                    );
                    let pole = self.vert(point(p1, tm), normal(n1, pm));
                    self.tri(v0a, pole, v0b);
                } else {
                    let v0a = self.vert(point(p0, ta), normal(n0, pa));
                    let v0b = self.vert(point(p0, tb), normal(n0, pb));
                    let v1a = self.vert(point(p1, ta), normal(n1, pa));
                    let v1b = self.vert(point(p1, tb), normal(n1, pb));
                    self.tri(v0a, v1a, v1b);
                    self.tri(v0a, v1b, v0b);
                }
            }
        }
    }

    /// The mesh, with exact duplicate vertices merged.
    fn finish(self) -> TriMesh {
        weld_exact(self.mesh)
    }
}

/// How a profile is swept.
#[derive(Clone, Copy)]
enum Sweep {
    Round(usize),
    Polygon(usize),
}

/// Merges vertices with identical position and normal bits (shrinks the revolve output).
fn weld_exact(mesh: TriMesh) -> TriMesh {
    let mut map: HashMap<([u32; 3], [u32; 3]), u32> = HashMap::new();
    let mut out = TriMesh::default();
    let mut remap = Vec::with_capacity(mesh.positions.len());
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        let key = (
            p.to_array().map(f32::to_bits),
            n.to_array().map(f32::to_bits),
        );
        let id = *map.entry(key).or_insert_with(|| {
            out.positions.push(*p);
            out.normals.push(*n);
            (out.positions.len() - 1) as u32
        });
        remap.push(id);
    }
    out.triangles = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| remap[i as usize]))
        .collect();
    out
}

/// A straight profile edge with its outward normal (right of the direction of travel).
fn edge(a: Vec2, b: Vec2) -> [(Vec2, Vec2); 2] {
    let d = b - a;
    let n = Vec2::new(d.y, -d.x).normalize_or(Vec2::X);
    [(a, n), (b, n)]
}

/// A circular arc of the profile: centre `c`, radius `r`, angles `a0 → a1` (radians,
/// counter-clockwise positive), `steps` pieces; normals point away from the centre.
fn arc(c: Vec2, r: f32, a0: f32, a1: f32, steps: usize) -> Vec<(Vec2, Vec2)> {
    (0..=steps)
        .map(|i| {
            let a = a0 + (a1 - a0) * i as f32 / steps as f32;
            let n = Vec2::new(a.cos(), a.sin());
            let mut p = c + r * n;
            if p.x.abs() < 1e-7 * r.max(1.0) {
                p.x = 0.0;
            }
            (p, n)
        })
        .collect()
}

impl Shape {
    /// A closed, outward-wound triangle mesh of the shape in its local frame (see the module).
    pub fn tessellate(&self, max_edge: f32) -> TriMesh {
        let mut b = Builder::default();
        match self {
            Shape::Box(bx) => {
                let (lo, hi) = (
                    bx.center - 0.5 * bx.size.abs(),
                    bx.center + 0.5 * bx.size.abs(),
                );
                let c = |i: u32| {
                    Vec3::new(
                        if i & 1 == 0 { lo.x } else { hi.x },
                        if i & 2 == 0 { lo.y } else { hi.y },
                        if i & 4 == 0 { lo.z } else { hi.z },
                    )
                };
                for q in [
                    [0, 2, 3, 1],
                    [4, 5, 7, 6],
                    [0, 1, 5, 4],
                    [2, 6, 7, 3],
                    [0, 4, 6, 2],
                    [1, 3, 7, 5],
                ] {
                    b.polygon(&q.map(c));
                }
            }
            Shape::Cylinder(cy) => {
                let (r, h) = (cy.radius, cy.height);
                let n = segments(r, max_edge);
                for s in [
                    edge(Vec2::ZERO, Vec2::new(r, 0.0)),
                    edge(Vec2::new(r, 0.0), Vec2::new(r, h)),
                    edge(Vec2::new(r, h), Vec2::new(0.0, h)),
                ] {
                    b.revolve(&s, Sweep::Round(n));
                }
                return translate(b.finish(), cy.base);
            }
            Shape::Cone(co) => {
                let (r0, r1, h) = (co.radius, co.top_radius.max(0.0), co.height);
                let n = segments(r0.max(r1), max_edge);
                b.revolve(&edge(Vec2::ZERO, Vec2::new(r0, 0.0)), Sweep::Round(n));
                b.revolve(&edge(Vec2::new(r0, 0.0), Vec2::new(r1, h)), Sweep::Round(n));
                if r1 > 0.0 {
                    b.revolve(&edge(Vec2::new(r1, h), Vec2::new(0.0, h)), Sweep::Round(n));
                }
                return translate(b.finish(), co.base);
            }
            Shape::Sphere(s) => {
                let n = segments(s.radius, max_edge);
                b.revolve(
                    &arc(Vec2::ZERO, s.radius, -PI / 2.0, PI / 2.0, (n / 2).max(4)),
                    Sweep::Round(n),
                );
                return translate(b.finish(), s.center);
            }
            Shape::Capsule(c) => {
                let axis = c.b - c.a;
                let len = axis.length();
                let r = c.radius;
                let n = segments(r, max_edge);
                let m = (n / 4).max(2);
                let mut strip = arc(Vec2::ZERO, r, -PI / 2.0, 0.0, m);
                strip.extend(arc(Vec2::new(0.0, len), r, 0.0, PI / 2.0, m));
                b.revolve(&strip, Sweep::Round(n));
                let q = if len > 0.0 {
                    Quat::from_rotation_arc(Vec3::Y, axis / len)
                } else {
                    Quat::IDENTITY
                };
                let mesh = b.finish();
                return mesh.transformed(|p| c.a + q * p, |nn| q * nn);
            }
            Shape::Prism(p) => {
                let (w, h, d) = (0.5 * p.size.x, p.size.y, 0.5 * p.size.z);
                let o = p.base;
                let v = |x: f32, y: f32, z: f32| o + Vec3::new(x, y, z);
                let (l0, r0, t0) = (v(-w, 0.0, -d), v(w, 0.0, -d), v(0.0, h, -d));
                let (l1, r1, t1) = (v(-w, 0.0, d), v(w, 0.0, d), v(0.0, h, d));
                b.polygon(&[l0, t0, r0]); // back face (−z)
                b.polygon(&[l1, r1, t1]); // front face (+z)
                b.polygon(&[l0, r0, r1, l1]); // bottom
                b.polygon(&[r0, t0, t1, r1]); // right slope
                b.polygon(&[t0, l0, l1, t1]); // left slope
            }
            Shape::Torus(t) => {
                let (big, small) = (t.major_radius, t.minor_radius);
                let n = segments(big + small, max_edge);
                let m = segments(small, max_edge);
                b.revolve(
                    &arc(Vec2::new(big, 0.0), small, -PI, PI, m),
                    Sweep::Round(n),
                );
                return translate(b.finish(), t.center);
            }
            Shape::Lathe(l) => {
                lathe(&mut b, l, max_edge);
                return translate(b.finish(), l.base);
            }
            Shape::Mesh(m) => return crease_normals(&m.mesh, CREASE_DEG),
        }
        b.finish()
    }
}

fn translate(mesh: TriMesh, d: Vec3) -> TriMesh {
    mesh.transformed(|p| p + d, |n| n)
}

/// Lathe: each profile edge revolved on its own, with normals averaged at profile corners
/// that turn by less than 30°.
fn lathe(b: &mut Builder, l: &Lathe, max_edge: f32) {
    let mut prof = l.profile.clone();
    if prof.len() < 3 {
        return;
    }
    if crate::query::polygon_area(&prof) < 0.0 {
        prof.reverse();
    }
    let n = prof.len();
    let edge_normal = |i: usize| {
        let d = prof[(i + 1) % n] - prof[i];
        Vec2::new(d.y, -d.x).normalize_or(Vec2::X)
    };
    let cos_crease = CREASE_DEG.to_radians().cos();
    let sweep = match l.sides {
        Some(s) => Sweep::Polygon(s.clamp(3, 64) as usize),
        None => Sweep::Round(segments(
            prof.iter().map(|p| p.x).fold(0.0, f32::max),
            max_edge,
        )),
    };
    for i in 0..n {
        let (a, b_) = (prof[i], prof[(i + 1) % n]);
        if (a - b_).length_squared() == 0.0 {
            continue;
        }
        let ne = edge_normal(i);
        let (np, nn) = (edge_normal((i + n - 1) % n), edge_normal((i + 1) % n));
        let na = if ne.dot(np) >= cos_crease {
            (ne + np).normalize_or(ne)
        } else {
            ne
        };
        let nb = if ne.dot(nn) >= cos_crease {
            (ne + nn).normalize_or(ne)
        } else {
            ne
        };
        b.revolve(&[(a, na), (b_, nb)], sweep);
    }
}

/// A copy of `mesh` with vertex normals averaged over incident faces within `deg` of each
/// face's normal (vertices duplicated where normals differ).
pub fn crease_normals(mesh: &TriMesh, deg: f32) -> TriMesh {
    let faces: Vec<Vec3> = (0..mesh.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            (b - a).cross(c - a)
        })
        .collect();
    let mut incident: Vec<Vec<u32>> = vec![Vec::new(); mesh.positions.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for &v in tri {
            incident[v as usize].push(t as u32);
        }
    }
    let cos_max = deg.to_radians().cos();
    let mut b = Builder::default();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let nt = faces[t].normalize_or_zero();
        let ids = tri.map(|v| {
            let n: Vec3 = incident[v as usize]
                .iter()
                .map(|&s| faces[s as usize])
                .filter(|f| f.normalize_or_zero().dot(nt) >= cos_max)
                .sum();
            b.vert(
                mesh.positions[v as usize],
                if n == Vec3::ZERO { faces[t] } else { n },
            )
        });
        b.tri(ids[0], ids[1], ids[2]);
    }
    b.finish()
}

impl Object {
    /// The object as one world-space triangle mesh (each part tessellated with chords of at
    /// most `max_edge` metres in the world, see the module).
    pub fn tessellate(&self, max_edge: f32) -> TriMesh {
        let mut out = TriMesh::default();
        for (i, part) in self.parts.iter().enumerate() {
            let m = self.part_matrix(i);
            let stretch = m
                .matrix3
                .x_axis
                .length()
                .max(m.matrix3.y_axis.length())
                .max(m.matrix3.z_axis.length());
            let local = part.shape.tessellate(max_edge / stretch.max(1e-6));
            let nm = normal_matrix(&m);
            let mut world = local.transformed(|p| m.transform_point3(p), |n| nm * n);
            if m.matrix3.determinant() < 0.0 {
                for t in &mut world.triangles {
                    t.swap(1, 2);
                }
            }
            out.append(&world);
        }
        out
    }
}
