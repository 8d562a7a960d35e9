//! The scene format's keys, read off the serde structs of the document model, and which
//! stage reads each one.
//!
//! Promise: [`keys`] lists every key a scene file may hold as a dotted path: tables by name,
//! an array of tables by its name (`object.part.box.size`), the user's material names as
//! `*` (`materials.*.albedo`). It is derived from the structs themselves, by a deserializer
//! that answers whatever the derived code asks for and records the field names it is
//! offered, so it cannot drift from what the parser accepts. [`reader`] says for each key
//! which stage reads it, or which stage not yet built it is reserved for; the tests check
//! that both lists hold the same keys, so a new key cannot land without a reader.

use crate::doc::SceneDoc;
use serde::de::{self, DeserializeSeed, Deserializer, IntoDeserializer, Visitor};
use snowscape_core::Stage;
use std::cell::RefCell;
use std::fmt;

/// Who reads a key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reader {
    /// The run itself: the scene's name (output folder, report), description (`check`),
    /// seed (every random stream), an object's name (messages, `check`, and the tables that
    /// refer to objects).
    Run,
    /// These stages.
    Stages(&'static [Stage]),
    /// Accepted and validated, but read by a stage that is not built yet.
    Reserved(Stage),
}

const GEOMETRY: &[Stage] = &[Stage::Voxelize, Stage::Render];
const DOMAIN: &[Stage] = &[Stage::Voxelize, Stage::Accumulate, Stage::Render];
const RENDER: &[Stage] = &[Stage::Render];
const ACCUMULATE: &[Stage] = &[Stage::Accumulate];
const MELT: &[Stage] = &[Stage::Melt];
const RENDER_AND_MELT: &[Stage] = &[Stage::Melt, Stage::Render];
const SNOWFALL: &[Stage] = &[Stage::Snowfall];

/// Which stage reads `key` (a path as [`keys`] writes it), or `None` for a key that is not
/// in the format.
pub fn reader(key: &str) -> Option<Reader> {
    let (table, rest) = key.split_once('.').unwrap_or((key, ""));
    let r = match (table, rest) {
        ("name" | "description" | "seed", "") => Reader::Run,
        ("domain", "origin" | "size" | "voxel") => Reader::Stages(DOMAIN),
        ("ground", "material") => Reader::Stages(RENDER),
        ("ground", k) if ground_key(k) => Reader::Stages(GEOMETRY),
        ("materials", k) => match k.strip_prefix("*.")? {
            "emissivity" => Reader::Stages(MELT),
            "preset" | "albedo" | "roughness" => Reader::Stages(RENDER),
            _ => return None,
        },
        ("object", "name") => Reader::Run,
        ("object", "material") => Reader::Stages(RENDER),
        // An object's open fraction: the mean wind and drifting snow pass partly through.
        ("object", "porosity") => Reader::Stages(ACCUMULATE),
        ("object", k) => {
            let k = k.strip_prefix("part.").unwrap_or(k);
            if matches!(k, "translate" | "rotate" | "scale" | "part") || shape_key(k) {
                Reader::Stages(GEOMETRY)
            } else {
                return None;
            }
        }
        ("snowfall", k) if SNOWFALL_KEYS.contains(&k) => Reader::Stages(ACCUMULATE),
        ("snowfall", k)
            if k.strip_prefix("animation.")
                .is_some_and(|a| ANIMATION_KEYS.contains(&a)) =>
        {
            Reader::Stages(SNOWFALL)
        }
        ("snowfall", k)
            if k.strip_prefix("drift.")
                .is_some_and(|d| DRIFT_KEYS.contains(&d)) =>
        {
            Reader::Stages(ACCUMULATE)
        }
        ("sun", "irradiance") => Reader::Stages(MELT),
        ("sun", "azimuth" | "elevation" | "latitude" | "longitude" | "time") => {
            Reader::Stages(RENDER_AND_MELT)
        }
        ("camera", "position" | "look_at" | "up" | "fov" | "width" | "height") => {
            Reader::Stages(RENDER)
        }
        ("render", k) if RENDER_KEYS.contains(&k) => Reader::Stages(RENDER),
        ("melt", k) if MELT_KEYS.contains(&k) => Reader::Stages(MELT),
        _ => return None,
    };
    Some(r)
}

/// Keys of `[snowfall]` (all read by accumulate).
const SNOWFALL_KEYS: &[&str] = &[
    "cloud_temperature",
    "ground_temperature",
    "depth",
    "preset",
    "wind",
    "roughness",
    "turbulence",
    "shedding",
    "vortex_lifetime",
    "vortex",
    "vortex.center",
    "vortex.axis",
    "vortex.strength",
    "vortex.radius",
    "vortex.span",
    "flutter",
    "parcels_per_voxel",
];

/// Keys of `[snowfall.drift]` (all read by accumulate: drifting is part of the cover's
/// making).
const DRIFT_KEYS: &[&str] = &[
    "enabled",
    "during",
    "after",
    "threshold",
    "boundary",
    "inflow",
];

/// Keys of `[snowfall.animation]` (all read by the snowfall animation).
const ANIMATION_KEYS: &[&str] = &[
    "duration",
    "fps",
    "rate",
    "count",
    "far",
    "shutter",
    "aperture",
    "focus",
    "size_spread",
    "orientation",
    "timelapse",
    "checkpoints",
    "preview_width",
    "camera",
    "camera.time",
    "camera.position",
    "camera.look_at",
];

/// Keys of `[melt]` (all read by melt).
const MELT_KEYS: &[&str] = &[
    "hours",
    "step",
    "frame_interval",
    "air_temperature",
    "cloudiness",
    "humidity",
    "wind",
    "snow_temperature",
    "snow_age",
    "ground_flux",
    "sky_samples",
    "heat",
    "heat.object",
    "heat.temperature",
];

/// Keys of `[render]` (all read by render).
const RENDER_KEYS: &[&str] = &[
    "mode",
    "blur_passes",
    "threshold",
    "i_0",
    "i_a",
    "k_d",
    "gamma",
    "step",
    "max_depth",
    "tile_size",
    "noise_size",
    "beta",
    "snow_type",
    "grain_size",
    "scatter_k_s",
    "scatter_n",
    "samples",
    "exposure",
    "filter",
    "translucency",
    "visibility",
    "exr",
];

fn ground_key(k: &str) -> bool {
    matches!(
        k,
        "height"
            | "slope"
            | "none"
            | "heightfield"
            | "heightfield.path"
            | "heightfield.size"
            | "heightfield.origin"
            | "heightfield.height_scale"
            | "heightfield.base"
    )
}

/// A shape key or one of its parameters (`cylinder`, `cylinder.radius`).
fn shape_key(k: &str) -> bool {
    let (shape, param) = k.split_once('.').unwrap_or((k, ""));
    let params: &[&str] = match shape {
        "box" => &["center", "size"],
        "cylinder" => &["base", "height", "radius"],
        "sphere" => &["center", "radius"],
        "cone" => &["base", "height", "radius", "top_radius"],
        "capsule" => &["a", "b", "radius"],
        "prism" => &["base", "size"],
        "torus" => &["center", "major_radius", "minor_radius"],
        "lathe" => &["base", "profile", "sides"],
        "mesh" => &[],
        _ => return false,
    };
    param.is_empty() || params.contains(&param)
}

/// Every key of the scene format, as dotted paths, read off the serde structs.
pub fn keys() -> Vec<String> {
    let rec = Recorder::default();
    // The walk always succeeds; an error would mean a type the recorder cannot answer,
    // which the tests would show as missing keys.
    let _ = <SceneDoc as serde::Deserialize>::deserialize(Walk {
        rec: &rec,
        path: String::new(),
    });
    rec.keys.into_inner()
}

#[derive(Default)]
struct Recorder {
    keys: RefCell<Vec<String>>,
}

impl Recorder {
    fn add(&self, path: &str) {
        let mut keys = self.keys.borrow_mut();
        if !path.is_empty() && !keys.iter().any(|k| k == path) {
            keys.push(path.to_string());
        }
    }
}

/// The deserializer of the walk, at key `path`: it answers every request with a plausible
/// value and records the fields of every struct it is asked for.
struct Walk<'r> {
    rec: &'r Recorder,
    path: String,
}

impl<'r> Walk<'r> {
    fn at(&self, key: &str) -> Walk<'r> {
        let path = if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        };
        self.rec.add(&path);
        Walk {
            rec: self.rec,
            path,
        }
    }
}

/// The walk's errors (serde needs a type; none is expected).
#[derive(Debug)]
struct WalkError(String);

impl fmt::Display for WalkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for WalkError {}

impl de::Error for WalkError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        WalkError(msg.to_string())
    }
}

/// A struct's fields, each key followed by the walk one level down.
struct Fields<'r> {
    walk: Walk<'r>,
    fields: std::slice::Iter<'static, &'static str>,
    next: Option<&'static str>,
}

impl<'de> de::MapAccess<'de> for Fields<'_> {
    type Error = WalkError;
    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, WalkError> {
        match self.fields.next() {
            Some(&f) => {
                self.next = Some(f);
                seed.deserialize(f.into_deserializer()).map(Some)
            }
            None => Ok(None),
        }
    }
    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, WalkError> {
        let f = self.next.take().unwrap_or_default();
        seed.deserialize(self.walk.at(f))
    }
}

/// A map with user-chosen keys (`[materials]`): one entry named `*`.
struct OneEntry<'r> {
    walk: Walk<'r>,
    done: bool,
}

impl<'de> de::MapAccess<'de> for OneEntry<'_> {
    type Error = WalkError;
    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, WalkError> {
        if self.done {
            return Ok(None);
        }
        self.done = true;
        seed.deserialize("*".into_deserializer()).map(Some)
    }
    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, WalkError> {
        seed.deserialize(Walk {
            rec: self.walk.rec,
            path: format!("{}.*", self.walk.path),
        })
    }
}

/// A sequence: `len` items (a fixed-size array or tuple) or one (a list), all at the same path.
struct Items<'r> {
    walk: Walk<'r>,
    left: usize,
}

impl<'de> de::SeqAccess<'de> for Items<'_> {
    type Error = WalkError;
    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, WalkError> {
        if self.left == 0 {
            return Ok(None);
        }
        self.left -= 1;
        seed.deserialize(Walk {
            rec: self.walk.rec,
            path: self.walk.path.clone(),
        })
        .map(Some)
    }
}

/// An enum: its first variant, as a unit.
struct FirstVariant(&'static str);

impl<'de> de::EnumAccess<'de> for FirstVariant {
    type Error = WalkError;
    type Variant = UnitOnly;
    fn variant_seed<V: DeserializeSeed<'de>>(
        self,
        seed: V,
    ) -> Result<(V::Value, UnitOnly), WalkError> {
        let v = seed.deserialize(self.0.into_deserializer())?;
        Ok((v, UnitOnly))
    }
}

struct UnitOnly;

impl<'de> de::VariantAccess<'de> for UnitOnly {
    type Error = WalkError;
    fn unit_variant(self) -> Result<(), WalkError> {
        Ok(())
    }
    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, _: T) -> Result<T::Value, WalkError> {
        Err(de::Error::custom("newtype variants are not walked"))
    }
    fn tuple_variant<V: Visitor<'de>>(self, _: usize, _: V) -> Result<V::Value, WalkError> {
        Err(de::Error::custom("tuple variants are not walked"))
    }
    fn struct_variant<V: Visitor<'de>>(
        self,
        _: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, WalkError> {
        Err(de::Error::custom("struct variants are not walked"))
    }
}

macro_rules! answer {
    ($($method:ident => $visit:ident($($value:expr)?);)*) => {
        $(fn $method<V: Visitor<'de>>(self, v: V) -> Result<V::Value, WalkError> {
            v.$visit($($value)?)
        })*
    };
}

impl<'de> Deserializer<'de> for Walk<'_> {
    type Error = WalkError;

    answer! {
        deserialize_bool => visit_bool(false);
        deserialize_i8 => visit_i8(0);
        deserialize_i16 => visit_i16(0);
        deserialize_i32 => visit_i32(0);
        deserialize_i64 => visit_i64(0);
        deserialize_u8 => visit_u8(0);
        deserialize_u16 => visit_u16(0);
        deserialize_u32 => visit_u32(0);
        deserialize_u64 => visit_u64(0);
        deserialize_f32 => visit_f32(0.0);
        deserialize_f64 => visit_f64(0.0);
        deserialize_char => visit_char('x');
        deserialize_str => visit_str("");
        deserialize_string => visit_str("");
        deserialize_bytes => visit_bytes(&[]);
        deserialize_byte_buf => visit_bytes(&[]);
        deserialize_unit => visit_unit();
        deserialize_identifier => visit_str("");
        deserialize_ignored_any => visit_unit();
    }

    /// A value of free form (a material name or table, a mesh path or table, a time): a
    /// string, its simplest form.
    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, WalkError> {
        v.visit_str("")
    }
    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, WalkError> {
        v.visit_some(self)
    }
    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        v: V,
    ) -> Result<V::Value, WalkError> {
        v.visit_unit()
    }
    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        v: V,
    ) -> Result<V::Value, WalkError> {
        v.visit_newtype_struct(self)
    }
    fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, WalkError> {
        v.visit_seq(Items {
            walk: self,
            left: 1,
        })
    }
    fn deserialize_tuple<V: Visitor<'de>>(self, len: usize, v: V) -> Result<V::Value, WalkError> {
        v.visit_seq(Items {
            walk: self,
            left: len,
        })
    }
    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        len: usize,
        v: V,
    ) -> Result<V::Value, WalkError> {
        v.visit_seq(Items {
            walk: self,
            left: len,
        })
    }
    fn deserialize_map<V: Visitor<'de>>(self, v: V) -> Result<V::Value, WalkError> {
        v.visit_map(OneEntry {
            walk: self,
            done: false,
        })
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, WalkError> {
        v.visit_map(Fields {
            walk: self,
            fields: fields.iter(),
            next: None,
        })
    }
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _: &'static str,
        variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, WalkError> {
        v.visit_enum(FirstVariant(variants.first().copied().unwrap_or("")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_walk_finds_the_tables_and_their_keys() {
        let k = keys();
        for key in [
            "name",
            "domain.voxel",
            "ground.heightfield.height_scale",
            "materials.*.emissivity",
            "object.part.lathe.profile",
            "object.cylinder.radius",
            "snowfall.vortex.span",
            "snowfall.parcels_per_voxel",
            "sun.time",
            "camera.up",
            "render.exr",
            "melt.heat.temperature",
            "melt.sky_samples",
            "snowfall.animation.preview_width",
            "snowfall.animation.camera.look_at",
            "snowfall.drift.boundary",
            "snowfall.drift.inflow",
            "object.porosity",
        ] {
            assert!(k.iter().any(|x| x == key), "{key} not in {k:?}");
        }
        assert!(!k.iter().any(|x| x == "object.part.porosity"));
        assert!(
            !k.iter().any(|x| x == "snowfall.porosity"),
            "filled in by the scene"
        );
        assert!(!k.iter().any(|x| x == "render.phong_n"));
    }

    /// Every key of the format has a reader (a stage, the run, or a stage still to come),
    /// and every key the readers name is in the format.
    #[test]
    fn every_key_is_read_or_reserved() {
        let k = keys();
        // A table's name is not a key of its own: its keys are read, not the table.
        let is_table = |key: &str| k.iter().any(|o| o.starts_with(&format!("{key}.")));
        let unread: Vec<&String> = k
            .iter()
            .filter(|key| !is_table(key) && reader(key).is_none())
            .collect();
        assert!(unread.is_empty(), "keys no stage reads: {unread:?}");
        for key in SNOWFALL_KEYS
            .iter()
            .map(|s| format!("snowfall.{s}"))
            .chain(
                ANIMATION_KEYS
                    .iter()
                    .map(|s| format!("snowfall.animation.{s}")),
            )
            .chain(DRIFT_KEYS.iter().map(|s| format!("snowfall.drift.{s}")))
            .chain(RENDER_KEYS.iter().map(|s| format!("render.{s}")))
            .chain(MELT_KEYS.iter().map(|s| format!("melt.{s}")))
        {
            assert!(
                k.contains(&key),
                "{key} is listed as read but is not in the format"
            );
        }
        assert_eq!(reader("sun.irradiance"), Some(Reader::Stages(MELT)));
        assert_eq!(reader("materials.*.emissivity"), Some(Reader::Stages(MELT)));
        assert_eq!(reader("render.phong_n"), None);
        assert_eq!(
            reader("snowfall.animation.camera.look_at"),
            Some(Reader::Stages(SNOWFALL))
        );
        assert_eq!(
            reader("snowfall.animation.fps"),
            Some(Reader::Stages(SNOWFALL))
        );
        assert_eq!(reader("snowfall.animation.wind"), None);
        assert_eq!(
            reader("snowfall.drift.threshold"),
            Some(Reader::Stages(ACCUMULATE))
        );
        assert_eq!(reader("snowfall.drift.wind"), None);
        assert_eq!(reader("object.porosity"), Some(Reader::Stages(ACCUMULATE)));
        assert_eq!(reader("object.part.porosity"), None);
    }
}
