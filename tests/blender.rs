//! Blender imports `scene.glb` and `snow.vdb`: the real binary runs the tiny fixture scene, then Blender (bpy,
//! the `bpy==5.0.1` wheel in the venv that `scripts/blender/setup.sh` makes) imports the file
//! with its own glTF importer (`scripts/blender/check_import.py`). Every mesh comes in as an
//! object named as in the scene (`snow`, each `[[object]]` by its name, `ground`), with its
//! material's colour, at scale 1 (metres), in Blender's +z-up axes: Blender (x, y, z) = ours
//! (x, −z, y). The snow's box is compared with `snow_surface.ply` from the same run, the
//! others' with the meshes stored in the file and, for the plate (a box, tessellated
//! exactly), with the scene file's numbers. Then Blender's OpenVDB importer loads the run's
//! `snow.vdb` (`scripts/blender/check_volume.py`): one FLOAT grid `density`, no load error,
//! and a box that holds every voxel with snow and exceeds it by at most one 8-voxel leaf.
//!
//! Without the venv or bpy the test prints `SKIPPED blender import: ...` (how to install) and
//! passes; it skips for no other reason. The venv is `$SNOWSCAPE_BPY_VENV` (relative to the
//! repository root) or `target/bpy-venv`, as in setup.sh.

use crate::util::{fixture, run, tempdir, text};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Tolerance of the box comparisons, metres.
const TOL: f64 = 1e-4;

/// An axis-aligned box, min and max corners.
type Bounds = ([f64; 3], [f64; 3]);

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The venv's python when it imports bpy; otherwise why not.
fn bpy_python() -> Result<PathBuf, String> {
    let venv = std::env::var_os("SNOWSCAPE_BPY_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/bpy-venv"));
    let venv = repo().join(venv); // an absolute path stays as it is
    let python = venv.join("bin").join("python");
    if !python.is_file() {
        return Err(format!("no Python venv at {}", venv.display()));
    }
    let o = Command::new(&python)
        .args(["-c", "import bpy; print(bpy.app.version_string)"])
        .output()
        .map_err(|e| format!("{} does not run: {e}", python.display()))?;
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        return Err(format!(
            "{} cannot import bpy ({})",
            python.display(),
            err.lines().last().unwrap_or("no message")
        ));
    }
    Ok(python)
}

/// Bounds of a list of points.
fn bounds(points: impl IntoIterator<Item = [f64; 3]>) -> Bounds {
    let mut b = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in points {
        for (i, v) in p.into_iter().enumerate() {
            b.0[i] = b.0[i].min(v);
            b.1[i] = b.1[i].max(v);
        }
    }
    b
}

/// Our +y-up box as Blender's glTF importer places it: Blender (x, y, z) = ours (x, −z, y).
fn to_blender((lo, hi): Bounds) -> Bounds {
    ([lo[0], -hi[2], lo[1]], [hi[0], -lo[2], hi[1]])
}

fn close(a: Bounds, b: Bounds) -> bool {
    (0..3).all(|i| (a.0[i] - b.0[i]).abs() <= TOL && (a.1[i] - b.1[i]).abs() <= TOL)
}

fn f32_at(b: &[u8], at: usize) -> f64 {
    f32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as f64
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// `snow_surface.ply` (docs/design.md section 3: binary little-endian, vertex float32
/// x y z nx ny nz first): its vertex positions.
fn read_ply_positions(path: &Path) -> Vec<[f64; 3]> {
    let bytes = std::fs::read(path).unwrap();
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .expect("a PLY header")
        + 11;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    assert!(
        header.contains("format binary_little_endian 1.0"),
        "{header}"
    );
    let props: Vec<&str> = header
        .lines()
        .skip_while(|l| !l.starts_with("element vertex"))
        .skip(1)
        .take_while(|l| l.starts_with("property"))
        .collect();
    assert_eq!(
        props,
        [
            "property float x",
            "property float y",
            "property float z",
            "property float nx",
            "property float ny",
            "property float nz"
        ]
    );
    let n: usize = header
        .lines()
        .find_map(|l| l.strip_prefix("element vertex "))
        .unwrap()
        .parse()
        .unwrap();
    (0..n)
        .map(|v| {
            let at = end + 24 * v;
            [
                f32_at(&bytes, at),
                f32_at(&bytes, at + 4),
                f32_at(&bytes, at + 8),
            ]
        })
        .collect()
}

/// What our GLB holds for one mesh node.
struct GlbMesh {
    /// Box of the stored positions, from the binary chunk.
    bounds: Bounds,
    /// The accessor's declared `min`/`max`.
    declared: Bounds,
    vertices: usize,
    material: String,
    base_color: [f64; 3],
}

/// Reads the mesh nodes of a GLB (our writer's layout: one primitive per mesh, no node
/// transforms) by its JSON and binary chunks.
fn read_glb(path: &Path) -> BTreeMap<String, GlbMesh> {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[0..4], b"glTF");
    let jlen = u32_at(&b, 12) as usize;
    let json: Value = serde_json::from_slice(&b[20..20 + jlen]).unwrap();
    let bin = &b[20 + jlen + 8..];
    assert_eq!(json["asset"]["generator"], "snowscape");
    let mut out = BTreeMap::new();
    for node in json["nodes"].as_array().unwrap() {
        let Some(m) = node["mesh"].as_u64() else {
            continue;
        };
        assert!(node.get("matrix").is_none() && node.get("translation").is_none());
        let prim = &json["meshes"][m as usize]["primitives"][0];
        let acc = &json["accessors"][prim["attributes"]["POSITION"].as_u64().unwrap() as usize];
        let view = &json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        let start = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        let count = acc["count"].as_u64().unwrap() as usize;
        let points = (0..count).map(|v| {
            let at = start + 12 * v;
            [f32_at(bin, at), f32_at(bin, at + 4), f32_at(bin, at + 8)]
        });
        let v3 = |a: &Value| -> [f64; 3] { [0, 1, 2].map(|i| a[i].as_f64().unwrap()) };
        let mat = &json["materials"][prim["material"].as_u64().unwrap() as usize];
        out.insert(
            node["name"].as_str().unwrap().to_string(),
            GlbMesh {
                bounds: bounds(points),
                declared: (v3(&acc["min"]), v3(&acc["max"])),
                vertices: count,
                material: mat["name"].as_str().unwrap().to_string(),
                base_color: v3(&mat["pbrMetallicRoughness"]["baseColorFactor"]),
            },
        );
    }
    out
}

#[test]
fn blender_imports_the_scene_in_metres_with_z_up() {
    let python = match bpy_python() {
        Ok(p) => p,
        Err(why) => {
            println!(
                "SKIPPED blender import: {why}. Install Blender as a Python module with \
                 scripts/blender/setup.sh (a venv with bpy==5.0.1 from PyPI; needs python3.11)."
            );
            return;
        }
    };
    let dir = tempdir();
    let out = dir.path().join("out");
    let scene_file = fixture("tiny.toml");
    let o = run(&[
        "run",
        scene_file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let glb_path = out.join("scene.glb");
    assert!(
        glb_path.is_file(),
        "the run wrote no scene.glb (the render stage writes it beside snow_surface.ply)"
    );
    let glb = read_glb(&glb_path);

    let o = Command::new(&python)
        .arg(repo().join("scripts/blender/check_import.py"))
        .arg(&glb_path)
        .output()
        .expect("the venv's python runs");
    assert!(o.status.success(), "check_import.py failed: {}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let report: Value = stdout
        .lines()
        .find_map(|l| l.strip_prefix("SNOWSCAPE_JSON "))
        .map(|j| serde_json::from_str(j).unwrap())
        .unwrap_or_else(|| panic!("no SNOWSCAPE_JSON line: {}", text(&o)));
    let objects: BTreeMap<String, &Value> = report["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| (o["name"].as_str().unwrap().to_string(), o))
        .collect();

    // Names: the snow, every obstacle by its scene name, the ground; nothing else.
    let scene = snowscape_scene::load(&scene_file).unwrap();
    let mut want: Vec<String> = vec!["snow".into(), "ground".into()];
    want.extend(scene.objects.iter().map(|o| o.name.clone()));
    want.sort();
    assert_eq!(
        objects.keys().cloned().collect::<Vec<_>>(),
        want,
        "{report}"
    );
    assert_eq!(glb.keys().cloned().collect::<Vec<_>>(), want);

    // Colours as the scene gives them, through the file into Blender's material.
    let mut colours: BTreeMap<&str, [f32; 3]> = BTreeMap::new();
    colours.insert("snow", [0.90, 0.92, 0.95]);
    colours.insert("ground", scene.ground_material.albedo);
    for o in &scene.objects {
        colours.insert(&o.name, o.material.albedo);
    }

    let blender_box = |o: &Value| -> Bounds {
        let v3 = |a: &Value| -> [f64; 3] { [0, 1, 2].map(|i| a[i].as_f64().unwrap()) };
        (v3(&o["bbox_min"]), v3(&o["bbox_max"]))
    };
    for (name, obj) in &objects {
        let ours = &glb[name];
        assert_eq!(obj["type"], "MESH", "{name}");
        assert_eq!(ours.bounds, ours.declared, "{name}: POSITION min/max");
        assert_eq!(
            obj["vertices"].as_u64().unwrap() as usize,
            ours.vertices,
            "{name}: vertex count"
        );
        let got = blender_box(obj);
        assert!(
            close(got, to_blender(ours.bounds)),
            "{name}: Blender's box {got:?}, ours {:?} converted {:?}",
            ours.bounds,
            to_blender(ours.bounds)
        );
        let mats = obj["materials"].as_array().unwrap();
        assert_eq!(mats.len(), 1, "{name}: {obj}");
        assert_eq!(mats[0]["name"].as_str().unwrap(), ours.material, "{name}");
        let want = colours[name.as_str()].map(|c| c as f64);
        for i in 0..3 {
            let b = mats[0]["base_color"][i].as_f64().unwrap();
            assert!(
                (b - want[i]).abs() < 1e-5,
                "{name}: Blender colour {mats:?}, want {want:?}"
            );
            assert!(
                (ours.base_color[i] - want[i]).abs() < 1e-6,
                "{name}: file colour"
            );
        }
    }

    // The snow is the mesh of snow_surface.ply.
    let ply = read_ply_positions(&out.join("snow_surface.ply"));
    assert!(!ply.is_empty(), "the tiny scene has snow");
    let ply_box = bounds(ply.iter().copied());
    assert_eq!(glb["snow"].vertices, ply.len());
    assert!(close(glb["snow"].bounds, ply_box));
    assert!(close(blender_box(objects["snow"]), to_blender(ply_box)));

    // The plate, a box, where the scene file puts it: centre (0, 0.31, 0), size 0.3 × 0.02 × 0.3.
    let plate = ([-0.15, 0.30, -0.15], [0.15, 0.32, 0.15]);
    assert!(
        close(blender_box(objects["plate"]), to_blender(plate)),
        "plate: {:?}",
        blender_box(objects["plate"])
    );
    // Metres at scale 1: the domain is 0.8 m across, and the ground lies within it.
    let g = blender_box(objects["ground"]);
    assert!(g.0[0] >= -0.4 - TOL && g.1[0] <= 0.4 + TOL, "ground {g:?}");
    assert!(g.0[1] >= -0.4 - TOL && g.1[1] <= 0.4 + TOL, "ground {g:?}");
    assert!(g.1[0] - g.0[0] > 0.5, "ground {g:?}");

    // The volume: Blender's OpenVDB import of snow.vdb from the same run.
    let o = Command::new(&python)
        .arg(repo().join("scripts/blender/check_volume.py"))
        .arg(out.join("snow.vdb"))
        .output()
        .expect("the venv's python runs");
    assert!(o.status.success(), "check_volume.py failed: {}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let vol: Value = stdout
        .lines()
        .find_map(|l| l.strip_prefix("SNOWSCAPE_JSON "))
        .map(|j| serde_json::from_str(j).unwrap())
        .unwrap_or_else(|| panic!("no SNOWSCAPE_JSON line: {}", text(&o)));
    assert_eq!(
        vol["grids"],
        serde_json::json!([["density", "FLOAT"]]),
        "{vol}"
    );
    assert!(vol["loaded"].as_bool().unwrap(), "{vol}");
    assert_eq!(vol["error"], "", "{vol}");
    // Its box holds every voxel with snow (world corners, the file's own axes: Blender does
    // not turn volumes) and exceeds it by at most one 8-voxel leaf on each side.
    let spec = scene.domain;
    let d = spec.dims;
    let snow = read_npy_f32(&out.join("snow.npy"), d.len());
    let (mut lo, mut hi) = ([usize::MAX; 3], [0usize; 3]);
    for (n, &v) in snow.iter().enumerate() {
        if v != 0.0 {
            let ijk = [n / (d.ny * d.nz), (n / d.nz) % d.ny, n % d.nz];
            for a in 0..3 {
                lo[a] = lo[a].min(ijk[a]);
                hi[a] = hi[a].max(ijk[a] + 1);
            }
        }
    }
    assert!(lo[0] != usize::MAX, "the run made no snow");
    let h = spec.voxel as f64;
    let origin = spec.origin.to_array();
    for a in 0..3 {
        let (want_lo, want_hi) = (
            origin[a] as f64 + lo[a] as f64 * h,
            origin[a] as f64 + hi[a] as f64 * h,
        );
        let got_lo = vol["bbox"][0][a].as_f64().unwrap();
        let got_hi = vol["bbox"][1][a].as_f64().unwrap();
        assert!(
            got_lo <= want_lo + TOL && got_lo >= want_lo - 8.0 * h - TOL,
            "axis {a}: Blender's volume starts at {got_lo}, the snow at {want_lo}"
        );
        assert!(
            got_hi >= want_hi - TOL && got_hi <= want_hi + 8.0 * h + TOL,
            "axis {a}: Blender's volume ends at {got_hi}, the snow at {want_hi}"
        );
    }
}

/// The `float32` values of a `.npy` file of `n` values (little-endian, as we write them).
fn read_npy_f32(path: &Path, n: usize) -> Vec<f32> {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..6], b"\x93NUMPY", "{}", path.display());
    let header = u16::from_le_bytes([b[8], b[9]]) as usize;
    let data = &b[10 + header..];
    assert_eq!(data.len(), 4 * n, "{}", path.display());
    data.chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}
