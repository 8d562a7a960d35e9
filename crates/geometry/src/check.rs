//! Validation of shape and object parameters, reported with key paths through a
//! [`Checker`] (the scene crate turns paths into file positions).
//!
//! Promise: a shape that passes has finite values, positive sizes and radii, and a lathe
//! profile that is a proper polygon (≥ 3 points, r ≥ 0, non-zero area, 3..=64 sides); every
//! query in this crate is then well defined on it.

use crate::{Ground, Object, Shape, query};
use snowscape_core::Checker;

impl Shape {
    /// Records every invalid parameter of this shape (keys are its field names).
    pub fn check(&self, c: &mut Checker) {
        match self {
            Shape::Box(b) => {
                c.finite("center", &b.center.to_array());
                for (i, s) in b.size.to_array().into_iter().enumerate() {
                    if !(s.is_finite() && s > 0.0) {
                        c.fail(
                            "size",
                            format!("positive edge lengths, found {s} at index {i}"),
                        );
                    }
                }
            }
            Shape::Cylinder(y) => {
                c.finite("base", &y.base.to_array());
                c.positive("height", y.height as f64);
                c.positive("radius", y.radius as f64);
            }
            Shape::Sphere(s) => {
                c.finite("center", &s.center.to_array());
                c.positive("radius", s.radius as f64);
            }
            Shape::Cone(k) => {
                c.finite("base", &k.base.to_array());
                c.positive("height", k.height as f64);
                c.positive("radius", k.radius as f64);
                c.non_negative("top_radius", k.top_radius as f64);
            }
            Shape::Capsule(k) => {
                c.finite("a", &k.a.to_array());
                c.finite("b", &k.b.to_array());
                c.positive("radius", k.radius as f64);
            }
            Shape::Prism(p) => {
                c.finite("base", &p.base.to_array());
                for (i, s) in p.size.to_array().into_iter().enumerate() {
                    if !(s.is_finite() && s > 0.0) {
                        c.fail(
                            "size",
                            format!("positive width, height and depth, found {s} at index {i}"),
                        );
                    }
                }
            }
            Shape::Torus(t) => {
                c.finite("center", &t.center.to_array());
                c.positive("major_radius", t.major_radius as f64);
                c.positive("minor_radius", t.minor_radius as f64);
                if t.minor_radius >= t.major_radius {
                    c.fail(
                        "minor_radius",
                        format!(
                            "a minor radius smaller than major_radius ({}), found {}",
                            t.major_radius, t.minor_radius
                        ),
                    );
                }
            }
            Shape::Lathe(l) => {
                c.finite("base", &l.base.to_array());
                if l.profile.len() < 3 {
                    c.fail(
                        "profile",
                        format!("at least 3 [r, y] points, found {}", l.profile.len()),
                    );
                } else if l.profile.iter().any(|p| !p.is_finite()) {
                    c.fail("profile", "finite [r, y] points");
                } else if let Some(i) = l.profile.iter().position(|p| p.x < 0.0) {
                    c.fail(
                        "profile",
                        format!("radii r >= 0, found {} at point {i}", l.profile[i].x),
                    );
                } else {
                    let scale = l
                        .profile
                        .iter()
                        .map(|p| p.abs().max_element())
                        .fold(0.0f32, f32::max) as f64;
                    if query::polygon_area(&l.profile).abs() <= 1e-9 * scale * scale {
                        c.fail("profile", "a profile polygon of non-zero area");
                    }
                }
                if let Some(n) = l.sides
                    && !(3..=64).contains(&n)
                {
                    c.fail("sides", format!("a number of sides in 3..=64, found {n}"));
                }
            }
            Shape::Mesh(m) => {
                if m.mesh.is_empty() {
                    c.fail("", format!("a mesh with triangles ({} has none)", m.path));
                }
                if m.mesh.positions.iter().any(|p| !p.is_finite()) {
                    c.fail("", format!("finite vertex positions in {}", m.path));
                }
            }
        }
    }
}

impl Object {
    /// Records every invalid parameter of this object: keys `transform.*`,
    /// `parts.N.*` (a part's shape fields and `parts.N.transform.*`).
    pub fn check(&self, c: &mut Checker) {
        if self.parts.is_empty() {
            c.fail("parts", "at least one part");
        }
        c.within("transform", |c| self.transform.check(c));
        for (i, part) in self.parts.iter().enumerate() {
            c.within("parts", |c| {
                c.within(i, |c| {
                    part.shape.check(c);
                    c.within("transform", |c| part.transform.check(c));
                })
            });
        }
    }
}

impl Ground {
    /// Records invalid ground parameters (`height`, `slope`, height-field samples).
    pub fn check(&self, c: &mut Checker) {
        match self {
            Ground::None => {}
            Ground::Plane { height, slope } => {
                c.finite("height", &[*height]);
                c.finite("slope", &slope.to_array());
            }
            Ground::HeightField(h) => {
                if h.nx < 2 || h.nz < 2 || h.heights.len() != h.nx * h.nz {
                    c.fail(
                        "heightfield",
                        format!(
                            "at least 2 x 2 samples, nx * nz of them, found {} x {}",
                            h.nx, h.nz
                        ),
                    );
                }
                c.finite("origin", &h.origin.to_array());
                if !(h.size.x > 0.0 && h.size.y > 0.0 && h.size.is_finite()) {
                    c.fail("size", "a positive extent in x and z");
                }
                if h.heights.iter().any(|v| !v.is_finite()) {
                    c.fail("heightfield", "finite heights");
                }
            }
        }
    }
}
