//! Pictures that hold up far away (issue 14): distant snow no noisier than near snow, stable
//! under a half-pixel camera move, a horizon with no band, no seam where the simulated snow
//! meets the surround. On the test fixture (a flat slab; `common::fixture`).

use crate::common::{contrast, *};
use glam::Vec3;
use snowscape_core::{Camera, NoProgress};
use snowscape_render::{LinearImage, RenderInput, RenderMode, RenderParams, render, to_srgb8};

fn input<'a>(f: &'a Fixture, params: &'a RenderParams, camera: Camera) -> RenderInput<'a> {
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

/// A camera low over the slab looking out to the horizon: the bottom rows see the slab a few
/// decimetres away, the top ones the surround tens of metres out, and the sky.
fn horizon_camera(width: u32, height: u32) -> Camera {
    Camera {
        position: Vec3::new(0.12, 0.16, 0.12),
        look_at: Vec3::new(1.0, 0.02, 1.0),
        up: Vec3::Y,
        fov: 30.0,
        width,
        height,
    }
}

/// The picture's grey levels (and the picture); a copy goes to the target directory as
/// `footprint_NAME.png` for looking at.
fn render_grey(
    f: &Fixture,
    params: &RenderParams,
    camera: Camera,
    name: &str,
) -> (Vec<f32>, LinearImage) {
    let out = render(&input(f, params, camera), &NoProgress).unwrap();
    let rgb = to_srgb8(&out.image);
    let path =
        std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("footprint_{name}.png"));
    let _ = image::save_buffer(
        &path,
        &rgb,
        camera.width,
        camera.height,
        image::ColorType::Rgb8,
    );
    (contrast::grey(&rgb), out.image)
}

#[test]
fn far_snow_is_no_noisier_than_near_snow_and_the_filter_is_what_does_it() {
    let f = fixture(0.01);
    let cam = horizon_camera(320, 240);
    let horizon = contrast::horizon_row(&cam);
    let filtered = RenderParams::default();
    let point = RenderParams {
        filter: false,
        ..Default::default()
    };
    let (g_on, _) = render_grey(&f, &filtered, cam, "far_on");
    let (g_off, _) = render_grey(&f, &point, cam, "far_off");
    let (far_on, near_on) = contrast::far_near(&g_on, 320, 240, horizon);
    let (far_off, near_off) = contrast::far_near(&g_off, 320, 240, horizon);
    eprintln!(
        "fine contrast far/near: filtered {far_on:.2}/{near_on:.2}, point-sampled {far_off:.2}/{near_off:.2}"
    );
    assert!(
        far_off > 1.5 * near_off,
        "point sampling turns far snow to noise (the case this guards)"
    );
    assert!(far_on <= near_on, "far {far_on} vs near {near_on}");
    assert!(
        near_on >= 0.9 * near_off,
        "the near snow keeps its detail: {near_on} vs {near_off}"
    );
}

#[test]
fn a_half_pixel_camera_move_barely_changes_far_snow() {
    let f = fixture(0.01);
    let (w, h) = (320u32, 240u32);
    let cam = horizon_camera(w, h);
    // The same camera turned by half a pixel to the right.
    let (right, _, forward) = cam.frame();
    let half_px = 0.5 * cam.fov.to_radians() / h as f32;
    let dist = (cam.look_at - cam.position).length();
    let moved = Camera {
        look_at: cam.position + (forward + right * half_px.tan()) * dist,
        ..cam
    };
    let horizon = contrast::horizon_row(&cam);
    let band = (0.12 * h as f32) as usize;
    let top = (horizon + 5.0).ceil() as usize;
    let mean_change = |params: &RenderParams| {
        let (a, _) = render_grey(&f, params, cam, "shift_a");
        let (b, _) = render_grey(&f, params, moved, "shift_b");
        let mut sum = 0.0;
        let mut n = 0;
        for y in top..top + band {
            for x in 0..w as usize / 4 {
                sum += (a[y * w as usize + x] - b[y * w as usize + x]).abs();
                n += 1;
            }
        }
        sum / n as f32
    };
    let on = mean_change(&RenderParams::default());
    let off = mean_change(&RenderParams {
        filter: false,
        ..Default::default()
    });
    eprintln!(
        "far rows, mean change for half a pixel: filtered {on:.2}, point-sampled {off:.2} codes"
    );
    assert!(
        on < 1.5,
        "filtered far snow moves {on} codes of 255 per half pixel"
    );
    assert!(off > 2.0 * on, "point-sampled {off} (the case this guards)");
}

#[test]
fn the_snow_goes_on_to_the_horizon_without_a_band() {
    let f = fixture(0.01);
    let (w, h) = (320u32, 240u32);
    let cam = horizon_camera(w, h);
    let (g, _) = render_grey(&f, &RenderParams::default(), cam, "horizon");
    let horizon = contrast::horizon_row(&cam).round() as usize;
    let row = |y: usize| (0..w as usize).map(|x| g[y * w as usize + x]).sum::<f32>() / w as f32;
    let sky = row(horizon - 3);
    let just_below = (horizon + 1..horizon + 4).map(row).sum::<f32>() / 3.0;
    let further = (horizon + 10..horizon + 20).map(row).sum::<f32>() / 10.0;
    eprintln!(
        "rows: sky {sky:.1}, just below the horizon {just_below:.1}, further down {further:.1}"
    );
    // The far snow is lit snow seen through clear air: brighter than the sky at the horizon
    // and close to the snow further down; a band (the sky's below-horizon grey) is darker
    // than both.
    assert!(just_below > sky, "snow, not a grey band, below the horizon");
    assert!(
        (just_below - further).abs() < 0.08 * further,
        "{just_below} against {further}"
    );
}

/// Pixel coordinates of a world point seen by `cam` (None behind the eye).
fn project(cam: &Camera, p: Vec3) -> Option<(f32, f32)> {
    let (right, up, forward) = cam.frame();
    let d = p - cam.position;
    let z = d.dot(forward);
    if z <= 0.0 {
        return None;
    }
    let tan_half = (0.5 * cam.fov.to_radians()).tan();
    let aspect = cam.width as f32 / cam.height as f32;
    let sx = d.dot(right) / z / (tan_half * aspect);
    let sy = d.dot(up) / z / tan_half;
    Some((
        0.5 * (sx + 1.0) * cam.width as f32,
        0.5 * (1.0 - sy) * cam.height as f32,
    ))
}

#[test]
fn no_seam_where_the_domain_meets_the_surround() {
    // The slab is level and the same depth everywhere, so the snow is the same on both sides
    // of the domain's edge at x = 0.3: any line there is a seam. Looking along the edge from
    // outside the domain, from above.
    let f = fixture(0.01);
    let (w, h) = (320u32, 240u32);
    let cam = Camera {
        position: Vec3::new(0.55, 0.35, 0.45),
        look_at: Vec3::new(0.3, SLAB, 0.0),
        up: Vec3::Y,
        fov: 40.0,
        width: w,
        height: h,
    };
    let mut results = Vec::new();
    for mode in [RenderMode::Polygon, RenderMode::Full] {
        let params = RenderParams {
            mode,
            ..Default::default()
        };
        let (g, _) = render_grey(&f, &params, cam, &format!("seam_{mode:?}"));
        // Mean grey along lines parallel to the edge's image at `offset` pixels from it
        // (positive: toward the domain), averaged over the edge's length so the snow's own
        // texture averages out.
        let along = |offset: f32| {
            let (mut sum, mut n) = (0.0, 0);
            for i in 0..120 {
                let z = 0.28 - 0.25 * i as f32 / 120.0;
                let (Some(a), Some(b)) = (
                    project(&cam, Vec3::new(0.3, SLAB, z)),
                    project(&cam, Vec3::new(0.29, SLAB, z)),
                ) else {
                    continue;
                };
                // Unit image direction toward the domain (−x in the world).
                let t = ((b.0 - a.0), (b.1 - a.1));
                let len = (t.0 * t.0 + t.1 * t.1).sqrt();
                let (x, y) = (a.0 + t.0 / len * offset, a.1 + t.1 / len * offset);
                let (x, y) = (x.round() as i64, y.round() as i64);
                if (0..w as i64).contains(&x) && (0..h as i64).contains(&y) {
                    sum += g[y as usize * w as usize + x as usize];
                    n += 1;
                }
            }
            assert!(n > 60, "the edge is in view");
            sum / n as f32
        };
        let inside = (2..=6).map(|o| along(o as f32)).sum::<f32>() / 5.0;
        let outside = (2..=6).map(|o| along(-o as f32)).sum::<f32>() / 5.0;
        let on = (along(-1.0) + along(0.0) + along(1.0)) / 3.0;
        let step = (inside - outside).abs();
        let line = (on - 0.5 * (inside + outside)).abs();
        eprintln!("{mode:?}: grey inside {inside:.2}, outside {outside:.2}, on the edge {on:.2}");
        results.push((mode, step, line));
    }
    for (mode, step, line) in results {
        assert!(
            step < 2.0 && line < 2.0,
            "{mode:?}: a seam along the domain's edge: a step of {step} codes, a line of {line}"
        );
    }
}

#[test]
fn translucency_fills_a_shadow_from_its_edge_and_leaves_open_snow_alone() {
    // Looking straight down on the fixture: the box's shadow falls to the north-west (the sun
    // is south-east, 35° up); open sunlit slab lies to the south-east.
    let f = fixture(0.01);
    let (w, h) = (160u32, 160u32);
    let cam = Camera {
        position: Vec3::new(0.0, 1.0, 0.001),
        look_at: Vec3::ZERO,
        up: Vec3::NEG_Z,
        fov: 36.0,
        width: w,
        height: h,
    };
    let luma = |m: f32| {
        let params = RenderParams {
            translucency: m,
            ..Default::default()
        };
        let (g, _) = render_grey(&f, &params, cam, &format!("translucency_{m}"));
        g
    };
    let patch = |g: &[f32], p: Vec3| {
        let (x, y) = project(&cam, p).unwrap();
        let (x, y) = (x as i64, y as i64);
        let mut sum = 0.0;
        for dy in -2..=2 {
            for dx in -2..=2 {
                sum += g[((y + dy) as usize) * w as usize + (x + dx) as usize];
            }
        }
        sum / 25.0
    };
    let (local, carried) = (luma(0.0), luma(1.0));
    // The shadow runs from the box to the north-west; its south-west edge leaves the box's
    // corner (−0.08, 0.08) along (−1, −1). A point 2 cm inside that edge, and open sunlit snow
    // to the south-east.
    let near_edge = Vec3::new(-0.126, SLAB, 0.006);
    let open = Vec3::new(0.2, SLAB, 0.2);
    let (e0, e1) = (patch(&local, near_edge), patch(&carried, near_edge));
    let (o0, o1) = (patch(&local, open), patch(&carried, open));
    eprintln!("shadow 2 cm from its edge: {e0:.1} → {e1:.1}; open snow {o0:.1} → {o1:.1}");
    assert!(e1 > e0 + 3.0, "light carried into the shadow: {e0} → {e1}");
    assert!(
        (o1 - o0).abs() < 0.01 * o0,
        "open snow as it was: {o0} → {o1}"
    );
}
