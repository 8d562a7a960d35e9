//! The seed's 3×3×3 spatial filter (6.2 step 3): a box filter, applied `passes` times.
//!
//! Promises: each pass replaces every voxel by the mean of the 27 voxels of its 3×3×3
//! neighbourhood, counting voxels outside the grid as 0 (so the surface closes at the
//! domain boundary). The box is separable, so a pass is three 3-tap sums; the x sum reads
//! three planes of the input and writes one plane of a scratch grid, then the y and z sums run
//! in place on that plane while it is in cache. Memory: one scratch grid, whatever the number
//! of passes. Parallel over x-planes; every voxel's arithmetic is fixed, so the result is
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
        out.par_chunks_mut(plane).enumerate().for_each_init(
            || (vec![0.0f32; nz], vec![0.0f32; nz], vec![0.0f32; nz + 2]),
            |(prev, keep, pad), (i, dst)| {
                // x: dst = src[i-1] + src[i] + src[i+1].
                let mid = &src[i * plane..][..plane];
                dst.copy_from_slice(mid);
                if i > 0 {
                    add(dst, &src[(i - 1) * plane..][..plane]);
                }
                if (i + 1) * plane < src.len() {
                    add(dst, &src[(i + 1) * plane..][..plane]);
                }
                // y, in place: row j = old(j-1) + old(j) + old(j+1).
                prev.fill(0.0);
                for j in 0..ny {
                    let (head, tail) = dst.split_at_mut((j + 1) * nz);
                    let row = &mut head[j * nz..];
                    keep.copy_from_slice(row);
                    if j + 1 < ny {
                        for ((r, &p), &n) in row.iter_mut().zip(prev.iter()).zip(&tail[..nz]) {
                            *r = (p + *r) + n;
                        }
                    } else {
                        add(row, prev);
                    }
                    std::mem::swap(prev, keep);
                }
                // z, in place with a zero-padded copy of the row, and the 1/27 of the mean.
                const INV27: f32 = 1.0 / 27.0;
                for row in dst.chunks_exact_mut(nz) {
                    pad[1..=nz].copy_from_slice(row);
                    for (k, r) in row.iter_mut().enumerate() {
                        *r = ((pad[k] + pad[k + 1]) + pad[k + 2]) * INV27;
                    }
                }
            },
        );
        std::mem::swap(&mut cur, &mut out);
    }
    *field = Grid3::from_vec(d, cur).expect("blur keeps the grid's length");
}

#[inline]
fn add(dst: &mut [f32], src: &[f32]) {
    for (o, &s) in dst.iter_mut().zip(src) {
        *o += s;
    }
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
                                if let Some(v) = g.get_checked(glam::IVec3::new((i + a) as i32, (j + b) as i32, (k + c) as i32)) {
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
        assert!(c.get(6, 6, 6) > c.get(6, 6, 7) && c.get(6, 6, 9) > &0.0 && c.get(6, 6, 10) == &0.0);
    }

    #[test]
    fn zero_passes_is_identity() {
        let g = pseudo_random(Dims::new(3, 3, 3));
        let mut b = g.clone();
        blur_box3(&mut b, 0);
        assert_eq!(b, g);
    }
}
