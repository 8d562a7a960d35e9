//! The same seed gives the same snow for any number of threads; the memory estimate fits.

use snowscape_core::{Dims, GridSpec, NoProgress, Vec3};
use snowscape_snowfall::testbed::plate_on_post;
use snowscape_snowfall::{SnowfallParams, accumulate, estimate_memory};

#[test]
fn same_seed_same_grid_for_any_thread_count() {
    let solid = plate_on_post(Vec3::new(0.5, 0.4, 0.5), 0.01, 0.2, 0.25);
    let p = SnowfallParams {
        wind: Vec3::new(0.8, 0.0, 0.3),
        turbulence: 0.3,
        depth: 0.06,
        ..Default::default()
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| accumulate(&solid, &p, 9, &NoProgress).unwrap())
    };
    let a = run(1);
    let b = run(3);
    assert_eq!(a.report, b.report);
    assert!(
        a.snow.as_slice() == b.snow.as_slice(),
        "grids differ between 1 and 3 threads"
    );
    let c = {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| accumulate(&solid, &p, 10, &NoProgress).unwrap())
    };
    assert!(
        a.snow.as_slice() != c.snow.as_slice(),
        "another seed gives another snowfall"
    );
}

#[test]
fn a_512_cubed_domain_fits_in_4_gib() {
    let spec = GridSpec {
        origin: Vec3::ZERO,
        voxel: 0.01,
        dims: Dims::new(512, 512, 512),
    };
    let p = SnowfallParams {
        wind: Vec3::new(3.0, 0.0, 0.0),
        turbulence: 0.5,
        ..Default::default()
    };
    let e = estimate_memory(&spec, &p);
    // Plus the solid labels the stage reads (2 B per voxel).
    let total = e.bytes + 2 * spec.dims.len() as u64;
    assert!(total < 4 << 30, "{} bytes", total);
}
