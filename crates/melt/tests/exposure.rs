//! Where the snow melts: slopes facing the sun, shadows, and the warmth of an object.

use crate::common::{World, ice_lost, night, sun};
use glam::Vec3;
use snowscape_core::SolidGrid;
use snowscape_melt::rays::Occluders;
use snowscape_melt::state::Cells;
use snowscape_melt::surface::{Field, RAY_SKIP, Surface, ray_origin, view, warm_spheres};
use snowscape_melt::{Forcing, MeltParams, SunPath, WarmObject};

/// A ridge running east–west: at midday in the northern hemisphere its south face (toward +z)
/// loses more snow than its north face. Bound: at least 1.5 times as much.
#[test]
fn south_facing_snow_melts_more_than_north_facing() {
    let (n, h) = (40usize, 0.02f32);
    let mut w = World::level([n, 30, n], h, 0);
    let ridge = |p: Vec3| p.y < 0.45 - 0.6 * (p.z - 0.4).abs();
    w.object(0, ridge);
    // Three voxels of snow on the ridge's faces.
    let spec = w.solid.spec;
    for i in 0..n {
        for k in 0..n {
            for j in 1..30 {
                let c = spec.center(i, j, k);
                if !ridge(c) && ridge(c - Vec3::Y * 3.0 * h) {
                    *w.snow.get_mut(i, j, k) = 1.0;
                }
            }
        }
    }
    // 21 March, solar noon at 40° N, longitude 0.
    let start = snowscape_params::solar::parse_time("2026-03-21T10:00Z").unwrap();
    let p = MeltParams {
        hours: 4.0,
        ..Default::default()
    };
    let clock = SunPath::Clock {
        latitude: 40.0,
        longitude: 0.0,
        start,
    };
    let m = w.melt(&p, clock, -1.0, Forcing::Weather);
    let inner = |p: Vec3| p.x > 0.1 && p.x < 0.7 && p.y > 0.1;
    let south = ice_lost(&w, &m, 200.0, |p| inner(p) && p.z > 0.45);
    let north = ice_lost(&w, &m, 200.0, |p| inner(p) && p.z < 0.35);
    assert!(
        south > 1.5 * north && south > 0.0,
        "south {south} kg, north {north} kg"
    );
}

/// Level snow in a wall's shadow loses less than level snow in the sun (at most 70 % of it).
#[test]
fn shaded_snow_melts_less_than_sunlit_snow() {
    let mut w = World::level([40, 30, 40], 0.02, 4);
    // A wall along x, 0.5 m tall, at z = 0.4; the sun in the south at 30°: its shadow falls north.
    w.object(0, |p| p.z > 0.38 && p.z < 0.42 && p.y < 0.5);
    let p = MeltParams {
        hours: 3.0,
        ..Default::default()
    };
    let m = w.melt(&p, sun(180.0, 30.0), -1.0, Forcing::Weather);
    let band = |p: Vec3| p.x > 0.2 && p.x < 0.6;
    let shaded = ice_lost(&w, &m, 200.0, |p| band(p) && p.z > 0.1 && p.z < 0.3);
    let lit = ice_lost(&w, &m, 200.0, |p| band(p) && p.z > 0.5 && p.z < 0.7);
    assert!(
        shaded < 0.7 * lit && lit > 0.0,
        "shaded {shaded} kg, sunlit {lit} kg"
    );
}

/// Around a warm object at night, melt falls with distance: each ring loses less than the ring
/// inside it.
#[test]
fn melt_around_a_warm_object_falls_with_distance() {
    let mut w = World::level([50, 24, 50], 0.02, 4);
    let c = Vec3::new(0.5, 0.2, 0.5);
    w.object(0, |p| (p - c).length() < 0.1);
    let p = MeltParams {
        hours: 3.0,
        air_temperature: 0.0,
        cloudiness: 1.0,
        ..Default::default()
    };
    let warm = vec![WarmObject {
        label: SolidGrid::object_label(0),
        temperature: 150.0,
        emissivity: 0.95,
    }];
    let m = w.melt_with(&p, night(), 0.0, Forcing::Weather, 200.0, warm);
    let ring = |r0: f32, r1: f32| {
        let area = std::f32::consts::PI * (r1 * r1 - r0 * r0);
        ice_lost(&w, &m, 200.0, |p| {
            let r = Vec3::new(p.x - c.x, 0.0, p.z - c.z).length();
            r >= r0 && r < r1 && p.y < 0.12
        }) / area as f64
    };
    let rings: Vec<f64> = [(0.12, 0.18), (0.18, 0.26), (0.26, 0.36), (0.36, 0.46)]
        .iter()
        .map(|&(a, b)| ring(a, b))
        .collect();
    assert!(rings[0] > 0.0, "{rings:?}");
    for pair in rings.windows(2) {
        assert!(
            pair[1] < pair[0],
            "melt per area by ring, inner to outer: {rings:?}"
        );
    }
}

/// The view factor from a small patch to a sphere of radius R straight above it at centre
/// distance r is (R/r)² (a patch facing the sphere squarely); within 2 % for r = 3R, 4R and
/// 6R from the snow's surface, the sphere 25 voxels in radius (measured: +1.7 %, +1.6 %,
/// +1.5 %; tracing the cube staircase instead of the smooth surface gave +4 to +5 %).
#[test]
fn view_factor_of_a_sphere_is_r_over_d_squared() {
    for dist in [0.3f32, 0.4, 0.6] {
        let (n, h) = (80usize, 0.004f32);
        let mut w = World::level([n, 190, n], h, 1);
        let radius = 0.1f32;
        // The patch is the snow's surface: the top face of the voxel at (n/2, 1, n/2).
        let patch = w.solid.spec.center(n / 2, 1, n / 2) + Vec3::Y * (0.5 * h);
        let c = patch + Vec3::Y * dist;
        w.object(0, |p| (p - c).length() < radius);
        let cells = Cells::new(&w.snow, h as f64, 200.0, -1.0, 5e-4);
        let occ = Occluders::new(&w.solid, &w.snow);
        let warm = [WarmObject {
            label: SolidGrid::object_label(0),
            temperature: 50.0,
            emissivity: 0.9,
        }];
        let spheres = warm_spheres(&w.solid, &warm);
        let surface = Surface::find(&cells, &Field::new(&cells, &w.solid));
        let cell = cells.snow_at(n / 2, 1, n / 2).unwrap();
        let s = surface
            .cells
            .iter()
            .position(|&c| c as usize == cell)
            .unwrap();
        assert!(
            (surface.normal[s] - Vec3::Y).length() < 1e-3,
            "{}",
            surface.normal[s]
        );
        let v = view(
            &occ,
            &cells,
            cell,
            surface.normal[s],
            64,
            &warm,
            &spheres,
            &[0.9; 4],
        );
        let expected = (radius / dist).powi(2);
        println!(
            "r = {dist} m: view factor {} against (R/r)² = {expected}",
            v.warm[0]
        );
        assert!(
            (v.warm[0] - expected).abs() < 0.02 * expected,
            "r = {dist} m: view factor {} against (R/r)² = {expected}",
            v.warm[0]
        );
    }
}

/// Open level snow sees the whole sky (sky-view fraction at least 0.98) and a sun 12° over the
/// horizon: its rays start on the snow's surface, so they pass over the neighbours' tops.
#[test]
fn open_level_snow_sees_the_whole_sky_and_a_low_sun() {
    let w = World::level([24, 12, 24], 0.01, 5);
    let cells = Cells::new(&w.snow, 0.01, 200.0, -1.0, 5e-4);
    let occ = Occluders::new(&w.solid, &w.snow);
    let surface = Surface::find(&cells, &Field::new(&cells, &w.solid));
    let low_sun = snowscape_core::Sun::direction_from_angles(200.0, 12.0);
    let mut checked = 0;
    for (&c, &n) in surface.cells.iter().zip(&surface.normal) {
        let (i, _, k) = cells.dims.coords(cells.voxel[c as usize] as usize);
        if !(6..18).contains(&i) || !(6..18).contains(&k) {
            continue;
        }
        let v = view(&occ, &cells, c as usize, n, 64, &[], &[], &[0.9; 4]);
        assert!(
            v.sky >= 0.98,
            "sky-view fraction {} of open level snow",
            v.sky
        );
        let o = ray_origin(&cells, c as usize, n);
        assert_eq!(
            occ.trace(o, low_sun, RAY_SKIP),
            snowscape_melt::rays::Hit::Sky
        );
        checked += 1;
    }
    assert_eq!(checked, 144);
}
