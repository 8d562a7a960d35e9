//! `report.json`: what a run did, per stage, in the figures users and the acceptance checks
//! read (docs/design.md section 3).

use serde::Serialize;
use serde_json::{Map, Value, json};
use snowscape_core::{Stage, Warning};
use snowscape_scene::Scene;
use std::path::Path;

/// The report of one run, filled stage by stage.
#[derive(Debug, Serialize)]
pub struct Report {
    scene: String,
    version: &'static str,
    seed: u64,
    grid: Value,
    stages: Map<String, Value>,
    warnings: Vec<Value>,
}

impl Report {
    /// A report for `scene` run with `seed`, with no stages yet.
    pub fn new(scene: &Scene, seed: u64) -> Self {
        let d = scene.domain;
        Self {
            scene: scene.name.clone(),
            version: env!("CARGO_PKG_VERSION"),
            seed,
            grid: json!({
                "dims": d.dims.as_array(),
                "voxel": d.voxel,
                "origin": d.origin.to_array(),
            }),
            stages: Map::new(),
            warnings: Vec::new(),
        }
    }

    /// Records a warning; returns it as recorded.
    pub fn warning(&mut self, w: &Warning) -> Value {
        let v = serde_json::to_value(w).unwrap_or(Value::Null);
        self.warnings.push(v.clone());
        v
    }

    /// Records a warning as an earlier run recorded it (`--resume`).
    pub fn warning_recorded(&mut self, v: Value) {
        self.warnings.push(v);
    }

    /// Records a stage's figures as an earlier run recorded them (`--resume`).
    pub fn stage_recorded(&mut self, stage: &str, figures: Value) {
        self.stages.insert(stage.to_string(), figures);
    }

    /// Records a stage's figures; `seconds` is added to them. Returns them as recorded.
    pub fn stage(&mut self, stage: Stage, seconds: f64, figures: impl Serialize) -> Value {
        let mut v = serde_json::to_value(figures).unwrap_or(Value::Null);
        if !v.is_object() {
            v = json!({});
        }
        if let Value::Object(m) = &mut v {
            m.insert("seconds".into(), json!((seconds * 1e4).round() / 1e4));
        }
        self.stages.insert(stage.name().to_string(), v.clone());
        v
    }

    /// Writes the report atomically as pretty JSON.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        snowscape_io::atomic::write_bytes_atomic(path, format!("{text}\n").as_bytes())
    }
}
