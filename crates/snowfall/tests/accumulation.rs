//! Accumulation against physical and geometric facts (issue 4, "Done when").

use crate::scenes;

use scenes::{boxed, column_snow, ground};
use snowscape_core::NoProgress;
use snowscape_snowfall::{SnowRules, SnowfallParams, accumulate, stability_violations};

fn calm(ground_t: f32, depth: f32) -> SnowfallParams {
    SnowfallParams {
        ground_temperature: ground_t,
        cloud_temperature: -8.0,
        depth,
        ..Default::default()
    }
}

fn assert_mass_and_stability(
    solid: &snowscape_core::SolidGrid,
    acc: &snowscape_snowfall::Accumulation,
    p: &SnowfallParams,
) {
    let r = &acc.report;
    assert_eq!(r.parcels_launched, r.parcels_settled + r.parcels_escaped);
    let total: f64 = acc.snow.as_slice().iter().map(|&f| f as f64).sum();
    let settled = r.parcels_settled as f64 / r.parcels_per_voxel as f64;
    assert!(
        (total - settled).abs() < 1e-3 * settled.max(1.0),
        "grid {total} vs settled {settled}"
    );
    let rules = SnowRules::from_ground(p.ground_temperature);
    assert_eq!(
        stability_violations(solid, &acc.snow, &rules),
        0,
        "unstable snow voxels"
    );
    assert_eq!(r.parcels_forced, 0);
}

#[test]
fn open_level_ground_gets_the_configured_depth() {
    let solid = ground([40, 24, 40], 0.02, 2);
    let p = calm(-5.0, 0.1);
    let acc = accumulate(&solid, &p, 7, &NoProgress).unwrap();
    assert_mass_and_stability(&solid, &acc, &p);
    let r = &acc.report;
    // Calm air: the sides wrap around; only a flake that wraps into snow on the far side may
    // be lost (rare).
    assert!(
        r.parcels_escaped * 1000 <= r.parcels_launched,
        "{} escaped",
        r.parcels_escaped
    );
    let err = (r.mean_depth_open_m - 0.1).abs() / 0.1;
    assert!(err < 0.05, "mean open depth {} vs 0.1", r.mean_depth_open_m);
    assert!(r.open_columns > 500);
}

#[test]
fn roof_shelters_the_ground_beneath() {
    // A 0.5 m square roof on four posts, 0.3 m above the ground (1 cm voxels).
    let mut solid = ground([80, 50, 80], 0.01, 2);
    boxed(&mut solid, [15, 32, 15], [65, 35, 65], 2);
    for (x, z) in [(15, 15), (62, 15), (15, 62), (62, 62)] {
        boxed(&mut solid, [x, 2, z], [x + 3, 32, z + 3], 3);
    }
    let p = calm(-5.0, 0.08);
    let acc = accumulate(&solid, &p, 3, &NoProgress).unwrap();
    assert_mass_and_stability(&solid, &acc, &p);
    let open = acc.report.mean_depth_open_m;
    assert!((open - 0.08).abs() < 0.1 * 0.08, "open {open}");
    let mut under = 0.0;
    let mut n = 0;
    for i in 20..60 {
        for k in 20..60 {
            under += column_snow(&acc.snow, i, k, 2, 32) as f64 * 0.01;
            n += 1;
        }
    }
    let under = under / n as f64;
    assert!(under < 0.2 * open, "under the roof {under} vs open {open}");
}
