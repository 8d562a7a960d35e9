//! Accumulation on the stone lantern: 25 cm of snow at 1 cm (final) and 2 cm (preview)
//! voxels, in still air and in the design sketch's light wind with a vortex. Prints the
//! parcel throughput. Run: `cargo bench -p snowscape-snowfall --bench accumulate`
//! (set RAYON_NUM_THREADS=2 for the 2-core figure).

use criterion::{Criterion, criterion_group, criterion_main};
use snowscape_core::NoProgress;
use snowscape_snowfall::accumulate;
use snowscape_snowfall::testbed::{bench_weather as weather, lantern};
use std::time::Instant;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("accumulate_lantern_25cm");
    g.sample_size(10);
    for (name, h) in [("preview_2cm", 0.02f32), ("final_1cm", 0.01)] {
        let solid = lantern(h);
        for windy in [false, true] {
            let p = weather(windy);
            // One timed run for the throughput line.
            let t = Instant::now();
            let acc = accumulate(&solid, &p, 1, &NoProgress).expect("accumulate");
            let s = t.elapsed().as_secs_f64();
            let r = &acc.report;
            let label = format!("{name}_{}", if windy { "wind" } else { "calm" });
            println!(
                "{label}: dims {:?}, {} parcels in {s:.2} s = {:.2} M parcels/s ({} retraced, {} escaped), open depth {:.3} m",
                solid.spec.dims,
                r.parcels_launched,
                r.parcels_launched as f64 / s / 1e6,
                r.parcels_retraced,
                r.parcels_escaped,
                r.mean_depth_open_m
            );
            g.bench_function(&label, |b| {
                b.iter(|| accumulate(&solid, &p, 1, &NoProgress).expect("accumulate"))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
