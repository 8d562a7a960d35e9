//! The scene file as written: serde structs that mirror the TOML one to one.
//!
//! Promise: every table rejects unknown keys (serde lists the accepted ones), every key
//! that has a sensible default is optional here, and nothing is validated yet beyond
//! types: ranges, cross-references and files are checked by [`crate::build`], which turns
//! this document into a [`crate::Scene`]. Tables owned by other stages
//! (`[snowfall]`, `[render]`, `[camera]`, shapes) are embedded with their own serde types.

use glam::{Vec2, Vec3};
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};
use snowscape_core::Camera;
use snowscape_geometry::{BoxShape, Capsule, Cone, Cylinder, Lathe, Prism, Sphere, Torus};
use snowscape_params::{MeltParams, RenderParams, SnowfallParams};
use std::collections::BTreeMap;
use std::fmt;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SceneDoc {
    pub name: Option<String>,
    pub description: Option<String>,
    pub seed: Option<u64>,
    pub domain: DomainDoc,
    pub ground: Option<GroundDoc>,
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialTable>,
    #[serde(default)]
    pub object: Vec<ObjectDoc>,
    pub snowfall: Option<SnowfallParams>,
    pub sun: Option<SunDoc>,
    pub camera: Option<Camera>,
    #[serde(default)]
    pub render: RenderParams,
    pub melt: Option<MeltParams>,
}

/// `[domain]`: the simulated box and its voxel size.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct DomainDoc {
    pub origin: Option<Vec3>,
    pub size: Vec3,
    pub voxel: Option<f32>,
}

/// `[ground]`: a plane, a height field, or none.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GroundDoc {
    pub height: Option<f32>,
    pub slope: Option<Vec2>,
    pub heightfield: Option<HeightFieldDoc>,
    pub none: Option<bool>,
    pub material: Option<MaterialRef>,
}

/// `ground.heightfield`: a 16-bit grayscale PNG stretched over x and z.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct HeightFieldDoc {
    pub path: String,
    pub size: Option<Vec2>,
    pub origin: Option<Vec2>,
    pub height_scale: Option<f32>,
    pub base: Option<f32>,
}

/// A material as written: a name (preset or `[materials]` entry) or an inline table.
#[derive(Debug, Clone)]
pub(crate) enum MaterialRef {
    Name(String),
    Table(MaterialTable),
}

/// Explicit material values, optionally starting from a preset.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MaterialTable {
    pub preset: Option<String>,
    pub albedo: Option<[f32; 3]>,
    pub roughness: Option<f32>,
    pub emissivity: Option<f32>,
}

/// A mesh file as written: `mesh = "file.obj"` or `mesh = { path = "file.obj" }`.
#[derive(Debug, Clone)]
pub(crate) struct MeshRef {
    pub path: String,
    /// True for the table form (the path then lies at key `mesh.path`).
    pub table: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshTable {
    path: String,
}

/// `[sun]`: angles, or place and time; and brightness.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SunDoc {
    pub azimuth: Option<f32>,
    pub elevation: Option<f32>,
    pub latitude: Option<f64>,
    pub longitude: Option<f64>,
    pub time: Option<TimeText>,
    pub irradiance: Option<f32>,
}

/// A date and time as written, either a TOML string or a TOML offset date-time.
#[derive(Debug, Clone)]
pub(crate) struct TimeText(pub String);

/// Declares a struct with the shape keys shared by `[[object]]` and `[[object.part]]`,
/// plus `shapes()` listing the ones present in the order of [`SHAPE_KEYS`].
macro_rules! with_shape_keys {
    ($(#[$m:meta])* struct $name:ident { $($field:ident : $ty:ty,)* }) => {
        $(#[$m])*
        pub(crate) struct $name {
            $(pub $field: $ty,)*
            #[serde(rename = "box")]
            pub box_: Option<BoxShape>,
            pub cylinder: Option<Cylinder>,
            pub sphere: Option<Sphere>,
            pub cone: Option<Cone>,
            pub capsule: Option<Capsule>,
            pub prism: Option<Prism>,
            pub torus: Option<Torus>,
            pub lathe: Option<Lathe>,
            pub mesh: Option<MeshRef>,
        }

        impl $name {
            /// The shape keys present, as `(key, shape)`.
            pub fn shapes(&self) -> Vec<(&'static str, ShapeDoc)> {
                use snowscape_geometry::Shape;
                let mut v = Vec::new();
                if let Some(s) = self.box_ { v.push(("box", ShapeDoc::Ready(Shape::Box(s)))); }
                if let Some(s) = self.cylinder { v.push(("cylinder", ShapeDoc::Ready(Shape::Cylinder(s)))); }
                if let Some(s) = self.sphere { v.push(("sphere", ShapeDoc::Ready(Shape::Sphere(s)))); }
                if let Some(s) = self.cone { v.push(("cone", ShapeDoc::Ready(Shape::Cone(s)))); }
                if let Some(s) = self.capsule { v.push(("capsule", ShapeDoc::Ready(Shape::Capsule(s)))); }
                if let Some(s) = self.prism { v.push(("prism", ShapeDoc::Ready(Shape::Prism(s)))); }
                if let Some(s) = self.torus { v.push(("torus", ShapeDoc::Ready(Shape::Torus(s)))); }
                if let Some(s) = &self.lathe { v.push(("lathe", ShapeDoc::Ready(Shape::Lathe(s.clone())))); }
                if let Some(m) = &self.mesh { v.push(("mesh", ShapeDoc::Mesh(m.clone()))); }
                v
            }
        }
    };
}

/// Every shape key, for messages.
pub(crate) const SHAPE_KEYS: [&str; 9] = [
    "box", "cylinder", "sphere", "cone", "capsule", "prism", "torus", "lathe", "mesh",
];

/// A shape as written: ready, or a mesh file still to be read.
#[derive(Debug, Clone)]
pub(crate) enum ShapeDoc {
    Ready(snowscape_geometry::Shape),
    Mesh(MeshRef),
}

with_shape_keys! {
    /// `[[object]]`: a named obstacle with one shape key, or a union of `[[object.part]]`.
    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct ObjectDoc {
        name: Option<String>,
        material: Option<MaterialRef>,
        translate: Option<Vec3>,
        rotate: Option<Vec3>,
        scale: Option<Vec3>,
        // Open-area fraction for the mean wind and drifting snow (0 = solid).
        porosity: Option<f32>,
        part: Option<Vec<PartDoc>>,
    }
}

with_shape_keys! {
    /// `[[object.part]]`: one member of a union, with its own transform.
    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct PartDoc {
        translate: Option<Vec3>,
        rotate: Option<Vec3>,
        scale: Option<Vec3>,
    }
}

impl<'de> Deserialize<'de> for MaterialRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = MaterialRef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a material name (stone, wood, soil, grass, roof, metal, snow or one from [materials]) or a table { preset, albedo, roughness, emissivity }")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<MaterialRef, E> {
                Ok(MaterialRef::Name(s.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<MaterialRef, A::Error> {
                MaterialTable::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(MaterialRef::Table)
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for MeshRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = MeshRef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a mesh file path (.obj, .gltf, .glb or .ply) or a table { path }")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<MeshRef, E> {
                Ok(MeshRef {
                    path: s.to_string(),
                    table: false,
                })
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<MeshRef, A::Error> {
                let t = MeshTable::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(MeshRef {
                    path: t.path,
                    table: true,
                })
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for TimeText {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = TimeText;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a local date and time with its UTC offset, e.g. \"2026-02-01T10:00+09:00\"",
                )
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<TimeText, E> {
                Ok(TimeText(s.to_string()))
            }
            // A TOML date-time literal arrives as a one-entry map holding its text.
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<TimeText, A::Error> {
                match map.next_entry::<String, String>()? {
                    Some((_, text)) => Ok(TimeText(text)),
                    None => Err(de::Error::custom("expected a date and time")),
                }
            }
        }
        d.deserialize_any(V)
    }
}
