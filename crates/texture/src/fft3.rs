//! Three-dimensional discrete Fourier transforms for the noise texture.
//!
//! [`inverse_real_3d`] turns a Hermitian half-spectrum into a real `n³` field, C order
//! (z fastest), without ever holding the full complex spectrum: the half along `k_z`
//! (`m = n/2 + 1` planes) is enough, and the last pass is a complex-to-real transform.
//! [`forward_3d`] is the plain complex forward transform used to measure spectra.
//!
//! Unnormalised, as in the textbook definition: the inverse is
//! `f(x) = Σ_k F(k) exp(+2πi k·x/n)` with no `1/n³` (the noise is normalised afterwards).
//!
//! Work order of the inverse (all passes are over contiguous rows, so each 1-D FFT reads and
//! writes cache lines in full; rustfft picks AVX kernels at run time):
//! 1. per `k_z` plane, in parallel: `fill` writes the plane as `[k_y][k_x]`; FFT the rows
//!    (along `k_x`), transpose to `[x][k_y]`, FFT the rows again (along `k_y`) → `[k_z][x][y]`;
//! 2. per block of 8 consecutive `x`, in parallel: gather the `k_z` column of each `(x, y)`
//!    (the block's part of each plane is contiguous), complex-to-real FFT along `z` into the
//!    output rows `[x][y][·]`, which the block owns; track min and max on the way.
//!
//! Every output value is computed by the same operations in the same order whatever the
//! thread count, so the result is bit-identical for any number of threads.

use rayon::prelude::*;
use realfft::RealFftPlanner;
use rustfft::FftPlanner;
use rustfft::num_complex::{Complex32, Complex64};

/// Number of `k_z` planes of the half-spectrum of an `n`-point real axis.
#[inline]
pub(crate) fn half_len(n: usize) -> usize {
    n / 2 + 1
}

/// Inverse 3-D DFT of a Hermitian half-spectrum to a real `n³` field, C order (z fastest),
/// with the field's smallest and largest value.
///
/// `fill(k_z, plane)` must write plane `k_z` (`0..n/2+1`) of the spectrum, `n × n` values in
/// layout `[k_y][k_x]` (k_x fastest). Planes `k_z = 0` and (for even `n`) `k_z = n/2` must be
/// Hermitian within themselves (`F(−k_x, −k_y) = F(k_x, k_y)*`); the imaginary part that
/// rounding leaves in those two planes is dropped before the last pass.
pub(crate) fn inverse_real_3d<F>(n: usize, fill: F) -> (Vec<f32>, f32, f32)
where
    F: Fn(usize, &mut [Complex32]) + Sync,
{
    let m = half_len(n);
    let nn = n * n;
    let fft = FftPlanner::<f32>::new().plan_fft_inverse(n);
    let c2r = RealFftPlanner::<f32>::new().plan_fft_inverse(n);

    // Pass 1: fill and 2-D inverse of each k_z plane → planes[k_z][x][y]. Each plane is its
    // own allocation, made inside the parallel task, so first-touch page faults run in parallel.
    let planes: Vec<Vec<Complex32>> = (0..m)
        .into_par_iter()
        .map_init(
            || {
                (
                    vec![Complex32::default(); nn],
                    vec![Complex32::default(); fft.get_inplace_scratch_len()],
                )
            },
            |(tmp, scratch), kz| {
                let mut plane = vec![Complex32::default(); nn];
                fill(kz, tmp); // [k_y][k_x]
                fft.process_with_scratch(tmp, scratch); // along k_x: [k_y][x]
                transpose::transpose(tmp, &mut plane, n, n); // [x][k_y]
                fft.process_with_scratch(&mut plane, scratch); // along k_y: [x][y]
                plane
            },
        )
        .collect();

    // Pass 2: complex-to-real along z, for blocks of B consecutive x. The block's part of
    // each k_z plane is contiguous (B·n values); the gathered rows [(x, y)][k_z] stay in L2.
    const B: usize = 8;
    let mut out = vec![0f32; n * nn];
    let planes = &planes;
    let (lo, hi) = out
        .par_chunks_mut(B * nn)
        .enumerate()
        .map_init(
            || {
                (
                    vec![Complex32::default(); B * n * m],
                    vec![Complex32::default(); c2r.get_scratch_len()],
                )
            },
            |(rows, scratch), (xb, chunk)| {
                let x0 = xb * B;
                let nr = (chunk.len() / nn) * n; // rows (x, y) in this block
                // In tiles of R rows, so the rows being written stay in L1.
                const R: usize = 32;
                for r0 in (0..nr).step_by(R) {
                    let len = R.min(nr - r0);
                    for (kz, plane) in planes.iter().enumerate() {
                        for (i, v) in plane[x0 * n + r0..][..len].iter().enumerate() {
                            rows[(r0 + i) * m + kz] = *v;
                        }
                    }
                }
                let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                for (row, dst) in rows.chunks_exact_mut(m).zip(chunk.chunks_exact_mut(n)) {
                    // DC and Nyquist of a real signal are real (Hermitian planes).
                    row[0].im = 0.0;
                    if n.is_multiple_of(2) {
                        row[m - 1].im = 0.0;
                    }
                    let res = c2r.process_with_scratch(row, dst, scratch);
                    debug_assert!(
                        res.is_ok(),
                        "c2r lengths and DC/Nyquist are set by construction"
                    );
                    let (a, b) = min_max(dst);
                    lo = lo.min(a);
                    hi = hi.max(b);
                }
                (lo, hi)
            },
        )
        .reduce(
            || (f32::INFINITY, f32::NEG_INFINITY),
            |(a, b), (c, d)| (a.min(c), b.max(d)),
        );
    (out, lo, hi)
}

/// Smallest and largest of `xs` (finite values), in 8 independent lanes so it vectorises.
#[inline]
pub(crate) fn min_max(xs: &[f32]) -> (f32, f32) {
    let mut lo = [f32::INFINITY; 8];
    let mut hi = [f32::NEG_INFINITY; 8];
    let mut chunks = xs.chunks_exact(8);
    for c in &mut chunks {
        for i in 0..8 {
            lo[i] = if c[i] < lo[i] { c[i] } else { lo[i] };
            hi[i] = if c[i] > hi[i] { c[i] } else { hi[i] };
        }
    }
    let (mut a, mut b) = (f32::INFINITY, f32::NEG_INFINITY);
    for i in 0..8 {
        a = a.min(lo[i]);
        b = b.max(hi[i]);
    }
    for &v in chunks.remainder() {
        a = a.min(v);
        b = b.max(v);
    }
    (a, b)
}

/// Forward 3-D DFT `F(k) = Σ_x f(x) exp(−2πi k·x/n)` of a real `n³` field (C order), in
/// double precision, C order `[k_x][k_y][k_z]`. Straightforward (used to measure spectra).
pub(crate) fn forward_3d(n: usize, data: &[f32]) -> Vec<Complex64> {
    let nn = n * n;
    let fft = FftPlanner::<f64>::new().plan_fft_forward(n);
    let mut buf: Vec<Complex64> = data
        .iter()
        .map(|&v| Complex64::new(v as f64, 0.0))
        .collect();
    // Along z: contiguous rows.
    buf.par_chunks_mut(n).for_each(|row| fft.process(row));
    // Along y, then x: gather each line, transform, scatter back. Per x-plane (for y) is
    // independent; for x the planes interleave, so gather lines of the whole array.
    buf.par_chunks_mut(nn).for_each(|plane| {
        let mut line = vec![Complex64::default(); n];
        for k in 0..n {
            for j in 0..n {
                line[j] = plane[j * n + k];
            }
            fft.process(&mut line);
            for j in 0..n {
                plane[j * n + k] = line[j];
            }
        }
    });
    let lines: Vec<Vec<Complex64>> = (0..nn)
        .into_par_iter()
        .map(|jk| {
            let mut line: Vec<Complex64> = (0..n).map(|i| buf[i * nn + jk]).collect();
            fft.process(&mut line);
            line
        })
        .collect();
    for (jk, line) in lines.iter().enumerate() {
        for (i, v) in line.iter().enumerate() {
            buf[i * nn + jk] = *v;
        }
    }
    buf
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Direct (slow) inverse DFT of one output point from a full spectrum.
    fn direct_inverse(n: usize, full: &[Complex64], x: [usize; 3]) -> f64 {
        let mut s = Complex64::default();
        for kx in 0..n {
            for ky in 0..n {
                for kz in 0..n {
                    let ph =
                        2.0 * std::f64::consts::PI * ((kx * x[0] + ky * x[1] + kz * x[2]) as f64)
                            / n as f64;
                    s += full[(kx * n + ky) * n + kz] * Complex64::from_polar(1.0, ph);
                }
            }
        }
        s.re
    }

    /// The half-spectrum inverse equals the direct inverse of the Hermitian full spectrum,
    /// for even and odd n; and forward(inverse(F)) = n³ F.
    #[test]
    fn inverse_matches_direct_dft_and_round_trips() {
        for n in [4usize, 5, 6] {
            // A Hermitian full spectrum from a real random field.
            let mut rng = snowscape_core::rng::stream(1, "test", n as u64);
            let field: Vec<f32> = (0..n * n * n)
                .map(|_| rand::RngExt::random::<f32>(&mut rng) - 0.5)
                .collect();
            let full = forward_3d(n, &field);
            let (out, lo, hi) = inverse_real_3d(n, |kz, plane| {
                for kx in 0..n {
                    for ky in 0..n {
                        let v = full[(kx * n + ky) * n + kz];
                        plane[ky * n + kx] = Complex32::new(v.re as f32, v.im as f32);
                    }
                }
            });
            assert_eq!(lo, out.iter().copied().fold(f32::INFINITY, f32::min));
            assert_eq!(hi, out.iter().copied().fold(f32::NEG_INFINITY, f32::max));
            let n3 = (n * n * n) as f64;
            for (idx, &v) in out.iter().enumerate() {
                let want = field[idx] as f64 * n3;
                assert!(
                    (v as f64 - want).abs() < 1e-3 * n3,
                    "n={n} idx={idx}: {v} vs {want}"
                );
            }
            let x = [1, 2, 3.min(n - 1)];
            let d = direct_inverse(n, &full, x);
            let got = out[(x[0] * n + x[1]) * n + x[2]] as f64;
            assert!((d - got).abs() < 1e-3 * n3, "direct {d} vs fft {got}");
        }
    }
}
