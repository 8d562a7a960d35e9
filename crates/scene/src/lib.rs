//! Scene files: TOML to validated plain data with source locations, and the built-in scenes.
//!
//! A scene file (docs/design.md section 5) is read in three steps: the TOML text is parsed with
//! spans ([`spans`]), deserialized into a document model that rejects unknown keys
//! ([`doc`], private), then checked and turned into a [`Scene`] ([`build`], private): ranges,
//! names, cross-references, mesh and height-field files. Every problem becomes a
//! [`SceneError`] naming file, line and column of the offending text.
//!
//! Promise: [`load`], [`parse`] and [`resolve`] never panic on any input; a returned
//! [`Scene`] is within every documented range, so later stages need not re-check it. The
//! [`Scene`] keeps its source ([`SceneSource`]) so a later stage can still point at a key
//! ([`Scene::error_at`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod build;
pub mod builtin;
mod describe;
mod doc;
pub mod error;
mod fingerprint;
mod load;
pub mod schema;
pub mod spans;
mod warnings;

pub use builtin::{builtin, builtin_names, builtins};
pub use error::SceneError;
pub use load::{load, parse, resolve};
pub use snowscape_params::solar;
pub use spans::SpanIndex;

use glam::Vec3;
use snowscape_core::{Camera, GridSpec, Material, Stage, Sun};
use snowscape_geometry::{Ground, Object};
use snowscape_params::solar::ZonedTime;
use snowscape_params::{MeltParams, RenderParams, SnowfallParams};
use std::path::PathBuf;
use std::sync::Arc;

/// The most voxels a scene's grid may have (2^31): beyond it a run cannot fit a machine.
pub const MAX_VOXELS: u64 = 1 << 31;

/// A validated scene: plain data for every stage, plus where it came from.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Scene name (the `name` key, else the file stem).
    pub name: String,
    /// Free-text description (the `description` key), if any.
    pub description: Option<String>,
    /// Seed of every random stream of the run (`seed`, default 1).
    pub seed: u64,
    /// The voxel grid over the domain box.
    pub domain: GridSpec,
    /// The domain's size as written (the grid may be up to one voxel larger per axis).
    pub domain_size: Vec3,
    /// The ground surface.
    pub ground: Ground,
    /// The ground's material.
    pub ground_material: Material,
    /// Obstacles, in file order, names unique.
    pub objects: Vec<Object>,
    /// Weather of the snowfall; `None` when the scene has no `[snowfall]` table (no
    /// accumulate or snowfall stage then). Its wind preset is applied (the result has
    /// `preset = none`), and its `animation` (`[snowfall.animation]`, the snowfall stage's
    /// table) has `rate` filled in with the preset's [`AnimationParams::default_rate`] when
    /// the file writes neither `rate` nor `count`. Its `porosity` holds every object's
    /// `porosity` key in file order (index n for object n, `SolidGrid` label n + 2; 0 where
    /// the object does not write it), and its `drift` the `[snowfall.drift]` table.
    ///
    /// [`AnimationParams::default_rate`]: snowscape_params::AnimationParams::default_rate
    pub snowfall: Option<SnowfallParams>,
    /// The sun (where it stands at the start).
    pub sun: Sun,
    /// The place and the moment the sun was given for, if it was (`[sun]` latitude,
    /// longitude, time): the melt stage moves the sun from there.
    pub sun_place: Option<SunPlace>,
    /// The weather of the melt; `None` without a `[melt]` table (no melt stage then).
    pub melt: Option<MeltParams>,
    /// The camera.
    pub camera: Camera,
    /// Snow-cover rendering parameters.
    pub render: RenderParams,
    /// The quality the scene was scaled to ([`Scene::with_quality`]).
    pub quality: Quality,
    /// The file, its text and the span index.
    pub source: SceneSource,
}

/// A place on the Earth and a moment, from which the sun's position follows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunPlace {
    /// Degrees north.
    pub latitude: f64,
    /// Degrees east.
    pub longitude: f64,
    /// Local time with its UTC offset.
    pub time: ZonedTime,
}

/// Where a scene came from: file name, text and key spans.
#[derive(Clone, Debug)]
pub struct SceneSource {
    /// The file as named in messages (the path given, or `builtin:NAME`).
    pub file: String,
    /// The file's path on disk, `None` for built-in scenes.
    pub path: Option<PathBuf>,
    /// Folder that relative mesh and height-field paths are resolved against.
    pub base_dir: PathBuf,
    /// The TOML text.
    pub text: Arc<str>,
    /// Key path → spans of the text.
    pub spans: SpanIndex,
    /// Key path of each object's parts: `part_paths[o][p]` is e.g. `"object.2.cylinder"`
    /// or `"object.2.part.1.box"`.
    pub part_paths: Vec<Vec<String>>,
}

/// How fine a run is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Quality {
    /// Quick look: voxel edge doubled (an eighth of the voxels), image half width and
    /// half height.
    Preview,
    /// As the scene file says.
    #[default]
    Final,
}

impl std::str::FromStr for Quality {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "preview" => Ok(Quality::Preview),
            "final" => Ok(Quality::Final),
            _ => Err(format!("unknown quality `{s}`; expected preview or final")),
        }
    }
}

impl std::fmt::Display for Quality {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Quality::Preview => "preview",
            Quality::Final => "final",
        })
    }
}

impl Scene {
    /// An error at the text of `key_path` (dotted, array items by 0-based index, e.g.
    /// `"object.2.cylinder.radius"`), or at its closest existing parent key; the message
    /// is prefixed with the key path.
    pub fn error_at(&self, key_path: &str, message: impl Into<String>) -> SceneError {
        let found = self.source.spans.lookup(key_path);
        let message = format!("{key_path}: {}", message.into());
        SceneError::at(
            &self.source.file,
            &self.source.text,
            found.entry.value,
            message,
            key_path.to_string(),
        )
    }

    /// Key path of part `part` of object `object`, e.g. `"object.2.part.1.box"`.
    pub fn part_key_path(&self, object: usize, part: usize) -> String {
        self.source
            .part_paths
            .get(object)
            .and_then(|p| p.get(part))
            .cloned()
            .unwrap_or_else(|| format!("object.{object}"))
    }

    /// The scene scaled to a quality. [`Quality::Preview`] doubles the voxel edge (dims
    /// recomputed from the domain size, so about an eighth of the voxels) and halves the
    /// image width and height (at least 16 pixels each); [`Quality::Final`] leaves the
    /// scene as written. Scaling is relative to the file: a preview of a preview is a
    /// preview. The snowfall animation is left as written: its duration, frame rate, flakes
    /// and `preview_width` (a preview of the animation is as long as the final one, at the
    /// preview's image size).
    pub fn with_quality(mut self, q: Quality) -> Scene {
        if self.quality == q {
            return self;
        }
        let (voxel_factor, image_factor) = match (self.quality, q) {
            (Quality::Final, Quality::Preview) => (2.0, 0.5),
            (Quality::Preview, Quality::Final) => (0.5, 2.0),
            _ => (1.0, 1.0),
        };
        let h = self.domain.voxel * voxel_factor;
        self.domain = GridSpec::from_domain(self.domain.origin, self.domain_size, h);
        let scale = |n: u32| ((n as f32 * image_factor).round() as u32).max(16);
        self.camera.width = scale(self.camera.width);
        self.camera.height = scale(self.camera.height);
        self.quality = q;
        self
    }

    /// The stages a full run of this scene performs, in pipeline order: `voxelize`,
    /// `accumulate` when the scene has a `[snowfall]` table, `melt` when it has a `[melt]`
    /// table, `render`, then `snowfall` (the animation) when its `[snowfall]` table has an
    /// `animation` table (`[snowfall.animation]`).
    pub fn stages(&self) -> Vec<Stage> {
        let mut s = vec![Stage::Voxelize];
        if self.snowfall.is_some() {
            s.push(Stage::Accumulate);
        }
        if self.melt.is_some() {
            s.push(Stage::Melt);
        }
        s.push(Stage::Render);
        if self
            .snowfall
            .as_ref()
            .is_some_and(|sf| sf.animation.is_some())
        {
            s.push(Stage::Snowfall);
        }
        s
    }

    /// Whether the scene has what `stage` needs (the table it reads).
    pub fn configures(&self, stage: Stage) -> bool {
        self.stages().contains(&stage)
    }

    /// A human summary for `snowscape check`: grid, memory, ground, objects (with their
    /// bounds), sun, camera, the stages that would run (several lines, no trailing newline).
    pub fn describe(&self) -> String {
        describe::describe(self, None)
    }

    /// [`Scene::describe`] with the voxels each object fills (`voxels[n]` for object `n`,
    /// from the solid grid).
    pub fn describe_with_voxels(&self, voxels: &[u64]) -> String {
        describe::describe(self, Some(voxels))
    }
}
