//! Drawing one frame of falling flakes over a cached backdrop: 100 000 flakes at 1280×720 and
//! 20 000 at 640×360 (the per-frame targets: 1 s and 0.2 s for simulating and drawing
//! together; the simulation's share is the snowfall crate's `snowfall_frame` bench).
//!
//! The flakes are the hut's (dendrite aggregates of a −15 °C cloud, 6 mm, log-normal spread
//! 0.3), falling at 1 m/s in a 0.5 m/s breeze, spread uniformly over the camera's view from
//! 0.3 m to 10 m; the backdrop is a wall 12 m away. The sun 30° up behind the camera's left.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use snowscape_core::{Camera, CrystalForm, FallingFlake, FlakeForm, rng};
use snowscape_render::LinearImage;
use snowscape_render::aerial::Haze;
use snowscape_render::flake_texture::FlakeSet;
use snowscape_render::flakes::{Backdrop, FlakeFrame, FlakeLight, Lens, tumble};
use std::hint::black_box;

fn flakes(cam: &Camera, n: u64) -> Vec<FallingFlake> {
    let (right, up, forward) = cam.frame();
    let tan_v = (0.5 * cam.fov.to_radians()).tan();
    let tan_h = tan_v * cam.width as f32 / cam.height as f32;
    (0..n)
        .map(|i| {
            let h = |k: u64| rng::hash01(11, "bench-flakes", 4 * i + k) as f32;
            // Uniform in the view's volume: distance ∝ cube root.
            let z = 0.3 + 9.7 * h(0).cbrt();
            let p = cam.position
                + forward * z
                + right * (2.0 * h(1) - 1.0) * tan_h * z
                + up * (2.0 * h(2) - 1.0) * tan_v * z;
            FallingFlake {
                id: i,
                position: p,
                velocity: Vec3::new(0.5, -1.0, 0.1),
                diameter: 0.006 * (0.3 * (2.0 * h(3) - 1.0) * 1.7).exp(),
                age: h(3) * 10.0,
            }
        })
        .collect()
}

fn frame(c: &mut Criterion, name: &str, width: u32, height: u32, n: u64) {
    let cam = Camera {
        position: Vec3::new(6.8, 3.4, 8.6),
        look_at: Vec3::new(0.0, 1.4, 0.0),
        up: Vec3::Y,
        fov: 34.0,
        width,
        height,
    };
    let form = FlakeForm {
        crystal: CrystalForm::Dendrite,
        crystal_diameter: 3e-3,
        aggregation: 1.0,
    };
    let set = FlakeSet::new(&form, 1, true);
    let params = snowscape_render::RenderParams::default();
    let light = FlakeLight::new(&params, Vec3::new(-0.4, 0.5, 0.75).normalize());
    let px = (width * height) as usize;
    let backdrop = Backdrop {
        image: LinearImage {
            width,
            height,
            rgb: vec![[0.12, 0.1, 0.08]; px],
        },
        depth: vec![12.0; px],
    };
    let fl = flakes(&cam, n);
    let f = FlakeFrame {
        camera: cam,
        flakes: &fl,
        set: &set,
        light,
        shadow: None,
        lens: Lens {
            exposure_time: 0.5 / 24.0,
            aperture: 0.006,
            focus: 11.1,
        },
        far: 10.0,
        exposure: 1.15,
        haze: Haze::CLEAR,
        orient: tumble,
    };
    c.bench_function(name, |b| b.iter(|| black_box(f.composite(&backdrop))));
}

fn flakes_1280(c: &mut Criterion) {
    frame(c, "flakes 100k 1280x720", 1280, 720, 100_000);
}

fn flakes_640(c: &mut Criterion) {
    frame(c, "flakes 20k 640x360", 640, 360, 20_000);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = flakes_1280, flakes_640
}
criterion_main!(benches);
