//! Objects in the world: unions of transformed parts, their world bounds, and a prepared
//! form for many inside queries (the voxelizer's).
//!
//! Promise: [`Object::contains`] is the union of its parts' exact inside tests after
//! mapping the world point into each part's frame; [`Object::bounds`] holds every inside
//! point (each part's local box mapped by its full transform, corners enclosed).
//! [`PreparedObject`] answers the same questions, with inverse matrices precomputed and
//! meshes accelerated by [`MeshInside`].

use crate::{MeshInside, Object, Part, Shape};
use glam::{Affine3A, Vec3};
use snowscape_core::Aabb;

/// The axis-aligned box enclosing `b` mapped by `m` (its 8 corners).
pub fn transform_aabb(m: &Affine3A, b: &Aabb) -> Aabb {
    if b.is_empty() {
        return Aabb::EMPTY;
    }
    Aabb::from_points((0..8).map(|i| {
        let c = Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        );
        m.transform_point3(c)
    }))
}

impl Part {
    /// True when `p`, in the object's frame, lies inside this part.
    pub fn contains(&self, p_object: Vec3) -> bool {
        let local = if self.transform.is_identity() {
            p_object
        } else {
            self.transform.inverse().transform_point3(p_object)
        };
        self.shape.contains_local(local)
    }
}

impl Object {
    /// Local-to-world matrix of part `i` (object transform after the part's own).
    pub fn part_matrix(&self, i: usize) -> Affine3A {
        self.transform.matrix() * self.parts[i].transform.matrix()
    }

    /// True when world point `p` lies inside any part (slow for mesh parts; see
    /// [`PreparedObject`]).
    pub fn contains(&self, p_world: Vec3) -> bool {
        let p = self.transform.inverse().transform_point3(p_world);
        self.parts.iter().any(|part| part.contains(p))
    }

    /// World-space bounds (conservative under rotation).
    pub fn bounds(&self) -> Aabb {
        (0..self.parts.len())
            .map(|i| transform_aabb(&self.part_matrix(i), &self.parts[i].shape.local_bounds()))
            .fold(Aabb::EMPTY, Aabb::union)
    }

    /// Sum of the parts' analytic volumes in world units (overlaps counted twice), or `None`
    /// when a part is a mesh.
    pub fn volume_sum(&self) -> Option<f64> {
        (0..self.parts.len())
            .map(|i| {
                let det = self.part_matrix(i).matrix3.determinant().abs() as f64;
                self.parts[i].shape.volume().map(|v| v * det)
            })
            .sum()
    }
}

/// How a prepared part answers inside queries in its local frame.
#[derive(Clone, Debug)]
enum Inside {
    Shape(Shape),
    Mesh(Box<MeshInside>),
}

/// One part, ready for world-space queries.
#[derive(Clone, Debug)]
pub struct PreparedPart {
    /// World-to-local matrix.
    pub to_local: Affine3A,
    /// World bounds of the part.
    pub bounds: Aabb,
    inside: Inside,
}

impl PreparedPart {
    /// True when world point `p` is inside the part.
    #[inline]
    pub fn contains(&self, p_world: Vec3) -> bool {
        let q = self.to_local.transform_point3(p_world);
        match &self.inside {
            Inside::Shape(s) => s.contains_local(q),
            Inside::Mesh(m) => m.contains(q),
        }
    }

    /// The shape (`None` for meshes, which are held in accelerated form).
    pub fn shape(&self) -> Option<&Shape> {
        match &self.inside {
            Inside::Shape(s) => Some(s),
            Inside::Mesh(_) => None,
        }
    }
}

/// An object with inverse matrices and mesh accelerators built once.
#[derive(Clone, Debug)]
pub struct PreparedObject {
    /// The parts.
    pub parts: Vec<PreparedPart>,
    /// World bounds of the union.
    pub bounds: Aabb,
}

impl PreparedObject {
    /// Prepares `object` for repeated queries.
    pub fn new(object: &Object) -> Self {
        let parts: Vec<PreparedPart> = object
            .parts
            .iter()
            .enumerate()
            .map(|(i, part)| {
                let m = object.part_matrix(i);
                let inside = match &part.shape {
                    Shape::Mesh(ms) => Inside::Mesh(Box::new(MeshInside::new(&ms.mesh))),
                    s => Inside::Shape(s.clone()),
                };
                PreparedPart {
                    to_local: m.inverse(),
                    bounds: transform_aabb(&m, &part.shape.local_bounds()),
                    inside,
                }
            })
            .collect();
        let bounds = parts
            .iter()
            .map(|p| p.bounds)
            .fold(Aabb::EMPTY, Aabb::union);
        Self { parts, bounds }
    }

    /// True when world point `p` is inside any part.
    #[inline]
    pub fn contains(&self, p_world: Vec3) -> bool {
        self.parts
            .iter()
            .any(|part| part.bounds.contains(p_world) && part.contains(p_world))
    }
}
