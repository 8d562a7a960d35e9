//! Every key of the stage tables is alive: changing it changes what the program writes.
//!
//! The keys come from the scene format itself (`snowscape_scene::schema::keys`, read off
//! the serde structs), so a key added to `[snowfall]`, `[melt]`, `[render]`, `[sun]` or
//! `[camera]` fails here until it has a changed value below and that value changes a file.
//! Each case runs the real binary on a small scene (the tiny post-and-plate scene with wind,
//! a vortex, an hour of melt and a warm post) with one key changed, and compares the files
//! with those of the unchanged scene: `snow.npy` for what accumulate reads,
//! `snow_melted.npy` (and the time-lapse frames) for what melt reads, `image.png` (and whether `image.exr` exists) for
//! what render reads, the snowfall's frames and preview for what the animation reads (its keys
//! against the scene with a short animation added), and `snow.npy` for drifting's keys
//! (`[snowfall.drift]`) against the scene in a wind strong enough to drift the snow. A key
//! reserved for a stage not built yet must change nothing.

use crate::util::{run, tempdir, text};
use snowscape_core::Stage;
use snowscape_scene::schema::{self, Reader};
use std::collections::BTreeMap;
use std::path::Path;

/// The scene's tables in order, each as `(key, value)` lines.
fn base() -> Vec<(&'static str, Vec<(&'static str, &'static str)>)> {
    vec![
        ("", vec![("name", "\"keys\""), ("seed", "5")]),
        (
            "domain",
            vec![
                ("origin", "[-0.4, 0.0, -0.4]"),
                ("size", "[0.8, 0.6, 0.8]"),
                ("voxel", "0.02"),
            ],
        ),
        ("ground", vec![("height", "0.04"), ("material", "\"soil\"")]),
        // The post's material: its sides stay bare of snow, in view.
        ("materials.rock", vec![("albedo", "[0.3, 0.3, 0.3]")]),
        (
            "[object]",
            vec![
                ("name", "\"post\""),
                (
                    "cylinder",
                    "{ base = [0.0, 0.0, 0.0], height = 0.3, radius = 0.05 }",
                ),
                ("material", "\"rock\""),
            ],
        ),
        (
            "[object]",
            vec![
                ("name", "\"plate\""),
                (
                    "box",
                    "{ center = [0.0, 0.31, 0.0], size = [0.3, 0.02, 0.3] }",
                ),
                ("material", "\"wood\""),
            ],
        ),
        (
            "snowfall",
            vec![
                ("cloud_temperature", "-3.0"),
                ("ground_temperature", "-0.5"),
                ("depth", "0.08"),
                ("wind", "[0.5, 0.0, 0.0]"),
            ],
        ),
        (
            "[snowfall.vortex]",
            vec![
                ("center", "[0.0, 0.4, 0.0]"),
                ("axis", "[0.0, 0.0, 1.0]"),
                ("strength", "0.3"),
                ("radius", "0.15"),
            ],
        ),
        ("melt", vec![("hours", "1.0")]),
        (
            "[melt.heat]",
            vec![("object", "\"post\""), ("temperature", "40.0")],
        ),
        ("sun", vec![("azimuth", "160"), ("elevation", "35")]),
        (
            "camera",
            vec![
                ("position", "[0.9, 0.7, 1.1]"),
                ("look_at", "[0.0, 0.2, 0.0]"),
                ("width", "96"),
                ("height", "64"),
            ],
        ),
        ("render", vec![]),
    ]
}

/// For each key, the value that replaces (or adds to) the base scene's.
fn changed() -> BTreeMap<&'static str, &'static str> {
    BTreeMap::from([
        ("snowfall.cloud_temperature", "-12.0"),
        ("snowfall.ground_temperature", "-6.0"),
        ("snowfall.depth", "0.05"),
        // Fills turbulence and roughness, which the base leaves at their defaults.
        ("snowfall.preset", "\"windy\""),
        ("snowfall.wind", "[0.2, 0.0, 0.3]"),
        ("snowfall.roughness", "0.05"),
        ("snowfall.turbulence", "0.4"),
        ("snowfall.shedding", "0.0"),
        ("snowfall.vortex_lifetime", "0.5"),
        ("snowfall.flutter", "2.0"),
        ("snowfall.parcels_per_voxel", "6"),
        ("snowfall.vortex.center", "[0.2, 0.3, 0.0]"),
        ("snowfall.vortex.axis", "[1.0, 0.0, 0.0]"),
        ("snowfall.vortex.strength", "-0.5"),
        ("snowfall.vortex.radius", "0.3"),
        ("snowfall.vortex.span", "0.2"),
        ("sun.azimuth", "250"),
        ("sun.elevation", "60"),
        // Place and time replace the angles (the case removes them).
        ("sun.latitude", "39.7"),
        ("sun.longitude", "141.1"),
        ("sun.time", "\"2026-02-01T10:00+09:00\""),
        ("sun.irradiance", "500.0"),
        ("camera.position", "[1.0, 0.5, 1.0]"),
        ("camera.look_at", "[0.1, 0.2, 0.0]"),
        ("camera.up", "[0.2, 1.0, 0.0]"),
        ("camera.fov", "50"),
        ("camera.width", "80"),
        ("camera.height", "60"),
        ("render.mode", "\"polygon\""),
        ("render.blur_passes", "1"),
        ("render.threshold", "0.4"),
        ("render.i_0", "0.7"),
        ("render.i_a", "0.5"),
        ("render.k_d", "0.5"),
        ("render.gamma", "120.0"),
        ("render.step", "0.005"),
        ("render.max_depth", "0.01"),
        ("render.tile_size", "0.2"),
        ("render.noise_size", "32"),
        ("render.beta", "1.0"),
        ("render.snow_type", "\"granular\""),
        // The finest grains: many glints even at 96×64.
        ("render.grain_size", "0.00005"),
        ("render.scatter_k_s", "0.3"),
        ("render.scatter_n", "5.0"),
        ("render.samples", "1"),
        ("render.exposure", "1.5"),
        ("render.exr", "true"),
        ("render.filter", "false"),
        ("render.visibility", "200.0"),
        ("render.translucency", "0.8"),
        // The preset fills the roughness the base leaves out.
        ("materials.*.preset", "\"metal\""),
        ("materials.*.albedo", "[0.6, 0.2, 0.1]"),
        ("materials.*.roughness", "0.1"),
        ("materials.*.emissivity", "0.5"),
        ("melt.hours", "2.0"),
        ("melt.step", "300.0"),
        ("melt.frame_interval", "0.5"),
        ("melt.air_temperature", "6.0"),
        ("melt.cloudiness", "0.8"),
        ("melt.humidity", "0.2"),
        ("melt.wind", "6.0"),
        ("melt.snow_temperature", "-4.0"),
        ("melt.snow_age", "5.0"),
        ("melt.ground_flux", "20.0"),
        ("melt.sky_samples", "16"),
        ("melt.heat.object", "\"plate\""),
        ("melt.heat.temperature", "200.0"),
        // The animation's keys, against the animated base (`animated`).
        ("snowfall.animation.duration", "0.625"),
        ("snowfall.animation.fps", "12.0"),
        ("snowfall.animation.rate", "6000.0"),
        ("snowfall.animation.count", "3000"),
        ("snowfall.animation.far", "1.2"),
        ("snowfall.animation.shutter", "0.0"),
        ("snowfall.animation.aperture", "0.05"),
        ("snowfall.animation.focus", "0.3"),
        ("snowfall.animation.size_spread", "0.9"),
        ("snowfall.animation.orientation", "\"full\""),
        ("snowfall.animation.timelapse", "false"),
        ("snowfall.animation.checkpoints", "3"),
        ("snowfall.animation.preview_width", "120"),
        ("snowfall.animation.camera.time", "0.1"),
        ("snowfall.animation.camera.position", "[0.8, 0.8, 1.2]"),
        ("snowfall.animation.camera.look_at", "[0.1, 0.3, 0.0]"),
        // Drifting's keys, against the drifting base (`drifting`).
        ("snowfall.drift.enabled", "false"),
        ("snowfall.drift.during", "2.0"),
        ("snowfall.drift.after", "1.0"),
        ("snowfall.drift.threshold", "0.3"),
        ("snowfall.drift.boundary", "\"tiled\""),
        ("snowfall.drift.inflow", "0.2"),
    ])
}

/// The base scene with a snowfall animation: three frames of a time-lapse of two covers, dense
/// large ぼたん雪 flakes from a warm cloud (some near enough to be ray-marched, in focus 0.45 m
/// from the lens), a camera path of two keys.
fn animated() -> Vec<(&'static str, Vec<(&'static str, &'static str)>)> {
    let mut t = base();
    let snowfall = t.iter_mut().find(|(n, _)| *n == "snowfall").unwrap();
    snowfall.1.retain(|(k, _)| *k != "cloud_temperature");
    snowfall.1.push(("cloud_temperature", "-0.5"));
    let at = t.iter().position(|(n, _)| *n == "melt").unwrap();
    t.insert(
        at,
        (
            "snowfall.animation",
            vec![
                ("duration", "0.375"),
                ("fps", "8.0"),
                ("rate", "3000.0"),
                ("far", "2.0"),
                ("aperture", "0.01"),
                ("focus", "0.45"),
                ("timelapse", "true"),
                ("checkpoints", "2"),
                ("preview_width", "64"),
            ],
        ),
    );
    for (time, position) in [("0.25", "[0.7, 0.6, 1.2]"), ("0.0", "[0.9, 0.7, 1.1]")] {
        t.insert(
            at + 1,
            (
                "[snowfall.animation.camera]",
                vec![
                    ("time", time),
                    ("position", position),
                    ("look_at", "[0.0, 0.2, 0.0]"),
                ],
            ),
        );
    }
    t
}

/// The base scene in a wind strong enough to drift the snow (8 m/s, friction velocity well
/// above a threshold of 0.1 m/s), drifting for an hour, open along the wind so that `inflow`
/// counts.
fn drifting() -> Vec<(&'static str, Vec<(&'static str, &'static str)>)> {
    let mut t = base();
    let snowfall = t.iter_mut().find(|(n, _)| *n == "snowfall").unwrap();
    snowfall.1.retain(|(k, _)| *k != "wind");
    snowfall.1.push(("wind", "[8.0, 0.0, 0.0]"));
    let at = t.iter().position(|(n, _)| *n == "melt").unwrap();
    t.insert(
        at,
        (
            "snowfall.drift",
            vec![
                ("during", "1.0"),
                ("threshold", "0.1"),
                ("boundary", "\"open\""),
            ],
        ),
    );
    t
}

/// Which base scene a key is tested against.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Base {
    Plain,
    /// For the snowfall animation's keys.
    Animated,
    /// For drifting's keys.
    Drifting,
}

/// The base that `key` is tested against.
fn base_for(key: &str) -> Base {
    if key.starts_with("snowfall.animation.") {
        Base::Animated
    } else if key.starts_with("snowfall.drift.") {
        Base::Drifting
    } else {
        Base::Plain
    }
}

/// The scene text (the animated one for the animation's keys, the drifting one for
/// drifting's) with `key` set to `value` (a key of the form `table.key`).
fn scene_text(change: Option<(&str, &str)>, base_scene: Base) -> String {
    let mut tables = match base_scene {
        Base::Plain => base(),
        Base::Animated => animated(),
        Base::Drifting => drifting(),
    };
    if let Some((key, value)) = change {
        let (table, k) = key.rsplit_once('.').unwrap_or(("", key));
        let table = match table {
            "materials.*" => "materials.rock".to_string(),
            "snowfall.vortex" => "[snowfall.vortex]".to_string(),
            "melt.heat" => "[melt.heat]".to_string(),
            // The first key of the path.
            "snowfall.animation.camera" => "[snowfall.animation.camera]".to_string(),
            t => t.to_string(),
        };
        let entry = tables
            .iter_mut()
            .find(|(t, _)| *t == table)
            .unwrap_or_else(|| panic!("no table {table} in the base scene"));
        if table == "sun" && ["latitude", "longitude", "time"].contains(&k) {
            // The place-and-time form, each key changed from the others' base.
            entry.1 = vec![
                ("latitude", "35.0"),
                ("longitude", "139.0"),
                ("time", "\"2026-02-01T12:00+09:00\""),
            ];
        }
        entry
            .1
            .retain(|(kk, _)| *kk != k && !(k == "count" && *kk == "rate"));
        let k: &'static str = Box::leak(k.to_string().into_boxed_str());
        let v: &'static str = Box::leak(value.to_string().into_boxed_str());
        entry.1.push((k, v));
    }
    let mut s = String::new();
    for (table, lines) in tables {
        if !table.is_empty() {
            s.push_str(&format!("\n[{table}]\n"));
        }
        for (k, v) in lines {
            s.push_str(&format!("{k} = {v}\n"));
        }
    }
    s
}

/// What a run wrote that a key could change.
#[derive(PartialEq, Eq)]
struct Written {
    snow: Vec<u8>,
    melted: Vec<u8>,
    frames: usize,
    image: Vec<u8>,
    exr: bool,
    /// The snowfall's frames and preview, in name order.
    snowfall: Vec<Vec<u8>>,
}

fn run_scene(dir: &Path, tag: &str, text_: &str) -> Written {
    let scene = dir.join(format!("{tag}.toml"));
    std::fs::write(&scene, text_).unwrap();
    let out = dir.join(tag);
    let o = run(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{tag}: {}\n{text_}", text(&o));
    Written {
        snow: std::fs::read(out.join("snow.npy")).unwrap(),
        melted: std::fs::read(out.join("snow_melted.npy")).unwrap(),
        frames: std::fs::read_dir(out.join("frames")).map_or(0, |d| d.count()),
        image: std::fs::read(out.join("image.png")).unwrap(),
        exr: out.join("image.exr").exists(),
        snowfall: {
            let mut names: Vec<_> = std::fs::read_dir(out.join("frames"))
                .map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).collect())
                .unwrap_or_default();
            names.push(out.join("snowfall_preview.png"));
            names.retain(|p| {
                p.exists()
                    && p.file_name()
                        .unwrap()
                        .to_string_lossy()
                        .starts_with("snowfall")
            });
            names.sort();
            names.iter().map(|p| std::fs::read(p).unwrap()).collect()
        },
    }
}

#[test]
fn every_stage_key_changes_the_output() {
    let keys: Vec<String> = schema::keys()
        .into_iter()
        .filter(|k| {
            [
                "snowfall.",
                "melt.",
                "render.",
                "sun.",
                "camera.",
                "materials.*.",
            ]
            .iter()
            .any(|p| k.starts_with(p))
                && k != "snowfall.vortex"
                && k != "snowfall.animation"
                && k != "snowfall.animation.camera"
                && k != "snowfall.drift"
                && k != "melt.heat"
        })
        .collect();
    let changed = changed();
    let untested: Vec<&String> = keys
        .iter()
        .filter(|k| !changed.contains_key(k.as_str()))
        .collect();
    assert!(
        untested.is_empty(),
        "keys without a changed value here: {untested:?}"
    );

    let dir = tempdir();
    let plain = run_scene(dir.path(), "base", &scene_text(None, Base::Plain));
    let animated = run_scene(dir.path(), "animated", &scene_text(None, Base::Animated));
    let drifting = run_scene(dir.path(), "drifting", &scene_text(None, Base::Drifting));
    assert!(animated.snowfall.len() == 4, "three frames and the preview");
    assert!(plain.snowfall.is_empty());
    let mut dead = Vec::new();
    for (n, key) in keys.iter().enumerate() {
        let value = changed[key.as_str()];
        let which = base_for(key);
        let base = match which {
            Base::Plain => &plain,
            Base::Animated => &animated,
            Base::Drifting => &drifting,
        };
        let got = run_scene(
            dir.path(),
            &format!("k{n}"),
            &scene_text(Some((key, value)), which),
        );
        let reads = match schema::reader(key) {
            Some(Reader::Stages(s)) => s,
            Some(Reader::Reserved(stage)) => {
                assert_eq!(stage, Stage::Melt, "{key}");
                assert!(
                    got == *base,
                    "{key} is reserved for {stage} but changed the output"
                );
                continue;
            }
            other => panic!("{key}: unexpected reader {other:?}"),
        };
        let changed_snow = got.snow != base.snow;
        let changed_melt = got.melted != base.melted || got.frames != base.frames;
        let changed_render = got.image != base.image || got.exr != base.exr;
        let changed_snowfall = got.snowfall != base.snowfall;
        let alive = (reads.contains(&Stage::Accumulate) && changed_snow)
            || (reads.contains(&Stage::Melt) && changed_melt)
            || (reads.contains(&Stage::Render) && changed_render)
            || (reads.contains(&Stage::Snowfall) && changed_snowfall);
        if !alive {
            dead.push(format!("{key} = {value}"));
        }
    }
    assert!(dead.is_empty(), "keys that changed nothing: {dead:?}");
}
