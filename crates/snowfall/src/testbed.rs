//! Solid grids of test and benchmark scenes, built directly (no scene file needed): open
//! ground, voxels filled by an inside test (a box, for a wall or a roof), a plate on a post,
//! and the weather of the accumulate bench.
//!
//! These are plain fixtures, public so tests, benchmarks and examples share them. The stone
//! lantern is not here: benches and examples voxelize the built-in scene
//! (`crates/scene/scenes/lantern.toml`, the one `snowscape demo` runs) through
//! `benches/common/lantern.rs`.

use snowscape_core::{Grid3, GridSpec, SolidGrid, Vec3};

/// A domain of `size` metres at voxel `h` with the ground's top at `ground` metres.
pub fn ground(size: Vec3, h: f32, ground: f32) -> SolidGrid {
    let spec = GridSpec::from_domain(Vec3::ZERO, size, h);
    let mut labels = Grid3::new(spec.dims);
    let g = ((ground / h).round() as usize).min(spec.dims.ny);
    for i in 0..spec.dims.nx {
        for j in 0..g {
            for k in 0..spec.dims.nz {
                *labels.get_mut(i, j, k) = SolidGrid::GROUND;
            }
        }
    }
    SolidGrid { spec, labels }
}

/// Fills every voxel whose centre lies inside `inside` with object label `label`.
pub fn fill(s: &mut SolidGrid, label: u16, inside: impl Fn(Vec3) -> bool) {
    let d = s.spec.dims;
    for i in 0..d.nx {
        for j in 0..d.ny {
            for k in 0..d.nz {
                if inside(s.spec.center(i, j, k)) {
                    *s.labels.get_mut(i, j, k) = label;
                }
            }
        }
    }
}

/// Inside the box `lo..hi`.
pub fn in_box(p: Vec3, lo: Vec3, hi: Vec3) -> bool {
    p.cmpge(lo).all() && p.cmplt(hi).all()
}

/// A plate `w` wide (square) and 3 voxels thick, its top at `y_top`, on a thin post,
/// centred in a domain of `size`.
pub fn plate_on_post(size: Vec3, h: f32, w: f32, y_top: f32) -> SolidGrid {
    let mut s = ground(size, h, 2.0 * h);
    let c = Vec3::new(0.5 * size.x, 0.0, 0.5 * size.z);
    let t = 3.0 * h;
    fill(&mut s, 2, |p| {
        in_box(
            p,
            Vec3::new(c.x - 0.5 * w, y_top - t, c.z - 0.5 * w),
            Vec3::new(c.x + 0.5 * w, y_top, c.z + 0.5 * w),
        )
    });
    fill(&mut s, 3, |p| {
        p.y < y_top - t && (p.x - c.x).abs() < 2.0 * h && (p.z - c.z).abs() < 2.0 * h
    });
    s
}

/// The weather of the lantern benchmark (issue 4: 25 cm of snow), calm or with a 0.3 m/s
/// wind and one vortex; shared by the criterion bench and the
/// `acc_timing` example so both time the same case.
pub fn bench_weather(windy: bool) -> crate::SnowfallParams {
    let mut p = crate::SnowfallParams {
        cloud_temperature: -2.0,
        ground_temperature: -1.0,
        depth: 0.25,
        ..Default::default()
    };
    if windy {
        p.wind = Vec3::new(0.3, 0.0, 0.0);
        p.vortex = vec![crate::Vortex {
            center: Vec3::new(0.0, 0.8, 0.0),
            axis: Vec3::Z,
            strength: 0.6,
            radius: 0.3,
            span: 0.0,
        }];
    }
    p
}

/// The snow-fence case: a fence 1.2 m high with a 10 % bottom gap (Tabler's), one 10 cm
/// voxel thick and of open fraction `porosity`, `fetch` metres from the upwind side with
/// `lee` fence heights behind it, `air` metres of air, 0.6 m wide; 10 cm voxels on 0.2 m of
/// ground; 0.1 m of dry snow (−10 °C) falling in a wind `wind` m/s along +x over 1 mm
/// roughness, drifting 0.1 h during it, with open sides. The caller sets the hours after.
pub fn snow_fence(
    fetch: f32,
    lee: f32,
    air: f32,
    porosity: f32,
    wind: f32,
) -> (SolidGrid, crate::SnowfallParams) {
    let (hf, h, g) = (1.2f32, 0.1f32, 0.2f32);
    let mut solid = ground(Vec3::new(fetch + lee * hf, air, 6.0 * h), h, g);
    fill(&mut solid, 2, |p| {
        in_box(
            p,
            Vec3::new(fetch, g + 0.1 * hf, -1.0),
            Vec3::new(fetch + h, g + hf, 9.0),
        )
    });
    let mut p = crate::SnowfallParams {
        cloud_temperature: -12.0,
        ground_temperature: -10.0,
        depth: 0.1,
        wind: Vec3::new(wind, 0.0, 0.0),
        roughness: 1e-3,
        shedding: 0.0,
        ..Default::default()
    };
    p.porosity = vec![porosity];
    p.drift.during = 0.1;
    p.drift.boundary = snowscape_params::DriftBoundary::Open;
    (solid, p)
}
