//! Every built-in scene parses, validates and looks like what it is named: sizes, object
//! counts and key features are asserted, so a broken or implausible scene fails here.

use snowscape_core::{Stage, Vec3};
use snowscape_geometry::{Ground, Shape};
use snowscape_scene::{Quality, Scene, builtin, builtin_names, builtins, parse, resolve};
use std::path::Path;

fn scene(name: &str) -> Scene {
    let text = builtin(name).unwrap_or_else(|| panic!("no built-in {name}"));
    match parse(text, &format!("builtin:{name}"), Path::new(".")) {
        Ok(s) => s,
        Err(e) => panic!(
            "{e}\n{:?}",
            e.related_errors()
                .iter()
                .map(|r| r.to_string())
                .collect::<Vec<_>>()
        ),
    }
}

#[test]
fn every_builtin_parses_and_validates() {
    assert_eq!(
        builtin_names(),
        &[
            "lantern",
            "hut",
            "garden",
            "lantern-sunny",
            "hut-chimney",
            "lantern-timelapse"
        ]
    );
    assert_eq!(builtins().len(), 6);
    for (name, about) in builtins() {
        let s = scene(name);
        assert_eq!(&s.name, name);
        assert!(!about.is_empty());
        // Moderate grids: other stages run on them.
        let n = s.domain.dims.len();
        assert!(n > 1_000_000 && n <= 40_000_000, "{name}: {n} voxels");
        assert!(s.snowfall.is_some(), "{name} has snow");
        let d = s.describe();
        let animated = s.snowfall.as_ref().unwrap().animation.is_some();
        let stages = match (s.melt.is_some(), animated) {
            (true, false) => "stages: voxelize, accumulate, melt, render",
            (false, false) => "stages: voxelize, accumulate, render",
            (false, true) => "stages: voxelize, accumulate, render, snowfall",
            (true, true) => "stages: voxelize, accumulate, melt, render, snowfall",
        };
        assert!(d.lines().any(|l| l == stages), "{d}");
        assert_eq!(d.contains("snowfall animation:"), animated, "{d}");
        println!("{d}");
    }
}

#[test]
fn resolve_finds_builtins_by_name() {
    assert_eq!(resolve("hut").unwrap().name, "hut");
    let e = resolve("lanturn").unwrap_err();
    assert!(e.message().contains("lantern, hut, garden"), "{e}");
}

#[test]
fn lantern_has_the_proportions_of_a_yukimi_doro() {
    let s = scene("lantern");
    assert_eq!(s.domain.dims.as_array(), [240, 160, 240]);
    let lantern = s.objects.iter().find(|o| o.name == "lantern").unwrap();
    let b = lantern.bounds();
    let (size, top) = (b.max - b.min, b.max.y);
    assert!((0.9..=1.1).contains(&top), "height {top}");
    // The roof is the widest part, about a metre across.
    assert!(
        (0.9..=1.15).contains(&size.x) && (0.9..=1.15).contains(&size.z),
        "{size}"
    );
    // The hexagonal roof and platform are lathes with six sides; the finial is round.
    let lathes: Vec<_> = lantern
        .parts
        .iter()
        .filter_map(|p| match &p.shape {
            Shape::Lathe(l) => Some(l),
            _ => None,
        })
        .collect();
    assert!(lathes.iter().filter(|l| l.sides == Some(6)).count() >= 3);
    assert!(
        lathes
            .iter()
            .any(|l| l.sides.is_none() && l.profile.iter().any(|p| p.y > 1.0)),
        "finial on top"
    );
    // Light box with openings: a ray through the middle of the box at window height from
    // the south passes between the posts, while the roof is solid above it.
    assert!(
        !lantern.contains(Vec3::new(0.0, 0.55, 0.0)),
        "the light box is hollow"
    );
    assert!(
        !lantern.contains(Vec3::new(0.0, 0.55, 0.13)),
        "the south window is open"
    );
    assert!(
        lantern.contains(Vec3::new(0.0, 0.55, -0.13)),
        "the north panel is closed"
    );
    assert!(lantern.contains(Vec3::new(0.0, 0.70, 0.3)), "the roof");
    assert!(
        !lantern.contains(Vec3::new(0.0, 0.2, 0.0)),
        "open between the legs"
    );
    // The rim curls up: near the corner the roof top is higher than a little inward.
    let top_at = |r: f32| {
        (0..400)
            .rev()
            .map(|j| 0.6 + j as f32 * 0.001)
            .find(|&y| lantern.contains(Vec3::new(r, y, 0.0)))
            .unwrap_or(0.0)
    };
    assert!(
        top_at(0.53) > top_at(0.44) + 0.02,
        "up-turned edge: {} vs {}",
        top_at(0.53),
        top_at(0.44)
    );
    assert!(
        matches!(s.ground, Ground::Plane { height, slope } if height == 0.0 && slope == glam::Vec2::ZERO)
    );
    let sf = s.snowfall.unwrap();
    assert!(
        sf.ground_temperature > -2.0 && sf.ground_temperature <= 0.0,
        "wet snow for caps"
    );
    // Sun from Kanazawa on a January morning: south-east, moderately low.
    let el = s.sun.direction.y.asin().to_degrees();
    assert!((15.0..35.0).contains(&el), "{el}");
    assert!(
        s.sun.direction.x > 0.0 && s.sun.direction.z > 0.0,
        "south-east: {}",
        s.sun.direction
    );
    // Camera: three-quarter view from above, looking at the lantern.
    assert!(
        s.camera.position.y > s.camera.look_at.y
            && s.camera.position.x > 0.5
            && s.camera.position.z > 0.5
    );
}

#[test]
fn hut_has_a_gabled_roof_with_eaves_chimney_door_fence_and_firs() {
    let s = scene("hut");
    let get = |n: &str| {
        s.objects
            .iter()
            .find(|o| o.name == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let walls = get("walls").bounds();
    let roof = get("roof").bounds();
    // Eaves: the roof overhangs the walls on every side.
    assert!(
        roof.min.x < walls.min.x - 0.3 && roof.max.x > walls.max.x + 0.3,
        "{roof:?} {walls:?}"
    );
    assert!(roof.min.z < walls.min.z - 0.3 && roof.max.z > walls.max.z + 0.3);
    // Gabled: the ridge is over the middle, the eaves lower.
    let roof_obj = get("roof");
    assert!(roof_obj.contains(Vec3::new(0.0, 3.6, 0.0)), "ridge");
    assert!(roof_obj.contains(Vec3::new(-1.8, 2.2, 0.0)), "west eave");
    assert!(
        !roof_obj.contains(Vec3::new(-1.8, 3.3, 0.0)),
        "nothing above the eave"
    );
    assert!(get("chimney").bounds().max.y > roof.max.y);
    assert!(get("door").bounds().max.y < walls.max.y);
    assert!(get("fence").parts.len() >= 10);
    let firs = s
        .objects
        .iter()
        .filter(|o| o.name.starts_with("fir"))
        .count();
    assert!((3..=5).contains(&firs));
    match s.ground {
        Ground::Plane { slope, .. } => {
            let deg = slope.length().atan().to_degrees();
            assert!(deg > 2.0 && deg < 10.0, "gentle slope {deg}");
        }
        _ => panic!("hut ground is a sloping plane"),
    }
    // Firs stand on the slope, not floating or buried.
    for o in s.objects.iter().filter(|o| o.name.starts_with("fir")) {
        let t = o.transform.translate;
        let g = s.ground.height_at(t.x, t.z);
        assert!((t.y - g).abs() < 0.01, "{} at {t} vs ground {g}", o.name);
    }
}

#[test]
fn garden_has_a_bench_a_wall_and_a_stump() {
    let s = scene("garden");
    let get = |n: &str| {
        s.objects
            .iter()
            .find(|o| o.name == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let bench = get("bench");
    let b = bench.bounds();
    assert!((0.8..1.0).contains(&b.max.y), "backrest top {}", b.max.y);
    // Seat at 0.45 m, open beneath.
    let c = bench.transform.translate;
    assert!(bench.contains(Vec3::new(c.x, 0.45, c.z)));
    assert!(!bench.contains(Vec3::new(c.x, 0.25, c.z)));
    let wall = get("wall").bounds();
    assert!(
        wall.max.x - wall.min.x > 2.0 && wall.max.y < 0.6,
        "a long low wall {wall:?}"
    );
    let stump = get("stump").bounds();
    assert!(stump.max.y > 0.3 && stump.max.y < 0.45);
}

#[test]
fn preview_quality_halves_resolution() {
    let s = scene("lantern");
    let n = s.domain.dims.len();
    let p = s.clone().with_quality(Quality::Preview);
    assert_eq!(p.domain.voxel, 2.0 * s.domain.voxel);
    assert_eq!(p.domain.dims.as_array(), [120, 80, 120]);
    assert_eq!(p.domain.dims.len() * 8, n);
    assert_eq!((p.camera.width, p.camera.height), (640, 480));
    let f = p.with_quality(Quality::Final);
    assert_eq!(f.domain, s.domain);
    assert_eq!((f.camera.width, f.camera.height), (1280, 960));
}

#[test]
fn the_hut_animates_its_snowfall_and_the_lantern_does_not() {
    let hut = scene("hut");
    assert_eq!(
        hut.stages(),
        [
            Stage::Voxelize,
            Stage::Accumulate,
            Stage::Render,
            Stage::Snowfall
        ]
    );
    assert!(hut.configures(Stage::Snowfall));
    let a = hut.snowfall.as_ref().unwrap().animation.clone().unwrap();
    assert_eq!((a.duration, a.fps, a.frame_count()), (4.0, 24.0, 96));
    assert_eq!((a.far, a.shutter, a.aperture), (10.0, 0.5, 0.006));
    assert_eq!(a.rate, Some(600.0), "heavy snowfall");
    assert!(!a.timelapse && a.camera.is_empty());
    assert_eq!(a.preview_width, 480);
    let d = hut.describe();
    assert!(
        d.contains(
            "snowfall animation: 96 frames (4 s at 24 fps), rate 600 flakes/s/m², \
             far 10 m, shutter 0.5, compact orientation, aperture 0.006 m focused at 11.14 m\n"
        ),
        "{d}"
    );
    // The demo scene and its melt copy stay still: their animation table is commented out.
    for name in ["lantern", "lantern-sunny", "garden", "hut-chimney"] {
        let s = scene(name);
        assert!(!s.stages().contains(&Stage::Snowfall), "{name}");
        assert!(!s.configures(Stage::Snowfall), "{name}");
        assert!(s.snowfall.unwrap().animation.is_none(), "{name}");
    }
}

#[test]
fn lantern_timelapse_grows_the_cover_over_24_frames() {
    let s = scene("lantern-timelapse");
    let lantern = scene("lantern");
    assert_eq!(s.domain, lantern.domain);
    assert_eq!(s.objects.len(), lantern.objects.len());
    assert_eq!(s.camera, lantern.camera);
    assert!(s.melt.is_none());
    assert_eq!(s.stages().last(), Some(&Stage::Snowfall));
    let sf = s.snowfall.unwrap();
    let a = sf.animation.as_ref().unwrap();
    assert!(a.timelapse);
    assert_eq!(
        (a.duration, a.fps, a.frame_count(), a.checkpoints),
        (1.0, 24.0, 24, 24)
    );
    // Apart from the animation and the warm cloud of its large flakes (ぼたん雪), the same
    // snowfall as the lantern's.
    assert_eq!(sf.cloud_temperature, -1.0);
    let mut without = sf.clone();
    without.animation = None;
    without.cloud_temperature = lantern.snowfall.as_ref().unwrap().cloud_temperature;
    assert_eq!(without, lantern.snowfall.unwrap());
    let d = scene("lantern-timelapse").describe();
    assert!(d.contains(", time-lapse of 24 covers"), "{d}");
    assert!(
        s.description.unwrap().contains("grows from bare ground"),
        "the description says what it shows"
    );
}

#[test]
fn preview_quality_leaves_the_animation_as_written() {
    let s = scene("hut");
    let p = s.clone().with_quality(Quality::Preview);
    assert_eq!(
        p.snowfall.as_ref().unwrap().animation,
        s.snowfall.as_ref().unwrap().animation
    );
    assert_eq!(
        p.snowfall.unwrap().animation.unwrap().preview_width,
        480,
        "preview_width is kept"
    );
}

/// The built-in scenes show `[snowfall.drift]` and each object's `porosity` commented out at
/// their defaults: uncommented, they give the same scene (and drifting's defaults, solid
/// objects).
#[test]
fn the_commented_drift_table_and_porosity_are_the_defaults() {
    for name in builtin_names() {
        let text = builtin(name).unwrap();
        let mut out = String::new();
        // Whether the last table header was written (not commented out), and whether the
        // lines are inside the commented drift table.
        let (mut real_table, mut in_drift) = (true, false);
        for line in text.lines() {
            let mut l = line;
            if line == "# [snowfall.drift]" {
                in_drift = true;
                real_table = true;
                l = &line[2..];
            } else if in_drift && line.starts_with("# ") && line.contains(" = ") {
                l = &line[2..];
            } else {
                in_drift = false;
                if line.starts_with('[') {
                    real_table = true;
                } else if line.starts_with("# [") {
                    real_table = false;
                } else if real_table && line.starts_with("# porosity = ") {
                    l = &line[2..];
                }
            }
            out.push_str(l);
            out.push('\n');
        }
        let plain = scene(name);
        let shown = parse(&out, &format!("builtin:{name}"), Path::new("."))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            shown.source.spans.contains("snowfall.drift.inflow"),
            "{name}: no drift table shown"
        );
        for n in 0..plain.objects.len() {
            assert!(
                shown.source.spans.contains(&format!("object.{n}.porosity")),
                "{name}: object {n} shows no porosity"
            );
        }
        assert_eq!(shown.snowfall, plain.snowfall, "{name}");
        let sf = plain.snowfall.unwrap();
        assert_eq!(sf.drift, snowscape_params::DriftParams::default(), "{name}");
        assert_eq!(sf.porosity, vec![0.0; plain.objects.len()], "{name}");
    }
}
