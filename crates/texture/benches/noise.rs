//! Benchmark of the 1/f-noise texture: `generate(128, β = 1)` end to end (spectrum fill,
//! inverse 3-D DFT, normalisation), plus the Sobel gradient table on its own, and the
//! per-pixel cost of the ice-grain texture (`grain_at`, 10 000 points of a plane).
//! Peer: `scripts/peers/texture.py` (numpy `irfftn` of the same construction).

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use snowscape_texture::{GrainParams, GrainTexture, NoiseTexture, SnowType};
use std::hint::black_box;

fn bench_noise(c: &mut Criterion) {
    let mut g = c.benchmark_group("noise");
    g.sample_size(30);
    g.bench_function("generate_128_beta1", |b| {
        b.iter(|| NoiseTexture::generate(black_box(128), black_box(1.0), black_box(7)).unwrap())
    });
    g.bench_function("generate_64_beta1", |b| {
        b.iter(|| NoiseTexture::generate(black_box(64), black_box(1.0), black_box(7)).unwrap())
    });
    let t = NoiseTexture::generate(128, 1.0, 7).unwrap();
    g.bench_function("gradient_table_128", |b| {
        b.iter(|| {
            let t2 = NoiseTexture::from_data(128, t.data().to_vec()).unwrap();
            black_box(t2.gradient_table().len())
        })
    });
    g.finish();
}

fn bench_grain(c: &mut Criterion) {
    let tex = GrainTexture::new(GrainParams::for_type(SnowType::Compacted), 7);
    let pts: Vec<Vec3> = (0..10_000)
        .map(|i| Vec3::new((i % 100) as f32 * 0.37e-3, 0.05, (i / 100) as f32 * 0.41e-3))
        .collect();
    c.bench_function("grain/grain_at_10k", |b| {
        b.iter(|| {
            pts.iter()
                .map(|&p| tex.grain_at(black_box(p)).k_s)
                .sum::<f32>()
        })
    });
}

criterion_group!(benches, bench_noise, bench_grain);
criterion_main!(benches);
