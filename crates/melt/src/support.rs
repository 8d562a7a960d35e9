//! Snow that has lost its support falls.
//!
//! Promise: a snow cell is supported when a chain of face-adjacent snow cells joins it to a
//! solid voxel (ground or object) or to the domain's sides (the snow around the domain holds
//! it). An unsupported cell (an overhang whose root melted away, a cap whose stone ledge
//! melted free) **falls** straight down, whole, with its state (ice, heat, water, grains)
//! until the voxel below is solid or snow, and lands there; lower cells land first, so a
//! falling block keeps its shape. Mass and heat are moved, not changed.

use crate::state::{Cells, NONE};
use crate::surface::NEIGHBOURS;
use snowscape_core::SolidGrid;

/// Cells that no chain of snow joins to a solid or to the domain's sides.
pub fn unsupported(cells: &Cells, solid: &SolidGrid) -> Vec<usize> {
    let d = cells.dims;
    let mut held = vec![false; cells.len()];
    let mut stack = Vec::new();
    #[allow(clippy::needless_range_loop)] // `c` indexes several per-cell arrays
    for c in 0..cells.len() {
        if !cells.has_snow(c) {
            continue;
        }
        let (i, j, k) = d.coords(cells.voxel[c] as usize);
        let at_side = i == 0 || k == 0 || i + 1 == d.nx || k + 1 == d.nz || j == 0;
        let on_solid = NEIGHBOURS.iter().any(|&(di, dj, dk)| {
            let (ni, nj, nk) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
            ni >= 0
                && nj >= 0
                && nk >= 0
                && (ni as usize) < d.nx
                && (nj as usize) < d.ny
                && (nk as usize) < d.nz
                && solid.is_solid(ni as usize, nj as usize, nk as usize)
        });
        if at_side || on_solid {
            held[c] = true;
            stack.push(c);
        }
    }
    while let Some(c) = stack.pop() {
        let (i, j, k) = d.coords(cells.voxel[c] as usize);
        for &(di, dj, dk) in &NEIGHBOURS {
            let (ni, nj, nk) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
            if ni < 0 || nj < 0 || nk < 0 {
                continue;
            }
            let (ni, nj, nk) = (ni as usize, nj as usize, nk as usize);
            if ni >= d.nx || nj >= d.ny || nk >= d.nz {
                continue;
            }
            if let Some(n) = cells.snow_at(ni, nj, nk)
                && !held[n]
            {
                held[n] = true;
                stack.push(n);
            }
        }
    }
    let mut free: Vec<usize> = (0..cells.len())
        .filter(|&c| cells.has_snow(c) && !held[c])
        .collect();
    // Lowest first, so a falling block lands bottom up.
    free.sort_by_key(|&c| {
        let (i, j, k) = d.coords(cells.voxel[c] as usize);
        (j, i, k)
    });
    free
}

/// Drops the unsupported cells; returns the ice moved, kg.
pub fn fall(cells: &mut Cells, solid: &SolidGrid) -> f64 {
    let free = unsupported(cells, solid);
    let d = cells.dims;
    let mut moved = 0.0;
    for c in free {
        let (i, j, k) = d.coords(cells.voxel[c] as usize);
        let mut land = j;
        while land > 0 {
            let below = land - 1;
            if solid.is_solid(i, below, k) || cells.snow_at(i, below, k).is_some() {
                break;
            }
            land = below;
        }
        if land == j {
            continue;
        }
        let to = cells.cell_for(d.index(i, land, k));
        debug_assert!(cells.index[d.index(i, land, k)] != NONE);
        moved += cells.ice[c] * cells.volume();
        cells.ice[to] = cells.ice[c];
        cells.fill[to] = cells.fill[c];
        cells.heat[to] = cells.heat[c];
        cells.water[to] = cells.water[c];
        cells.grain[to] = cells.grain[c];
        cells.wet[to] = cells.wet[c];
        cells.ice[c] = 0.0;
        cells.fill[c] = 0.0;
        cells.heat[c] = 0.0;
        cells.water[c] = 0.0;
    }
    moved
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::{Grid3, GridSpec, Vec3};

    #[test]
    fn a_floating_block_falls_onto_the_snow_below() {
        let spec = GridSpec::from_domain(Vec3::ZERO, Vec3::new(0.05, 0.1, 0.05), 0.01);
        let mut labels = Grid3::new(spec.dims);
        let mut fill = Grid3::new(spec.dims);
        for i in 0..5 {
            for k in 0..5 {
                *labels.get_mut(i, 0, k) = SolidGrid::GROUND;
                *fill.get_mut(i, 1, k) = 1.0;
            }
        }
        // Two cells stacked at (2, 6..8, 2), joined to nothing.
        *fill.get_mut(2, 6, 2) = 1.0;
        *fill.get_mut(2, 7, 2) = 0.5;
        let solid = SolidGrid { spec, labels };
        let mut cells = Cells::new(&fill, 0.01, 150.0, -1.0, 5e-4);
        let ice = cells.ice_kg();
        assert_eq!(unsupported(&cells, &solid).len(), 2);
        let moved = fall(&mut cells, &solid);
        assert!((moved - 1.5 * 150.0 * 1e-6).abs() < 1e-12);
        assert!((cells.ice_kg() - ice).abs() < 1e-15);
        assert!(cells.snow_at(2, 2, 2).is_some() && cells.snow_at(2, 3, 2).is_some());
        assert!(cells.snow_at(2, 6, 2).is_none());
        assert!(unsupported(&cells, &solid).is_empty());
    }
}
