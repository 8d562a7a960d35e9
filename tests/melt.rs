//! The melt stage end to end: the built-in melt scenes, melting an earlier run's snow, and
//! what report.json says.

use crate::util::{run, tempdir, text};

fn report(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap()
}

/// `run lantern-sunny` melts the cap and the ground snow, writes the melted grid and its
/// state, and accounts for the energy and the mass; melting the same run's `snow.npy` again
/// with `--snow` gives the same melted grid byte for byte.
#[test]
fn a_sunny_day_melts_the_lantern_and_a_saved_cover_melts_the_same() {
    let dir = tempdir();
    let out = dir.path().join("full");
    let o = run(&[
        "run",
        "lantern-sunny",
        "--quality",
        "preview",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for f in [
        "snow.npy",
        "snow_melted.npy",
        "melt_density.npy",
        "melt_water.npy",
        "melt_temperature.npy",
        "melt_grain.npy",
        "image.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let r = report(&out);
    let m = &r["stages"]["melt"];
    let f = |k: &str| m[k].as_f64().unwrap_or_else(|| panic!("{k} in {m}"));
    assert_eq!(f("hours"), 6.0);
    assert!(f("snow_volume_after_m3") < f("snow_volume_before_m3"));
    assert!(f("meltwater_kg") > 0.0 && f("energy_absorbed_j") > 0.0);
    for term in [
        "direct_j",
        "diffuse_j",
        "reflected_j",
        "longwave_sky_j",
        "longwave_objects_j",
        "sensible_j",
        "emitted_j",
        "ground_j",
    ] {
        assert!(m["energy"][term].is_number(), "{term}");
    }
    assert!(m["energy"]["direct_j"].as_f64().unwrap() > 0.0);
    let mass = f("ice_after_kg") + f("drained_kg") + f("water_held_kg");
    assert!((f("ice_before_kg") - mass).abs() < 1e-6 * f("ice_before_kg"));

    let again = dir.path().join("again");
    let snow = out.join("snow.npy");
    let o = run(&[
        "run",
        "lantern-sunny",
        "--quality",
        "preview",
        "--stages",
        "melt",
        "--snow",
        snow.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        std::fs::read(out.join("snow_melted.npy")).unwrap(),
        std::fs::read(again.join("snow_melted.npy")).unwrap()
    );
    assert!(
        !again.join("image.png").exists(),
        "--stages melt does not render"
    );
}

/// Both built-in melt scenes are listed by `snowscape scenes`.
#[test]
fn the_melt_scenes_are_built_in() {
    let o = run(&["scenes"]);
    let s = text(&o);
    assert!(
        s.contains("lantern-sunny") && s.contains("hut-chimney"),
        "{s}"
    );
}

/// `frame_interval` makes a time-lapse: a frame at the start and one every interval, each a
/// picture of the camera's size, the last one the melted snow.
#[test]
fn a_time_lapse_has_a_frame_per_interval() {
    let dir = tempdir();
    let scene = dir.path().join("lapse.toml");
    let o = run(&["new", "lantern-sunny"]);
    let text_ = String::from_utf8(o.stdout)
        .unwrap()
        .replace("# frame_interval = 0.0 ", "frame_interval = 2.0 # ");
    assert!(text_.contains("frame_interval = 2.0"));
    std::fs::write(&scene, text_).unwrap();
    let out = dir.path().join("out");
    let o = run(&[
        "run",
        scene.to_str().unwrap(),
        "--quality",
        "preview",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let mut frames: Vec<String> = std::fs::read_dir(out.join("frames"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    frames.sort();
    assert_eq!(
        frames,
        [
            "melt_0000.png",
            "melt_0001.png",
            "melt_0002.png",
            "melt_0003.png"
        ]
    );
    let first = std::fs::read(out.join("frames/melt_0000.png")).unwrap();
    let last = std::fs::read(out.join("frames/melt_0003.png")).unwrap();
    assert_ne!(
        first, last,
        "the snow melts between the first and the last frame"
    );
}
