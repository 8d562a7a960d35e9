//! Voxelize a scene's ground and obstacles into the labelled solid grid
#![forbid(unsafe_code)]
#![warn(missing_docs)]
