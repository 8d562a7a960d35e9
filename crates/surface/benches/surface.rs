//! Surface benchmarks on a 256³ grid: the 3×3×3 box blur (3 passes) and marching
//! tetrahedra on the blurred field. The peer script `scripts/peers/surface.py` times
//! scipy's `uniform_filter(size=3)` ×3 and scikit-image's `marching_cubes` on the same field,
//! which this bench writes to `target/surface_bench_field.npy` (set `SURFACE_BENCH_NPY` to
//! change the path).
//!
//! The field: a snow-cover-like 0/1 grid — terrain up to a noisy height plus a noisy ball —
//! with a fixed seed.

use criterion::{Criterion, criterion_group, criterion_main};
use snowscape_core::{Dims, Grid3, GridSpec, Vec3};
use snowscape_surface::{blur_box3, marching_tetrahedra, mesh_stats};
use std::hint::black_box;
use std::io::Write;

const N: usize = 256;

/// 0/1 field: ground up to a wavy, noisy height, plus a ball of snow with a rough skin.
fn field() -> Grid3<f32> {
    let d = Dims::new(N, N, N);
    let mut g = Grid3::new(d);
    let mut x = 0x9e37_79b9u32;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        x as f32 / u32::MAX as f32
    };
    let c = Vec3::new(0.5, 0.6, 0.5) * N as f32;
    for i in 0..N {
        for j in 0..N {
            for k in 0..N {
                let (fx, fz) = (i as f32 / N as f32, k as f32 / N as f32);
                let h = N as f32 * (0.25 + 0.05 * (9.0 * fx).sin() * (7.0 * fz).cos());
                let p = Vec3::new(i as f32, j as f32, k as f32);
                let r = (p - c).length() / (0.25 * N as f32);
                let noise = rnd();
                let ground = (j as f32) < h + 3.0 * (noise - 0.5);
                let ball = r < 1.0 + 0.08 * (noise - 0.5);
                *g.get_mut(i, j, k) = (ground || ball) as u8 as f32;
            }
        }
    }
    g
}

/// Writes the field as a little-endian float32 `.npy` of shape (N, N, N), C order.
fn save_npy(g: &Grid3<f32>) {
    let path = std::env::var("SURFACE_BENCH_NPY").unwrap_or_else(|_| {
        let dir = std::env::var("CARGO_TARGET_DIR")
            .unwrap_or_else(|_| format!("{}/../../target", env!("CARGO_MANIFEST_DIR")));
        format!("{dir}/surface_bench_field.npy")
    });
    let d = g.dims();
    let mut header = format!(
        "{{'descr': '<f4', 'fortran_order': False, 'shape': ({}, {}, {}), }}",
        d.nx, d.ny, d.nz
    );
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 4 * d.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in g.as_slice() {
        out.extend_from_slice(&v.to_le_bytes());
    }
    if let Ok(mut f) = std::fs::File::create(&path) {
        let _ = f.write_all(&out);
        eprintln!("field written to {path}");
    }
}

fn bench(c: &mut Criterion) {
    let raw = field();
    save_npy(&raw);
    let spec = GridSpec {
        origin: Vec3::ZERO,
        voxel: 1.0 / N as f32,
        dims: raw.dims(),
    };
    let mut blurred = raw.clone();
    blur_box3(&mut blurred, 3);
    let m = marching_tetrahedra(&blurred, &spec, 0.5).expect("valid input");
    let s = mesh_stats(&m);
    eprintln!(
        "256³ mesh: {} vertices, {} triangles, closed manifold {}, euler {}",
        m.positions.len(),
        m.triangles.len(),
        s.is_closed_manifold(),
        s.euler_characteristic
    );
    let mut g = c.benchmark_group("surface_256");
    g.sample_size(10);
    g.bench_function("blur_box3_3_passes", |b| {
        b.iter_batched_ref(
            || raw.clone(),
            |f| blur_box3(black_box(f), 3),
            criterion::BatchSize::LargeInput,
        )
    });
    g.bench_function("marching_tetrahedra_t0.5", |b| {
        b.iter(|| marching_tetrahedra(black_box(&blurred), &spec, 0.5))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
