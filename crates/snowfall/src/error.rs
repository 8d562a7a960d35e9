//! Errors of the snowfall stages (accumulate and the snowfall animation).

use snowscape_core::Invalid;
use thiserror::Error;

/// Why accumulation or the snowfall animation could not run.
#[derive(Debug, Error, PartialEq)]
pub enum SnowfallError {
    /// Parameters out of range (key paths relative to `[snowfall]`).
    #[error("invalid [snowfall] parameters: {}", .0.iter().map(|i| format!("{} (expected {})", i.path, i.expected)).collect::<Vec<_>>().join("; "))]
    Params(Vec<Invalid>),
    /// The solid grid cannot be used.
    #[error("unusable solid grid: {0}")]
    Grid(String),
    /// The animation's region of flakes cannot be used (empty, or holding too many).
    #[error("unusable snowfall animation region: {0}")]
    Region(String),
    /// A saved accumulation cannot be read or does not belong to this accumulation.
    #[error("unusable accumulation checkpoint: {0}")]
    Checkpoint(String),
    /// The caller asked the accumulation to stop (e.g. on SIGINT) at a resumable point.
    #[error("accumulation stopped after {done} of {total} parcels")]
    Stopped {
        /// Parcels settled or escaped by then.
        done: u64,
        /// Parcels of the whole accumulation.
        total: u64,
    },
}
