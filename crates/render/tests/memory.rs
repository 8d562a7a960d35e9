//! Peak memory of rendering a 512³ snow grid stays under 4 GiB (issue 3). Heavy, so ignored
//! by default: `cargo test --release -p snowscape-render --test render memory -- --ignored`.
//! The snow is a TEST FIXTURE: a wavy slab over the whole grid, made by a formula.

use crate::common;

use snowscape_core::{Camera, GridSpec, NoProgress, Vec3};
use snowscape_render::{RenderInput, RenderMode, RenderParams, render};

/// Peak resident set of this process, bytes (Linux `VmHWM`).
fn peak_rss() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

#[test]
#[ignore]
fn render_512_cubed_under_4_gib() {
    let n = 512;
    let h = 2.0 / n as f32;
    let spec = GridSpec::from_domain(Vec3::new(-1.0, 0.0, -1.0), Vec3::splat(2.0), h);
    let mut snow = snowscape_core::Grid3::new(spec.dims);
    for i in 0..n {
        for k in 0..n {
            let c = spec.center(i, 0, k);
            let top = 0.5 + 0.15 * (c.x * 7.0).sin() * (c.z * 5.0).cos();
            for j in 0..n {
                let y0 = spec.center(i, j, k).y - 0.5 * h;
                *snow.get_mut(i, j, k) = ((top - y0) / h).clamp(0.0, 1.0);
            }
        }
    }
    let objects = vec![snowscape_render::RenderObject {
        mesh: common::ground_quad(1.5, 0.0),
        material: snowscape_core::Material::preset("soil").unwrap(),
    }];
    let camera = Camera {
        position: Vec3::new(1.6, 1.4, 2.2),
        look_at: Vec3::new(0.0, 0.4, 0.0),
        up: Vec3::Y,
        fov: 40.0,
        width: 640,
        height: 360,
    };
    let params = RenderParams {
        mode: RenderMode::Both,
        ..Default::default()
    };
    let est = snowscape_render::estimate_memory(spec.dims, &params, &camera);
    // The ground: solid below y = 0.02 (the snow starts above it).
    let labels = snowscape_core::Grid3::from_vec(
        spec.dims,
        (0..spec.dims.len())
            .map(|idx| {
                let (_, j, _) = spec.dims.coords(idx);
                u16::from(spec.center(0, j, 0).y < 0.02)
            })
            .collect(),
    )
    .unwrap();
    for (v, &l) in snow.as_mut_slice().iter_mut().zip(labels.as_slice()) {
        if l != 0 {
            *v = 0.0;
        }
    }
    let solid = snowscape_core::SolidGrid { spec, labels };
    let ground = snowscape_geometry::Ground::Plane {
        height: 0.02,
        slope: glam::Vec2::ZERO,
    };
    let input = RenderInput {
        snow: &snow,
        spec,
        solid: Some(&solid),
        ground: Some(&ground),
        objects: &objects,
        camera,
        sun: common::sun(),
        params: &params,
        seed: 3,
        grain: None,
    };
    let t0 = std::time::Instant::now();
    let out = render(&input, &NoProgress).unwrap();
    let peak = peak_rss().unwrap();
    eprintln!(
        "512³: {:.1} s, {} triangles, peak RSS {:.2} GiB (estimate {:.2} GiB + 0.5 GiB input), {:?}",
        t0.elapsed().as_secs_f64(),
        out.stats.triangles,
        peak as f64 / (1u64 << 30) as f64,
        est.bytes as f64 / (1u64 << 30) as f64,
        out.stats
    );
    assert!(peak < 4 << 30, "peak {peak} bytes");
}
