//! The ground is the ground wherever the domain's floor is: meshes exported by Blender
//! (`tests/fixtures/blender/`, from `../shared/fixtures/blender`) on a plane at the domain's
//! floor, and the same scene with no `domain.origin` at all, get the depth of snow they ask
//! for on open ground, lose no parcel, and warn of nothing; calm air loses nothing.

use crate::util::{fixture, run, tempdir, text};
use std::fs;
use std::path::Path;

const DEPTH: f64 = 0.1;

/// Runs the Blender fixture `mesh` with `origin` (a `[domain]` line, or empty), returning
/// the report and the solid grid's bytes.
fn run_blender(dir: &Path, tag: &str, mesh: &str, origin: &str) -> (serde_json::Value, Vec<u8>) {
    let scene = format!(
        "name = \"{tag}\"\n[domain]\n{origin}\nsize = [2.4, 1.0, 2.0]\nvoxel = 0.04\n\
         [ground]\nheight = 0.0\n[[object]]\nname = \"shapes\"\nmesh = \"{}\"\n\
         [snowfall]\ndepth = {DEPTH}\n[camera]\nposition = [2.0, 1.4, 2.6]\nlook_at = [0.0, 0.3, 0.0]\n\
         width = 48\nheight = 32\n",
        fixture(&format!("blender/{mesh}")).display()
    );
    let p = dir.join(format!("{tag}.toml"));
    fs::write(&p, scene).unwrap();
    let out = dir.join(tag);
    let o = run(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("warning"), "{tag}: {err}");
    let report =
        serde_json::from_str(&fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    (report, fs::read(out.join("solid.npy")).unwrap())
}

fn assert_full_depth(tag: &str, r: &serde_json::Value) {
    let a = &r["stages"]["accumulate"];
    assert_eq!(a["parcels_escaped"], 0, "{tag}: {a}");
    let depth = a["mean_depth_open_m"].as_f64().unwrap();
    assert!(
        (depth / DEPTH - 1.0).abs() < 0.05,
        "{tag}: open depth {depth} m of {DEPTH}"
    );
    assert!(a["open_columns"].as_u64().unwrap() > 1000, "{tag}: {a}");
    assert_eq!(r["warnings"].as_array().map(Vec::len), Some(0), "{tag}");
}

#[test]
fn snow_lies_on_a_ground_at_the_domain_floor_and_with_the_default_origin() {
    let dir = tempdir();
    // The floor exactly at the ground (y = 0): no voxel centre lies below the ground.
    let (floor, _) = run_blender(
        dir.path(),
        "floor",
        "blender_shapes.glb",
        "origin = [-1.2, 0.0, -1.0]",
    );
    assert_full_depth("floor", &floor);
    // No origin: centred, the floor two voxels under the ground.
    let (default, solid_glb) = run_blender(dir.path(), "default", "blender_shapes.glb", "");
    assert_full_depth("default", &default);
    let floor_y = default["grid"]["origin"][1].as_f64().unwrap();
    assert!((floor_y + 0.08).abs() < 1e-6, "floor at {floor_y}");
    // The OBJ export of the same objects voxelizes identically.
    let (obj, solid_obj) = run_blender(dir.path(), "obj", "blender_shapes.obj", "");
    assert_full_depth("obj", &obj);
    assert!(
        solid_glb == solid_obj,
        "glTF and OBJ exports voxelize differently"
    );
}

#[test]
fn nothing_escapes_in_calm_air() {
    let dir = tempdir();
    let out = dir.path().join("out");
    let o = run(&[
        "run",
        fixture("tiny.toml").to_str().unwrap(),
        "--stages",
        "accumulate",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let r: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(r["stages"]["accumulate"]["parcels_escaped"], 0, "{r}");
}
