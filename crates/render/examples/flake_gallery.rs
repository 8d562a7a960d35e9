//! A gallery of single flakes, large, as the animation draws them: a row per kind (single
//! plates, single dendrites, aggregates of dendrites, of columns, and ぼたん雪 of sixteen
//! plates), each flake at four moments of its tumble, over a dark backdrop, lit by a low sun
//! from behind the viewer's left. `--full` draws them with the full orientation data.
//! `cargo run --release -p snowscape-render --features bench --example flake_gallery -- OUT.png`

use glam::Vec3;
use snowscape_core::{Camera, CrystalForm, FallingFlake, FlakeForm};
use snowscape_render::LinearImage;
use snowscape_render::aerial::Haze;
use snowscape_render::flake_texture::FlakeSet;
use snowscape_render::flakes::{Backdrop, FlakeFrame, FlakeLight, Lens, tumble};

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "flakes.png".into());
    let full = std::env::args().any(|a| a == "--full");
    let rows = [
        ("single plate", CrystalForm::Plate, 0.0, 0.004),
        ("single dendrite", CrystalForm::Dendrite, 0.0, 0.004),
        ("dendrite aggregate", CrystalForm::Dendrite, 1.0, 0.006),
        ("columns", CrystalForm::Column, 3.0, 0.004),
        ("botan-yuki", CrystalForm::Plate, 11.7, 0.013),
    ];
    let (w, h) = (640u32, 640u32);
    let cam = Camera {
        position: Vec3::ZERO,
        look_at: Vec3::new(0.0, 0.0, -1.0),
        up: Vec3::Y,
        fov: 2.5,
        width: w,
        height: h,
    };
    let params = snowscape_render::RenderParams::default();
    let light = FlakeLight::new(&params, Vec3::new(-0.5, 0.6, 0.62).normalize());
    let mut img = LinearImage {
        width: w,
        height: h,
        rgb: vec![[0.02, 0.025, 0.035]; (w * h) as usize],
    };
    for (r, (name, crystal, aggregation, d)) in rows.iter().enumerate() {
        let form = FlakeForm {
            crystal: *crystal,
            crystal_diameter: 2e-3,
            aggregation: *aggregation,
        };
        let set = FlakeSet::new(&form, 7, !full);
        let flakes: Vec<FallingFlake> = (0..4)
            .map(|c| FallingFlake {
                id: 100 * r as u64 + c,
                position: Vec3::new(-0.0165 + 0.011 * c as f32, 0.0176 - 0.0088 * r as f32, -1.0),
                velocity: Vec3::ZERO,
                diameter: *d * 0.6,
                age: 0.7 * c as f32,
            })
            .collect();
        let frame = FlakeFrame {
            camera: cam,
            flakes: &flakes,
            set: &set,
            light,
            shadow: None,
            lens: Lens {
                exposure_time: 0.0,
                aperture: 0.0,
                focus: 1.0,
            },
            far: 10.0,
            exposure: 1.0,
            haze: Haze::CLEAR,
            orient: tumble,
        };
        let bd = Backdrop {
            image: img.clone(),
            depth: vec![f32::INFINITY; (w * h) as usize],
        };
        let (next, stats) = frame.composite(&bd);
        eprintln!("{name}: {} marched of {}", stats.marched, stats.drawn);
        img = next;
    }
    let rgb8 = snowscape_render::to_srgb8(&img);
    image::save_buffer(&out, &rgb8, w, h, image::ColorType::Rgb8).unwrap();
    eprintln!("wrote {out}");
}
