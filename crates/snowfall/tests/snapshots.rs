//! The accumulation's snapshots (the time-lapse's stages of the cover): the cover grows from
//! one to the next, the last cover is the accumulation's own, and asking for other fractions
//! changes neither the snapshots nor the result.

use glam::Vec3;
use snowscape_core::{Grid3, NoProgress};
use snowscape_snowfall::testbed::{bench_weather, plate_on_post};
use snowscape_snowfall::{accumulate, accumulate_with_snapshots};

#[test]
fn snapshots_grow_to_the_final_cover_whatever_is_asked() {
    let solid = plate_on_post(Vec3::new(0.6, 0.7, 0.6), 0.02, 0.3, 0.3);
    let mut p = bench_weather(false);
    // Deep enough for several batches of parcels (snapshots fall at the ends of batches).
    p.depth = 0.3;
    let plain = accumulate(&solid, &p, 9, &NoProgress).unwrap();
    let mut four: Vec<Grid3<f32>> = Vec::new();
    let acc = accumulate_with_snapshots(
        &solid,
        &p,
        9,
        &[0.25, 0.5, 0.75, 1.0],
        &NoProgress,
        &mut |i, g| {
            assert_eq!(i, four.len());
            four.push(g)
        },
    )
    .unwrap();
    assert_eq!(acc.snow, plain.snow, "snapshots change nothing");
    assert_eq!(four.len(), 4);
    let volume = |g: &Grid3<f32>| g.as_slice().iter().map(|&v| v as f64).sum::<f64>();
    let v: Vec<f64> = four.iter().map(volume).collect();
    for w in v.windows(2) {
        assert!(w[1] > w[0], "the cover grows: {v:?}");
    }
    assert!(
        v[0] > 0.15 * v[3] && v[0] < 0.35 * v[3],
        "a quarter of the snow: {v:?}"
    );
    assert_eq!(four[3], plain.snow, "the last snapshot is the whole cover");
    // Asking for one fraction gives the same cover at it.
    let mut half = Vec::new();
    accumulate_with_snapshots(&solid, &p, 9, &[0.5], &NoProgress, &mut |_, g| half.push(g))
        .unwrap();
    assert_eq!(half[0], four[1]);
}
