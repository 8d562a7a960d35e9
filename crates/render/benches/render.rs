//! Full-mode renders of the built-in lantern (after its real snowfall) at 640×360 and
//! 1280×720: `cargo bench -p snowscape-render --bench render`.

#[path = "../tests/common/lantern.rs"]
mod lantern;

use criterion::{Criterion, criterion_group, criterion_main};
use snowscape_core::NoProgress;
use snowscape_render::{RenderInput, RenderMode, RenderParams, render};

fn bench(c: &mut Criterion) {
    let l = lantern::lantern();
    let params = RenderParams {
        mode: RenderMode::Full,
        ..l.params.clone()
    };
    let mut g = c.benchmark_group("render_lantern_full");
    g.sample_size(10);
    for (w, h) in [(640u32, 360u32), (1280, 720)] {
        let mut camera = l.camera;
        camera.width = w;
        camera.height = h;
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
        g.bench_function(format!("{w}x{h}"), |b| {
            b.iter(|| render(&input, &NoProgress).expect("render"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
