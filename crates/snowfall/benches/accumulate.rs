//! Accumulation on the built-in lantern scene (`crates/scene/scenes/lantern.toml`, voxelized
//! over its 2.4 × 1.6 × 2.4 m domain): 25 cm of snow in the bench weather
//! (`testbed::bench_weather`: cloud −2 °C, ground −1 °C), in still air and in a 0.3 m/s
//! wind with one vortex, at 2 cm (preview, 120 × 80 × 120 voxels, 0.72 M parcels) and 1 cm
//! (final, 240 × 160 × 240, 5.76 M parcels) voxels. Prints the parcel throughput; the 1 cm
//! cases are plain timed runs, not criterion samples (see `bench`).
//! Run: `cargo bench -p snowscape-snowfall --bench accumulate` (set RAYON_NUM_THREADS=2 for
//! the 2-core figure).

use criterion::{Criterion, criterion_group, criterion_main};
use snowscape_core::NoProgress;
use snowscape_snowfall::accumulate;
use snowscape_snowfall::testbed::bench_weather as weather;
use std::time::Instant;

#[path = "common/lantern.rs"]
mod lantern;

/// Plain timed runs of each 1 cm case (criterion is not used there, see [`bench`]).
const FINAL_RUNS: usize = 2;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("accumulate_builtin_lantern_25cm");
    // Criterion takes at least 10 samples (its minimum) and a warm-up per function. At 1 cm
    // one accumulation takes 6 to 20 s on 2 cores (calm to windy, idle to loaded), so 12 runs
    // per case would make the bench last 4 to 7 minutes: the 1 cm cases are timed by
    // FINAL_RUNS plain runs each instead (printed), and only the 2 cm cases run under
    // criterion.
    g.sample_size(10);
    for (name, h, under_criterion) in [
        ("preview_2cm_120x80x120", 0.02f32, true),
        ("final_1cm_240x160x240", 0.01, false),
    ] {
        let solid = lantern::builtin_lantern(h);
        for windy in [false, true] {
            let p = weather(windy);
            let label = format!("{name}_{}", if windy { "wind" } else { "calm" });
            // Timed runs for the throughput line.
            let runs = if under_criterion { 1 } else { FINAL_RUNS };
            for run in 1..=runs {
                let t = Instant::now();
                let acc = accumulate(&solid, &p, 1, &NoProgress).expect("accumulate");
                let s = t.elapsed().as_secs_f64();
                let r = &acc.report;
                println!(
                    "{label} (run {run}/{runs}): dims {:?}, {} parcels in {s:.2} s = {:.2} M parcels/s ({} retraced, {} escaped), open depth {:.3} m",
                    solid.spec.dims,
                    r.parcels_launched,
                    r.parcels_launched as f64 / s / 1e6,
                    r.parcels_retraced,
                    r.parcels_escaped,
                    r.mean_depth_open_m
                );
            }
            if under_criterion {
                g.bench_function(&label, |b| {
                    b.iter(|| accumulate(&solid, &p, 1, &NoProgress).expect("accumulate"))
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
