//! The accumulator's working layout: voxels stored column by column, y fastest.
//!
//! Falling parcels walk mostly downward and the stability rules search columns up and down,
//! so the accumulator keeps its grids with the voxels of one column (i, k) contiguous:
//! index = (i·nz + k)·ny + j. A vertical walk then reads one cache line per 64 voxels
//! instead of one per voxel (the C order of [`snowscape_core::Grid3`], z fastest, puts
//! vertical neighbours nz elements apart). Grids are converted once on the way in (the solid
//! labels) and once on the way out (the fill fraction); the column index of (i, k) is the
//! same `i·nz + k` as in the column-top arrays.

use rayon::prelude::*;
use snowscape_core::{Dims, Grid3};

/// Index arithmetic of the column layout over `dims`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Columns {
    pub dims: Dims,
}

impl Columns {
    /// The layout over `dims`.
    pub fn new(dims: Dims) -> Self {
        Columns { dims }
    }

    /// Index of voxel (i, j, k).
    #[inline(always)]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (i * self.dims.nz + k) * self.dims.ny + j
    }

    /// Voxel (i, j, k) of an index.
    #[inline(always)]
    pub fn coords(&self, c: usize) -> (usize, usize, usize) {
        let d = self.dims;
        let (col, j) = (c / d.ny, c % d.ny);
        (col / d.nz, j, col % d.nz)
    }

    /// `grid` (C order) mapped by `f` into the column layout.
    pub fn gather<T: Sync, U: Send + Default + Clone>(
        &self,
        grid: &Grid3<T>,
        f: impl Fn(&T) -> U + Sync,
    ) -> Vec<U> {
        let d = self.dims;
        let mut out = vec![U::default(); d.len()];
        let src = grid.as_slice();
        out.par_chunks_mut(d.nz * d.ny)
            .enumerate()
            .for_each(|(i, slab)| {
                for k in 0..d.nz {
                    for j in 0..d.ny {
                        slab[k * d.ny + j] = f(&src[d.index(i, j, k)]);
                    }
                }
            });
        out
    }

    /// Column-layout values `data` mapped by `f` into a C-order grid.
    pub fn scatter<T: Sync, U: Send + Default + Clone>(
        &self,
        data: &[T],
        f: impl Fn(&T) -> U + Sync,
    ) -> Grid3<U> {
        let d = self.dims;
        let mut out = vec![U::default(); d.len()];
        out.par_chunks_mut(d.ny * d.nz)
            .enumerate()
            .for_each(|(i, slab)| {
                for j in 0..d.ny {
                    for k in 0..d.nz {
                        slab[j * d.nz + k] = f(&data[self.index(i, j, k)]);
                    }
                }
            });
        Grid3::from_vec(d, out).unwrap_or_else(|| Grid3::new(d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_and_coords_are_inverse_and_columns_contiguous() {
        let c = Columns::new(Dims::new(3, 5, 4));
        let mut seen = [false; 60];
        for i in 0..3 {
            for j in 0..5 {
                for k in 0..4 {
                    let n = c.index(i, j, k);
                    assert!(!seen[n]);
                    seen[n] = true;
                    assert_eq!(c.coords(n), (i, j, k));
                    if j > 0 {
                        assert_eq!(c.index(i, j - 1, k) + 1, n);
                    }
                }
            }
        }
    }

    #[test]
    fn gather_then_scatter_round_trips() {
        let d = Dims::new(4, 3, 5);
        let mut g = Grid3::<f32>::new(d);
        for (n, v) in g.as_mut_slice().iter_mut().enumerate() {
            *v = n as f32;
        }
        let c = Columns::new(d);
        let col = c.gather(&g, |&v| v);
        assert_eq!(col[c.index(1, 2, 3)], *g.get(1, 2, 3));
        let back = c.scatter(&col, |&v| v);
        assert_eq!(back.as_slice(), g.as_slice());
    }
}
