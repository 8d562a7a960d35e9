//! The io crate's integration tests, one module per file (one test binary per crate).

mod apng;
mod exr_layers;
mod scene_glb;
mod robustness;
mod vdb;
