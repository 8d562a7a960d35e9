//! Obstacle shapes, transforms, triangle BVH, inside tests and tessellation.
//!
//! The shapes of a scene ([`shape`]) are plain data; this crate answers the geometric
//! questions later stages ask of them: is a point inside (voxelization), what is the
//! bounding box, what is the analytic volume (tests), what triangles approximate it
//! (rendering), and where does a ray hit a triangle mesh (BVH).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bvh;
mod check;
pub mod ground;
pub mod object;
pub mod query;
pub mod shape;
pub mod tessellate;
pub mod transform;
pub mod triangle;
pub mod winding;

pub use bvh::{Bvh, Hit};
pub use object::{PreparedObject, PreparedPart, transform_aabb};
pub use shape::*;
pub use triangle::Tri;
pub use winding::MeshInside;
