//! The seed's 3×3×3 spatial filter (6.2 step 3): a box filter, applied `passes` times.
//!
//! Promises: each pass replaces every voxel by the mean of the 27 voxels of its 3×3×3
//! neighbourhood, counting voxels outside the grid as 0 (so the surface closes at the
//! domain boundary). The box is separable, so a pass is three 3-tap sums, fused row by row:
//! for output row (i, j) the x sums of rows j-1, j, j+1 (three input planes) are kept in a
//! rolling set of three row buffers, summed along y, then along z, and written once to the
//! scratch grid; everything between the input read and the output write stays in L1.
//! Memory: one scratch grid, whatever the number of passes. Parallel over x-planes; every voxel's arithmetic is fixed, so the result is
//! bit-identical for any number of threads.

use rayon::prelude::*;
use snowscape_core::{Dims, Grid3};

/// Blurs `field` in place with the 3×3×3 box filter, `passes` times (0 leaves it unchanged).
pub fn blur_box3(field: &mut Grid3<f32>, passes: u32) {
    let d = field.dims();
    if passes == 0 || d.is_empty() {
        return;
    }
    let (ny, nz) = (d.ny, d.nz);
    let plane = ny * nz;
    let mut cur = std::mem::replace(field, Grid3::new(Dims::new(0, 0, 0))).into_vec();
    let mut out = vec![0.0f32; cur.len()];
    for _ in 0..passes {
        let src = &cur;
        let nx = d.nx;
        out.par_chunks_mut(plane).enumerate().for_each_init(
            // Three zero-padded rows of x-sums (rolling over j) and one of y-sums.
            || {
                (
                    [
                        vec![0.0f32; nz + 2],
                        vec![0.0f32; nz + 2],
                        vec![0.0f32; nz + 2],
                    ],
                    vec![0.0f32; nz + 2],
                )
            },
            |(xs, ys), (i, dst)| {
                let lo = i.saturating_sub(1);
                let hi = (i + 1).min(nx - 1);
                // x: sum of row j over planes i-1 ..= i+1 (zero outside), into a padded row.
                let x_row = |j: usize, row: &mut [f32]| {
                    let row = &mut row[1..=nz];
                    if j >= ny {
                        row.fill(0.0);
                        return;
                    }
                    row.copy_from_slice(&src[(lo * ny + j) * nz..][..nz]);
                    for p in lo + 1..=hi {
                        for (o, &s) in row.iter_mut().zip(&src[(p * ny + j) * nz..][..nz]) {
                            *o += s;
                        }
                    }
                };
                let (mut a, mut b, mut c) = (0usize, 1usize, 2usize);
                xs[a][1..=nz].fill(0.0);
                x_row(0, &mut xs[b]);
                const INV27: f32 = 1.0 / 27.0;
                for (j, out_row) in dst.chunks_exact_mut(nz).enumerate() {
                    x_row(j + 1, &mut xs[c]);
                    // y: rows j-1, j, j+1 of x-sums.
                    {
                        let (r0, r1, r2) = (&xs[a][1..=nz], &xs[b][1..=nz], &xs[c][1..=nz]);
                        for (((y, &u), &v), &w) in ys[1..=nz].iter_mut().zip(r0).zip(r1).zip(r2) {
                            *y = (u + v) + w;
                        }
                    }
                    // z: three neighbours in the padded y-row, and the 1/27 of the mean.
                    for (k, o) in out_row.iter_mut().enumerate() {
                        *o = ((ys[k] + ys[k + 1]) + ys[k + 2]) * INV27;
                    }
                    (a, b, c) = (b, c, a);
                }
            },
        );
        std::mem::swap(&mut cur, &mut out);
    }
    *field = Grid3::from_vec(d, cur).expect("blur keeps the grid's length");
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Direct 27-point mean with zeros outside, the definition.
    fn reference(g: &Grid3<f32>) -> Grid3<f32> {
        let d = g.dims();
        let mut o = Grid3::new(d);
        for i in 0..d.nx as i64 {
            for j in 0..d.ny as i64 {
                for k in 0..d.nz as i64 {
                    let mut s = 0.0f64;
                    for a in -1..=1 {
                        for b in -1..=1 {
                            for c in -1..=1 {
                                if let Some(v) = g.get_checked(glam::IVec3::new(
                                    (i + a) as i32,
                                    (j + b) as i32,
                                    (k + c) as i32,
                                )) {
                                    s += *v as f64;
                                }
                            }
                        }
                    }
                    *o.get_mut(i as usize, j as usize, k as usize) = (s / 27.0) as f32;
                }
            }
        }
        o
    }

    fn pseudo_random(d: Dims) -> Grid3<f32> {
        let mut x = 12345u32;
        let data = (0..d.len())
            .map(|_| {
                x = x.wrapping_mul(1664525).wrapping_add(1013904223);
                (x >> 31) as f32
            })
            .collect();
        Grid3::from_vec(d, data).unwrap()
    }

    #[test]
    fn one_pass_is_the_27_point_mean_with_zero_outside() {
        for d in [Dims::new(5, 6, 7), Dims::new(1, 1, 1), Dims::new(2, 1, 3)] {
            let g = pseudo_random(d);
            let mut b = g.clone();
            blur_box3(&mut b, 1);
            let r = reference(&g);
            for (x, y) in b.as_slice().iter().zip(r.as_slice()) {
                assert!((x - y).abs() < 1e-6, "{x} vs {y}");
            }
        }
    }

    #[test]
    fn passes_compose_and_mass_leaks_only_at_the_boundary() {
        let d = Dims::new(9, 8, 7);
        let g = pseudo_random(d);
        let mut two = g.clone();
        blur_box3(&mut two, 2);
        let r = reference(&reference(&g));
        for (x, y) in two.as_slice().iter().zip(r.as_slice()) {
            assert!((x - y).abs() < 1e-6);
        }
        // A blob far from the walls keeps its mass exactly (up to rounding).
        let mut c = Grid3::new(Dims::new(12, 12, 12));
        *c.get_mut(6, 6, 6) = 1.0;
        blur_box3(&mut c, 3);
        let m: f64 = c.as_slice().iter().map(|&v| v as f64).sum();
        assert!((m - 1.0).abs() < 1e-5, "{m}");
        // Symmetric spread: (1,2,3,2,1)-like weights along each axis.
        assert!((c.get(5, 6, 6) - c.get(7, 6, 6)).abs() < 1e-9);
        assert!((c.get(6, 4, 6) - c.get(6, 6, 8)).abs() < 1e-9);
        assert!(
            c.get(6, 6, 6) > c.get(6, 6, 7) && c.get(6, 6, 9) > &0.0 && c.get(6, 6, 10) == &0.0
        );
    }

    #[test]
    fn zero_passes_is_identity() {
        let g = pseudo_random(Dims::new(3, 3, 3));
        let mut b = g.clone();
        blur_box3(&mut b, 0);
        assert_eq!(b, g);
    }
}
