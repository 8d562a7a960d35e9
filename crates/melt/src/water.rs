//! Phase change and meltwater: heat above 0 °C melts ice, cold snow refreezes water, water
//! beyond what the snow holds runs down the column and drains out at the bottom of the snow.
//!
//! Promise: mass is conserved exactly in the account (ice + water held + drained) and so is
//! energy (latent heat of melt and refreeze, and heat passed on). Per column, top to bottom:
//! 1. a cell with positive heat melts `min(ice, heat / L_f)` of ice; its fill falls with its
//!    ice at constant density; heat left in a cell with no ice passes down with its water;
//! 2. a cell below 0 °C holding water refreezes `min(water, −heat / L_f)`; the new ice fills
//!    the pores, so its density rises at constant fill (up to ice's 917 kg/m³);
//! 3. water beyond [`WATER_HOLDING`] of the ice moves into the next snow cell down the column;
//!    where the next voxel down is solid, or the grid ends, it drains (and heat in transit
//!    passes into that solid). Through air it falls on to the snow below.
//!
//! Columns are independent, so they run in parallel with the same result on any thread count.

use crate::physics::{L_F, RHO_ICE, WATER_HOLDING};
use crate::state::Cells;
use rayon::prelude::*;
use snowscape_core::SolidGrid;

/// What one phase step did, per m³ of voxel summed over cells (multiply by the voxel volume).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WaterAccount {
    /// Ice melted.
    pub melted: f64,
    /// Water refrozen.
    pub refrozen: f64,
    /// Water drained out of the snow.
    pub drained: f64,
    /// Heat passed into solid below cells that melted away.
    pub to_ground: f64,
    /// Cells that lost all their ice.
    pub emptied: u64,
}

impl WaterAccount {
    fn add(mut self, o: WaterAccount) -> WaterAccount {
        self.melted += o.melted;
        self.refrozen += o.refrozen;
        self.drained += o.drained;
        self.to_ground += o.to_ground;
        self.emptied += o.emptied;
        self
    }
}

/// One cell's state, moved through a column.
#[derive(Clone, Copy, Debug)]
struct Cell {
    ice: f64,
    fill: f64,
    heat: f64,
    water: f64,
    wet: bool,
}

/// The cells of each column that has any, top first: `(column (i, k), cell ids)`.
pub fn columns(cells: &Cells) -> Vec<((usize, usize), Vec<u32>)> {
    let d = cells.dims;
    let mut by_column: std::collections::BTreeMap<(usize, usize), Vec<(usize, u32)>> =
        std::collections::BTreeMap::new();
    for c in 0..cells.len() {
        let (i, j, k) = d.coords(cells.voxel[c] as usize);
        by_column.entry((i, k)).or_default().push((j, c as u32));
    }
    by_column
        .into_iter()
        .map(|(col, mut v)| {
            v.sort_by_key(|&(j, _)| std::cmp::Reverse(j));
            (col, v.into_iter().map(|(_, c)| c).collect())
        })
        .collect()
}

/// Melts, refreezes and percolates every column once; `columns` as [`columns`] made them
/// for these cells. The cells whose ice or fill changed are added to `changed`.
pub fn phase_step(
    cells: &mut Cells,
    solid: &SolidGrid,
    columns: &[((usize, usize), Vec<u32>)],
    changed: &mut Vec<u32>,
) -> WaterAccount {
    // Each column reads and writes only its own cells: gather, update, scatter.
    let results: Vec<(Vec<(u32, Cell)>, WaterAccount)> = columns
        .par_iter()
        .map(|((i, k), ids)| column(cells, solid, *i, *k, ids))
        .collect();
    let mut total = WaterAccount::default();
    for (updates, acc) in results {
        total = total.add(acc);
        for (id, s) in updates {
            let c = id as usize;
            if cells.ice[c] != s.ice || cells.fill[c] != s.fill {
                changed.push(id);
            }
            cells.ice[c] = s.ice;
            cells.fill[c] = s.fill;
            cells.heat[c] = s.heat;
            cells.water[c] = s.water;
            cells.wet[c] = s.wet;
        }
    }
    total
}

fn column(
    cells: &Cells,
    solid: &SolidGrid,
    i: usize,
    k: usize,
    ids: &[u32],
) -> (Vec<(u32, Cell)>, WaterAccount) {
    let d = cells.dims;
    let mut acc = WaterAccount::default();
    let mut out = Vec::new();
    let (mut carry_w, mut carry_h) = (0.0f64, 0.0f64);
    let mut above: Option<u32> = None;
    for &c in ids {
        let ci = c as usize;
        let voxel = cells.voxel[ci];
        let carrying = carry_w > 0.0 || carry_h > 0.0;
        let (heat, water) = (cells.heat[ci], cells.water[ci]);
        let settled = water <= 0.0 || (heat == 0.0 && water <= WATER_HOLDING * cells.ice[ci]);
        if !carrying && heat <= 0.0 && settled {
            // Nothing arrives, nothing to melt, nothing to refreeze or pass on.
            above = Some(voxel);
            continue;
        }
        // Water and heat in transit that meet a solid between the cell above and this one
        // drain there, passed into it.
        if let Some(va) = above
            && carrying
        {
            let (_, j, _) = d.coords(voxel as usize);
            let (_, ja, _) = d.coords(va as usize);
            if (j + 1..ja).any(|jj| solid.is_solid(i, jj, k)) {
                acc.drained += carry_w;
                acc.to_ground += carry_h;
                carry_w = 0.0;
                carry_h = 0.0;
            }
        }
        above = Some(voxel);
        let mut s = Cell {
            ice: cells.ice[ci],
            fill: cells.fill[ci],
            heat: cells.heat[ci] + carry_h,
            water: cells.water[ci] + carry_w,
            wet: cells.wet[ci],
        };
        carry_w = 0.0;
        carry_h = 0.0;
        let had_ice = s.ice > 0.0;
        // 1. Melt.
        if s.heat > 0.0 && s.ice > 0.0 {
            let m = s.ice.min(s.heat / L_F);
            let density = s.ice / s.fill;
            s.heat -= m * L_F;
            s.ice -= m;
            s.water += m;
            acc.melted += m;
            if s.ice <= 1e-12 * density {
                // The last of it: count the crumb as melted too.
                acc.melted += s.ice;
                s.water += s.ice;
                s.heat -= s.ice * L_F;
                s.ice = 0.0;
                s.fill = 0.0;
            } else {
                s.fill = s.ice / density;
            }
        }
        // 2. Refreeze.
        if s.heat < 0.0 && s.water > 0.0 && s.ice > 0.0 {
            let r = s.water.min(-s.heat / L_F);
            s.water -= r;
            s.ice += r;
            s.heat += r * L_F;
            acc.refrozen += r;
            if s.ice > RHO_ICE * s.fill {
                s.fill = (s.ice / RHO_ICE).min(1.0);
            }
        }
        if s.water > 0.0 {
            s.wet = true;
        }
        // 3. Percolate: water beyond the holding capacity, and all heat and water of a cell
        // left without ice, go on down.
        let hold = WATER_HOLDING * s.ice;
        if s.water > hold {
            carry_w = s.water - hold;
            s.water = hold;
        }
        if s.ice <= 0.0 {
            if had_ice {
                acc.emptied += 1;
            }
            carry_h = s.heat.max(0.0);
            carry_w += s.water;
            s.water = 0.0;
            s.heat = 0.0;
        }
        out.push((c, s));
    }
    // Out of the bottom of the grid.
    acc.drained += carry_w;
    acc.to_ground += carry_h;
    (out, acc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::{Dims, Grid3, GridSpec, Vec3};

    fn column_world(n: usize, depth: usize) -> (Cells, SolidGrid) {
        let spec = GridSpec::from_domain(Vec3::ZERO, Vec3::new(0.01, 0.01 * n as f32, 0.01), 0.01);
        let mut labels = Grid3::new(spec.dims);
        *labels.get_mut(0, 0, 0) = SolidGrid::GROUND;
        let mut fill = Grid3::new(Dims::new(1, n, 1));
        for j in 1..=depth {
            *fill.get_mut(0, j, 0) = 1.0;
        }
        (
            Cells::new(&fill, 0.01, 200.0, -2.0, 5e-4),
            SolidGrid { spec, labels },
        )
    }

    #[test]
    fn surface_melt_refreezes_in_cold_snow_below_and_conserves_mass() {
        let (mut cells, solid) = column_world(8, 5);
        let top = cells.snow_at(0, 5, 0).unwrap();
        // Enough heat to melt half of the top cell.
        cells.heat[top] = 0.5 * 200.0 * L_F;
        let before = cells.ice_kg() + cells.water_kg();
        let cols = columns(&cells);
        let acc = phase_step(&mut cells, &solid, &cols, &mut Vec::new());
        let v = cells.volume();
        let after = cells.ice_kg() + cells.water_kg() + acc.drained * v;
        assert!((before - after).abs() < 1e-12 * before);
        assert!(acc.melted > 0.0);
        // The top cell holds 5 % of its remaining ice; the rest runs down and refreezes until
        // the cold content of the four cells below (c_i ρ ΔT each) is used up, then drains.
        use crate::physics::C_ICE;
        let cold = 4.0 * C_ICE * 200.0 * 2.0 / L_F;
        assert!((acc.refrozen - cold).abs() < 1e-9 * cold, "{acc:?}");
        assert!(
            (acc.drained - (100.0 - 0.05 * 100.0 - cold - 4.0 * 0.05 * (200.0 + cold / 4.0))).abs()
                < 1e-6,
            "{acc:?}"
        );
        let below = cells.snow_at(0, 4, 0).unwrap();
        assert!(cells.density(below) > 200.0 && cells.temperature(below) == 0.0);
        assert!((cells.fill[top] - 0.5).abs() < 1e-9);
    }

    #[test]
    fn a_melted_column_drains_all_its_water() {
        let (mut cells, solid) = column_world(8, 3);
        for c in 0..cells.len() {
            cells.heat[c] = 300.0 * L_F; // more than the ice needs
        }
        let ice = cells.ice_kg();
        let cols = columns(&cells);
        let acc = phase_step(&mut cells, &solid, &cols, &mut Vec::new());
        assert_eq!(cells.ice_kg(), 0.0);
        assert!((acc.drained * cells.volume() - ice).abs() < 1e-12 * ice);
        assert_eq!(acc.emptied, 3);
        assert!(acc.to_ground > 0.0);
    }
}
