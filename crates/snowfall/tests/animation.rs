//! The snowfall animation's flakes: their fall speed in still air, their drift in a breeze,
//! a blizzard against quiet snow, byte-identical frames whatever the range and the thread
//! count, a wind that does not loop, and a cover that stops them.

use snowscape_core::CrystalForm;
use snowscape_core::{Aabb, Camera, FallingFlake, Grid3, SolidGrid, Vec3};
use snowscape_snowfall::testbed::{fill, ground, in_box};
use snowscape_snowfall::wind_grid::{WindGrid, WindGridOptions};
use snowscape_snowfall::{
    AnimationParams, AnimationWind, CoverMask, FlakeRegion, Snowfall, SnowfallParams, VortexField,
    WindPreset, estimate_animation_memory, flake_region,
};

/// Ground top of the test domains, metres.
const GROUND: f32 = 0.08;

/// A 2 × 1.2 × 2 m domain of level ground at 4 cm voxels.
fn open_ground() -> SolidGrid {
    ground(Vec3::new(2.0, 1.2, 2.0), 0.04, GROUND)
}

/// A region of 3 × 1.92 × 3 m around the domain, from its ground up (as `flake_region` clips).
fn region() -> Aabb {
    Aabb::new(Vec3::new(-0.5, GROUND, -0.5), Vec3::new(2.5, 2.0, 2.5))
}

/// Weather: a cloud at −2 °C (plate aggregates of 6.5 mm, 1.5 m/s), the given air.
fn weather(preset: WindPreset, flutter: f32) -> SnowfallParams {
    SnowfallParams {
        cloud_temperature: -2.0,
        preset,
        flutter,
        ..Default::default()
    }
}

fn anim(duration: f32, rate: f32) -> AnimationParams {
    AnimationParams {
        duration,
        rate: Some(rate),
        ..Default::default()
    }
}

/// The bare cover of `solid`: its solids, the level ground outside.
fn bare(solid: &SolidGrid) -> CoverMask<'static> {
    let mut m = CoverMask::new(solid.spec, |_, _| GROUND);
    m.push_stage(0.0, solid, &Grid3::new(solid.spec.dims), 0.0)
        .unwrap();
    m
}

/// Every frame's flakes of frames 0..=last.
fn all_frames(sim: &Snowfall, mask: &CoverMask, last: u32) -> Vec<Vec<FallingFlake>> {
    let mut out = Vec::new();
    sim.frames(0, last, mask, |_, f| out.push(f.to_vec()));
    out
}

/// Mean horizontal velocity and mean horizontal speed of the flakes of all frames.
fn horizontal(frames: &[Vec<FallingFlake>]) -> (Vec3, f64) {
    let (mut v, mut speed, mut n) = (Vec3::ZERO.as_dvec3(), 0.0f64, 0usize);
    for f in frames.iter().flatten() {
        let h = Vec3::new(f.velocity.x, 0.0, f.velocity.z);
        v += h.as_dvec3();
        speed += h.length() as f64;
        n += 1;
    }
    ((v / n as f64).as_vec3(), speed / n as f64)
}

#[test]
fn flakes_fall_at_their_own_terminal_speed_in_still_air() {
    let solid = open_ground();
    let mask = bare(&solid);
    for flutter in [0.0f32, 1.0] {
        let p = weather(WindPreset::Calm, flutter);
        let sim = Snowfall::new(&solid, &p, &anim(0.5, 200.0), region(), 1).unwrap();
        assert!(sim.wind().grid().is_none(), "calm air needs no grid");
        let frames = all_frames(&sim, &mask, 11);
        let (mut ratio, mut worst, mut n) = (0.0f64, 0.0f32, 0usize);
        for f in frames.iter().flatten() {
            let v_t = sim.flake_type_at(f.diameter).terminal_speed;
            let r = -f.velocity.y / v_t;
            ratio += r as f64;
            worst = worst.max((r - 1.0).abs());
            n += 1;
        }
        let mean = ratio / n as f64;
        assert!(n > 10_000, "{n} flakes");
        eprintln!(
            "still air, flutter {flutter}: mean v_y / v_T = {mean:.5}, worst flake {worst:.4}"
        );
        if flutter == 0.0 {
            // Every flake, at every frame.
            assert!(worst < 0.02, "a flake off its terminal speed by {worst}");
        } else {
            // Flutter shakes each flake; on average they fall at their own v_T.
            assert!((mean - 1.0).abs() < 0.02, "mean v_y / v_T = {mean}");
        }
    }
}

#[test]
fn flakes_drift_with_a_uniform_breeze() {
    let solid = open_ground();
    let mask = bare(&solid);
    let u = Vec3::new(1.0, 0.0, 0.4);
    let p = SnowfallParams {
        wind: u,
        shedding: 0.0,
        ..weather(WindPreset::None, 1.0)
    };
    let sim = Snowfall::new(&solid, &p, &anim(0.5, 200.0), region(), 2).unwrap();
    assert_eq!(sim.wind().frames(), 1, "a steady wind");
    let (v, _) = horizontal(&all_frames(&sim, &mask, 11));
    let err = (v - u).length() / u.length();
    eprintln!(
        "uniform breeze {u}: mean flake drift {v} ({:.2} % off)",
        100.0 * err
    );
    // Slowed only in the cells next to the domain's ground.
    assert!(err < 0.05, "mean drift {v} against the wind {u}");
}

#[test]
fn blizzard_flakes_move_sideways_several_times_faster_than_quiet_snow() {
    let solid = open_ground();
    let mask = bare(&solid);
    let speed = |preset: WindPreset| {
        let sim = Snowfall::new(
            &solid,
            &weather(preset, 1.0),
            &anim(0.5, 150.0),
            region(),
            3,
        )
        .unwrap();
        horizontal(&all_frames(&sim, &mask, 11)).1
    };
    let (calm, breeze, blizzard) = (
        speed(WindPreset::Calm),
        speed(WindPreset::Breeze),
        speed(WindPreset::Blizzard),
    );
    eprintln!(
        "mean horizontal speed: calm {calm:.3}, breeze {breeze:.3}, blizzard {blizzard:.3} m/s"
    );
    // Calm: flutter only (about 0.1 v_T); breeze: about its 1 m/s; blizzard: its 8 m/s, a
    // little less in the boundary layer near the ground.
    assert!(calm < 0.3, "{calm}");
    assert!(blizzard > 20.0 * calm, "blizzard {blizzard} vs calm {calm}");
    assert!(
        blizzard > 5.0 * breeze,
        "blizzard {blizzard} vs breeze {breeze}"
    );
}

/// A domain with a block on the ground and a roof on posts, in a windy, eddying air.
fn obstacle_scene() -> (SolidGrid, SnowfallParams) {
    let mut solid = open_ground();
    fill(&mut solid, 2, |p| {
        in_box(p, Vec3::new(0.7, GROUND, 0.7), Vec3::new(1.3, 0.5, 1.3))
    });
    let p = SnowfallParams {
        vortex: vec![snowscape_snowfall::Vortex {
            center: Vec3::new(1.0, 0.8, 1.0),
            axis: Vec3::Z,
            strength: 0.5,
            radius: 0.3,
            span: 0.0,
        }],
        ..weather(WindPreset::Windy, 1.0)
    };
    (solid, p)
}

fn bits(f: &[FallingFlake]) -> Vec<u32> {
    f.iter()
        .flat_map(|f| {
            let mut v = vec![(f.id >> 32) as u32, f.id as u32, f.diameter.to_bits()];
            v.extend(f.position.to_array().map(f32::to_bits));
            v.extend(f.velocity.to_array().map(f32::to_bits));
            v.push(f.age.to_bits());
            v
        })
        .collect()
}

#[test]
fn a_frame_alone_is_the_frame_of_the_whole_run_for_any_thread_count() {
    let (solid, eddying) = obstacle_scene();
    // An updraft of 1.3 m/s: the slower flakes (down to 1.1 m/s) rise and live to the
    // maximum age, so a frame alone must start exactly as early as the oldest flake's birth.
    let updraft = SnowfallParams {
        wind: Vec3::new(0.2, 1.3, 0.0),
        ..weather(WindPreset::None, 1.0)
    };
    let mask = bare(&solid);
    let pool = |k: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(k)
            .build()
            .unwrap()
    };
    for p in [eddying, updraft] {
        let a = anim(0.5, 150.0);
        let sim = Snowfall::new(&solid, &p, &a, region(), 4).unwrap();
        // Late enough that a frame alone starts after the region's first fill.
        let n = ((sim.max_age() - sim.pre_roll()) * a.fps as f64).ceil() as u32 + 4;
        let mut whole = Vec::new();
        let report = pool(1).install(|| sim.frames(0, n, &mask, |_, f| whole.push(f.to_vec())));
        let mut alone = Vec::new();
        pool(2).install(|| sim.frames(n, n, &mask, |_, f| alone = f.to_vec()));
        let mut ranged = Vec::new();
        pool(2).install(|| {
            sim.frames(3, n, &mask, |f, fl| {
                if f == n {
                    ranged = fl.to_vec()
                }
            })
        });
        let last = &whole[n as usize];
        assert!(last.len() > 1000);
        assert!(bits(last) == bits(&alone), "frame {n} alone differs");
        assert!(bits(last) == bits(&ranged), "frame {n} of 3..={n} differs");
        let two = pool(2).install(|| all_frames(&sim, &mask, n));
        for (a, b) in whole.iter().zip(&two) {
            assert!(bits(a) == bits(b), "1 and 2 threads differ");
        }
        let oldest = last.iter().map(|f| f.age).fold(0.0f32, f32::max);
        assert!(oldest <= sim.max_age() as f32 + 1e-4);
        if p.wind.y > 0.0 {
            assert!(report.expired > 100, "{report:?}");
            assert!(oldest > sim.max_age() as f32 - 0.05, "{oldest} s");
        }
        // Another seed, other flakes.
        let other = Snowfall::new(&solid, &p, &anim(0.5, 150.0), region(), 5).unwrap();
        let mut o = Vec::new();
        other.frames(n, n, &mask, |_, f| o = f.to_vec());
        assert!(bits(&o) != bits(&alone));
    }
}

#[test]
fn a_turned_region_keeps_its_flakes_inside_and_its_frames_the_same() {
    // A box of 3.2 × 1.92 × 3.2 m about the domain's centre, turned by 35°, in a breeze
    // across its sides: the flakes wrap around the turned sides, not the world's.
    let solid = open_ground();
    let mask = bare(&solid);
    let frame = FlakeRegion::new(35f32.to_radians(), Vec3::ZERO, Vec3::ZERO);
    let c = frame.to_local(Vec3::new(1.0, 0.0, 1.0));
    let half = Vec3::new(1.6, 0.0, 1.6);
    let r = FlakeRegion::new(
        frame.yaw(),
        Vec3::new(c.x - half.x, GROUND, c.z - half.z),
        Vec3::new(c.x + half.x, 2.0, c.z + half.z),
    );
    let p = SnowfallParams {
        wind: Vec3::new(1.5, 0.0, -0.6),
        shedding: 0.0,
        ..weather(WindPreset::None, 1.0)
    };
    let a = anim(0.5, 150.0);
    let sim = Snowfall::new(&solid, &p, &a, r, 8).unwrap();
    let aligned = Snowfall::new(&solid, &p, &a, region(), 8).unwrap();
    // The same air per m³, as many flakes as its volume holds.
    assert_eq!(sim.number_density(), aligned.number_density());
    assert!((sim.flakes_in_region() / sim.number_density() - r.volume()).abs() < 1e-6);
    let n = ((sim.max_age() - sim.pre_roll()) * a.fps as f64).ceil() as u32 + 2;
    let frames = all_frames(&sim, &mask, n);
    let (lo, hi) = (r.local_min(), r.local_max());
    let mut count = 0usize;
    for f in frames.iter().flatten() {
        let l = r.to_local(f.position);
        assert!(
            l.x >= lo.x - 1e-4 && l.x <= hi.x + 1e-4 && l.z >= lo.z - 1e-4 && l.z <= hi.z + 1e-4,
            "{} ({l} in the box's frame) outside {r:?}",
            f.position
        );
        count += 1;
    }
    // Spread over the whole box: as many in each half across the wind as in the other.
    let last = &frames[n as usize];
    let mid = 0.5 * (lo.z + hi.z);
    let left = last
        .iter()
        .filter(|f| r.to_local(f.position).z < mid)
        .count() as f64;
    let share = left / last.len() as f64;
    assert!(
        (share - 0.5).abs() < 0.03,
        "{share} of the flakes in one half"
    );
    assert!(count > 10_000);
    let mut alone = Vec::new();
    sim.frames(n, n, &mask, |_, f| alone = f.to_vec());
    assert!(bits(last) == bits(&alone), "frame {n} alone differs");
}

/// Correlation of two sets of vectors (all components together).
fn correlation(a: &[Vec3], b: &[Vec3]) -> f64 {
    let dot =
        |x: &[Vec3], y: &[Vec3]| -> f64 { x.iter().zip(y).map(|(p, q)| p.dot(*q) as f64).sum() };
    dot(a, b) / (dot(a, a) * dot(b, b)).sqrt()
}

#[test]
fn the_animation_wind_does_not_loop_where_the_accumulations_does() {
    let (solid, p) = obstacle_scene();
    let wind = AnimationWind::new(&p, &solid, 6.0, 6);
    let g = wind.grid().unwrap();
    assert!(wind.period() >= 7.0, "{} s", wind.period());
    // The accumulation's grid of the same weather and seed: 4.8 s, then the same again.
    let pe = p.effective();
    let mut field = VortexField::for_solid(&pe, &solid, 6);
    let opt = WindGridOptions::for_wind(&solid.spec, 3.0);
    let acc = WindGrid::build(&mut field, &solid, &opt);
    let period = acc.dt_frame * acc.frames.len() as f32;
    assert!((period - 4.8).abs() < 1e-4);
    let pts: Vec<Vec3> = (0..400)
        .map(|i| {
            let h = snowscape_core::rng::hash01(1, "test", i) as f32;
            let k = snowscape_core::rng::hash01(2, "test", i) as f32;
            let y = snowscape_core::rng::hash01(3, "test", i) as f32;
            Vec3::new(0.05 + 1.9 * h, 0.55 + 0.6 * y, 0.05 + 1.9 * k)
        })
        .collect();
    let eddies = |t: f32, f: &dyn Fn(Vec3, f32) -> Vec3| -> Vec<Vec3> {
        pts.iter().map(|&q| f(q, t)).collect()
    };
    let anim_eddy = |q: Vec3, t: f32| g.vortex_at(q, t);
    let acc_eddy = |q: Vec3, t: f32| acc.vortex_at(q, t);
    let t = 0.537;
    let c_anim = correlation(&eddies(t, &anim_eddy), &eddies(t + 4.8, &anim_eddy));
    let c_acc = correlation(&eddies(t, &acc_eddy), &eddies(t + period, &acc_eddy));
    eprintln!(
        "eddies at t and t + 4.8 s: correlation {c_anim:.3} (animation), {c_acc:.6} (accumulation)"
    );
    assert!(c_acc > 0.9999, "the accumulation's wind repeats: {c_acc}");
    assert!(c_anim < 0.5, "the animation's wind does not: {c_anim}");
    // And the first period is the accumulation's own field (same seed, same steps).
    let c_same = correlation(&eddies(t, &acc_eddy), &eddies(t, &anim_eddy));
    assert!(c_same > 0.999, "{c_same}");
    // The flakes read it at wind time t + 1 s.
    let q = pts[0];
    assert_eq!(wind.velocity(q, t), g.sample(q, t + 1.0));
}

#[test]
fn the_cover_stops_flakes_and_none_is_ever_inside_it() {
    // A roof 0.1 m thick over the middle of the domain, 0.6 m up; calm snow.
    let mut solid = open_ground();
    let (lo, hi) = (Vec3::new(0.6, 0.6, 0.6), Vec3::new(1.4, 0.7, 1.4));
    fill(&mut solid, 2, |p| in_box(p, lo, hi));
    let mask = bare(&solid);
    let sim = Snowfall::new(
        &solid,
        &weather(WindPreset::Calm, 1.0),
        &anim(0.5, 300.0),
        region(),
        7,
    )
    .unwrap();
    let (mut under, mut open, mut inside, mut low) = (0usize, 0usize, 0usize, 0usize);
    let report = sim.frames(0, 11, &mask, |f, flakes| {
        let view = mask.view_at(f as f32 / 24.0);
        for fl in flakes {
            let p = fl.position;
            inside += mask.blocked(&view, p) as usize;
            low += (p.y < GROUND) as usize;
            // Under the roof (1 cm in from its edges) against as much open air beside it.
            let col = |c: Vec3| {
                (p.x - c.x).abs() < 0.39 && (p.z - c.z).abs() < 0.39 && p.y > GROUND && p.y < 0.6
            };
            under += col(Vec3::new(1.0, 0.0, 1.0)) as usize;
            open += col(Vec3::new(1.0, 0.0, -0.0)) as usize;
        }
    });
    eprintln!(
        "cover: {} solid hits, {} on the floor, {} fell out; under the roof {under}, beside it {open}",
        report.hits_solid, report.hits_floor, report.fell_out
    );
    assert_eq!(
        (inside, low),
        (0, 0),
        "flakes inside the cover or under the floor"
    );
    assert!(
        report.hits_solid > 1000 && report.hits_floor > 1000,
        "{report:?}"
    );
    assert_eq!((report.fell_out, report.lost), (0, 0));
    // Flutter carries a few in under the edges; the roof shelters the rest.
    assert!(
        open > 500 && under * 20 < open,
        "under {under}, open {open}"
    );
}

#[test]
fn the_region_holds_a_camera_path_and_reaches_the_sky() {
    let cam = |x: f32| Camera {
        position: Vec3::new(x, 0.8, 4.0),
        look_at: Vec3::new(0.0, 0.5, 0.0),
        up: Vec3::Y,
        fov: 35.0,
        width: 1280,
        height: 720,
    };
    let path = [cam(-1.0), cam(1.0)];
    let r = flake_region(&path, 10.0, 0.0, 1.6);
    for c in &path {
        for (x, y) in [(0.0, 0.0), (1280.0, 720.0), (640.0, 360.0), (0.0, 720.0)] {
            let ray = c.ray(x, y);
            let p = ray.origin + ray.dir * 10.0;
            if p.y >= 0.0 {
                assert!(r.contains(p), "{p} not in {r:?}");
            }
        }
    }
    assert_eq!(r.bottom(), 0.0);
    assert!(r.top() >= 2.1);
    // Turned to the path's mean view (straight down −z here: yaw −90°).
    assert!((r.yaw_degrees() + 90.0).abs() < 1e-3, "{}", r.yaw_degrees());
}

#[test]
fn memory_estimate_counts_the_flakes_and_the_wind_frames() {
    let (solid, p) = obstacle_scene();
    let counted = |n: u32| AnimationParams {
        duration: 3.0,
        count: Some(n),
        ..Default::default()
    };
    let sim = Snowfall::new(&solid, &p, &counted(10_000), region(), 1).unwrap();
    assert!((sim.flakes_in_region() - 10_000.0).abs() < 1e-6);
    let e1 = estimate_animation_memory(&solid.spec, &p, &counted(10_000), region());
    let e2 = estimate_animation_memory(&solid.spec, &p, &counted(110_000), region());
    // 100 000 more flakes: their state and their hand-out copy, 100 to 400 B each (+10 %).
    let per_flake = (e2.bytes - e1.bytes) as f64 / 110_000.0;
    assert!(
        (100.0..400.0).contains(&per_flake),
        "{per_flake} B per flake"
    );
    // The wind: 3 B per cell per frame, for the whole animation and 1 s before it.
    let w = sim.wind();
    let cells = w.grid().unwrap().spec.dims.len() as u64;
    assert!(w.frames() as f32 * w.dt_frame() >= 4.0);
    assert!(w.bytes() >= 3 * cells * w.frames() as u64);
    assert!(
        e1.bytes > w.bytes(),
        "{} vs the wind's {}",
        e1.bytes,
        w.bytes()
    );
}

#[test]
fn the_flakes_form_follows_the_habit() {
    let solid = open_ground();
    let form = |t: f32| {
        let p = SnowfallParams {
            cloud_temperature: t,
            ..Default::default()
        };
        Snowfall::new(&solid, &p, &anim(0.5, 50.0), region(), 1)
            .unwrap()
            .form()
    };
    for (t, crystal) in [
        (-2.0, CrystalForm::Plate),
        (-5.0, CrystalForm::Column),
        (-8.0, CrystalForm::Column),
        (-11.0, CrystalForm::Dendrite),
        (-14.0, CrystalForm::Dendrite),
        (-19.0, CrystalForm::Plate),
        (-30.0, CrystalForm::Column),
    ] {
        assert_eq!(form(t).crystal, crystal, "at {t} °C");
    }
    // ぼたん雪 near 0 °C: many crystals per flake; cold plates single.
    let warm = form(-0.5);
    assert!(warm.aggregation > 10.0 && (warm.crystal_diameter - 1e-3).abs() < 1e-9);
    assert!(form(-19.0).aggregation < 0.01);
}
