//! Writes side sections and height maps of test scenes (a plate on a post, the built-in
//! lantern at 2 cm, a wall in the wind) as PNG, to look at the snow:
//! `cargo run --release -p snowscape-snowfall --example snow_views -- OUT_DIR [scene]`.
//! Sections: solid grey, snow white (by fill), air dark blue. Height maps: snow depth.

use image::{Rgb, RgbImage};
use snowscape_core::{Grid3, NoProgress, SolidGrid, Vec3};
use snowscape_snowfall::testbed::{fill, ground, in_box, plate_on_post};
use snowscape_snowfall::{SnowfallParams, accumulate};
use std::time::Instant;

#[path = "../benches/common/lantern.rs"]
mod lantern;

fn section(solid: &SolidGrid, snow: &Grid3<f32>, k: usize, scale: u32) -> RgbImage {
    let d = solid.spec.dims;
    let mut img = RgbImage::new(d.nx as u32 * scale, d.ny as u32 * scale);
    for i in 0..d.nx {
        for j in 0..d.ny {
            let c = if solid.is_solid(i, j, k) {
                Rgb([110, 100, 90])
            } else {
                let f = *snow.get(i, j, k);
                if f > 0.0 {
                    let v = (120.0 + 135.0 * f) as u8;
                    Rgb([v, v, v])
                } else {
                    Rgb([20, 30, 60])
                }
            };
            for a in 0..scale {
                for b in 0..scale {
                    img.put_pixel(i as u32 * scale + a, (d.ny - 1 - j) as u32 * scale + b, c);
                }
            }
        }
    }
    img
}

fn height_map(solid: &SolidGrid, snow: &Grid3<f32>, scale: u32) -> RgbImage {
    let d = solid.spec.dims;
    let mut depth = vec![0.0f32; d.nx * d.nz];
    for i in 0..d.nx {
        for k in 0..d.nz {
            depth[i * d.nz + k] = (0..d.ny).map(|j| *snow.get(i, j, k)).sum();
        }
    }
    let max = depth.iter().cloned().fold(1e-6, f32::max);
    let mut img = RgbImage::new(d.nx as u32 * scale, d.nz as u32 * scale);
    for i in 0..d.nx {
        for k in 0..d.nz {
            let v = (255.0 * depth[i * d.nz + k] / max) as u8;
            for a in 0..scale {
                for b in 0..scale {
                    img.put_pixel(i as u32 * scale + a, k as u32 * scale + b, Rgb([v, v, v]));
                }
            }
        }
    }
    img
}

fn run(out: &std::path::Path, name: &str, solid: &SolidGrid, p: &SnowfallParams, scale: u32) {
    let t = Instant::now();
    let acc = accumulate(solid, p, 1, &NoProgress).expect("accumulate");
    let r = &acc.report;
    println!(
        "{name}: {:.2} s, {} parcels ({} escaped, {} retraced), open depth {:.4} m, repose {:.1}°, overhang {} vox",
        t.elapsed().as_secs_f64(),
        r.parcels_launched,
        r.parcels_escaped,
        r.parcels_retraced,
        r.mean_depth_open_m,
        r.repose_angle_deg,
        r.max_overhang_voxels
    );
    let d = solid.spec.dims;
    section(solid, &acc.snow, d.nz / 2, scale)
        .save(out.join(format!("{name}_section.png")))
        .expect("png");
    height_map(solid, &acc.snow, scale)
        .save(out.join(format!("{name}_depth.png")))
        .expect("png");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out =
        std::path::PathBuf::from(args.get(1).map(String::as_str).unwrap_or("/tmp/snow_views"));
    let only = args.get(2).cloned();
    std::fs::create_dir_all(&out).expect("out dir");
    let want = |n: &str| only.as_deref().is_none_or(|o| n.starts_with(o));
    let wet = SnowfallParams {
        ground_temperature: 0.0,
        cloud_temperature: -2.0,
        depth: 0.15,
        ..Default::default()
    };
    let dry = SnowfallParams {
        ground_temperature: -10.0,
        cloud_temperature: -14.0,
        depth: 0.15,
        ..Default::default()
    };
    if want("plate") {
        let s = plate_on_post(Vec3::new(0.8, 0.6, 0.8), 0.01, 0.3, 0.35);
        run(&out, "plate_wet", &s, &wet, 3);
        run(&out, "plate_dry", &s, &dry, 3);
    }
    if want("lantern") {
        let s = lantern::builtin_lantern(0.02);
        let wet = SnowfallParams {
            depth: 0.25,
            ..wet.clone()
        };
        let dry = SnowfallParams {
            depth: 0.25,
            ..dry.clone()
        };
        run(&out, "lantern_wet", &s, &wet, 3);
        run(&out, "lantern_dry", &s, &dry, 3);
    }
    if want("wall") {
        let mut s = ground(Vec3::new(3.0, 0.8, 0.4), 0.02, 0.04);
        fill(&mut s, 2, |p| {
            in_box(p, Vec3::new(1.0, 0.0, -1.0), Vec3::new(1.04, 0.34, 1.0))
        });
        let windy = SnowfallParams {
            wind: Vec3::new(2.0, 0.0, 0.0),
            roughness: 0.01,
            ground_temperature: -8.0,
            depth: 0.1,
            ..Default::default()
        };
        run(&out, "wall_wind", &s, &windy, 3);
    }
}
