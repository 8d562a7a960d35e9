//! Renders of the test fixture: golden images per mode, the full method's fine structure,
//! thread-count independence, bad input refused without panics.

use crate::common;

use common::*;
use snowscape_core::NoProgress;
use snowscape_render::{LinearImage, RenderInput, RenderMode, RenderParams, render, to_srgb8};
use std::path::PathBuf;

fn input<'a>(
    f: &'a Fixture,
    params: &'a RenderParams,
    camera: snowscape_core::Camera,
) -> RenderInput<'a> {
    RenderInput {
        snow: &f.snow,
        spec: f.spec,
        solid: Some(&f.solid),
        ground: Some(&f.ground),
        objects: &f.objects,
        camera,
        sun: sun(),
        params,
        seed: 11,
        grain: None,
    }
}

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/golden")
}

fn save_png(path: &std::path::Path, img: &LinearImage) {
    image::save_buffer(
        path,
        &to_srgb8(img),
        img.width,
        img.height,
        image::ColorType::Rgb8,
    )
    .unwrap();
}

/// Compares with the golden PNG (mean absolute difference of 8-bit codes ≤ 1.5 and at most
/// 1 % of pixels off by more than 24), or writes it with `SNOWSCAPE_BLESS=1`. A copy of what
/// was rendered goes to the target directory for looking at.
fn check_golden(name: &str, img: &LinearImage) {
    let path = golden_dir().join(format!("render_{name}.png"));
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("render_{name}.png"));
    save_png(&out, img);
    if std::env::var("SNOWSCAPE_BLESS").is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(golden_dir()).unwrap();
        save_png(&path, img);
        return;
    }
    let golden = image::open(&path)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (run with SNOWSCAPE_BLESS=1 to create)",
                path.display()
            )
        })
        .to_rgb8();
    assert_eq!(
        (golden.width(), golden.height()),
        (img.width, img.height),
        "{name}: size"
    );
    let ours = to_srgb8(img);
    let diffs: Vec<u32> = golden
        .as_raw()
        .iter()
        .zip(&ours)
        .map(|(&a, &b)| (a as i32 - b as i32).unsigned_abs())
        .collect();
    let mad = diffs.iter().sum::<u32>() as f64 / diffs.len() as f64;
    let big = diffs
        .chunks(3)
        .filter(|p| p.iter().any(|&d| d > 24))
        .count() as f64
        / (diffs.len() / 3) as f64;
    assert!(
        mad <= 1.5 && big <= 0.01,
        "{name}: mean abs diff {mad:.2}, {:.2} % pixels off; see {}",
        big * 100.0,
        out.display()
    );
}

#[test]
fn golden_images_of_each_mode() {
    let f = fixture(0.01);
    for mode in [RenderMode::Full, RenderMode::Polygon, RenderMode::Both] {
        let params = RenderParams {
            mode,
            ..Default::default()
        };
        let out = render(&input(&f, &params, camera(96, 64)), &NoProgress).unwrap();
        assert!(out.stats.triangles > 1000);
        let name = format!("{mode:?}").to_lowercase();
        check_golden(&name, &out.image);
        if let Some(p) = &out.polygon_image {
            check_golden(&format!("{name}_polygon"), p);
        }
        assert_eq!(out.polygon_image.is_some(), mode == RenderMode::Both);
    }
}

/// Luminance of each pixel.
fn luma(img: &LinearImage) -> Vec<f32> {
    img.rgb
        .iter()
        .map(|c| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2])
        .collect()
}

/// Variance of a 3×3 high-pass (pixel minus its neighbourhood mean), relative to the mean².
fn fine_variation(img: &LinearImage) -> f64 {
    let (w, h) = (img.width as usize, img.height as usize);
    let l = luma(img);
    let mean = l.iter().map(|&v| v as f64).sum::<f64>() / l.len() as f64;
    let mut sum = 0.0;
    let mut n = 0;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let mut m = 0.0;
            for dy in 0..3 {
                for dx in 0..3 {
                    m += l[(y + dy - 1) * w + x + dx - 1] as f64;
                }
            }
            let hp = l[y * w + x] as f64 - m / 9.0;
            sum += hp * hp;
            n += 1;
        }
    }
    sum / n as f64 / (mean * mean)
}

#[test]
fn full_mode_shows_more_fine_structure_than_polygons() {
    let f = fixture(0.01);
    let params = RenderParams {
        mode: RenderMode::Both,
        ..Default::default()
    };
    let out = render(&input(&f, &params, camera_on_slab(96, 64)), &NoProgress).unwrap();
    let (full, poly) = (
        fine_variation(&out.image),
        fine_variation(out.polygon_image.as_ref().unwrap()),
    );
    assert!(
        full > 2.0 * poly,
        "fine variation: full {full:.2e} vs polygon {poly:.2e}"
    );
    // The slab is bright snow, not fog: mean display level high, shadows bluish.
    let l = luma(&out.image);
    let mean = l.iter().sum::<f32>() / l.len() as f32;
    assert!(mean > 0.3, "snow too dark: {mean}");
}

#[test]
fn same_picture_for_one_and_two_threads() {
    let f = fixture(0.01);
    let params = RenderParams {
        mode: RenderMode::Both,
        ..Default::default()
    };
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| render(&input(&f, &params, camera(48, 32)), &NoProgress).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.image, b.image);
    assert_eq!(a.polygon_image, b.polygon_image);
    assert_eq!(a.snow_mesh, b.snow_mesh);
}

#[test]
fn shadows_are_bluish_and_sun_is_warm() {
    let f = fixture(0.01);
    let params = RenderParams {
        mode: RenderMode::Polygon,
        ..Default::default()
    };
    // From the north-west, so the box's shadow (the sun is in the south-east) is in view.
    let mut cam = camera(96, 64);
    cam.position = snowscape_core::Vec3::new(-0.42, 0.34, -0.52);
    let out = render(&input(&f, &params, cam), &NoProgress).unwrap();
    // Brightest and darkest quarter of the snow-coloured (nearly neutral, bright) pixels.
    let mut px: Vec<[f32; 3]> = out
        .image
        .rgb
        .iter()
        .copied()
        .filter(|c| c[2] > 0.15)
        .collect();
    px.sort_by(|a, b| (a[0] + a[1] + a[2]).total_cmp(&(b[0] + b[1] + b[2])));
    let q = px.len() / 4;
    let avg = |s: &[[f32; 3]]| {
        s.iter().fold([0.0f32; 3], |acc, c| {
            [acc[0] + c[0], acc[1] + c[1], acc[2] + c[2]]
        })
    };
    let (dark, bright) = (avg(&px[..q]), avg(&px[px.len() - q..]));
    assert!(
        dark[2] / dark[0] > bright[2] / bright[0],
        "shadow b/r {} vs sun b/r {}",
        dark[2] / dark[0],
        bright[2] / bright[0]
    );
    assert!(dark[2] > dark[0], "shadows bluish: {dark:?}");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let f = fixture(0.02);
    let bad = RenderParams {
        gamma: f32::NAN,
        ..Default::default()
    };
    assert!(render(&input(&f, &bad, camera(8, 8)), &NoProgress).is_err());
    let params = RenderParams::default();
    let mut cam = camera(8, 8);
    cam.look_at = cam.position;
    assert!(render(&input(&f, &params, cam), &NoProgress).is_err());
    let mut i = input(&f, &params, camera(8, 8));
    i.sun.direction = snowscape_core::Vec3::ZERO;
    assert!(render(&i, &NoProgress).is_err());
    let empty = snowscape_core::Grid3::new(f.spec.dims);
    let i = RenderInput {
        snow: &empty,
        ..input(&f, &params, camera(8, 8))
    };
    let out = render(&i, &NoProgress).unwrap();
    assert_eq!(out.stats.triangles, 0);
}

/// Not a check: writes larger pictures of the fixture to /tmp for looking at
/// (`cargo test -p snowscape-render --release --test render -- --ignored look`).
#[test]
#[ignore]
fn look() {
    let f = fixture(0.005);
    let params = RenderParams {
        mode: RenderMode::Both,
        ..Default::default()
    };
    for (name, cam) in [
        ("box", camera(480, 320)),
        ("slab", camera_on_slab(480, 320)),
    ] {
        let out = render(&input(&f, &params, cam), &NoProgress).unwrap();
        save_png(
            std::path::Path::new(&format!("/tmp/render_look_{name}_full.png")),
            &out.image,
        );
        save_png(
            std::path::Path::new(&format!("/tmp/render_look_{name}_polygon.png")),
            out.polygon_image.as_ref().unwrap(),
        );
        eprintln!("{name}: {:?}", out.stats);
    }
}

/// Where the melt stage's grains are coarse (2 mm melt forms in every snow voxel), the snow
/// draws darker by the melt forms' albedo loss (crate::aged: 8 % off the diffuse term) and
/// with the granular snow's glints; a grain grid no coarser than the scene's changes nothing.
#[test]
fn melted_grains_draw_as_coarse_wet_snow() {
    let f = fixture(0.01);
    let params = RenderParams {
        mode: RenderMode::Polygon,
        ..Default::default()
    };
    let base = render(&input(&f, &params, camera(96, 64)), &NoProgress).unwrap();
    let coarse = f.snow.map(|&s| if s > 0.0 { 2e-3f32 } else { 0.0 });
    let fine = f.snow.map(|&s| if s > 0.0 { 5e-4f32 } else { 0.0 });
    let aged = render(
        &RenderInput {
            grain: Some(&coarse),
            ..input(&f, &params, camera(96, 64))
        },
        &NoProgress,
    )
    .unwrap();
    let same = render(
        &RenderInput {
            grain: Some(&fine),
            ..input(&f, &params, camera(96, 64))
        },
        &NoProgress,
    )
    .unwrap();
    assert_eq!(
        same.image.rgb, base.image.rgb,
        "the scene's own grain size: no change"
    );
    let mean = |img: &LinearImage| img.rgb.iter().flatten().map(|&v| v as f64).sum::<f64>();
    let ratio = mean(&aged.image) / mean(&base.image);
    assert!(
        ratio < 0.99 && ratio > 0.85,
        "aged / new brightness {ratio}"
    );
}
