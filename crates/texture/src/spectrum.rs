//! The 1/f^β spectrum of the noise texture (seed 6.2, steps 1–2) and its measurement.
//!
//! Spectrum: at integer frequency `k = (k_x, k_y, k_z)` (signed, `−n/2 < k_i ≤ n/2`, in cycles
//! per tile) the coefficient is `F(k) = |k|^(−β/2) · e^{iφ(k)}` with a uniformly random phase
//! `φ`, so the power `|F|² = |k|^(−β)`: "power inversely proportional to frequency" for the
//! seed's β = 1. The mean term `F(0)` is zero. Hermitian symmetry `F(−k) = F(k)*` makes the
//! inverse transform real; only the half `k_z ≥ 0` is stored, and inside the planes
//! `k_z = 0` and `k_z = n/2` the symmetry is enforced explicitly (points that are their own
//! mirror, such as `(n/2, 0, 0)`, get a real coefficient of the same magnitude, sign random).
//!
//! Randomness: the phases of row `(k_z, k_y)` come from
//! `rng::stream(seed, "noise", k_z · n + k_y)`, so they do not depend on threads. Phases are
//! uniform over 4096 equally spaced angles (a table instead of trigonometry).
//!
//! Measurement: [`radial_power_spectrum`] averages `|F(k)|²` over shells of `|k|` rounded to
//! the nearest integer, and [`spectral_slope`] fits the log-log slope.

use crate::fft3;
use rand::Rng;
use rustfft::num_complex::Complex32;
use snowscape_core::rng;

/// Signed frequency of DFT bin `k` of an `n`-point axis (`−n/2 < k_s ≤ n/2`), squared.
#[inline]
fn freq2(k: usize, n: usize) -> usize {
    let ks = if k <= n / 2 { k } else { n - k };
    ks * ks
}

/// Bits of one random phase: phases are uniform over 2^12 equally spaced angles (steps of
/// 0.09°, far below anything the field's statistics can show), read from a table, so filling
/// the spectrum needs no trigonometry and one `u64` gives five phases.
const PHASE_BITS: u32 = 12;

/// `e^{iφ}` for the 2^12 phases `φ = 2π j / 2^12`.
fn phase_table() -> &'static [Complex32] {
    static TABLE: std::sync::OnceLock<Vec<Complex32>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let len = 1usize << PHASE_BITS;
        (0..len)
            .map(|j| {
                let (s, c) = (std::f64::consts::TAU * j as f64 / len as f64).sin_cos();
                Complex32::new(c as f32, s as f32)
            })
            .collect()
    })
}

/// The 1/f^β half-spectrum generator for an `n³` texture.
pub(crate) struct OneOverF {
    n: usize,
    seed: u64,
    /// `|k|^(−β/2)` indexed by the integer `|k|²` (0 for the mean term).
    amp: Vec<f32>,
    /// Squared signed frequency of each bin, `k²` for `k` in `0..n`.
    k2: Vec<usize>,
}

impl OneOverF {
    /// Spectrum generator; `beta` and `n` are validated by the caller.
    pub(crate) fn new(n: usize, beta: f32, seed: u64) -> Self {
        let h = n / 2;
        let max_k2 = 3 * h * h;
        let e = -(beta as f64) / 4.0; // |k|^(−β/2) = (|k|²)^(−β/4)
        let amp = (0..=max_k2)
            .map(|k2| {
                if k2 == 0 {
                    0.0
                } else {
                    (k2 as f64).powf(e) as f32
                }
            })
            .collect();
        let k2 = (0..n).map(|k| freq2(k, n)).collect();
        Self { n, seed, amp, k2 }
    }

    /// Writes plane `k_z` of the half-spectrum, layout `[k_y][k_x]` (k_x fastest).
    pub(crate) fn fill_plane(&self, kz: usize, plane: &mut [Complex32]) {
        let n = self.n;
        const MASK: u64 = (1 << PHASE_BITS) - 1;
        const PER_DRAW: usize = (64 / PHASE_BITS) as usize;
        let table = phase_table();
        let kz2 = kz * kz;
        for (ky, row) in plane.chunks_exact_mut(n).enumerate() {
            let mut rng = rng::stream(self.seed, "noise", (kz * n + ky) as u64);
            let amp = &self.amp[freq2(ky, n) + kz2..];
            // One u64 gives PER_DRAW phases of PHASE_BITS bits each.
            for (fs, k2s) in row.chunks_mut(PER_DRAW).zip(self.k2.chunks(PER_DRAW)) {
                let mut bits = rng.next_u64();
                for (f, &k2) in fs.iter_mut().zip(k2s) {
                    *f = table[(bits & MASK) as usize] * amp[k2];
                    bits >>= PHASE_BITS;
                }
            }
        }
        if kz == 0 || (n.is_multiple_of(2) && kz == n / 2) {
            hermitian_plane(plane, n);
        }
    }
}

/// Makes an `n × n` plane Hermitian, `F(−k_x, −k_y) = F(k_x, k_y)*`: of each mirror pair the
/// one with the smaller linear index is kept and the other set to its conjugate; a point that
/// is its own mirror becomes real with its magnitude kept and the sign of its real part.
fn hermitian_plane(plane: &mut [Complex32], n: usize) {
    // The mirror negates both indices, so this holds for either index order of the plane.
    for a in 0..n {
        let ma = (n - a) % n;
        for b in 0..n {
            let mb = (n - b) % n;
            let (i, j) = (a * n + b, ma * n + mb);
            if i > j {
                plane[i] = plane[j].conj();
            } else if i == j {
                let a = plane[i].norm();
                plane[i] = Complex32::new(if plane[i].re < 0.0 { -a } else { a }, 0.0);
            }
        }
    }
}

/// Mean power `|F(k)|²` of a real `n³` field (C order) over shells of integer radius
/// `|k|` (rounded), for shells `0..=n/2`; element `s` is the mean over shell `s` (0 when the
/// shell is empty; shell 0 holds only the mean term).
///
/// The spectrum is unnormalised (`F(k) = Σ_x f(x) e^{−2πi k·x/n}`); an affine change of the
/// field (such as the texture's normalisation to 0..1) scales it by a constant and changes
/// shell 0 only, so slopes are the same before and after normalisation.
pub fn radial_power_spectrum(data: &[f32], n: usize) -> Vec<f64> {
    let mut sum = vec![0f64; n / 2 + 1];
    let mut count = vec![0u64; n / 2 + 1];
    if n == 0 || data.len() != n * n * n {
        return sum;
    }
    let spec = fft3::forward_3d(n, data);
    for kx in 0..n {
        for ky in 0..n {
            for kz in 0..n {
                let k2 = (freq2(kx, n) + freq2(ky, n) + freq2(kz, n)) as f64;
                let s = k2.sqrt().round() as usize;
                if s < sum.len() {
                    sum[s] += spec[(kx * n + ky) * n + kz].norm_sqr();
                    count[s] += 1;
                }
            }
        }
    }
    sum.iter()
        .zip(&count)
        .map(|(&s, &c)| if c > 0 { s / c as f64 } else { 0.0 })
        .collect()
}

/// Least-squares slope of `ln P(k)` against `ln k` over shells `k_lo..=k_hi` of a radial
/// power spectrum (−β for 1/f^β noise). `NaN` when fewer than two usable shells.
pub fn spectral_slope(power: &[f64], k_lo: usize, k_hi: usize) -> f64 {
    let pts: Vec<(f64, f64)> = (k_lo.max(1)..=k_hi.min(power.len().saturating_sub(1)))
        .filter(|&k| power[k] > 0.0)
        .map(|k| ((k as f64).ln(), power[k].ln()))
        .collect();
    if pts.len() < 2 {
        return f64::NAN;
    }
    let np = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / np, b + y / np));
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), &(x, y)| {
        (a + (x - mx) * (y - my), b + (x - mx) * (x - mx))
    });
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The filled half-spectrum has |F|² = |k|^−β exactly, a zero mean term, and the two
    /// Hermitian planes satisfy F(−k) = F(k)*.
    #[test]
    fn spectrum_has_power_law_and_hermitian_planes() {
        let n = 8;
        let g = OneOverF::new(n, 1.0, 3);
        for kz in 0..fft3::half_len(n) {
            let mut plane = vec![Complex32::default(); n * n];
            g.fill_plane(kz, &mut plane);
            for kx in 0..n {
                for ky in 0..n {
                    let k2 = (freq2(kx, n) + freq2(ky, n) + kz * kz) as f32;
                    let f = plane[ky * n + kx];
                    let want = if k2 == 0.0 { 0.0 } else { 1.0 / k2.sqrt() };
                    assert!((f.norm_sqr() - want).abs() < 1e-5, "|F|² at {kx},{ky},{kz}");
                    if kz == 0 || kz == n / 2 {
                        let g = plane[((n - ky) % n) * n + (n - kx) % n];
                        assert!((f - g.conj()).norm() < 1e-7, "Hermitian at {kx},{ky},{kz}");
                    }
                }
            }
        }
    }

    /// The slope fit recovers an exact power law, and is NaN without data.
    #[test]
    fn slope_of_exact_power_law() {
        let p: Vec<f64> = (0..40)
            .map(|k| if k == 0 { 0.0 } else { (k as f64).powf(-1.7) })
            .collect();
        assert!((spectral_slope(&p, 2, 30) + 1.7).abs() < 1e-12);
        assert!(spectral_slope(&p, 5, 5).is_nan());
    }
}
