//! A conical pile from a point source stands at the configured angle of repose.

use snowscape_core::{NoProgress, Vec3};
use snowscape_snowfall::testbed::ground;
use snowscape_snowfall::{
    SnowRules, SnowfallParams, Source, accumulate_from, stability_violations,
};

/// Least-squares slope (degrees) of snow height against distance from the apex, over the
/// flank (heights between 20 % and 80 % of the apex).
fn cone_slope(t_ground: f32) -> (f32, f32) {
    let h = 0.01;
    let solid = ground(Vec3::new(0.81, 0.5, 0.81), h, 0.02);
    let p = SnowfallParams {
        ground_temperature: t_ground,
        flutter: 0.0,
        ..Default::default()
    };
    let src = Source::Point {
        at: Vec3::new(0.405, 0.495, 0.405),
        parcels: 60_000,
    };
    let acc = accumulate_from(&solid, &p, 5, src, &NoProgress).unwrap();
    let r = &acc.report;
    assert_eq!(r.parcels_launched, r.parcels_settled + r.parcels_escaped);
    let rules = SnowRules::from_ground(t_ground);
    assert_eq!(stability_violations(&solid, &acc.snow, &rules), 0);
    let d = solid.spec.dims;
    let height = |i: usize, k: usize| (2..d.ny).map(|j| *acc.snow.get(i, j, k)).sum::<f32>();
    let apex = height(40, 40);
    let (mut sx, mut sy, mut sxx, mut sxy, mut n) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for i in 0..d.nx {
        for k in 0..d.nz {
            let z = height(i, k);
            if z > 0.2 * apex && z < 0.8 * apex {
                let rr = (((i as f64) - 40.0).powi(2) + ((k as f64) - 40.0).powi(2)).sqrt();
                sx += rr;
                sy += z as f64;
                sxx += rr * rr;
                sxy += rr * z as f64;
                n += 1.0;
            }
        }
    }
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    ((-slope).atan().to_degrees() as f32, rules.repose_angle_deg)
}

#[test]
fn dry_cone_stands_at_the_dry_angle_of_repose() {
    let (got, want) = cone_slope(-10.0);
    eprintln!("dry cone {got:.2}° (repose {want:.1}°)");
    assert!(
        (got - want).abs() <= 3.0,
        "slope {got:.1}° vs repose {want:.1}°"
    );
}

#[test]
fn wet_cone_stands_at_the_wet_angle_of_repose() {
    let (got, want) = cone_slope(0.0);
    eprintln!("wet cone {got:.2}° (repose {want:.1}°)");
    assert!(
        (got - want).abs() <= 3.0,
        "slope {got:.1}° vs repose {want:.1}°"
    );
}
