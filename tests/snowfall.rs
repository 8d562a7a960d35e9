//! The snowfall animation through the real binary: frames as independent jobs (frame N the
//! same file alone, in a range and in the whole sequence, on one thread or two), the stage
//! alone over bare ground or a given cover, the cached backdrop, and clear refusals.

use crate::util::{run, tempdir, text};
use std::path::Path;

/// A small scene: a post and plate on level ground, dense large flakes from a warm cloud,
/// four frames at 8 fps, 96 × 64 pixels.
const SCENE: &str = r#"
name = "flakes"
seed = 3
[domain]
origin = [-0.4, 0.0, -0.4]
size = [0.8, 0.6, 0.8]
voxel = 0.02
[ground]
height = 0.04
[[object]]
name = "post"
cylinder = { base = [0.0, 0.0, 0.0], height = 0.3, radius = 0.05 }
[[object]]
name = "plate"
box = { center = [0.0, 0.31, 0.0], size = [0.3, 0.02, 0.3] }
[snowfall]
cloud_temperature = -0.5
depth = 0.06
preset = "breeze"
[snowfall.animation]
duration = 0.5
fps = 8.0
rate = 2000.0
far = 3.0
preview_width = 64
[camera]
position = [0.9, 0.5, 1.1]
look_at = [0.0, 0.2, 0.0]
width = 96
height = 64
"#;

fn write_scene(dir: &Path, text_: &str) -> String {
    let p = dir.join("flakes.toml");
    std::fs::write(&p, text_).unwrap();
    p.to_str().unwrap().to_string()
}

fn frame(out: &Path, n: u32) -> Vec<u8> {
    std::fs::read(out.join("frames").join(format!("snowfall_{n:04}.png")))
        .unwrap_or_else(|e| panic!("frame {n} in {}: {e}", out.display()))
}

#[test]
fn a_frame_is_the_same_file_alone_in_a_range_and_on_any_thread_count() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), SCENE);
    let whole = dir.path().join("whole");
    let o = run(&[
        "run",
        &scene,
        "--out",
        whole.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("frames 0..3 of 4"), "{}", text(&o));
    for name in [
        "snowfall_preview.png",
        "snowfall_background.exr",
        "snowfall_depth.npy",
        "snow.npy",
        "image.png",
    ] {
        assert!(whole.join(name).exists(), "{name} missing");
    }
    // The depth is (height, width) float32, finite where the ground is in view.
    let depth = std::fs::read(whole.join("snowfall_depth.npy")).unwrap();
    let header = String::from_utf8_lossy(&depth[..128]);
    assert!(
        header.contains("'shape': (64, 96)") && header.contains("<f4"),
        "{header}"
    );
    // Frame 2 alone on one thread, and within 1..3 on two.
    let alone = dir.path().join("alone");
    let o = run(&[
        "run",
        &scene,
        "--out",
        alone.to_str().unwrap(),
        "--frames",
        "2..2",
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let ranged = dir.path().join("ranged");
    let o = run(&[
        "run",
        &scene,
        "--out",
        ranged.to_str().unwrap(),
        "--frames",
        "1..3",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        frame(&whole, 2) == frame(&alone, 2),
        "frame 2 alone differs"
    );
    assert!(
        frame(&whole, 2) == frame(&ranged, 2),
        "frame 2 of 1..3 differs"
    );
    assert!(
        frame(&whole, 3) == frame(&ranged, 3),
        "frame 3 of 1..3 differs"
    );
    assert!(!alone.join("frames").join("snowfall_0001.png").exists());
    // A part of the animation makes no preview.
    assert!(!alone.join("snowfall_preview.png").exists());
    // Frames differ from one another: the flakes move.
    assert!(frame(&whole, 1) != frame(&whole, 2));
}

#[test]
fn the_stage_alone_draws_over_bare_ground_or_a_given_cover() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), SCENE);
    let bare = dir.path().join("bare");
    let o = run(&[
        "run",
        &scene,
        "--stages",
        "snowfall",
        "--out",
        bare.to_str().unwrap(),
        "--frames",
        "0..0",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("bare ground"), "{}", text(&o));
    assert!(!bare.join("snow.npy").exists());
    // With the cover of a full run.
    let full = dir.path().join("full");
    let o = run(&[
        "run",
        &scene,
        "--out",
        full.to_str().unwrap(),
        "--frames",
        "0..0",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let covered = dir.path().join("covered");
    let snow = full.join("snow.npy");
    let o = run(&[
        "run",
        &scene,
        "--stages",
        "snowfall",
        "--snow",
        snow.to_str().unwrap(),
        "--out",
        covered.to_str().unwrap(),
        "--frames",
        "0..0",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!text(&o).contains("bare ground"), "{}", text(&o));
    assert!(
        frame(&covered, 0) == frame(&full, 0),
        "the given cover draws as the run's own"
    );
    assert!(frame(&bare, 0) != frame(&full, 0));
}

#[test]
fn bad_frame_ranges_and_a_time_lapse_without_its_snowfall_are_refused() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), SCENE);
    let out = dir.path().join("o");
    for (frames, says) in [
        ("3..1", "comes before"),
        ("0..9", "the animation has 4 frames, 0..3"),
        ("a..b", "expected A..B"),
    ] {
        let o = run(&[
            "run",
            &scene,
            "--out",
            out.to_str().unwrap(),
            "--frames",
            frames,
        ]);
        assert_eq!(o.status.code(), Some(2), "{frames}: {}", text(&o));
        assert!(text(&o).contains(says), "{frames}: {}", text(&o));
        // Refused before any stage ran.
        assert!(
            !out.join("snow.npy").exists(),
            "{frames}: a stage ran first"
        );
    }
    let o = run(&[
        "run",
        &scene,
        "--stages",
        "render",
        "--frames",
        "0..1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("belong to the snowfall stage"),
        "{}",
        text(&o)
    );
    // A camera path whose keys are fine but whose way between them looks at the eye.
    let turn = SCENE.replace(
        "preview_width = 64",
        "preview_width = 64\n[[snowfall.animation.camera]]\ntime = 0.0\nposition = [0.9, 0.5, 1.1]\nlook_at = [1.9, 0.5, 1.1]\n[[snowfall.animation.camera]]\ntime = 0.25\nposition = [0.9, 0.5, 1.1]\nlook_at = [-0.1, 0.5, 1.1]",
    );
    let turn_scene = write_scene(dir.path(), &turn);
    let o = run(&["check", &turn_scene]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("snowfall.animation.camera.1: on the way"),
        "{}",
        text(&o)
    );
    // A time-lapse needs two stages of the cover, and two frames.
    for (edit, says) in [
        ("timelapse = true\ncheckpoints = 1", "checkpoints"),
        (
            "timelapse = true\nfps = 2.0",
            "a time-lapse of at least 2 frames",
        ),
    ] {
        let t = SCENE
            .replace("duration = 0.5\nfps = 8.0\n", "duration = 0.5\n")
            .replace("preview_width = 64", &format!("preview_width = 64\n{edit}"));
        let t = if edit.contains("fps") {
            t.replace("duration = 0.5\n", "duration = 0.25\n")
        } else {
            t.replace("duration = 0.5\n", "duration = 0.5\nfps = 8.0\n")
        };
        let sc = write_scene(dir.path(), &t);
        let o = run(&["check", &sc]);
        assert_eq!(o.status.code(), Some(2), "{edit}: {}", text(&o));
        assert!(text(&o).contains(says), "{edit}: {}", text(&o));
    }
    let lapse = SCENE.replace("preview_width = 64", "preview_width = 64\ntimelapse = true");
    let scene = write_scene(dir.path(), &lapse);
    let o = run(&[
        "run",
        &scene,
        "--stages",
        "snowfall",
        "--snow",
        "snow.npy",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("timelapse grows the cover"),
        "{}",
        text(&o)
    );
}

#[test]
fn a_time_lapse_grows_the_cover_under_the_falling_snow() {
    let dir = tempdir();
    let lapse = SCENE.replace("preview_width = 64", "preview_width = 0\ntimelapse = true");
    let scene = write_scene(dir.path(), &lapse);
    let out = dir.path().join("lapse");
    let o = run(&["run", &scene, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("4 backdrops"), "{}", text(&o));
    // Mean brightness of the lower half (the ground) rises as the snow covers it.
    let mean = |n: u32| {
        let (w, h, rgb) = snowscape_io::image::read_png_rgb8(
            &out.join("frames").join(format!("snowfall_{n:04}.png")),
        )
        .unwrap();
        let lower = &rgb[(w * h / 2 * 3) as usize..];
        lower.iter().map(|&v| v as f64).sum::<f64>() / lower.len() as f64
    };
    let (first, last) = (mean(0), mean(3));
    assert!(last > first + 20.0, "ground {first:.1} → {last:.1}");
    assert!(
        !out.join("snowfall_preview.png").exists(),
        "preview_width = 0 makes none"
    );
}

#[test]
fn video_without_ffmpeg_says_so_and_keeps_the_frames() {
    let dir = tempdir();
    let scene = write_scene(dir.path(), SCENE);
    let out = dir.path().join("v");
    let o = crate::util::snowscape()
        .args(["run", &scene, "--out", out.to_str().unwrap(), "--video"])
        .env("PATH", dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("ffmpeg is not on the PATH"),
        "{}",
        text(&o)
    );
    assert!(!out.join("snowfall.mp4").exists());
    assert!(out.join("frames").join("snowfall_0003.png").exists());
}
