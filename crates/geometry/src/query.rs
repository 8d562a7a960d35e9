//! Point-in-shape tests, local bounding boxes and analytic volumes of the primitives.
//!
//! Promise: [`Shape::contains_local`] is the exact membership test of the solid (boundary
//! counts as inside) in the shape's local frame; [`Shape::local_bounds`] holds every inside
//! point; [`Shape::volume`] is the closed-form volume (`None` for meshes).

use crate::{Lathe, Shape, winding};
use glam::{Vec2, Vec3};
use snowscape_core::Aabb;
use std::f64::consts::PI;

impl Shape {
    /// True when local point `p` lies inside the solid (or on its boundary). Meshes use the
    /// exact generalized winding number over all triangles (O(n); the voxelizer uses the
    /// accelerated [`crate::MeshInside`] instead).
    pub fn contains_local(&self, p: Vec3) -> bool {
        match self {
            Shape::Box(b) => ((p - b.center).abs() - 0.5 * b.size).max_element() <= 0.0,
            Shape::Cylinder(c) => {
                let q = p - c.base;
                q.y >= 0.0 && q.y <= c.height && q.x * q.x + q.z * q.z <= c.radius * c.radius
            }
            Shape::Sphere(s) => (p - s.center).length_squared() <= s.radius * s.radius,
            Shape::Cone(c) => {
                let q = p - c.base;
                if q.y < 0.0 || q.y > c.height {
                    return false;
                }
                let r = c.radius + (c.top_radius - c.radius) * (q.y / c.height);
                q.x * q.x + q.z * q.z <= r * r
            }
            Shape::Capsule(c) => {
                let ab = c.b - c.a;
                let t = ((p - c.a).dot(ab) / ab.length_squared().max(f32::MIN_POSITIVE))
                    .clamp(0.0, 1.0);
                (p - (c.a + t * ab)).length_squared() <= c.radius * c.radius
            }
            Shape::Prism(pr) => {
                let q = p - pr.base;
                let (w, h, d) = (pr.size.x, pr.size.y, pr.size.z);
                q.y >= 0.0
                    && q.y <= h
                    && q.z.abs() <= 0.5 * d
                    && q.x.abs() <= 0.5 * w * (1.0 - q.y / h)
            }
            Shape::Torus(t) => {
                let q = p - t.center;
                let rho = (q.x * q.x + q.z * q.z).sqrt() - t.major_radius;
                rho * rho + q.y * q.y <= t.minor_radius * t.minor_radius
            }
            Shape::Lathe(l) => {
                let q = p - l.base;
                point_in_polygon(&l.profile, Vec2::new(l.gauge(q.x, q.z), q.y))
            }
            Shape::Mesh(m) => winding::winding_number_exact(&m.mesh, p) >= 0.5,
        }
    }

    /// Axis-aligned bounds of the solid in its local frame.
    pub fn local_bounds(&self) -> Aabb {
        match self {
            Shape::Box(b) => {
                Aabb::new(b.center - 0.5 * b.size.abs(), b.center + 0.5 * b.size.abs())
            }
            Shape::Cylinder(c) => {
                let r = Vec3::new(c.radius, 0.0, c.radius);
                Aabb::new(c.base - r, c.base + r + Vec3::Y * c.height)
            }
            Shape::Sphere(s) => Aabb::new(
                s.center - Vec3::splat(s.radius),
                s.center + Vec3::splat(s.radius),
            ),
            Shape::Cone(c) => {
                let rm = c.radius.max(c.top_radius);
                let r = Vec3::new(rm, 0.0, rm);
                Aabb::new(c.base - r, c.base + r + Vec3::Y * c.height)
            }
            Shape::Capsule(c) => {
                let r = Vec3::splat(c.radius);
                Aabb::new(c.a.min(c.b) - r, c.a.max(c.b) + r)
            }
            Shape::Prism(p) => {
                let h = Vec3::new(0.5 * p.size.x, 0.0, 0.5 * p.size.z);
                Aabb::new(p.base - h, p.base + h + Vec3::Y * p.size.y)
            }
            Shape::Torus(t) => {
                let rr = t.major_radius + t.minor_radius;
                let e = Vec3::new(rr, t.minor_radius, rr);
                Aabb::new(t.center - e, t.center + e)
            }
            Shape::Lathe(l) => {
                let r = l.profile.iter().map(|q| q.x).fold(0.0f32, f32::max);
                let y0 = l.profile.iter().map(|q| q.y).fold(f32::INFINITY, f32::min);
                let y1 = l
                    .profile
                    .iter()
                    .map(|q| q.y)
                    .fold(f32::NEG_INFINITY, f32::max);
                Aabb::new(l.base + Vec3::new(-r, y0, -r), l.base + Vec3::new(r, y1, r))
            }
            Shape::Mesh(m) => m.mesh.bounds(),
        }
    }

    /// The analytic volume, m³ (before any transform); `None` for meshes.
    pub fn volume(&self) -> Option<f64> {
        Some(match self {
            Shape::Box(b) => b.size.as_dvec3().abs().element_product(),
            Shape::Cylinder(c) => PI * (c.radius as f64).powi(2) * c.height as f64,
            Shape::Sphere(s) => 4.0 / 3.0 * PI * (s.radius as f64).powi(3),
            Shape::Cone(c) => {
                let (r0, r1, h) = (c.radius as f64, c.top_radius as f64, c.height as f64);
                PI * h / 3.0 * (r0 * r0 + r0 * r1 + r1 * r1)
            }
            Shape::Capsule(c) => {
                let r = c.radius as f64;
                PI * r * r * (c.b - c.a).as_dvec3().length() + 4.0 / 3.0 * PI * r.powi(3)
            }
            Shape::Prism(p) => 0.5 * p.size.as_dvec3().element_product(),
            Shape::Torus(t) => {
                2.0 * PI * PI * t.major_radius as f64 * (t.minor_radius as f64).powi(2)
            }
            Shape::Lathe(l) => l.volume(),
            Shape::Mesh(_) => return None,
        })
    }
}

impl Lathe {
    /// The "radius" of local offset `(x, z)` from the axis in the sweep's metric: the
    /// Euclidean radius when round; for `n` sides, the circumradius of the regular n-gon
    /// (first corner on +x) through the point, `r cos(φ − φ_face) / cos(π/n)`.
    #[inline]
    pub fn gauge(&self, x: f32, z: f32) -> f32 {
        let r = (x * x + z * z).sqrt();
        match self.sides {
            None => r,
            Some(n) => {
                let n = n.max(3) as f32;
                let sector = std::f32::consts::TAU / n;
                // Angle from +x toward +z; faces are centred at (k + ½)·sector.
                let phi = z.atan2(x).rem_euclid(sector);
                r * (phi - 0.5 * sector).cos() / (0.5 * sector).cos()
            }
        }
    }

    /// Volume by Pappus: `k ∬_P r dr dy`, with `k = 2π` round and `n sin(2π/n)` for n sides
    /// (the derivative of the n-gon area `(n/2) R² sin(2π/n)` with respect to R).
    pub fn volume(&self) -> f64 {
        let k = match self.sides {
            None => 2.0 * PI,
            Some(n) => n as f64 * (2.0 * PI / n as f64).sin(),
        };
        k * polygon_first_moment_r(&self.profile).abs()
    }
}

/// `∬ r dA` over a polygon in `(r, y)`, signed by orientation (Green's theorem).
pub(crate) fn polygon_first_moment_r(poly: &[Vec2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i].as_dvec2(), poly[(i + 1) % n].as_dvec2());
            (a.x + b.x) * (a.x * b.y - b.x * a.y) / 6.0
        })
        .sum()
}

/// Signed area of a polygon (positive counter-clockwise).
pub(crate) fn polygon_area(poly: &[Vec2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i].as_dvec2(), poly[(i + 1) % n].as_dvec2());
            0.5 * (a.x * b.y - b.x * a.y)
        })
        .sum()
}

/// Crossing-number point-in-polygon test (even–odd rule).
pub(crate) fn point_in_polygon(poly: &[Vec2], q: Vec2) -> bool {
    let n = poly.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > q.y) != (b.y > q.y) && q.x < (b.x - a.x) * (q.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}
