//! The io crate's integration tests, one module per file (one test binary per crate).

mod apng;
mod exr_layers;
mod robustness;
mod scene_glb;
mod vdb;
