//! Warnings through the real binary: a mesh in centimetres, an object outside the domain or
//! cut by it, one too small to show, one filling the domain, a camera that misses it, snow
//! that fell through; `--strict`; `report.json`'s `warnings`; and none for the built-ins.

use crate::util::{fixture, run, tempdir, text};
use std::fs;
use std::path::Path;

/// A scene with the Blender glTF fixture as its one object, `extra` lines added to it.
fn blender_scene(dir: &Path, extra: &str) -> String {
    let mesh = fixture("blender/blender_shapes.glb");
    let text = format!(
        "name = \"blender\"\n[domain]\norigin = [-1.2, 0.0, -1.0]\nsize = [2.4, 1.0, 2.0]\nvoxel = 0.04\n\
         [ground]\nheight = 0.0\n[[object]]\nname = \"shapes\"\nmesh = \"{}\"\n{extra}\n\
         [snowfall]\ndepth = 0.08\n[camera]\nposition = [2.0, 1.4, 2.6]\nlook_at = [0.0, 0.3, 0.0]\n\
         width = 64\nheight = 48\n",
        mesh.display()
    );
    let p = dir.join("scene.toml");
    fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

/// `check` on the scene: (exit status, stderr).
fn check(scene: &str, strict: bool) -> (Option<i32>, String) {
    let mut args = vec!["check", scene];
    if strict {
        args.push("--strict");
    }
    let o = run(&args);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_mesh_in_centimetres_is_named_with_the_scale_to_write() {
    let dir = tempdir();
    let scene = blender_scene(dir.path(), "scale = [100, 100, 100]");
    let (code, err) = check(&scene, false);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("warning[object-too-large] object.0")
            && err.contains("216.000 × 70.000 × 151.000 m")
            && err.contains("scale = [0.01, 0.01, 0.01]"),
        "{err}"
    );
    assert!(err.contains("warning[object-fills-domain]"), "{err}");
    let (code, err) = check(&scene, true);
    assert_eq!(code, Some(2), "{err}");
    // `run --strict` stops before any work: no output folder.
    let out = dir.path().join("out");
    let o = run(&["run", &scene, "--strict", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(!out.exists(), "run --strict wrote {}", out.display());
}

#[test]
fn objects_outside_the_domain_cut_by_it_or_too_small_are_named() {
    let dir = tempdir();
    for (extra, code, said) in [
        (
            "translate = [10, 0, 0]",
            "object-outside-domain",
            "left out",
        ),
        ("translate = [0.6, 0, 0]", "object-cut-by-domain", "26 %"),
        (
            "scale = [0.01, 0.01, 0.01]",
            "object-too-small",
            "will not show",
        ),
    ] {
        let (status, err) = check(&blender_scene(dir.path(), extra), false);
        assert_eq!(status, Some(0), "{extra}: {err}");
        assert!(
            err.contains(&format!("warning[{code}] object.0")) && err.contains(said),
            "{extra}: {err}"
        );
        assert_eq!(check(&blender_scene(dir.path(), extra), true).0, Some(2));
    }
    // The unchanged scene: no warning.
    let (status, err) = check(&blender_scene(dir.path(), ""), true);
    assert_eq!(status, Some(0), "{err}");
    assert!(!err.contains("warning"), "{err}");
}

#[test]
fn check_lists_every_object_with_its_bounds_and_voxels() {
    let dir = tempdir();
    let o = run(&["check", &blender_scene(dir.path(), "")]);
    assert!(o.status.success(), "{}", text(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    let line = said
        .lines()
        .find(|l| l.contains("bounds"))
        .unwrap_or_else(|| panic!("{said}"));
    // The fixture spans x −1.0..1.16 m, 0.7 m tall (README of the fixtures).
    assert!(line.contains("m (") && line.contains("voxels"), "{line}");
    assert!(line.contains("-1.000") && line.contains("1.160"), "{line}");
}

#[test]
fn a_box_filling_the_domain_and_a_camera_looking_away_are_named() {
    let dir = tempdir();
    let p = dir.path().join("full.toml");
    fs::write(
        &p,
        "[domain]\norigin = [-0.5, 0.0, -0.5]\nsize = [1.0, 0.5, 1.0]\nvoxel = 0.05\n\
         [[object]]\nname = \"slab\"\nbox = { center = [0.0, 0.2, 0.0], size = [1.0, 0.4, 1.0] }\n\
         [camera]\nposition = [0.0, 0.5, 3.0]\nlook_at = [0.0, 0.5, 6.0]\nwidth = 32\nheight = 24\n",
    )
    .unwrap();
    let (status, err) = check(p.to_str().unwrap(), false);
    assert_eq!(status, Some(0), "{err}");
    assert!(
        err.contains("warning[object-fills-domain] object.0"),
        "{err}"
    );
    assert!(
        err.contains("warning[camera-misses-domain] camera"),
        "{err}"
    );
}

#[test]
fn snow_that_falls_through_is_a_warning_in_the_report_not_an_error() {
    let dir = tempdir();
    let text_ = fs::read_to_string(fixture("tiny.toml"))
        .unwrap()
        .replace("height = 0.04\nmaterial = \"soil\"", "none = true");
    let p = dir.path().join("bare.toml");
    fs::write(&p, text_).unwrap();
    let out = dir.path().join("out");
    // After-run warnings stay warnings under --strict.
    let o = run(&[
        "run",
        p.to_str().unwrap(),
        "--strict",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("warning[parcels-escaped] ground"),
        "{}",
        text(&o)
    );
    let r: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let w = &r["warnings"][0];
    assert_eq!(w["code"], "parcels-escaped", "{r}");
    assert_eq!(w["key"], "ground");
    assert!(w["message"].as_str().unwrap().contains("through the floor"));
}

#[test]
fn no_builtin_scene_warns() {
    for name in ["lantern", "hut", "garden"] {
        let (status, err) = check(name, true);
        assert_eq!(status, Some(0), "{name}: {err}");
        assert!(!err.contains("warning"), "{name}: {err}");
    }
}
