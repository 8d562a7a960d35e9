//! The render crate's integration tests, one binary (one link) for all of them: each module
//! is one file of this folder.

mod common;
mod footprint;
mod memory;
mod passes;
mod render;
