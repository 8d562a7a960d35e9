//! Facts about the 1/f-noise texture: range, spectrum slope, seamless tiling, determinism,
//! exact trilinear sampling and Sobel gradients of linear fields, world tiling.

use glam::Vec3;
use snowscape_texture::{NoiseTexture, TextureError, TiledNoise, spectral_slope};

/// The seed's step 4: texels span exactly 0..1 (min is 0.0, max is 1.0, nothing outside).
#[test]
fn values_span_exactly_zero_to_one() {
    for (n, beta) in [(32, 1.0), (17, 2.0), (4, 0.0)] {
        let t = NoiseTexture::generate(n, beta, 3).unwrap();
        let lo = t.data().iter().copied().fold(f32::INFINITY, f32::min);
        let hi = t.data().iter().copied().fold(f32::NEG_INFINITY, f32::max);
        assert_eq!((lo, hi), (0.0, 1.0), "n={n} β={beta}");
        assert_eq!(t.data().len(), n * n * n);
    }
}

/// Radially averaged power of the raw field (before normalisation) falls as k^−β over the
/// middle octaves (k = 4..16 of 64³), for β = 1 and β = 2; the normalised texture has the
/// same slope (an affine map only scales the spectrum).
#[test]
fn power_spectrum_slope_is_minus_beta() {
    let n = 64;
    for beta in [1.0f32, 2.0] {
        let raw = NoiseTexture::generate_raw(n, beta, 11).unwrap();
        let mean = raw.iter().map(|&v| v as f64).sum::<f64>() / raw.len() as f64;
        let rms = (raw.iter().map(|&v| (v as f64).powi(2)).sum::<f64>() / raw.len() as f64).sqrt();
        assert!(
            mean.abs() < 1e-4 * rms,
            "zero mean term: mean {mean}, rms {rms}"
        );
        let p = snowscape_texture::radial_power_spectrum(&raw, n);
        let s = spectral_slope(&p, 4, 16);
        assert!((s + beta as f64).abs() < 0.1, "β={beta}: raw slope {s}");
        let t = NoiseTexture::generate(n, beta, 11).unwrap();
        let s2 = spectral_slope(&t.radial_power_spectrum(), 4, 16);
        assert!((s2 - s).abs() < 1e-6, "normalised slope {s2} vs raw {s}");
    }
}

/// Mean |Δ| between neighbouring texels across a face of the block (wrap-around) and inside it.
fn wrap_and_interior_step(t: &NoiseTexture, axis: usize) -> (f64, f64) {
    let n = t.n();
    let at = |c: [usize; 3]| t.texel(c[0], c[1], c[2]) as f64;
    let (mut wrap, mut inner, mut nw, mut ni) = (0.0, 0.0, 0u64, 0u64);
    for a in 0..n {
        for b in 0..n {
            for i in 0..n {
                let mut c = [0; 3];
                c[axis] = i;
                c[(axis + 1) % 3] = a;
                c[(axis + 2) % 3] = b;
                let mut d = c;
                d[axis] = (i + 1) % n;
                let step = (at(d) - at(c)).abs();
                if i + 1 == n {
                    wrap += step;
                    nw += 1;
                } else {
                    inner += step;
                    ni += 1;
                }
            }
        }
    }
    (wrap / nw as f64, inner / ni as f64)
}

/// The block tiles without a seam: across each face the step between neighbours is no
/// larger than between neighbours inside (within 5 %, the sampling noise of 32² pairs is ~2 %).
/// A non-periodic smooth field (a corner of a bigger β = 4 block) fails this.
#[test]
fn tiles_seamlessly() {
    let t = NoiseTexture::generate(32, 1.0, 5).unwrap();
    for axis in 0..3 {
        let (wrap, inner) = wrap_and_interior_step(&t, axis);
        assert!(
            wrap <= inner * 1.05,
            "axis {axis}: wrap {wrap} vs interior {inner}"
        );
    }
    // The test can fail: the first 32³ corner of a 64³ block is not periodic.
    let big = NoiseTexture::generate(64, 4.0, 5).unwrap();
    let crop: Vec<f32> = (0..32 * 32 * 32)
        .map(|idx| big.texel(idx / 1024, (idx / 32) % 32, idx % 32))
        .collect();
    let c = NoiseTexture::from_data(32, crop).unwrap();
    let worst = (0..3)
        .map(|a| wrap_and_interior_step(&c, a))
        .map(|(w, i)| w / i)
        .fold(0.0, f64::max);
    assert!(
        worst > 1.5,
        "a cropped block must show its seam (ratio {worst})"
    );
}

/// The same (n, β, seed) gives bit-identical texels on 1 and 3 threads; another seed differs.
#[test]
fn deterministic_for_any_thread_count() {
    let run = |threads: usize, seed: u64| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                NoiseTexture::generate(24, 1.0, seed)
                    .unwrap()
                    .data()
                    .to_vec()
            })
    };
    let a = run(1, 9);
    assert_eq!(a, run(3, 9));
    assert_ne!(a, run(1, 10));
}

/// Bad requests are errors, not panics.
#[test]
fn bad_parameters_are_errors() {
    assert!(matches!(
        NoiseTexture::generate(3, 1.0, 0),
        Err(TextureError::BadSize { .. })
    ));
    assert!(matches!(
        NoiseTexture::generate(100_000, 1.0, 0),
        Err(TextureError::BadSize { .. })
    ));
    assert!(matches!(
        NoiseTexture::generate(8, f32::NAN, 0),
        Err(TextureError::BadBeta(_))
    ));
    assert!(matches!(
        NoiseTexture::generate(8, -1.0, 0),
        Err(TextureError::BadBeta(_))
    ));
    assert!(matches!(
        NoiseTexture::from_data(4, vec![0.0; 63]),
        Err(TextureError::BadLength { .. })
    ));
    let mut d = vec![0.0; 64];
    d[5] = f32::INFINITY;
    assert_eq!(
        NoiseTexture::from_data(4, d).unwrap_err(),
        TextureError::NotFinite {
            index: 5,
            value: f32::INFINITY
        }
    );
    let t = NoiseTexture::generate(8, 1.0, 0).unwrap();
    assert!(TiledNoise::new(t.clone(), 0.0).is_err());
    assert!(TiledNoise::new(t, f32::NAN).is_err());
}

/// A linear field f = a·x + b·y + c·z + e on a 16³ block (periodicity broken at the faces).
fn linear(n: usize, g: Vec3, e: f32) -> NoiseTexture {
    let data = (0..n * n * n)
        .map(|idx| {
            let (i, j, k) = (idx / (n * n), (idx / n) % n, idx % n);
            g.dot(Vec3::new(i as f32, j as f32, k as f32)) + e
        })
        .collect();
    NoiseTexture::from_data(n, data).unwrap()
}

/// Trilinear sampling reproduces a linear field exactly at any point of the interior cells,
/// and the texel values at integer coordinates.
#[test]
fn trilinear_is_exact_on_linear_fields() {
    let g = Vec3::new(0.25, -0.5, 0.125);
    let t = linear(16, g, 3.0);
    let mut rng = snowscape_core::rng::stream(1, "test", 0);
    for _ in 0..2000 {
        let p = Vec3::new(
            rand::RngExt::random::<f32>(&mut rng),
            rand::RngExt::random::<f32>(&mut rng),
            rand::RngExt::random::<f32>(&mut rng),
        ) * 14.99;
        let want = g.dot(p) + 3.0;
        assert!(
            (t.sample(p) - want).abs() < 1e-5,
            "at {p}: {} vs {want}",
            t.sample(p)
        );
    }
    assert_eq!(t.sample(Vec3::new(2.0, 3.0, 4.0)), t.texel(2, 3, 4));
}

/// The Sobel gradient of a linear ramp is exact (value per texel) at every interior texel
/// and, interpolated, at every interior point.
#[test]
fn sobel_gradient_of_ramp_is_exact() {
    let g = Vec3::new(0.5, -1.25, 2.0);
    let t = linear(16, g, -1.0);
    for i in 1..15 {
        for j in 1..15 {
            for k in 1..15 {
                let got = t.gradient(Vec3::new(i as f32, j as f32, k as f32));
                assert!(
                    (got - g).abs().max_element() < 1e-5,
                    "texel {i},{j},{k}: {got}"
                );
            }
        }
    }
    let got = t.gradient(Vec3::new(5.3, 7.81, 10.02));
    assert!((got - g).abs().max_element() < 1e-5, "interpolated: {got}");
}

/// Sampling is periodic: shifting by whole tiles (positive or negative) changes nothing,
/// and values are continuous across the wrap.
#[test]
fn sampling_wraps_around() {
    let t = NoiseTexture::generate(16, 1.0, 2).unwrap();
    let p = Vec3::new(3.3, 15.7, 0.2);
    for s in [
        Vec3::new(16.0, 0.0, 0.0),
        Vec3::new(0.0, -32.0, 16.0),
        Vec3::splat(-160.0),
    ] {
        assert!((t.sample(p + s) - t.sample(p)).abs() < 1e-5);
        assert!((t.gradient(p + s) - t.gradient(p)).length() < 1e-4);
    }
    let e = 1e-3;
    let a = t.sample(Vec3::new(16.0 - e, 4.0, 4.0));
    let b = t.sample(Vec3::new(16.0 + e, 4.0, 4.0));
    assert!((a - b).abs() < 0.01, "continuous across the wrap: {a} {b}");
}

/// World tiling: one tile of `tile_m` metres holds the block and density repeats every tile;
/// on a ramp texture the world density is the ramp at `p / tile_m · n` and the world
/// gradient is the texel gradient times `n / tile_m`, exactly.
#[test]
fn tiled_noise_maps_metres_to_texels() {
    let t = NoiseTexture::generate(32, 2.0, 4).unwrap();
    let tile = TiledNoise::new(t, 0.2).unwrap();
    let p = Vec3::new(0.0123, 0.4567, -0.089);
    assert!((tile.density(p) - tile.density(p + Vec3::new(0.2, -0.4, 1.0))).abs() < 1e-4);
    assert_eq!(
        tile.texture.sample(Vec3::new(8.0, 16.0, 0.0)),
        tile.density(Vec3::new(0.05, 0.1, 0.0))
    );
    assert!((tile.texel_m() - 0.2 / 32.0).abs() < 1e-9);

    let g = Vec3::new(0.5, -1.0, 0.25);
    let ramp = TiledNoise::new(linear(16, g, 0.0), 0.5).unwrap();
    let q = Vec3::new(0.2, 0.31, 0.123) + Vec3::splat(1.5); // interior of the fourth tile
    let want = g.dot((q - Vec3::splat(1.5)) / 0.5 * 16.0);
    assert!(
        (ramp.density(q) - want).abs() < 1e-4,
        "{} vs {want}",
        ramp.density(q)
    );
    let gw = ramp.gradient_world(q);
    assert!(
        (gw - g * 32.0).abs().max_element() < 1e-4,
        "per metre: {gw}"
    );
}

/// The grid handed to the `.npy` writer has shape (n, n, n) and the same C-order texels.
#[test]
fn into_grid_keeps_layout() {
    let t = NoiseTexture::generate(8, 1.0, 1).unwrap();
    let v = t.texel(1, 2, 3);
    let g = t.into_grid();
    assert_eq!(g.dims().as_array(), [8, 8, 8]);
    assert_eq!(*g.get(1, 2, 3), v);
    let back = NoiseTexture::from_grid(g).unwrap();
    assert_eq!(back.texel(1, 2, 3), v);
}
