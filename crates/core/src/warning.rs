//! Warnings: a run that will go ahead but probably not as the user meant it (an object
//! outside the domain, a mesh in the wrong units, snow that fell through, a camera that sees
//! nothing of the scene). Each names its cause and its fix, and the scene key it concerns.
//!
//! Promise: plain data; `code` is stable (scripts may match on it), `message` is for people.

use serde::Serialize;

/// One warning, as printed by `check` and `run` and kept in `report.json` (`warnings`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Warning {
    /// Stable identifier, e.g. `object-outside-domain`.
    pub code: &'static str,
    /// What was found, why it matters and what to change.
    pub message: String,
    /// The scene key it concerns, dotted as in error messages (`object.2`, `camera`,
    /// `snowfall.depth`).
    pub key: String,
    /// Known before any stage runs (from the scene or the solid grid), as opposed to found
    /// in a stage's results; `--strict` turns the former into errors.
    #[serde(skip)]
    pub before_run: bool,
}

impl Warning {
    /// A warning known before the run.
    pub fn before_run(
        code: &'static str,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self {
            code,
            message: message.into(),
            key: key.into(),
            before_run: true,
        }
    }

    /// A warning found in a stage's results.
    pub fn after_run(
        code: &'static str,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self {
            before_run: false,
            ..Self::before_run(code, key, message)
        }
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "warning[{}] {}: {}", self.code, self.key, self.message)
    }
}
