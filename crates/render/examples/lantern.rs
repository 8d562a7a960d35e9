//! Renders the built-in lantern in both modes and writes PNGs (for looking at and for the
//! README): `cargo run --release -p snowscape-render --example lantern -- OUT_DIR [W H]`.

#[path = "../tests/common/lantern.rs"]
mod lantern;

use snowscape_core::NoProgress;
use snowscape_render::{RenderInput, RenderMode, render, to_srgb8};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out = std::path::PathBuf::from(args.get(1).map_or("/tmp", |s| s.as_str()));
    let t0 = Instant::now();
    let l = lantern::lantern();
    eprintln!(
        "scene + voxelize + accumulate: {:.2} s, grid {:?}",
        t0.elapsed().as_secs_f64(),
        l.spec.dims
    );
    let mut camera = l.camera;
    if let (Some(w), Some(h)) = (args.get(2), args.get(3)) {
        camera.width = w.parse().expect("width");
        camera.height = h.parse().expect("height");
    }
    let params = snowscape_render::RenderParams {
        mode: RenderMode::Both,
        ..l.params.clone()
    };
    let tris: usize = l.objects.iter().map(|o| o.mesh.len()).sum();
    eprintln!("obstacle triangles: {tris}");
    // SNOWSCAPE_TIMING_ONLY=1: one full-mode render, timed, no pictures.
    let timing_only = std::env::var("SNOWSCAPE_TIMING_ONLY").is_ok_and(|v| v == "1");
    let modes: &[RenderMode] = if timing_only {
        &[RenderMode::Full]
    } else {
        &[RenderMode::Polygon, RenderMode::Full]
    };
    for &mode in modes {
        let p = snowscape_render::RenderParams {
            mode,
            ..params.clone()
        };
        let input = RenderInput {
            snow: &l.snow,
            spec: l.spec,
            solid: Some(&l.solid),
            ground: Some(&l.ground),
            objects: &l.objects,
            camera,
            sun: l.sun,
            params: &p,
            seed: l.seed,
            grain: None,
        };
        let t0 = Instant::now();
        let r = render(&input, &NoProgress).expect("render");
        eprintln!(
            "render {mode:?}: {:.2} s, {:?}",
            t0.elapsed().as_secs_f64(),
            r.stats
        );
    }
    if timing_only {
        return;
    }
    let input = RenderInput {
        snow: &l.snow,
        spec: l.spec,
        solid: Some(&l.solid),
        ground: Some(&l.ground),
        objects: &l.objects,
        camera,
        sun: l.sun,
        params: &params,
        seed: l.seed,
        grain: None,
    };
    let t0 = Instant::now();
    let r = render(&input, &NoProgress).expect("render");
    eprintln!(
        "render both: {:.2} s, {:?}",
        t0.elapsed().as_secs_f64(),
        r.stats
    );
    for (name, img) in [
        ("lantern_full", &r.image),
        ("lantern_polygon", r.polygon_image.as_ref().unwrap()),
    ] {
        let p = out.join(format!("{name}.png"));
        image::save_buffer(
            &p,
            &to_srgb8(img),
            img.width,
            img.height,
            image::ColorType::Rgb8,
        )
        .expect("write png");
        eprintln!("wrote {}", p.display());
    }
}
