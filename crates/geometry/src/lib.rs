//! Obstacle shapes, transforms, triangle BVH, inside tests and tessellation
#![forbid(unsafe_code)]
#![warn(missing_docs)]
