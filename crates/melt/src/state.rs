//! The snow as the melt stage holds it: one record per voxel that has (or had) snow.
//!
//! Promise: a cell's ice mass per voxel volume `ice` (kg/m³) and its fill share one density,
//! `ice = fill × density`; melting lowers both at constant density, refreezing raises the
//! density at constant fill. `heat` is the enthalpy relative to ice at 0 °C, J per m³ of
//! voxel: negative is cold content (`T = heat / (c_i ice)`), positive is heat that melts ice at
//! the next phase step. Everything is f64 so that the energy and mass accounts close to
//! rounding. Cells never disappear (an emptied cell keeps its slot with no ice), so cell ids
//! stay valid through a run; snow that falls may add cells.

use crate::physics::{C_ICE, RHO_ICE};
use crate::{MeltState, WarmObject};
use snowscape_core::{Dims, Grid3};

/// No cell in this voxel.
pub const NONE: u32 = u32::MAX;

/// The snow voxels and their state.
#[derive(Clone, Debug)]
pub struct Cells {
    /// Grid dims.
    pub dims: Dims,
    /// Voxel edge, m.
    pub h: f64,
    /// Per voxel of the grid: its cell id, or [`NONE`].
    pub index: Vec<u32>,
    /// Per cell: its voxel's index in the grid.
    pub voxel: Vec<u32>,
    /// Ice, kg per m³ of voxel.
    pub ice: Vec<f64>,
    /// Fraction of the voxel the snow fills.
    pub fill: Vec<f64>,
    /// Enthalpy relative to ice at 0 °C, J per m³ of voxel.
    pub heat: Vec<f64>,
    /// Liquid water held, kg per m³ of voxel.
    pub water: Vec<f64>,
    /// Mean grain diameter, m.
    pub grain: Vec<f64>,
    /// True once the cell has held liquid water (its albedo then follows the thaw curve).
    pub wet: Vec<bool>,
}

impl Cells {
    /// Cells for every voxel with `fill > 0`, of density `rho` (kg/m³ where full), at
    /// temperature `t_c` (°C, at most 0), with grains of diameter `grain` m.
    pub fn new(fill: &Grid3<f32>, h: f64, rho: f64, t_c: f64, grain: f64) -> Self {
        let dims = fill.dims();
        let mut index = vec![NONE; dims.len()];
        let mut voxel = Vec::new();
        for (v, &f) in fill.as_slice().iter().enumerate() {
            if f > 0.0 {
                index[v] = voxel.len() as u32;
                voxel.push(v as u32);
            }
        }
        let fills: Vec<f64> = voxel
            .iter()
            .map(|&v| (fill.as_slice()[v as usize] as f64).min(1.0))
            .collect();
        let ice: Vec<f64> = fills.iter().map(|f| f * rho).collect();
        let n = voxel.len();
        Self {
            dims,
            h,
            index,
            heat: ice.iter().map(|m| C_ICE * m * t_c.min(0.0)).collect(),
            voxel,
            ice,
            fill: fills,
            water: vec![0.0; n],
            grain: vec![grain; n],
            wet: vec![false; n],
        }
    }

    /// Number of cells (with or without ice left).
    pub fn len(&self) -> usize {
        self.voxel.len()
    }

    /// True when there are no cells.
    pub fn is_empty(&self) -> bool {
        self.voxel.is_empty()
    }

    /// Voxel volume, m³.
    pub fn volume(&self) -> f64 {
        self.h.powi(3)
    }

    /// Temperature of cell `c`, °C (0 while it holds water or pending melt heat, or no ice).
    #[inline]
    pub fn temperature(&self, c: usize) -> f64 {
        if self.ice[c] > 0.0 && self.heat[c] < 0.0 {
            self.heat[c] / (C_ICE * self.ice[c])
        } else {
            0.0
        }
    }

    /// Density of cell `c`'s snow, kg/m³ (0 when empty).
    #[inline]
    pub fn density(&self, c: usize) -> f64 {
        if self.fill[c] > 0.0 {
            (self.ice[c] / self.fill[c]).min(RHO_ICE)
        } else {
            0.0
        }
    }

    /// True when cell `c` holds ice.
    #[inline]
    pub fn has_snow(&self, c: usize) -> bool {
        self.ice[c] > 0.0
    }

    /// The cell at voxel `(i, j, k)` if it holds ice.
    #[inline]
    pub fn snow_at(&self, i: usize, j: usize, k: usize) -> Option<usize> {
        let c = self.index[self.dims.index(i, j, k)];
        (c != NONE && self.ice[c as usize] > 0.0).then_some(c as usize)
    }

    /// The cell of voxel `v`, made empty first if there was none.
    pub fn cell_for(&mut self, v: usize) -> usize {
        if self.index[v] == NONE {
            self.index[v] = self.voxel.len() as u32;
            self.voxel.push(v as u32);
            self.ice.push(0.0);
            self.fill.push(0.0);
            self.heat.push(0.0);
            self.water.push(0.0);
            self.grain.push(0.0);
            self.wet.push(false);
        }
        self.index[v] as usize
    }

    // The sums start from +0 so that an empty cover reports 0, not −0 (a float sum of
    // nothing is −0).

    /// Total ice, kg.
    pub fn ice_kg(&self) -> f64 {
        (0.0 + self.ice.iter().sum::<f64>()) * self.volume()
    }

    /// Total liquid water held, kg.
    pub fn water_kg(&self) -> f64 {
        (0.0 + self.water.iter().sum::<f64>()) * self.volume()
    }

    /// Total enthalpy, J.
    pub fn heat_j(&self) -> f64 {
        (0.0 + self.heat.iter().sum::<f64>()) * self.volume()
    }

    /// Snow volume (fill × voxel volume), m³.
    pub fn snow_volume(&self) -> f64 {
        (0.0 + self.fill.iter().sum::<f64>()) * self.volume()
    }

    /// The state as dense grids.
    pub fn to_state(&self) -> MeltState {
        let mut s = MeltState {
            fill: Grid3::new(self.dims),
            density: Grid3::new(self.dims),
            water: Grid3::new(self.dims),
            temperature: Grid3::new(self.dims),
            grain: Grid3::new(self.dims),
        };
        for c in 0..self.len() {
            let v = self.voxel[c] as usize;
            if self.ice[c] > 0.0 {
                s.fill.as_mut_slice()[v] = self.fill[c].clamp(0.0, 1.0) as f32;
                s.density.as_mut_slice()[v] = self.density(c) as f32;
                s.temperature.as_mut_slice()[v] = self.temperature(c) as f32;
                s.grain.as_mut_slice()[v] = self.grain[c] as f32;
            }
            s.water.as_mut_slice()[v] = self.water[c] as f32;
        }
        s
    }
}

/// Per solid label: true when it is a warm object, and its index in the warm list.
pub fn warm_index(warm: &[WarmObject], label: u16) -> Option<usize> {
    warm.iter().position(|w| w.label == label)
}
