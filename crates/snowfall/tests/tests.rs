//! The snowfall crate's integration tests, one binary (one link) for all of them: each module
//! is one file of this folder.

mod accumulation;
mod animation;
mod caps;
mod cornice;
mod determinism;
mod drifting;
mod drip_line;
mod repose;
mod resume;
mod scenes;
mod slats;
mod snapshots;
mod wind_drift;
