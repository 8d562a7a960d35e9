//! Obstacle shapes as plain data, as they appear in scene files.
//!
//! Each primitive is described in its own local frame; an [`Object`] places one or more
//! [`Part`]s (a union) in the world with a [`Transform`] per part and one for the whole
//! object. These types derive `Deserialize` with unknown keys rejected, so the scene crate
//! embeds them directly. Geometry queries (inside tests, bounds, tessellation, analytic
//! volume) are implemented next to them in this crate.

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use snowscape_core::{Material, TriMesh};

/// An axis-aligned box (before the part's transform), given by centre and edge lengths.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxShape {
    /// Centre of the box.
    pub center: Vec3,
    /// Edge lengths along x, y, z.
    pub size: Vec3,
}

/// A solid cylinder standing on `base` along +y.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cylinder {
    /// Centre of the bottom disc.
    pub base: Vec3,
    /// Height along +y.
    pub height: f32,
    /// Radius.
    pub radius: f32,
}

/// A solid sphere.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3,
    /// Radius.
    pub radius: f32,
}

/// A cone or truncated cone (frustum) standing on `base` along +y.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cone {
    /// Centre of the bottom disc.
    pub base: Vec3,
    /// Height along +y.
    pub height: f32,
    /// Radius at the bottom.
    pub radius: f32,
    /// Radius at the top (0 for a pointed cone).
    #[serde(default)]
    pub top_radius: f32,
}

/// A capsule: all points within `radius` of the segment `a`–`b`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Capsule {
    /// One end of the axis segment.
    pub a: Vec3,
    /// The other end.
    pub b: Vec3,
    /// Radius.
    pub radius: f32,
}

/// A triangular prism for gable roofs: the triangle spans x (width) at the bottom and
/// rises to a ridge at the top centre; it is extruded along z (depth).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prism {
    /// Centre of the bottom face.
    pub base: Vec3,
    /// Width (x), height of the ridge above the base (y), depth (z).
    pub size: Vec3,
}

/// A torus around the +y axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Torus {
    /// Centre.
    pub center: Vec3,
    /// Distance from the centre to the tube's centre line.
    pub major_radius: f32,
    /// Radius of the tube.
    pub minor_radius: f32,
}

/// A solid of revolution around the +y axis through `base`: the closed polygon `profile`
/// of `(r, y)` points (r ≥ 0, y relative to `base`) is swept around the axis. With `sides`
/// set, the sweep is a regular polygon (a hexagonal lantern roof has `sides = 6`) whose
/// corners lie at the profile radius, the first corner on +x; otherwise it is round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lathe {
    /// Point on the axis where `y = 0` of the profile lies.
    pub base: Vec3,
    /// Closed profile polygon of `[r, y]` points, at least 3.
    pub profile: Vec<Vec2>,
    /// Number of sides of a polygonal sweep (3..=64); round when absent.
    #[serde(default)]
    pub sides: Option<u32>,
}

/// A triangle mesh loaded from a file (OBJ, glTF/GLB or PLY), in the part's local frame.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshShape {
    /// Path as written in the scene (for messages).
    pub path: String,
    /// The triangles.
    pub mesh: TriMesh,
}

/// One primitive shape.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// See [`BoxShape`].
    Box(BoxShape),
    /// See [`Cylinder`].
    Cylinder(Cylinder),
    /// See [`Sphere`].
    Sphere(Sphere),
    /// See [`Cone`].
    Cone(Cone),
    /// See [`Capsule`].
    Capsule(Capsule),
    /// See [`Prism`].
    Prism(Prism),
    /// See [`Torus`].
    Torus(Torus),
    /// See [`Lathe`].
    Lathe(Lathe),
    /// See [`MeshShape`].
    Mesh(MeshShape),
}

/// Scale, then rotate (Euler angles in degrees about x, then y, then z), then translate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Transform {
    /// Translation, metres.
    pub translate: Vec3,
    /// Rotation: Euler angles in degrees, applied about x, then y, then z.
    pub rotate: Vec3,
    /// Per-axis scale factors.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self {
            translate: Vec3::ZERO,
            rotate: Vec3::ZERO,
            scale: Vec3::ONE,
        }
    }
}

/// A shape with its own transform: one member of an object's union.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// The shape in its local frame.
    pub shape: Shape,
    /// Local-to-object transform.
    pub transform: Transform,
}

/// A named obstacle: a union of parts, placed by one transform, with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Unique name (melt's heat sources refer to objects by name).
    pub name: String,
    /// The union's members.
    pub parts: Vec<Part>,
    /// Object-to-world transform, applied after each part's own.
    pub transform: Transform,
    /// Surface material.
    pub material: Material,
}

/// A height field sampled on a regular grid over x and z.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightField {
    /// World (x, z) of sample `[0, 0]`.
    pub origin: Vec2,
    /// World extent in x and z covered by the samples (first to last sample).
    pub size: Vec2,
    /// Samples along x.
    pub nx: usize,
    /// Samples along z.
    pub nz: usize,
    /// Heights (world y), row-major with x fastest: `heights[iz * nx + ix]`.
    pub heights: Vec<f32>,
}

/// The ground: everything below its surface is solid.
#[derive(Clone, Debug, PartialEq)]
pub enum Ground {
    /// No ground at all (objects only).
    None,
    /// The plane `y = height + slope.x * x + slope.y * z`.
    Plane {
        /// Height at x = z = 0.
        height: f32,
        /// Rise per metre toward +x and toward +z.
        slope: Vec2,
    },
    /// A height field, bilinearly interpolated, clamped at its edges.
    HeightField(HeightField),
}
