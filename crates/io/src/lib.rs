//! Files in and out: `.npy` arrays, PNG/EXR images, PLY/OBJ/glTF meshes, height-field PNGs,
//! and atomic writes (every output is written to a temporary name, then renamed).
//! Animated PNGs of 8-bit sRGB frames (`apng::write_apng`, played by browsers) and
//! linear-light area-averaging downscales for their previews (`image::resize_rgb8`).
//!
//! This crate depends only on `snowscape-core`; stages never do I/O themselves.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod apng;
pub mod atomic;
pub mod heightfield;
pub mod image;
pub mod mesh_in;
pub mod mesh_out;
pub mod npy;
pub mod scene_glb;
pub mod vdb;
