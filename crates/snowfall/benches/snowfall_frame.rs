//! One frame of the snowfall animation: 100 000 flakes stepped through 1/24 s (3 sub-steps)
//! in a windy field (the `windy` preset, 3 m/s with eddies and the lantern's lee vortices)
//! over the built-in lantern at 2 cm voxels, in the region its camera sees up to 10 m, the
//! bare cover stopping them. The pre-roll that fills the region is done once, before timing.
//! Run: `cargo bench -p snowscape-snowfall --features bench --bench snowfall_frame --
//! --warm-up-time 1 --measurement-time 5` (set RAYON_NUM_THREADS=2 for the 2-core figure).

use criterion::{Criterion, criterion_group, criterion_main};
use snowscape_core::Grid3;
use snowscape_snowfall::{
    AnimationParams, CoverMask, Snowfall, SnowfallParams, WindPreset, flake_region,
};
use std::time::Instant;

#[path = "common/lantern.rs"]
mod lantern;

/// Flakes in the region at once.
const FLAKES: u32 = 100_000;

fn bench(c: &mut Criterion) {
    let scene = snowscape_scene::resolve("lantern").expect("built-in lantern");
    let solid = lantern::builtin_lantern(0.02);
    let params = SnowfallParams {
        preset: WindPreset::Windy,
        ..snowscape_snowfall::testbed::bench_weather(false)
    };
    let anim = AnimationParams {
        duration: 10.0,
        count: Some(FLAKES),
        ..Default::default()
    };
    let top = solid.spec.bounds().max.y;
    let region = flake_region(&[scene.camera], anim.far, 0.0, top);
    let t = Instant::now();
    let sim = Snowfall::new(&solid, &params, &anim, region, 1).expect("snowfall");
    let built = t.elapsed().as_secs_f64();
    let mut mask = CoverMask::new(solid.spec, |x, z| scene.ground.height_at(x, z));
    mask.push_stage(0.0, &solid, &Grid3::new(solid.spec.dims), 0.0)
        .expect("mask");
    let t = Instant::now();
    let mut run = sim.run(0, &mask);
    let pre = t.elapsed().as_secs_f64();
    let t = Instant::now();
    for _ in 0..24 {
        run.advance();
    }
    let second = t.elapsed().as_secs_f64();
    let r = run.report();
    println!(
        "snowfall frame: region {:?} .. {:?} (yaw {:.1}°), {} flakes alive ({:.0} expected), \
         wind {} frames ({:.1} s, built with the sim in {built:.2} s), pre-roll {:.1} s \
         simulated in {pre:.2} s, 24 frames in {second:.3} s = {:.1} ms per frame",
        region.bounds().min,
        region.bounds().max,
        region.yaw_degrees(),
        run.flakes().len(),
        sim.flakes_in_region(),
        r.wind_frames,
        r.wind_period_s,
        sim.pre_roll(),
        1e3 * second / 24.0
    );
    let mut g = c.benchmark_group("snowfall_animation");
    g.sample_size(10);
    g.bench_function("lantern_windy_100k_flakes_one_frame_24fps", |b| {
        b.iter(|| {
            run.advance();
            run.flakes().len()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
