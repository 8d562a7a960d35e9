//! Voxelizing the built-in lantern scene (`crates/scene/scenes/lantern.toml`, what
//! `snowscape demo` runs: the lantern of 21 primitives and two garden stones on level ground)
//! over its own 2.4 × 1.6 × 2.4 m domain at 5 mm (480 × 320 × 480 voxels, twice as fine as
//! the scene's 1 cm). Target: under 2 s on 2 cores.

use criterion::{Criterion, criterion_group, criterion_main};
use snowscape_core::{GridSpec, NoProgress};
use snowscape_voxel::voxelize;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let scene = snowscape_scene::resolve("lantern").expect("built-in lantern");
    let spec = GridSpec::from_domain(scene.domain.origin, scene.domain_size, 0.005);
    let primitives: usize = scene.objects.iter().map(|o| o.parts.len()).sum();
    eprintln!(
        "grid {:?}, {} objects, {primitives} primitives",
        spec.dims,
        scene.objects.len()
    );
    let mut g = c.benchmark_group("voxelize_builtin_lantern");
    g.sample_size(10);
    g.bench_function("domain_2.4x1.6x2.4m_5mm_480x320x480", |b| {
        b.iter(|| {
            black_box(voxelize(&scene.ground, &scene.objects, &spec, &NoProgress))
                .labels
                .dims()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
