//! Snow caps (冠雪): wet snow overhangs a plate's edge, dry snow does not.

use snowscape_core::{Grid3, NoProgress, SolidGrid, Vec3};
use snowscape_snowfall::testbed::plate_on_post;
use snowscape_snowfall::{SnowRules, SnowfallParams, accumulate, stability_violations};

/// Largest distance (voxels) by which snow at or above the plate's underside reaches past the
/// plate's edge, over all four sides and all rows.
fn overhang(
    solid: &SolidGrid,
    snow: &Grid3<f32>,
    plate: [usize; 3],
    y_under: usize,
    verbose: bool,
) -> usize {
    let d = solid.spec.dims;
    let (lo, hi) = (plate[0], plate[1]);
    let mut best = 0;
    for j in y_under..d.ny {
        let mut row_best = 0;
        for k in lo..hi {
            for i in 0..d.nx {
                if *snow.get(i, j, k) > 0.0 {
                    let out = if i < lo {
                        lo - i
                    } else if i >= hi {
                        i + 1 - hi
                    } else {
                        0
                    };
                    row_best = row_best.max(out);
                }
            }
        }
        if verbose {
            eprintln!("y {j}: overhang {row_best}");
        }
        best = best.max(row_best);
    }
    best
}

#[test]
fn wet_snow_caps_overhang_the_plate_and_dry_snow_does_not() {
    let h = 0.01;
    let solid = plate_on_post(Vec3::new(0.6, 0.5, 0.6), h, 0.24, 0.35);
    // Plate voxels 18..42 in x and z, top at y = 35, underside at 32.
    let plate = [18, 42, 0];
    for (t, want_cap) in [(0.0f32, true), (-10.0, false)] {
        let p = SnowfallParams {
            ground_temperature: t,
            cloud_temperature: -2.0,
            depth: 0.12,
            ..Default::default()
        };
        let acc = accumulate(&solid, &p, 11, &NoProgress).unwrap();
        let r = &acc.report;
        assert_eq!(r.parcels_launched, r.parcels_settled + r.parcels_escaped);
        assert_eq!(
            stability_violations(&solid, &acc.snow, &SnowRules::from_ground(t)),
            0
        );
        let o = overhang(&solid, &acc.snow, plate, 32, true);
        if want_cap {
            assert!(o >= 3, "wet snow overhang {o} voxels");
        } else {
            assert_eq!(o, 0, "dry snow overhangs by {o}");
        }
    }
}
