//! Stage *melt* (the seed's chapter 4): sun, sky, warm objects and heat conduction reshape the
//! snow cover.
//!
//! Starting from the accumulated cover (a fill grid) and the solid world, each step of
//! `params.step` seconds:
//!
//! 1. **Surface** ([`surface`]): the snow voxels open to the air, their normal (the gradient
//!    of the twice box-blurred field, as the renderer's surface) and their true area (the
//!    exposed faces' area divided by `‖n‖₁`, exact for a plane); cached per voxel, the
//!    sky-view fraction and what the rest of the hemisphere sees, and the view factor to each
//!    warm object, by rays through the voxel world ([`rays`]).
//! 2. **Energy balance** ([`balance`]) at each surface voxel, W/m²: direct and diffuse sun,
//!    long-wave from the sky, the surroundings and the warm objects, sensible heat, minus
//!    the snow's emission (the equation is in [`balance`]), plus the ground's heat under
//!    snow lying on it. The terms that depend on the snow's own temperature are taken
//!    implicitly, so a thin voxel cannot overshoot.
//! 3. **Conduction** ([`conduct`]) inside the snow, `ρc ∂T/∂t = ∇·(k(ρ)∇T)` with Sturm's
//!    conductivity, explicit sub-steps under the positivity bound (each sub-step at most
//!    `C_i / Σ_j G_ij` for every voxel: new temperatures are convex mixtures of old ones).
//! 4. **Phase change and water** ([`water`]): heat above 0 °C melts ice; a voxel's fill falls
//!    with its ice and it empties when none is left; meltwater beyond 5 % of the ice
//!    percolates down the column, refreezes where the snow is below 0 °C (its density
//!    rises), and drains out at the bottom of the snow.
//! 5. **Support** ([`support`]), checked once per simulated hour: snow no longer joined to a
//!    solid through other snow (an overhang whose root melted) **falls** straight down and
//!    lands on what lies beneath.
//!
//! Promise: mass and energy are accounted for exactly ([`MeltReport`]): ice before = ice
//! after + water drained + water held; energy absorbed = change of the snow's heat content +
//! latent heat of the ice melted − of the water refrozen (+ what passed into the ground from
//! voxels that melted away). Fill stays in 0..1. The output is the same, bit for bit, for any
//! number of threads.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod balance;
pub mod checkpoint;
pub mod conduct;
pub mod physics;
pub mod rays;
mod run;
pub mod state;
pub mod support;
pub mod surface;
pub mod water;

pub use checkpoint::MeltCheckpoint;
pub use run::{MeltPoint, MeltResume, melt, melt_resumable, melt_with_frames};
pub use snowscape_params::{HeatSource, MeltParams};

use glam::Vec3;
use snowscape_core::{Dims, Grid3, MemoryEstimate, SolidGrid};
use snowscape_params::solar::ZonedTime;

/// Where the sun stands through the melt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SunPath {
    /// The same direction (unit, toward the sun) for the whole melt: the scene gave azimuth and
    /// elevation.
    Fixed(Vec3),
    /// The sun moves: the scene gave a place and the moment the melt starts.
    Clock {
        /// Degrees north.
        latitude: f64,
        /// Degrees east.
        longitude: f64,
        /// The start of the melt.
        start: ZonedTime,
    },
}

impl SunPath {
    /// Unit vector toward the sun and its elevation in degrees, `seconds` after the start.
    pub fn at(&self, seconds: f64) -> (Vec3, f64) {
        match *self {
            SunPath::Fixed(d) => (d, d.y.clamp(-1.0, 1.0).asin().to_degrees() as f64),
            SunPath::Clock {
                latitude,
                longitude,
                start,
            } => {
                let t = start.plus_seconds(seconds);
                let p = snowscape_params::solar::solar_position(latitude, longitude, &t);
                let d = snowscape_core::Sun::direction_from_angles(
                    p.azimuth_deg as f32,
                    p.elevation_deg as f32,
                );
                (d, p.elevation_deg)
            }
        }
    }
}

/// A warm object as the melt stage sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmObject {
    /// Its label in the solid grid.
    pub label: u16,
    /// Surface temperature, °C.
    pub temperature: f32,
    /// Long-wave emissivity of its material.
    pub emissivity: f32,
}

/// How energy reaches the snow surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Forcing {
    /// The energy balance of sun, sky, objects and air (the stage's normal use).
    Weather,
    /// A fixed net flux into every exposed surface, W/m² of true area, and nothing else: for
    /// tests and calibration against the closed-form melt `Q·A·t / L_f`.
    Constant(f64),
}

/// Everything the melt stage reads.
#[derive(Clone, Debug)]
pub struct MeltInput<'a> {
    /// The cover: fill 0..1 per voxel (`snow.npy`).
    pub snow: &'a Grid3<f32>,
    /// The solid world with object labels.
    pub solid: &'a SolidGrid,
    /// The `[melt]` table.
    pub params: &'a MeltParams,
    /// The sun's path.
    pub sun: SunPath,
    /// The beam with the sun at the zenith, W/m² (`sun.irradiance`).
    pub irradiance: f32,
    /// Density of the snow where it is full, kg/m³ (the accumulation's fresh density).
    pub snow_density: f32,
    /// Temperature of the snow at the start, °C (at most 0).
    pub snow_temperature: f32,
    /// Grain diameter of the snow at the start, m (the render's snow type).
    pub grain_size: f32,
    /// Warm objects.
    pub warm: Vec<WarmObject>,
    /// Long-wave emissivity per solid label (index 1 the ground, `n + 2` object `n`);
    /// labels beyond the list count as 0.9.
    pub emissivity: Vec<f32>,
    /// Energy source.
    pub forcing: Forcing,
}

/// The melt state a later stage or run needs, per voxel of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct MeltState {
    /// Fraction of the voxel the snow fills, 0..1 (`snow_melted.npy`): its ice mass is
    /// `fill × density × h³`.
    pub fill: Grid3<f32>,
    /// Density of the snow in its part of the voxel, kg/m³ (`melt_density.npy`), 0 without
    /// snow; refreezing raises it.
    pub density: Grid3<f32>,
    /// Liquid water held, kg per m³ of voxel (`melt_water.npy`).
    pub water: Grid3<f32>,
    /// Temperature, °C (`melt_temperature.npy`), 0 without snow.
    pub temperature: Grid3<f32>,
    /// Mean grain diameter, m (`melt_grain.npy`), 0 without snow: wet and refrozen snow
    /// coarsens into melt forms.
    pub grain: Grid3<f32>,
}

/// The energy account of a melt, joules over the whole run (positive into the snow).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct EnergyTerms {
    /// Direct sun absorbed.
    pub direct_j: f64,
    /// Diffuse sky light absorbed.
    pub diffuse_j: f64,
    /// Sunlight reflected by the snow around onto the snow, absorbed.
    pub reflected_j: f64,
    /// Long-wave from the sky absorbed.
    pub longwave_sky_j: f64,
    /// Long-wave from objects, ground and other snow absorbed (warm objects included).
    pub longwave_objects_j: f64,
    /// Of which from the warm objects.
    pub longwave_warm_j: f64,
    /// Sensible heat from the air (negative when the air is colder than the snow).
    pub sensible_j: f64,
    /// Long-wave emitted by the snow (a loss, written positive).
    pub emitted_j: f64,
    /// Heat from the ground into snow lying on it.
    pub ground_j: f64,
    /// A prescribed flux ([`Forcing::Constant`]).
    pub prescribed_j: f64,
}

impl EnergyTerms {
    /// The net energy absorbed: every term in, minus what was emitted.
    pub fn net(&self) -> f64 {
        self.direct_j
            + self.diffuse_j
            + self.reflected_j
            + self.longwave_sky_j
            + self.longwave_objects_j
            + self.sensible_j
            + self.ground_j
            + self.prescribed_j
            - self.emitted_j
    }
}

/// What a melt did (`stages.melt` of report.json).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct MeltReport {
    /// Hours melted.
    pub hours: f64,
    /// Melt steps taken.
    pub steps: u64,
    /// Conduction sub-steps taken in all.
    pub conduction_substeps: u64,
    /// Net energy absorbed by the snow, J (the sum of `energy`'s terms).
    pub energy_absorbed_j: f64,
    /// Its terms.
    pub energy: EnergyTerms,
    /// Change of the snow's sensible heat content, J (warming cold snow toward 0 °C).
    pub sensible_heat_change_j: f64,
    /// Latent heat of the ice melted, J.
    pub latent_melt_j: f64,
    /// Latent heat released by water refreezing, J.
    pub latent_refreeze_j: f64,
    /// Heat left over where a voxel melted away with nothing beneath but the ground, J.
    pub passed_to_ground_j: f64,
    /// Snow volume (fill × voxel volume) at the start, m³.
    pub snow_volume_before_m3: f64,
    /// Snow volume at the end, m³.
    pub snow_volume_after_m3: f64,
    /// Ice at the start, kg.
    pub ice_before_kg: f64,
    /// Ice at the end, kg.
    pub ice_after_kg: f64,
    /// Ice melted, kg.
    pub meltwater_kg: f64,
    /// Water refrozen, kg.
    pub refrozen_kg: f64,
    /// Water that left the snow at its bottom, kg.
    pub drained_kg: f64,
    /// Water still held in the snow, kg.
    pub water_held_kg: f64,
    /// Snow that lost its support and fell, kg.
    pub fallen_kg: f64,
    /// Surface voxels at the end.
    pub surface_voxels: u64,
    /// Voxels holding snow at the start (the cells conduction updates each sub-step).
    pub snow_voxels: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Of which finding the surface (normals, areas).
    pub surface_seconds: f64,
    /// Of which what the surface sees (sky, surroundings, warm objects).
    pub view_seconds: f64,
    /// Of which the energy balance with its shadow rays.
    pub energy_seconds: f64,
    /// Of which conduction.
    pub conduction_seconds: f64,
    /// Of which melt, water, grains, occluders and support.
    pub water_seconds: f64,
}

/// A melt's result.
#[derive(Clone, Debug)]
pub struct Melted {
    /// The melted snow and its state.
    pub state: MeltState,
    /// The account.
    pub report: MeltReport,
}

/// Errors of the melt stage.
#[derive(Debug, thiserror::Error)]
pub enum MeltError {
    /// The snow grid and the solid grid differ in size.
    #[error("the snow grid is {snow:?} voxels but the solid grid is {solid:?}")]
    Dims {
        /// The snow's dims.
        snow: [usize; 3],
        /// The solid's dims.
        solid: [usize; 3],
    },
    /// An input value is out of range.
    #[error("{0}")]
    Input(String),
    /// A saved melt cannot be read or does not belong to this melt.
    #[error("unusable melt checkpoint: {0}")]
    Checkpoint(String),
    /// The caller asked the melt to stop ([`snowscape_core::Progress::stop_requested`], or
    /// the resumable melt's hook).
    #[error("the melt stopped after {done} of {steps} steps")]
    Stopped {
        /// Steps done.
        done: u64,
        /// Steps of the whole melt.
        steps: u64,
    },
}

/// Memory the melt stage needs for a grid of `dims` with about `snow_voxels` voxels of snow:
/// the occluder codes and cell index over the grid, per-voxel state of the snow, and the five
/// output grids.
pub fn estimate_memory(dims: Dims, snow_voxels: u64) -> MemoryEstimate {
    let n = dims.len() as u64;
    let bytes = n * (2 + 4 + 5 * 4 + 4) + snow_voxels * 160;
    MemoryEstimate::new(
        "melt",
        bytes,
        "a coarser [domain].voxel (memory falls with its cube) or a smaller domain",
    )
}
