//! Snow on narrow horizontal boards (a bench's seat slats): what falls on a supported
//! horizontal surface stays there, so a slat a few voxels wide carries a real layer of snow,
//! not just a dusting.

use snowscape_core::{NoProgress, Vec3};
use snowscape_snowfall::testbed::{fill, ground, in_box};
use snowscape_snowfall::{SnowfallParams, accumulate};

/// Mean snow depth (metres) over the slat's top columns and over open ground, for a slat
/// `w` voxels wide and 2 voxels thick, long along z, in dry snow.
fn slat_depths(w: usize, t_ground: f32) -> (f32, f32) {
    let h = 0.02;
    let mut solid = ground(Vec3::new(0.6, 0.6, 0.6), h, 0.04);
    let (x0, x1) = (0.30 - 0.5 * w as f32 * h, 0.30 + 0.5 * w as f32 * h);
    fill(&mut solid, 2, |p| {
        in_box(p, Vec3::new(x0, 0.30, 0.0), Vec3::new(x1, 0.34, 0.6))
    });
    let p = SnowfallParams {
        cloud_temperature: -16.0,
        ground_temperature: t_ground,
        depth: 0.12,
        ..Default::default()
    };
    let acc = accumulate(&solid, &p, 3, &NoProgress).unwrap();
    let d = solid.spec.dims;
    let col =
        |i: usize, k: usize, j0: usize| (j0..d.ny).map(|j| *acc.snow.get(i, j, k)).sum::<f32>() * h;
    let (mut slat, mut n_slat, mut open, mut n_open) = (0.0, 0, 0.0, 0);
    for i in 0..d.nx {
        let x = solid.spec.center(i, 0, 0).x;
        for k in 4..d.nz - 4 {
            if x > x0 && x < x1 {
                slat += col(i, k, 17);
                n_slat += 1;
            } else if (x - 0.3).abs() > 0.15 {
                open += col(i, k, 2);
                n_open += 1;
            }
        }
    }
    (slat / n_slat as f32, open / n_open as f32)
}

#[test]
fn dry_powder_keeps_a_layer_on_narrow_slats() {
    // Dry powder (−7 °C, stickiness 0) on slats 4 cm and 10 cm wide under 12 cm of
    // snowfall: each keeps at least the standing height of dry snow (4 cm, density.rs rule
    // 5) less a bevel, and no more than open ground gets.
    for (w, least) in [(2, 0.03f32), (5, 0.045)] {
        let (on, open) = slat_depths(w, -7.0);
        assert!((0.11..0.13).contains(&open), "open ground {open} m");
        assert!(
            on >= least && on <= open + 0.01,
            "slat {w} voxels wide holds {on} m (open {open} m)"
        );
    }
}
