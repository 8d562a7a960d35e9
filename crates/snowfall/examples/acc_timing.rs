//! Times one accumulation of 25 cm of snow on the stone lantern per case (the bench's
//! weather): `cargo run --release -p snowscape-snowfall --example acc_timing -- [2cm|1cm|all]`.

use snowscape_core::{NoProgress, Vec3};
use snowscape_snowfall::testbed::lantern;
use snowscape_snowfall::{SnowfallParams, Vortex, accumulate};
use std::time::Instant;

fn weather(windy: bool) -> SnowfallParams {
    let mut p = SnowfallParams {
        cloud_temperature: -2.0,
        ground_temperature: -1.0,
        depth: 0.25,
        ..Default::default()
    };
    if windy {
        p.wind = Vec3::new(0.3, 0.0, 0.0);
        p.vortex = vec![Vortex {
            center: Vec3::new(0.0, 0.8, 0.0),
            axis: Vec3::Z,
            strength: 0.6,
            radius: 0.3,
            span: 0.0,
        }];
    }
    p
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "all".into());
    for (name, h) in [("2cm", 0.02f32), ("1cm", 0.01)] {
        if which != "all" && which != name {
            continue;
        }
        let solid = lantern(h);
        for windy in [false, true] {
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
