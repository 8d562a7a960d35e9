//! Voxelizing the stone lantern on level ground at 5 mm in a 2.0 × 1.6 × 2.0 m domain
//! (400 × 320 × 400 voxels). Target: under 2 s on 2 cores.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Vec2, Vec3};
use snowscape_core::{GridSpec, NoProgress};
use snowscape_geometry::Ground;
use snowscape_voxel::{lantern::lantern, voxelize};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let spec = GridSpec::from_domain(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(2.0, 1.6, 2.0), 0.005);
    let ground = Ground::Plane {
        height: 0.05,
        slope: Vec2::ZERO,
    };
    let objects = vec![lantern(0.05)];
    eprintln!(
        "grid {:?}, {} primitives",
        spec.dims,
        objects[0].parts.len()
    );
    let mut g = c.benchmark_group("voxelize");
    g.sample_size(10);
    g.bench_function("lantern_5mm_400x320x400", |b| {
        b.iter(|| {
            black_box(voxelize(&ground, &objects, &spec, &NoProgress))
                .labels
                .dims()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
