//! Shared plain-data types of the snowscape pipeline.
//!
//! Every stage (voxelize, snowfall, accumulate, melt, surface, render) is a function from
//! plain data to plain data; the types they pass each other live here and nowhere else:
//! a dense voxel grid ([`Grid3`]) placed in the world by a [`GridSpec`], a triangle mesh
//! ([`TriMesh`]), a [`Camera`], a [`Sun`], falling flakes ([`flake`]), surface [`Material`]s, seed streams ([`rng`]),
//! the memory guard ([`memory`]), range checks for parameters ([`check`]) and the one list
//! of the pipeline's stages ([`Stage`]).
//! This crate does no I/O.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod camera;
pub mod check;
pub mod flake;
pub mod geom;
pub mod grid;
pub mod material;
pub mod memory;
pub mod mesh;
pub mod progress;
pub mod rng;
pub mod solid;
pub mod stage;
pub mod sun;
pub mod warning;

pub use camera::Camera;
pub use check::{Checker, Invalid};
pub use flake::{CrystalForm, FallingFlake, FlakeForm};
pub use geom::{Aabb, Ray};
pub use glam::{self, Vec3};
pub use grid::{Dims, Grid3, GridSpec};
pub use material::Material;
pub use memory::{MemoryBudget, MemoryError, MemoryEstimate};
pub use mesh::TriMesh;
pub use progress::{NoProgress, Progress};
pub use solid::SolidGrid;
pub use stage::Stage;
pub use sun::Sun;
pub use warning::Warning;
