//! Facts about the ice-grain specular texture: sparkle statistics, grain size, look by snow
//! type, seamlessness (a function of world position only, continuous inside grains),
//! determinism and facets.

use glam::Vec3;
use snowscape_texture::{GrainParams, GrainTexture, SnowType, TextureError};
use std::collections::HashMap;

fn rng(i: u64) -> snowscape_core::rng::Rng {
    snowscape_core::rng::stream(42, "grain-test", i)
}
fn uniform(r: &mut snowscape_core::rng::Rng) -> f32 {
    rand::RngExt::random::<f32>(r)
}
fn direction(r: &mut snowscape_core::rng::Rng) -> Vec3 {
    let z = 2.0 * uniform(r) - 1.0;
    let phi = std::f32::consts::TAU * uniform(r);
    let s = (1.0 - z * z).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), z)
}

/// Points of a square patch of an arbitrary plane through `o` (normal `n`), `m × m` samples
/// `step` metres apart.
fn plane_patch(o: Vec3, n: Vec3, m: usize, step: f32) -> impl Iterator<Item = Vec3> {
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    (0..m * m).map(move |i| o + u * ((i % m) as f32 * step) + v * ((i / m) as f32 * step))
}

/// The fraction of distinct grains that sparkle matches `density` (binomial, 4 σ), for each
/// snow type's defaults and for a custom density.
#[test]
fn sparkling_fraction_matches_density() {
    let cases = [
        GrainParams::for_type(SnowType::New),
        GrainParams::for_type(SnowType::Compacted),
        GrainParams::for_type(SnowType::Granular),
        GrainParams {
            grain_size_mm: 1.0,
            density: 0.5,
            snow_type: SnowType::Granular,
        },
    ];
    for (ci, p) in cases.iter().enumerate() {
        let tex = GrainTexture::new(*p, 1);
        let d = p.grain_size_mm * 1e-3;
        let mut grains: HashMap<u64, bool> = HashMap::new();
        let mut r = rng(ci as u64);
        for plane in 0..4 {
            let o = Vec3::new(uniform(&mut r), uniform(&mut r), uniform(&mut r))
                + Vec3::splat(plane as f32);
            for q in plane_patch(o, direction(&mut r), 180, d * 0.4) {
                let g = tex.grain_at(q);
                grains.insert(g.id, g.sparkles);
            }
        }
        let n = grains.len() as f64;
        let frac = grains.values().filter(|&&s| s).count() as f64 / n;
        let rho = p.density as f64;
        let sigma = (rho * (1.0 - rho) / n).sqrt();
        assert!(n > 5000.0, "enough grains: {n}");
        assert!(
            (frac - rho).abs() < 4.0 * sigma,
            "{p:?}: fraction {frac} of {n} grains vs {rho}"
        );
    }
}

/// Mean linear intercept L of grains along random lines in random directions, metres.
fn mean_intercept(tex: &GrainTexture, d: f32, lines: usize) -> f32 {
    let mut r = rng(99);
    let step = d / 25.0;
    let steps = 1000;
    let (mut len, mut crossings) = (0.0f64, 0u64);
    for _ in 0..lines {
        let o = Vec3::new(uniform(&mut r), uniform(&mut r), uniform(&mut r)) * 0.5;
        let dir = direction(&mut r);
        let mut prev = tex.grain_at(o).id;
        for i in 1..=steps {
            let id = tex.grain_at(o + dir * (i as f32 * step)).id;
            if id != prev {
                crossings += 1;
                prev = id;
            }
        }
        len += (steps as f32 * step) as f64;
    }
    (len / crossings as f64) as f32
}

/// Grain size is the stereological mean diameter 1.5 L: it matches `grain_size_mm` within
/// 5 % for fine and coarse grains, and doubles when the size doubles.
#[test]
fn grain_size_matches_mean_intercept() {
    for size_mm in [0.5f32, 2.0] {
        let tex = GrainTexture::new(
            GrainParams {
                grain_size_mm: size_mm,
                ..Default::default()
            },
            3,
        );
        let d = size_mm * 1e-3;
        let measured = 1.5 * mean_intercept(&tex, d, 150);
        assert!(
            (measured / d - 1.0).abs() < 0.05,
            "size {size_mm} mm: measured {} mm",
            measured * 1e3
        );
    }
}

/// Bright (K_s > 0.5) area fraction and mean bright-chord length on a plane section.
fn bright_stats(p: GrainParams) -> (f64, f64) {
    let tex = GrainTexture::new(p, 8);
    let mut r = rng(7);
    let (mut bright, mut total, mut runs) = (0u64, 0u64, 0u64);
    let step = 0.05e-3; // 0.05 mm: finer than the finest spot
    for plane in 0..3 {
        let o = Vec3::new(uniform(&mut r), 0.3 * plane as f32, uniform(&mut r));
        let n = direction(&mut r);
        let m = 400;
        let mut was = false;
        for (i, q) in plane_patch(o, n, m, step).enumerate() {
            let b = tex.k_s(q, n) > 0.5;
            if b && (!was || i % m == 0) {
                runs += 1;
            }
            was = b;
            bright += b as u64;
            total += 1;
        }
    }
    let frac = bright as f64 / total as f64;
    let chord_mm = if runs > 0 {
        bright as f64 * step as f64 * 1e3 / runs as f64
    } else {
        0.0
    };
    (frac, chord_mm)
}

/// The look follows snow type: new snow has fewer and finer sparkles than compacted, which
/// has fewer and finer than granular; bright area never exceeds the sparkling fraction.
#[test]
fn new_snow_sparkles_fewer_and_finer_than_granular() {
    let s: Vec<(f64, f64)> = [SnowType::New, SnowType::Compacted, SnowType::Granular]
        .iter()
        .map(|&t| bright_stats(GrainParams::for_type(t)))
        .collect();
    for (t, &(frac, chord)) in s.iter().enumerate() {
        let p = GrainParams::for_type([SnowType::New, SnowType::Compacted, SnowType::Granular][t]);
        assert!(
            frac > 0.0 && frac < p.density as f64,
            "type {t}: bright fraction {frac}"
        );
        assert!(
            chord > 0.0 && chord < p.grain_size_mm as f64,
            "type {t}: spot chord {chord} mm"
        );
    }
    assert!(s[0].0 < s[1].0 && s[1].0 < s[2].0, "bright fractions {s:?}");
    assert!(s[0].1 < s[1].1 && s[1].1 < s[2].1, "spot sizes {s:?}");
    assert!(
        s[2].0 > 5.0 * s[0].0,
        "granular is much more sparkly: {s:?}"
    );
}

/// Seam-free: K_s is a function of world position only (the same on any polygon through
/// the point, whatever its normal), continuous inside each grain (a jump between samples
/// shrinks with the sample spacing), and across a grain boundary it steps by no more than
/// the base-K_s difference of two dull grains (≤ 0.04): sparkles fade out before the
/// boundary, and there are no lattice-aligned seams.
#[test]
fn seam_free_function_of_position() {
    let p = GrainParams::for_type(SnowType::Granular);
    let tex = GrainTexture::new(GrainParams { density: 0.6, ..p }, 5);
    let d = p.grain_size_mm * 1e-3;
    let mut r = rng(3);
    let (mut boundaries, mut refined) = (0, 0);
    for _ in 0..100 {
        let o = Vec3::new(uniform(&mut r), uniform(&mut r), uniform(&mut r)) * 2.0 - 1.0;
        let (n1, n2) = (direction(&mut r), direction(&mut r));
        assert_eq!(tex.k_s(o, n1), tex.k_s(o, n2));
        let dir = direction(&mut r);
        let h = d / 200.0;
        for i in 0..2000 {
            let (a, b) = (o + dir * (i as f32 * h), o + dir * ((i + 1) as f32 * h));
            let (ga, gb) = (tex.grain_at(a), tex.grain_at(b));
            assert!((0.0..=1.0).contains(&ga.k_s) && (0.0..=1.0).contains(&ga.edge));
            let jump = (gb.k_s - ga.k_s).abs();
            if ga.id == gb.id {
                if jump > 0.02 {
                    // Steep but continuous: 1/64 of the spacing gives well under 1/8 the jump.
                    let fine = (tex.grain_at(a + dir * (h / 64.0)).k_s - ga.k_s).abs();
                    assert!(
                        fine < jump / 8.0,
                        "discontinuity inside a grain at {a}: {jump} then {fine}"
                    );
                    refined += 1;
                }
            } else {
                // Bisect to the boundary, then compare the two sides.
                let (mut lo, mut hi) = (0.0f32, h);
                for _ in 0..14 {
                    let mid = 0.5 * (lo + hi);
                    if tex.grain_at(a + dir * mid).id == ga.id {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let step = (tex.grain_at(a + dir * hi).k_s - tex.grain_at(a + dir * lo).k_s).abs();
                assert!(step <= 0.041, "step {step} across a grain boundary at {a}");
                boundaries += 1;
            }
        }
    }
    assert!(boundaries > 1000, "crossed {boundaries} boundaries");
    assert!(refined > 0, "the steep parts were exercised");
}

/// The same seed gives the same grains; another seed other grains.
#[test]
fn deterministic_per_seed() {
    let p = GrainParams::for_type(SnowType::Compacted);
    let (a, b, c) = (
        GrainTexture::new(p, 1),
        GrainTexture::new(p, 1),
        GrainTexture::new(p, 2),
    );
    let mut differ = 0;
    for i in 0..500 {
        let q = Vec3::new(i as f32 * 0.37e-3, 0.1, -(i as f32) * 0.11e-3);
        assert_eq!(a.grain_at(q), b.grain_at(q));
        differ += (a.grain_at(q).id != c.grain_at(q).id) as u32;
    }
    assert!(differ > 450);
}

/// Facets are unit and uniformly oriented (mean ≈ 0, ⟨f_z²⟩ ≈ 1/3); the tilted shading
/// normal stays in the surface's hemisphere and is the normal itself at zero tilt; the
/// edge coordinate runs from near 0 at a grain centre to 1 on its boundary.
#[test]
fn facets_and_edges() {
    let tex = GrainTexture::new(GrainParams::for_type(SnowType::Granular), 4);
    let mut r = rng(11);
    let (mut mean, mut z2, mut k) = (Vec3::ZERO, 0.0, 0);
    let mut seen = std::collections::HashSet::new();
    for _ in 0..20000 {
        let q = Vec3::new(uniform(&mut r), uniform(&mut r), uniform(&mut r)) * 0.2;
        let g = tex.grain_at(q);
        assert!((g.facet.length() - 1.0).abs() < 1e-5);
        if seen.insert(g.id) {
            mean += g.facet;
            z2 += g.facet.z * g.facet.z;
            k += 1;
        }
        let n = direction(&mut r);
        assert!(g.facet_normal(n, 0.5).dot(n) > 0.8);
        assert!((g.facet_normal(n, 0.0) - n).length() < 1e-6);
        // The centre is in its own grain, at edge 0.
        let c = tex.grain_at(g.centre);
        assert_eq!(c.id, g.id);
        assert!(c.edge < 1e-3, "edge at centre {}", c.edge);
    }
    let mean = mean / k as f32;
    assert!(mean.length() < 0.05, "mean facet {mean}");
    assert!((z2 / k as f32 - 1.0 / 3.0).abs() < 0.02);
}

/// Bad parameters: `try_new` rejects them with the range; `new` brings them into range
/// without panicking.
#[test]
fn bad_parameters() {
    let bad = GrainParams {
        grain_size_mm: 0.0,
        ..Default::default()
    };
    assert!(matches!(
        GrainTexture::try_new(bad, 0),
        Err(TextureError::BadGrainSize { .. })
    ));
    let bad = GrainParams {
        density: 1.5,
        ..Default::default()
    };
    assert!(matches!(
        GrainTexture::try_new(bad, 0),
        Err(TextureError::BadDensity(_))
    ));
    let t = GrainTexture::new(
        GrainParams {
            grain_size_mm: f32::NAN,
            density: f32::INFINITY,
            snow_type: SnowType::New,
        },
        0,
    );
    assert_eq!(t.params().grain_size_mm, 0.5);
    assert_eq!(t.params().density, 1.0);
    let g = t.grain_at(Vec3::new(f32::NAN, 0.0, 1e30));
    let _ = g.k_s; // no panic on absurd positions
}

/// Snow types read and write as lowercase words in scene files.
#[test]
fn snow_type_serde_lowercase() {
    let s = serde_json::to_string(&SnowType::Granular).unwrap();
    assert_eq!(s, "\"granular\"");
    let t: SnowType = serde_json::from_str("\"compacted\"").unwrap();
    assert_eq!(t, SnowType::Compacted);
}
