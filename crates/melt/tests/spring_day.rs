//! A clear spring day at 40° N against the degree-day factors of the field.

use crate::common::World;
use snowscape_melt::{Forcing, MeltParams, SunPath};

/// A clear spring day at 40° N with a daily mean air temperature of +3 °C melts open level
/// snow by 7–35 mm water equivalent: the range that degree-day factors of 2.5–11.6 mm w.e.
/// per °C per day give at +3 °C (Hock 2003, J. Hydrol. 282, table 1, snow). Spring snow: a
/// few days old (albedo about 0.6–0.7 by the end), 300 kg/m³, just below 0 °C.
#[test]
fn a_clear_spring_day_melts_what_degree_days_say() {
    let w = World::level([4, 30, 4], 0.01, 25);
    let start = snowscape_params::solar::parse_time("2026-04-10T00:00Z").unwrap();
    let p = MeltParams {
        hours: 24.0,
        air_temperature: 3.0,
        cloudiness: 0.0,
        humidity: 0.7,
        wind: 2.0,
        snow_age: 3.0,
        ..Default::default()
    };
    let clock = SunPath::Clock {
        latitude: 40.0,
        longitude: 0.0,
        start,
    };
    let m = w.melt_with(&p, clock, -1.0, Forcing::Weather, 300.0, vec![]);
    let r = m.report;
    let area = 0.04 * 0.04;
    let mm_we = (r.ice_before_kg - r.ice_after_kg) / area; // kg/m² = mm of water
    let (lo, hi) = (2.5 * 3.0, 11.6 * 3.0);
    let at = (mm_we - lo) / (hi - lo);
    println!(
        "spring day: {mm_we:.1} mm w.e. melted, {:.0} % of the way from {lo} to {hi} mm \
         (degree-day factor {:.1} mm/°C/day); energy {:.2} MJ/m²: direct {:.2}, diffuse {:.2}, \
         long-wave in {:.2}, emitted {:.2}, sensible {:.2}, ground {:.2}",
        100.0 * at,
        mm_we / 3.0,
        r.energy_absorbed_j / area / 1e6,
        r.energy.direct_j / area / 1e6,
        r.energy.diffuse_j / area / 1e6,
        (r.energy.longwave_sky_j + r.energy.longwave_objects_j) / area / 1e6,
        r.energy.emitted_j / area / 1e6,
        r.energy.sensible_j / area / 1e6,
        r.energy.ground_j / area / 1e6,
    );
    assert!(
        (lo..=hi).contains(&mm_we),
        "{mm_we} mm w.e. outside {lo}..{hi}"
    );
}
