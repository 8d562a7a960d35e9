//! Falling flakes as the snowfall animation hands them to the renderer: plain data, one frame
//! at a time.
//!
//! The snowfall crate moves the flakes (the accumulation stage's wind and flake physics); the
//! render crate draws them (3-D textures of aggregated crystals). Neither knows the other:
//! this is all that passes between them.

use glam::Vec3;

/// The crystal form the flakes are built of (from the cloud's virtual temperature).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CrystalForm {
    /// Thin hexagonal plates (and sector plates' solid cores).
    Plate,
    /// Stellar dendrites: six branched arms.
    Dendrite,
    /// Needles and columns.
    Column,
}

/// What the flakes of one snowfall are made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlakeForm {
    /// The single crystals' form.
    pub crystal: CrystalForm,
    /// A single crystal's largest dimension, metres.
    pub crystal_diameter: f32,
    /// Mean number of crystals stuck together beyond the first (0: single crystals; 10 and
    /// more: large soft ぼたん雪 aggregates).
    pub aggregation: f32,
}

/// One flake at one moment (the middle of a frame's exposure).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FallingFlake {
    /// Which flake this is (unique in an animation): picks its shape and how it tumbles,
    /// the same in every frame.
    pub id: u64,
    /// Centre, metres.
    pub position: Vec3,
    /// Velocity, m/s (the motion blur is drawn along it).
    pub velocity: Vec3,
    /// Largest dimension, metres.
    pub diameter: f32,
    /// Seconds since the flake entered the animation (its tumbling phase).
    pub age: f32,
}
