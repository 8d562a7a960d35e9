//! Times one accumulation of 25 cm of snow on the built-in lantern scene per case (the
//! accumulate bench's solid and weather):
//! `cargo run --release -p snowscape-snowfall --example acc_timing -- [2cm|1cm|all] [calm|wind|both]`.

use snowscape_core::NoProgress;
use snowscape_snowfall::accumulate;
use snowscape_snowfall::testbed::bench_weather as weather;
use std::time::Instant;

#[path = "../benches/common/lantern.rs"]
mod lantern;

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "all".into());
    let cases = std::env::args().nth(2).unwrap_or_else(|| "both".into());
    for (name, h) in [("2cm", 0.02f32), ("1cm", 0.01)] {
        if which != "all" && which != name {
            continue;
        }
        let solid = lantern::builtin_lantern(h);
        for windy in [false, true] {
            if cases != "both" && (cases == "wind") != windy {
                continue;
            }
            let p = weather(windy);
            let t = Instant::now();
            let acc = accumulate(&solid, &p, 1, &NoProgress).expect("accumulate");
            let s = t.elapsed().as_secs_f64();
            let r = &acc.report;
            println!(
                "{name} {}: {s:.2} s, {} parcels ({} retraced, {} escaped), open depth {:.4} m",
                if windy { "wind" } else { "calm" },
                r.parcels_launched,
                r.parcels_retraced,
                r.parcels_escaped,
                r.mean_depth_open_m
            );
        }
    }
}
