//! With a steady side wind a wall gathers a drift on its windward side and shelters its lee.

use snowscape_core::{NoProgress, Vec3};
use snowscape_snowfall::testbed::{fill, ground, in_box};
use snowscape_snowfall::{SnowRules, SnowfallParams, accumulate, stability_violations};

#[test]
fn open_ground_in_a_side_wind_is_even_up_to_the_sides() {
    // Level open ground, a steady wind across the diagonal: the sides join up, so the
    // columns at every side get the depth of the interior (without the join the downwind
    // sides got less than half of it).
    let h = 0.02;
    let solid = ground(Vec3::new(1.2, 0.8, 1.2), h, 0.04);
    let p = SnowfallParams {
        wind: Vec3::new(0.8, 0.0, 0.3),
        depth: 0.1,
        ..Default::default()
    };
    let acc = accumulate(&solid, &p, 5, &NoProgress).unwrap();
    let r = &acc.report;
    assert_eq!(r.parcels_launched, r.parcels_settled);
    let d = solid.spec.dims;
    let column = |i: usize, k: usize| -> f64 {
        (2..d.ny)
            .map(|j| *acc.snow.get(i, j, k) as f64)
            .sum::<f64>()
            * h as f64
    };
    let strip = |cols: &mut dyn Iterator<Item = (usize, usize)>| {
        let (s, n) = cols.fold((0.0, 0), |(s, n), (i, k)| (s + column(i, k), n + 1));
        s / n as f64
    };
    let mean = strip(&mut (0..d.nx).flat_map(|i| (0..d.nz).map(move |k| (i, k))));
    assert!((mean - 0.1).abs() < 0.002, "mean depth {mean}");
    let sides = [
        (
            "west",
            strip(&mut (0..3).flat_map(|i| (0..d.nz).map(move |k| (i, k)))),
        ),
        (
            "east",
            strip(&mut (d.nx - 3..d.nx).flat_map(|i| (0..d.nz).map(move |k| (i, k)))),
        ),
        (
            "north",
            strip(&mut (0..d.nx).flat_map(|i| (0..3).map(move |k| (i, k)))),
        ),
        (
            "south",
            strip(&mut (0..d.nx).flat_map(|i| (d.nz - 3..d.nz).map(move |k| (i, k)))),
        ),
    ];
    for (side, depth) in sides {
        assert!(
            (depth - mean).abs() < 0.06 * mean,
            "{side} side {depth:.4} m against {mean:.4} m"
        );
    }
}

#[test]
fn wall_in_side_wind_has_windward_drift_and_a_lee_sheltered_but_not_bare() {
    // A 0.3 m wall across a 6 m long domain, wind 2 m/s along +x (2 cm voxels). The domain
    // tiles the plane, so the wall's image stands 6 m upwind: its lee bubble (about 8 H)
    // ends 3.4 m before this wall.
    let h = 0.02;
    let mut solid = ground(Vec3::new(6.0, 0.8, 0.3), h, 0.04);
    fill(&mut solid, 2, |p| {
        in_box(p, Vec3::new(4.0, 0.0, -1.0), Vec3::new(4.04, 0.34, 1.0))
    });
    let mut p = SnowfallParams {
        wind: Vec3::new(2.0, 0.0, 0.0),
        roughness: 0.01,
        ground_temperature: -8.0,
        depth: 0.1,
        ..Default::default()
    };
    // The falling snow alone (drifting is `tests/drifting.rs`'s).
    p.drift.enabled = false;
    let acc = accumulate(&solid, &p, 2, &NoProgress).unwrap();
    let r = &acc.report;
    assert_eq!(r.parcels_launched, r.parcels_settled + r.parcels_escaped);
    // The sides join (the domain tiles the plane): over ground everywhere nothing is lost.
    assert_eq!(r.parcels_escaped, 0);
    assert_eq!(
        stability_violations(&solid, &acc.snow, &SnowRules::from_ground(-8.0)),
        0
    );
    let d = solid.spec.dims;
    let depth = |i0: usize, i1: usize| {
        let mut s = 0.0f64;
        for i in i0..i1 {
            for k in 0..d.nz {
                s += (2..d.ny)
                    .map(|j| *acc.snow.get(i, j, k) as f64)
                    .sum::<f64>();
            }
        }
        s * h as f64 / ((i1 - i0) * d.nz) as f64
    };
    // Wall at voxels 200..202, height H = 15 voxels above the ground.
    let open = depth(0, d.nx); // the whole domain: what fell
    let windward = depth(185, 200); // within 1 H upwind
    let lee = depth(202, 217); // within 1 H downwind
    eprintln!("open {open:.4} windward {windward:.4} lee {lee:.4}");
    assert!(
        (open - 0.1).abs() < 0.02 * 0.1,
        "the domain holds the depth that fell: {open}"
    );
    // The solved wind slows in front of the wall (flakes settle there) and turns back behind
    // it: the bubble carries flakes back to the wall's lee face, so the lee is sheltered
    // but not the bare strip the old kinematic wake left (0.35 m of bare ground measured
    // before this wind, against field drifts that fill the lee).
    assert!(
        windward > 1.2 * open,
        "windward drift {windward} vs open {open}"
    );
    assert!(
        lee > 0.3 * open && lee < 0.95 * open,
        "lee shelter {lee} vs open {open}"
    );
}
