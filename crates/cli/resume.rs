//! `resume.json` and `checkpoint/` in a run's output folder (docs/design.md section 3): what
//! a run had completed, so `snowscape run … --resume` goes on from there.
//!
//! The manifest holds the run's settings (every scene value by key path, the referenced
//! files' hashes, the seed, the stages and the flags that change outputs) and, for each stage
//! completed in order, its figures for `report.json`, its summary line and its warnings. It
//! is rewritten (atomically) after every stage, once the stage's files are written, so a
//! stage it lists has all its files under their final names. `checkpoint/` holds the slow
//! stages' checkpoints within a stage (the accumulation's, with the time-lapse covers it
//! handed out); it is removed when its stage completes.
//!
//! Promise: a resumed run with the same settings gives the same grids, images and report
//! (apart from timings) as an uninterrupted run; with other settings it is refused with a
//! message naming each changed key.

use crate::error::CliError;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use snowscape_core::Stage;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The manifest's file name in the output folder.
pub const MANIFEST: &str = "resume.json";
/// The folder of checkpoints within a stage.
pub const CHECKPOINT_DIR: &str = "checkpoint";
const FORMAT: u32 = 1;

/// A warning as recorded: its `report.json` form and its printed line.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct WarningRecord {
    /// As `report.json` lists it.
    pub json: Value,
    /// As it was printed.
    pub text: String,
}

/// A completed stage.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StageRecord {
    /// The stage's name (`Stage::name`).
    pub stage: String,
    /// Its figures in `report.json` (with its `seconds`).
    pub figures: Value,
    /// Its summary line.
    pub summary: String,
    /// The warnings it raised.
    pub warnings: Vec<WarningRecord>,
}

/// `resume.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Manifest {
    /// Format of this file.
    pub format: u32,
    /// The run's settings, key path → value.
    pub settings: BTreeMap<String, String>,
    /// The stages completed, in pipeline order.
    pub stages: Vec<StageRecord>,
}

impl Manifest {
    /// A manifest of a run with `settings` that has completed nothing yet.
    pub fn new(settings: BTreeMap<String, String>) -> Self {
        Self {
            format: FORMAT,
            settings,
            stages: Vec::new(),
        }
    }

    /// The record of `stage`, if it completed.
    pub fn completed(&self, stage: Stage) -> Option<&StageRecord> {
        self.stages.iter().find(|r| r.stage == stage.name())
    }

    /// Records `stage` as completed (replacing an earlier record of it).
    pub fn complete(&mut self, record: StageRecord) {
        self.stages.retain(|r| r.stage != record.stage);
        self.stages.push(record);
    }

    /// Reads `dir`'s manifest: `Ok(None)` when there is none.
    pub fn read(dir: &Path) -> Result<Option<Self>, CliError> {
        let path = dir.join(MANIFEST);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => {
                return Err(CliError::input(format!(
                    "{}: cannot read the run's checkpoint manifest: {e}",
                    path.display()
                )));
            }
        };
        let m: Manifest = serde_json::from_str(&text).map_err(|e| {
            CliError::input(format!(
                "{}: not a checkpoint manifest of this version ({e}); run without --resume to start again",
                path.display()
            ))
        })?;
        if m.format != FORMAT {
            return Err(CliError::input(format!(
                "{}: manifest format {}, this version reads {FORMAT}; run without --resume to start again",
                path.display(),
                m.format
            )));
        }
        Ok(Some(m))
    }

    /// Writes the manifest into `dir`, atomically.
    pub fn write(&self, dir: &Path) -> Result<(), CliError> {
        let path = dir.join(MANIFEST);
        let text = serde_json::to_string_pretty(self).map_err(|e| CliError::Write {
            path: path.clone(),
            source: std::io::Error::other(e),
        })?;
        snowscape_io::atomic::write_bytes_atomic(&path, format!("{text}\n").as_bytes())
            .map_err(CliError::write(&path))
    }
}

/// The checkpoint folder of `dir`.
pub fn checkpoint_dir(dir: &Path) -> PathBuf {
    dir.join(CHECKPOINT_DIR)
}

/// The keys whose values differ between `was` and `now`, as lines such as
/// `snowfall.depth: 0.2 → 0.3`, `object.2.name: added ("fir")`.
pub fn differences(was: &BTreeMap<String, String>, now: &BTreeMap<String, String>) -> Vec<String> {
    let mut keys: Vec<&String> = was.keys().chain(now.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter_map(|k| match (was.get(k), now.get(k)) {
            (Some(a), Some(b)) if a != b => Some(format!("{k}: {a} → {b}")),
            (Some(a), None) => Some(format!("{k}: removed (was {a})")),
            (None, Some(b)) => Some(format!("{k}: added ({b})")),
            _ => None,
        })
        .collect()
}

/// The refusal of a resume whose settings changed, naming the changes (at most 12).
pub fn changed_error(dir: &Path, changes: &[String]) -> CliError {
    let mut list: Vec<String> = changes.iter().take(12).map(|c| format!("  {c}")).collect();
    if changes.len() > 12 {
        list.push(format!("  … and {} more", changes.len() - 12));
    }
    CliError::Usage(format!(
        "--resume: the run in {} was made with other settings, so its results do not belong to this run:\n{}\nPut the settings back to resume it, or run without --resume to start again (its files are overwritten).",
        dir.display(),
        list.join("\n")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_name_changed_added_and_removed_keys() {
        let a: BTreeMap<String, String> = [("seed", "1"), ("snowfall.depth", "0.2"), ("x", "1")]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let mut b = a.clone();
        b.insert("snowfall.depth".into(), "0.3".into());
        b.remove("x");
        b.insert("y".into(), "2".into());
        assert_eq!(
            differences(&a, &b),
            [
                "snowfall.depth: 0.2 → 0.3",
                "x: removed (was 1)",
                "y: added (2)"
            ]
        );
        assert!(differences(&a, &a).is_empty());
    }
}
