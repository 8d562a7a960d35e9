//! A cornice: sticky snow blown across a flat roof grows out over its lee edge (drifting's
//! catch at a lee edge, held sideways by the accumulation's overhang rules); dry snow in
//! calm air makes none.

use snowscape_core::{NoProgress, Vec3};
use snowscape_snowfall::testbed::{fill, ground, in_box};
use snowscape_snowfall::{SnowfallParams, accumulate};

/// Snow voxels hanging past the roof's (west, east) edges with air under them, of a
/// 1 m block with a flat roof in 15 cm of snow at `t` °C in a wind `u` m/s along +x.
fn overhangs(t: f32, u: f32, threshold: f32, drift: bool) -> (usize, usize, Option<u64>) {
    let h = 0.04;
    let g = 0.08;
    let (x0, x1, top) = (1.6f32, 2.4f32, 1.08f32);
    let mut solid = ground(Vec3::new(4.0, 2.4, 0.4), h, g);
    fill(&mut solid, 2, |p| {
        in_box(p, Vec3::new(x0, 0.0, -1.0), Vec3::new(x1, top, 9.0))
    });
    let mut p = SnowfallParams {
        cloud_temperature: -12.0,
        ground_temperature: t,
        depth: 0.15,
        wind: Vec3::new(u, 0.0, 0.0),
        roughness: 0.01,
        shedding: 0.0,
        ..Default::default()
    };
    p.drift.during = 2.0;
    p.drift.after = 2.0;
    p.drift.threshold = threshold;
    p.drift.enabled = drift;
    let acc = accumulate(&solid, &p, 11, &NoProgress).unwrap();
    let d = solid.spec.dims;
    let j_top = (top / h).round() as usize;
    let (i0, i1) = ((x0 / h).round() as usize, (x1 / h).round() as usize);
    // Snow beside the roof at its top's level or above (nothing rises that high beside a
    // 1 m wall but snow hanging from the roof's edge and what rests on it), in voxels.
    let hanging = |i: usize| -> usize {
        let mut fill = 0.0f32;
        for k in 0..d.nz {
            for j in j_top - 1..d.ny {
                fill += *acc.snow.get(i, j, k);
            }
        }
        fill.round() as usize
    };
    let west: usize = (i0.saturating_sub(3)..i0).map(hanging).sum();
    let east: usize = (i1..i1 + 3).map(hanging).sum();
    let moved = acc.report.drift.as_ref().map(|r| r.parcels_deposited);
    (west, east, moved)
}

#[test]
fn sticky_snow_blown_across_a_roof_grows_a_cornice_over_its_lee_edge() {
    // Wet snow (−1 °C: stickiness 0.93, held by one side neighbour, 2 voxels of overhang),
    // blown by 10 m/s; its threshold set to 0.25 m/s (fresh snow that the wind can lift:
    // the −1 °C default, 0.39 m/s, moves little of it in four hours).
    let (w_wind, e_wind, moved) = overhangs(-1.0, 10.0, 0.25, true);
    let (_, e_still, _) = overhangs(-1.0, 10.0, 0.25, false);
    let (w_dry, e_dry, _) = overhangs(-10.0, 0.0, 0.0, true);
    eprintln!("wind {w_wind}/{e_wind} {moved:?}, no drifting {e_still}, dry calm {w_dry}/{e_dry}");
    assert!(
        moved.is_some_and(|m| m > 500),
        "the wind moved snow: {moved:?}"
    );
    // Over the lee (east) edge a cornice that drifting grew: in the same wind without
    // drifting the flakes leave none there. (The windward side is buried to the roof by the
    // flakes' own drift against the wall, so it is no measure of a cornice.)
    assert!(e_wind >= 4, "cornice over the lee edge: {e_wind} voxels");
    assert!(
        e_wind > 2 * e_still,
        "lee {e_wind} against {e_still} without drifting"
    );
    // Dry snow in calm air hangs nowhere.
    assert_eq!((w_dry, e_dry), (0, 0));
}
