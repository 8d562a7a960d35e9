//! The depth step at the built-in lantern's drip line (issue 16, item 3): blurred by the
//! flakes' horizontal velocity fluctuations over their fall from the umbrella roof's edge
//! where the air moves, sharp where it is calm.
//!
//! **The measurement.** The lantern (`crates/scene/scenes/lantern.toml`, its garden stones
//! left out) is voxelized at the preview's 2 cm voxels. Its umbrella roof is a hexagon
//! 1.09 m across the corners, so each of its six flat edges lies at the apothem
//! a = 0.545 cos 30° = 0.472 m from the axis, at the rim's top y ≈ 0.79 m. For each flat, the
//! columns within ±0.12 m of the flat's middle (clear of the corners) are binned by their
//! distance ρ from the axis along the flat's normal, one voxel per bin; a bin's depth is the
//! mean snow (fill × h) below y = 0.5 m of its columns (columns holding the lantern below
//! 0.5 m, its base stone and legs, are left out). The 10–90 % width of that profile is
//! measured two ways:
//!
//! - directly: the crossings of 10 % and 90 % of the open depth (the outermost fifth) by the
//!   profile's monotone (pool-adjacent-violators) fit, interpolated within a bin;
//! - by the least-squares fit of a blurred ideal step D Φ((ρ − ρ₀)/σ) over ±0.15 m about the
//!   half-way point, whose 10–90 % width is 2 · 1.2816 σ = 2.563 σ (Φ the normal CDF). In
//!   moving air the depth outside the step is not quite level (the wind's eddies, repeating
//!   with the wind's period, leave gentle swells), which moves the direct 90 % crossing; the
//!   fit reads the step itself.
//!
//! **The physics it is held to.** A flake that lands just beside the roof's shadow passed the
//! roof's edge at the edge's height and then fell h_fall to the snow surface, for
//! t_fall = h_fall / v_T (v_T from `habit`). Its landing point scatters about the edge's
//! projection by the horizontal velocity fluctuations it meets on the way; a Gaussian scatter
//! σ of an ideal sharp edge makes a step 2.563 σ wide (10–90 %). Two independent parts:
//!
//! - the wind's: measured from the wind field itself (`accumulation_wind`, the frames the
//!   parcels fly through): flakes leave the edge at ρ = a, at 11 points along it and at 96
//!   release times over the wind's period, and fall through the frames at v_T − w; σ_wind is
//!   the standard deviation of their landing points along the normal, over time and along the
//!   edge. For eddies slower than the fall (the vortex elements, the ambient eddies) this is
//!   σ_u · t_fall, σ_u the wind's RMS fluctuation normal to the edge;
//! - the flutter's (`flake`): an Ornstein–Uhlenbeck acceleration of RMS σ_a, correlation time
//!   τ_f, felt through the drag lag τ, gives a velocity of RMS σ_v = σ_a τ √(τ_f / (τ_f + τ))
//!   with integral time T_L = τ_f + τ (so σ_v² T_L = σ_a² τ² τ_f, the diffusivity of
//!   `flake`'s notes). Over a fall of t its spread is Taylor's (1921, Proc. London Math. Soc.
//!   s2-20, 196) σ_f² = 2 σ_v² T_L² (t/T_L − 1 + e^{−t/T_L}): σ_v · t while t ≪ T_L, but the
//!   flutter decorrelates in 0.35 s and the flakes fall from the lantern's roof for about
//!   1.8 s, so there σ_f ≈ 0.56 σ_v t_fall;
//! - the voxels: a column averages the profile over its width and the oblique flats cross
//!   the columns in steps, two boxes of width h, variance h²/12 each.
//!
//! So the expected width is W = 2.563 √(σ_wind² + σ_f² + h²/6). The bound: the fitted width
//! within a factor 1.5 of W on each flat measured, and their mean ratio within 0.85 … 1.2.
//! The margin is the model's own scatter, measured over seeds 1–8 (`scan_seeds`): fitted
//! width / W was 0.87–1.22 per flat in the demo's weather (mean per run 1.01–1.08) and
//! 0.89–1.43 with the eddies (mean per run 1.01–1.17; the eddies spread the flakes some 10 %
//! more than the estimate along the mean path gives). A seed moves one flat's width by up to
//! 20 %: its bins hold a dozen columns each, the fall height changes by a few per cent as the
//! roof's snow cushion and the ground's snow rise, and the eddies are another draw. A sharp
//! shadow (about 0.02 m wide against the 0.16 m expected in the demo's weather) misses the
//! bound by a factor 8, the ballistic 2.563 σ_u · t_fall (about 0.28 m) by 1.75.
//!
//! Which flats: in the demo's weather (its 0.16 m/s breeze toward the east-south-east) the
//! shadow of the three upwind flats is carried under the roof onto the base stone, so only
//! flats whose shadow the wind moves outward (mean landing shift ≥ 0, read off the same
//! flights) are measured; with no mean wind all six.
//!
//! **Calm air** (no wind, no vortices, `turbulence` = 0, `flutter` = 0): flakes fall
//! straight, the shadow is the roof's outline, and the wet snow beside it stands in a
//! vertical face (the cut rule of `snow`): the step is under two voxels wide on every flat.

use snowscape_core::{Grid3, GridSpec, NoProgress, SolidGrid, Vec3};
use snowscape_snowfall::accumulate::accumulation_wind;
use snowscape_snowfall::{FlakeType, SnowfallParams, accumulate};

/// Voxel edge: the lantern's `--quality preview` (its final quality is 1 cm).
const H: f32 = 0.02;
/// Distance of the umbrella roof's flat edges from its axis: 0.545 m to the corners, cos 30°.
const APOTHEM: f32 = 0.545 * 0.866_025_4;
/// Half the length of edge each flat's profile takes (the flat is 0.545 m long).
const ALONG: f32 = 0.12;
/// Ratio 10–90 % width / σ of a Gaussian-blurred step: 2 Φ⁻¹(0.9).
const W_PER_SIGMA: f64 = 2.0 * 1.281_551_6;

/// The built-in lantern at voxel `h`, without the scene's two garden stones (they lie in
/// the way of two flats' profiles), and the scene's weather.
fn lantern(h: f32) -> (SolidGrid, SnowfallParams) {
    let scene = snowscape_scene::resolve("lantern").expect("built-in lantern");
    let spec = GridSpec::from_domain(scene.domain.origin, scene.domain_size, h);
    let objects: Vec<_> = scene
        .objects
        .iter()
        .filter(|o| o.name == "lantern")
        .cloned()
        .collect();
    assert_eq!(objects.len(), 1, "the scene has its lantern");
    let solid = snowscape_voxel::voxelize(&scene.ground, &objects, &spec, &NoProgress);
    (
        solid,
        scene.snowfall.expect("the lantern has a [snowfall] table"),
    )
}

/// Outward normal and along-edge direction of flat `s` (0..6; normals at 30° + 60° s from
/// +x toward +z, the hexagon's first corner on +x).
fn flat(s: usize) -> (Vec3, Vec3) {
    let phi = (30.0 + 60.0 * s as f32).to_radians();
    (
        Vec3::new(phi.cos(), 0.0, phi.sin()),
        Vec3::new(-phi.sin(), 0.0, phi.cos()),
    )
}

/// Mean snow depth (m, below y = 0.5 m) per bin of one voxel in ρ along flat `s`'s normal,
/// from ρ = 0.3 to 1.0 m: (bin centre, depth), empty bins left out.
fn profile(solid: &SolidGrid, snow: &Grid3<f32>, s: usize) -> Vec<(f64, f64)> {
    let d = solid.spec.dims;
    let h = solid.spec.voxel;
    let (n, t) = flat(s);
    let (r0, r1) = (0.3f32, 1.0f32);
    let nb = ((r1 - r0) / h).round() as usize;
    let (mut sum, mut cnt) = (vec![0.0f64; nb], vec![0usize; nb]);
    let low = (0..d.ny)
        .take_while(|&j| solid.spec.center(0, j, 0).y < 0.5)
        .count();
    for i in 0..d.nx {
        for k in 0..d.nz {
            let c = solid.spec.center(i, 0, k);
            let (rho, along) = (c.dot(n), c.dot(t));
            if along.abs() > ALONG || rho < r0 || rho >= r1 {
                continue;
            }
            if (0..low).any(|j| *solid.labels.get(i, j, k) >= 2) {
                continue;
            }
            let b = (((rho - r0) / h) as usize).min(nb - 1);
            sum[b] += (0..low).map(|j| *snow.get(i, j, k) as f64).sum::<f64>() * h as f64;
            cnt[b] += 1;
        }
    }
    (0..nb)
        .filter(|&b| cnt[b] > 0)
        .map(|b| ((r0 + (b as f32 + 0.5) * h) as f64, sum[b] / cnt[b] as f64))
        .collect()
}

/// The monotone non-decreasing least-squares fit of `y` (pool adjacent violators).
fn monotone(y: &[f64]) -> Vec<f64> {
    let mut blocks: Vec<(f64, usize)> = Vec::new(); // (sum, count)
    for &v in y {
        blocks.push((v, 1));
        while blocks.len() > 1 {
            let (b, a) = (blocks[blocks.len() - 1], blocks[blocks.len() - 2]);
            if a.0 / a.1 as f64 > b.0 / b.1 as f64 {
                blocks.truncate(blocks.len() - 2);
                blocks.push((a.0 + b.0, a.1 + b.1));
            } else {
                break;
            }
        }
    }
    blocks
        .iter()
        .flat_map(|&(s, n)| std::iter::repeat_n(s / n as f64, n))
        .collect()
}

/// The direct 10–90 % width (m) of a profile: where its monotone fit crosses 10 % and 90 %
/// of the open depth (the mean of its outermost fifth), interpolated within a bin.
fn direct_width(prof: &[(f64, f64)]) -> f64 {
    let fit = monotone(&prof.iter().map(|p| p.1).collect::<Vec<_>>());
    let n = fit.len();
    let top = fit[n - n / 5..].iter().sum::<f64>() / (n / 5) as f64;
    let cross = |level: f64| {
        (1..n)
            .find(|&i| fit[i] >= level && fit[i - 1] < level)
            .map(|i| {
                let w = (level - fit[i - 1]) / (fit[i] - fit[i - 1]);
                prof[i - 1].0 + w * (prof[i].0 - prof[i - 1].0)
            })
            .unwrap_or(prof[0].0)
    };
    cross(0.9 * top) - cross(0.1 * top)
}

/// The standard normal CDF (erf by Abramowitz & Stegun 7.1.26, |error| < 1.5 × 10⁻⁷).
fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly = ((((1.061_405_429 * t - 1.453_152_027) * t + 1.421_413_741) * t - 0.284_496_736)
        * t
        + 0.254_829_592)
        * t;
    let erf = 1.0 - poly * (-z * z).exp();
    0.5 * (1.0 + erf.copysign(x))
}

/// Least-squares fit of D Φ((ρ − ρ₀)/σ) over ±0.15 m about the profile's half-way point (D
/// solved exactly for each ρ₀, σ on a grid of 2 mm and 1 mm): (D, ρ₀, σ).
fn fit_step(prof: &[(f64, f64)]) -> (f64, f64, f64) {
    let fit = monotone(&prof.iter().map(|p| p.1).collect::<Vec<_>>());
    let n = fit.len();
    let top = fit[n - n / 5..].iter().sum::<f64>() / (n / 5) as f64;
    let half = (0..n)
        .find(|&i| fit[i] >= 0.5 * top)
        .map_or(prof[0].0, |i| prof[i].0);
    let win: Vec<(f64, f64)> = prof
        .iter()
        .copied()
        .filter(|(r, _)| (r - half).abs() <= 0.15)
        .collect();
    let mut best = (f64::MAX, 0.0, 0.0, 0.0);
    for a in -40..=40 {
        let r0 = half + 0.002 * a as f64;
        for b in 1..=150 {
            let sigma = 0.001 * b as f64;
            let (mut gy, mut gg) = (0.0, 0.0);
            for &(r, y) in &win {
                let g = normal_cdf((r - r0) / sigma);
                gy += g * y;
                gg += g * g;
            }
            let d = gy / gg;
            let e: f64 = win
                .iter()
                .map(|&(r, y)| (y - d * normal_cdf((r - r0) / sigma)).powi(2))
                .sum();
            if e < best.0 {
                best = (e, d, r0, sigma);
            }
        }
    }
    (best.1, best.2, best.3)
}

/// Heights (m) of the roof's rim above flat `s` (the top of its highest solid voxel, within
/// 1.5 voxels inside the edge) and, after the snowfall, of the snow on it.
fn rim_heights(solid: &SolidGrid, snow: &Grid3<f32>, s: usize) -> (f32, f32) {
    let d = solid.spec.dims;
    let h = solid.spec.voxel;
    let (n, t) = flat(s);
    let (mut rim, mut top) = (f32::MIN, f32::MIN);
    for i in 0..d.nx {
        for k in 0..d.nz {
            let c = solid.spec.center(i, 0, k);
            let (rho, along) = (c.dot(n), c.dot(t));
            if along.abs() > ALONG || rho > APOTHEM || rho < APOTHEM - 1.5 * h {
                continue;
            }
            for j in 0..d.ny {
                let y = solid.spec.center(i, j, k).y + 0.5 * h;
                if *solid.labels.get(i, j, k) >= 2 {
                    rim = rim.max(y);
                }
                if *snow.get(i, j, k) > 0.0 {
                    top = top.max(y - (1.0 - *snow.get(i, j, k)) * h);
                }
            }
        }
    }
    (rim, top.max(rim))
}

/// The top of the ground (m): its highest voxel in the domain's corner column.
fn ground_top(solid: &SolidGrid) -> f32 {
    let h = solid.spec.voxel;
    (0..solid.spec.dims.ny)
        .filter(|&j| *solid.labels.get(0, j, 0) == SolidGrid::GROUND)
        .map(|j| solid.spec.center(0, j, 0).y + 0.5 * h)
        .fold(f32::MIN, f32::max)
}

/// Flakes leaving flat `s`'s edge (ρ = a, at 11 points along it, at 96 release times over
/// the wind's period) from height `y_edge`, falling through the accumulation's wind at
/// v_T − w down to `y_snow`: the standard deviation (m) and mean of their landing points
/// along the flat's normal, relative to the edge. (0, 0) in still air.
fn wind_spread(
    wind: Option<&snowscape_snowfall::WindGrid>,
    s: usize,
    y_edge: f32,
    y_snow: f32,
    v_t: f32,
) -> (f64, f64) {
    let Some(w) = wind else {
        return (0.0, 0.0);
    };
    let (n, t) = flat(s);
    let period = w.dt_frame * w.frames.len() as f32;
    let dt = 0.01f32;
    let mut shifts = Vec::new();
    for a in -5..=5 {
        let along = ALONG * a as f32 / 5.0;
        for it in 0..96 {
            let t0 = period * it as f32 / 96.0;
            let start = APOTHEM * n + along * t + Vec3::new(0.0, y_edge, 0.0);
            let mut x = start;
            let mut tt = t0;
            while x.y > y_snow && tt < t0 + 60.0 {
                let u = w.sample(x, tt);
                x += dt * Vec3::new(u.x, u.y - v_t, u.z);
                tt += dt;
            }
            shifts.push((x - start).dot(n) as f64);
        }
    }
    let m = shifts.len() as f64;
    let mean = shifts.iter().sum::<f64>() / m;
    let var = shifts.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / m;
    (var.sqrt(), mean)
}

/// One flat's step: measured and expected.
#[derive(Debug)]
struct Step {
    flat: usize,
    /// Direct 10–90 % width, m.
    direct: f64,
    /// 10–90 % width of the fitted blurred step, m.
    fitted: f64,
    /// Expected 10–90 % width 2.563 √(σ_wind² + σ_f² + h²/6), m.
    expected: f64,
    /// Mean landing shift of the flakes from the edge along the normal (wind), m.
    shift: f64,
}

/// Accumulates `p` on the lantern `solid` with `seed` and measures the step at every flat.
fn steps(solid: &SolidGrid, p: &SnowfallParams, seed: u64) -> Vec<Step> {
    let acc = accumulate(solid, p, seed, &NoProgress).expect("accumulate");
    let r = &acc.report;
    assert_eq!(r.parcels_launched, r.parcels_settled + r.parcels_escaped);
    let e = p.effective();
    let ft = FlakeType::from_cloud(e.cloud_temperature, e.flutter);
    let wind = accumulation_wind(solid, p, seed);
    let h = solid.spec.voxel as f64;
    let ground = ground_top(solid);
    let depth = r.mean_depth_open_m as f32;
    // Flutter through the drag lag: σ_v and T_L (module notes).
    let (sa, tau, tf) = (
        ft.flutter_sigma as f64,
        ft.tau as f64,
        ft.flutter_tau as f64,
    );
    let t_l = tf + tau;
    let sv2 = sa * sa * tau * tau * tf / t_l;
    (0..6)
        .map(|s| {
            let prof = profile(solid, &acc.snow, s);
            let (rim, cushion) = rim_heights(solid, &acc.snow, s);
            // The edge and the snow under it both rise through the snowfall: the mean of the
            // fall at the start and at the end.
            let y_edge = 0.5 * (rim + cushion);
            let y_snow = ground + 0.5 * depth;
            let t_fall = ((y_edge - y_snow) / ft.terminal_speed) as f64;
            let sf2 = 2.0 * sv2 * t_l * t_l * (t_fall / t_l - 1.0 + (-t_fall / t_l).exp());
            let (sw, shift) = wind_spread(wind.as_ref(), s, y_edge, y_snow, ft.terminal_speed);
            let expected = W_PER_SIGMA * (sw * sw + sf2 + h * h / 6.0).sqrt();
            let (_, _, sigma) = fit_step(&prof);
            let step = Step {
                flat: s,
                direct: direct_width(&prof),
                fitted: W_PER_SIGMA * sigma,
                expected,
                shift,
            };
            eprintln!(
                "flat {s}: t_fall {t_fall:.2} s, sigma_wind {sw:.4} m, sigma_flutter {:.4} m \
                 (sigma_v t_fall {:.4} m), shift {shift:+.3} m; width expected {expected:.3} m, \
                 fitted {:.3} m, direct {:.3} m",
                sf2.sqrt(),
                sv2.sqrt() * t_fall,
                step.fitted,
                step.direct
            );
            step
        })
        .collect()
}

/// Holds the measured widths of `steps` to the expected ones (module notes: each within a
/// factor 1.5, their mean ratio within 0.85 … 1.2).
fn check_against_spread(case: &str, steps: &[Step]) {
    assert!(!steps.is_empty(), "{case}: no flat measured");
    let mut sum = 0.0;
    for st in steps {
        let ratio = st.fitted / st.expected;
        sum += ratio;
        assert!(
            (1.0 / 1.5..=1.5).contains(&ratio),
            "{case}, flat {}: step {:.3} m wide against {:.3} m from the flakes' spread \
             (ratio {ratio:.2})",
            st.flat,
            st.fitted,
            st.expected
        );
    }
    let mean = sum / steps.len() as f64;
    assert!(
        (0.85..=1.2).contains(&mean),
        "{case}: mean ratio of width to the flakes' spread {mean:.2}"
    );
}

#[test]
fn calm_air_leaves_a_sharp_step_at_the_drip_line() {
    let (solid, mut p) = lantern(H);
    p.wind = Vec3::ZERO;
    p.vortex.clear();
    p.turbulence = 0.0;
    p.flutter = 0.0;
    for st in steps(&solid, &p, 7) {
        let h = H as f64;
        assert!(
            st.direct < 2.0 * h && st.fitted < 2.0 * h,
            "flat {}: the step is {:.2} voxels wide (fitted {:.2}) in calm air",
            st.flat,
            st.direct / h,
            st.fitted / h
        );
    }
}

#[test]
fn the_demo_weather_blurs_the_step_by_the_flakes_spread() {
    // The scene's own weather: a 0.16 m/s breeze, two scene vortices, nominal flutter.
    let (solid, p) = lantern(H);
    let downwind: Vec<Step> = steps(&solid, &p, 7)
        .into_iter()
        .filter(|st| st.shift >= 0.0)
        .collect();
    check_against_spread("demo weather", &downwind);
}

#[test]
fn eddies_and_flutter_blur_the_step_by_their_spread() {
    // No mean wind (so no flat's shadow is carried onto the base stone); the ambient eddies
    // of turbulence 1 and nominal flutter, of about equal parts in the spread.
    let (solid, mut p) = lantern(H);
    p.wind = Vec3::ZERO;
    p.vortex.clear();
    p.turbulence = 1.0;
    check_against_spread("eddies and flutter", &steps(&solid, &p, 7));
}

/// The scatter behind the bounds: fitted / expected and direct / expected per flat for
/// seeds 1–8 in both weathers (`cargo test -p snowscape-snowfall --release --test snowfall
/// -- --ignored --nocapture scan_seeds`, half a minute).
#[test]
#[ignore]
fn scan_seeds() {
    let (solid, p) = lantern(H);
    let mut q = p.clone();
    q.wind = Vec3::ZERO;
    q.vortex.clear();
    q.turbulence = 1.0;
    for seed in 1..=8u64 {
        for (name, pp) in [("demo", &p), ("eddies", &q)] {
            let st = steps(&solid, pp, seed);
            let r: Vec<String> = st
                .iter()
                .filter(|s| name != "demo" || s.shift >= 0.0)
                .map(|s| {
                    format!(
                        "{}:{:.2}/{:.2}",
                        s.flat,
                        s.fitted / s.expected,
                        s.direct / s.expected
                    )
                })
                .collect();
            println!("seed {seed} {name}: {}", r.join(" "));
        }
    }
}
