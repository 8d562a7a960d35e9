//! 3-D Sobel gradient of a periodic `n³` field (seed 6.3: "the normal is the density
//! gradient from a 3D Sobel operator").
//!
//! The operator is separable: for `∂/∂x` it is the central difference `[−1, 0, 1]` along x
//! times the smoothing `[1, 2, 1]` along y and along z (and likewise for y and z). Its
//! weights sum to 32 on a linear ramp `f = a·x`, so the result is divided by 32 and a ramp's
//! gradient comes out exactly as `a`, in units of value per texel. Indices wrap around
//! (the texture is periodic).

use glam::Vec3;
use rayon::prelude::*;

/// Sobel gradient of every texel of a periodic `n³` field (C order, z fastest).
pub(crate) fn sobel_gradient(n: usize, data: &[f32]) -> Vec<Vec3> {
    let nn = n * n;
    // Along z, per row: s = [1,2,1] smoothing, d = [−1,0,1] difference (wrapped).
    let mut s_z = vec![0f32; n * nn];
    let mut d_z = vec![0f32; n * nn];
    s_z.par_chunks_mut(n)
        .zip(d_z.par_chunks_mut(n))
        .zip(data.par_chunks(n))
        .for_each(|((s, d), f)| {
            for k in 0..n {
                let km = if k == 0 { n - 1 } else { k - 1 };
                let kp = if k + 1 == n { 0 } else { k + 1 };
                s[k] = f[km] + 2.0 * f[k] + f[kp];
                d[k] = f[kp] - f[km];
            }
        });
    let wrap = |i: usize, di: isize| ((i as isize + di).rem_euclid(n as isize)) as usize;
    let mut grad = vec![Vec3::ZERO; n * nn];
    grad.par_chunks_mut(nn).enumerate().for_each(|(i, plane)| {
        let ii = [wrap(i, -1), i, wrap(i, 1)];
        for j in 0..n {
            let jj = [wrap(j, -1), j, wrap(j, 1)];
            fn slice(buf: &[f32], r: usize, n: usize) -> &[f32] {
                &buf[r * n..(r + 1) * n]
            }
            let row = |buf, a: usize, b: usize| slice(buf, ii[a] * n + jj[b], n);
            // s rows at (x±1, y−1..y+1) and (x−1..x+1, y±1); d rows at all 9 (x, y).
            let (sxm, sxp) = (
                [row(&s_z, 0, 0), row(&s_z, 0, 1), row(&s_z, 0, 2)],
                [row(&s_z, 2, 0), row(&s_z, 2, 1), row(&s_z, 2, 2)],
            );
            let (sym, syp) = (
                [row(&s_z, 0, 0), row(&s_z, 1, 0), row(&s_z, 2, 0)],
                [row(&s_z, 0, 2), row(&s_z, 1, 2), row(&s_z, 2, 2)],
            );
            let d: [[&[f32]; 3]; 3] =
                std::array::from_fn(|a| std::array::from_fn(|b| row(&d_z, a, b)));
            let out = &mut plane[j * n..(j + 1) * n];
            for k in 0..n {
                let gx = (sxp[0][k] - sxm[0][k])
                    + 2.0 * (sxp[1][k] - sxm[1][k])
                    + (sxp[2][k] - sxm[2][k]);
                let gy = (syp[0][k] - sym[0][k])
                    + 2.0 * (syp[1][k] - sym[1][k])
                    + (syp[2][k] - sym[2][k]);
                let dz = |a: usize| d[a][0][k] + 2.0 * d[a][1][k] + d[a][2][k];
                let gz = dz(0) + 2.0 * dz(1) + dz(2);
                out[k] = Vec3::new(gx, gy, gz) * (1.0 / 32.0);
            }
        }
    });
    grad
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A periodic plane wave `sin(ωx)` along each axis: the difference gives
    /// `2 sin ω cos ωx`, the smoothing across (constant there) 4 · 4, so after /32 the
    /// estimate is exactly `sin ω · cos ωx` along the wave and 0 across it, wrap included.
    #[test]
    fn plane_wave_along_each_axis() {
        let n = 16;
        let w = 2.0 * std::f32::consts::PI / n as f32;
        for axis in 0..3 {
            let data: Vec<f32> = (0..n * n * n)
                .map(|idx| {
                    let c = [idx / (n * n), (idx / n) % n, idx % n];
                    (w * c[axis] as f32).sin()
                })
                .collect();
            let g = sobel_gradient(n, &data);
            for (idx, gi) in g.iter().enumerate() {
                let c = [idx / (n * n), (idx / n) % n, idx % n];
                let want = w.sin() * (w * c[axis] as f32).cos();
                let got = gi.to_array();
                for (a, &v) in got.iter().enumerate() {
                    let e = if a == axis { want } else { 0.0 };
                    assert!(
                        (v - e).abs() < 1e-5,
                        "axis {axis} comp {a} at {c:?}: {v} vs {e}"
                    );
                }
            }
        }
    }
}
