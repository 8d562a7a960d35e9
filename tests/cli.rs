//! The commands of docs/design.md section 4, end to end on small inputs.

use crate::util::{fixture, run, tempdir, text};
use std::fs;

fn read_json(p: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(p).expect("report exists")).expect("report is JSON")
}

#[test]
fn scenes_lists_the_builtins_and_new_prints_checkable_toml() {
    let o = run(&["scenes"]);
    assert!(o.status.success(), "{}", text(&o));
    let listing = String::from_utf8_lossy(&o.stdout);
    for name in ["lantern", "hut", "garden"] {
        assert!(listing.contains(name), "{listing}");
        let o = run(&["new", name]);
        assert!(o.status.success(), "{}", text(&o));
        let dir = tempdir();
        let p = dir.path().join(format!("{name}.toml"));
        fs::write(&p, &o.stdout).unwrap();
        let o = run(&["check", p.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
        let said = String::from_utf8_lossy(&o.stdout);
        assert!(
            said.contains("grid:") && said.contains("memory:"),
            "{}",
            text(&o)
        );
    }
    let o = run(&["new", "igloo"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn run_writes_every_file_of_the_contract() {
    let dir = tempdir();
    let out = dir.path().join("out");
    let o = run(&[
        "run",
        fixture("tiny.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for f in [
        "report.json",
        "solid.npy",
        "snow.npy",
        "snow_surface.ply",
        "image.png",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    // No temporary file is left behind.
    for e in fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp"), "left {name}");
    }
    let r = read_json(&out.join("report.json"));
    assert_eq!(r["scene"], "tiny");
    assert_eq!(r["seed"], 3);
    assert_eq!(r["grid"]["dims"], serde_json::json!([40, 30, 40]));
    let acc = &r["stages"]["accumulate"];
    let launched = acc["parcels_launched"].as_u64().unwrap();
    let settled = acc["parcels_settled"].as_u64().unwrap();
    let escaped = acc["parcels_escaped"].as_u64().unwrap();
    assert!(launched > 0);
    assert_eq!(launched, settled + escaped);
    for key in [
        "snow_volume_m3",
        "fresh_density_kg_m3",
        "mean_depth_open_m",
        "seconds",
    ] {
        assert!(acc[key].is_number(), "accumulate.{key} missing: {acc}");
    }
    let rs = &r["stages"]["render"];
    assert_eq!(rs["width"], 96);
    assert_eq!(rs["height"], 64);
    assert!(rs["triangles"].as_u64().unwrap() > 0);
    assert_eq!(rs["mode"], "full");
    assert!(r["stages"]["voxelize"]["seconds"].is_number());
}

#[test]
fn solid_npy_has_numpys_header_and_round_trips() {
    let dir = tempdir();
    let out = dir.path().join("o");
    let o = run(&[
        "run",
        fixture("tiny.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--stages",
        "render",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let bytes = fs::read(out.join("solid.npy")).unwrap();
    // Exactly what numpy.save writes for a (40, 30, 40) uint8 array: 128-byte v1.0 header.
    let mut header = b"\x93NUMPY\x01\x00\x76\x00".to_vec();
    header.extend_from_slice(b"{'descr': '|u1', 'fortran_order': False, 'shape': (40, 30, 40), }");
    header.resize(127, b' ');
    header.push(b'\n');
    assert_eq!(&bytes[..128], &header[..]);
    assert_eq!(bytes.len(), 128 + 40 * 30 * 40);
    let body = &bytes[128..];
    assert!(body.iter().all(|&b| b <= 1));
    // The ground (y centre below 0.04 m: the two bottom layers) is solid; the top layer is air.
    let at = |i: usize, j: usize, k: usize| body[(i * 30 + j) * 40 + k];
    assert_eq!(at(0, 0, 0), 1);
    assert_eq!(at(0, 1, 0), 1);
    assert_eq!(at(0, 2, 0), 0);
    assert_eq!(at(20, 29, 20), 0);
    // Read it back through the library and compare.
    let g = snowscape_io::npy::read_grid_f32(&out.join("solid.npy")).unwrap();
    assert!(g.as_slice().iter().zip(body).all(|(&a, &b)| a == b as f32));
}

#[test]
fn outputs_are_identical_with_one_and_two_threads() {
    let dir = tempdir();
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}"));
        let o = run(&[
            "run",
            fixture("tiny.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
        ]);
        assert!(o.status.success(), "{}", text(&o));
        outs.push(out);
    }
    for f in ["solid.npy", "snow.npy", "snow_surface.ply", "image.png"] {
        let a = fs::read(outs[0].join(f)).unwrap();
        let b = fs::read(outs[1].join(f)).unwrap();
        assert!(a == b, "{f} differs between 1 and 2 threads");
    }
}

#[test]
fn memory_guard_refuses_before_allocating_with_the_figure() {
    let o = run(&[
        "check",
        fixture("tiny.toml").to_str().unwrap(),
        "--max-memory",
        "64K",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("needs about") && err.contains("domain.voxel"),
        "{err}"
    );
    assert!(err.contains("tiny.toml:"), "names the file and line: {err}");
}

#[test]
fn render_rejects_a_snow_grid_of_the_wrong_shape() {
    let dir = tempdir();
    let npy = dir.path().join("noise.npy");
    let o = run(&["noise", "--out", npy.to_str().unwrap(), "--size", "8"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = run(&[
        "render",
        fixture("tiny.toml").to_str().unwrap(),
        "--snow",
        npy.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("(40, 30, 40)"),
        "{}",
        text(&o)
    );
    let o = run(&[
        "render",
        fixture("tiny.toml").to_str().unwrap(),
        "--snow",
        "/nonexistent.npy",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn mesh_and_noise_commands_write_their_files() {
    let dir = tempdir();
    let npy = dir.path().join("n.npy");
    let o = run(&[
        "noise",
        "--out",
        npy.to_str().unwrap(),
        "--size",
        "16",
        "--beta",
        "1",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let g = snowscape_io::npy::read_grid_f32(&npy).unwrap();
    assert_eq!(g.dims().as_array(), [16, 16, 16]);
    let (lo, hi) = g
        .as_slice()
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    assert_eq!((lo, hi), (0.0, 1.0));
    for ext in ["ply", "obj", "glb"] {
        let out = dir.path().join(format!("m.{ext}"));
        let o = run(&[
            "mesh",
            npy.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--blur",
            "1",
        ]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(fs::metadata(&out).unwrap().len() > 100);
    }
    let o = run(&["mesh", npy.to_str().unwrap(), "--out", "x.stl"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = run(&[
        "mesh",
        npy.to_str().unwrap(),
        "--out",
        "x.ply",
        "--threshold",
        "0.9",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn unavailable_stages_and_bad_flags_exit_2() {
    let t = fixture("tiny.toml");
    let t = t.to_str().unwrap();
    for args in [
        // No [melt] table in the scene; the snowfall animation is not built yet.
        vec!["run", t, "--stages", "melt"],
        vec!["run", t, "--stages", "snowfall"],
        vec!["run", t, "--stages", "sledging"],
        vec!["run", t, "--threads", "0"],
        vec!["run", t, "--quality", "ultra"],
        vec!["run", "no-such-scene"],
        vec!["frobnicate"],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
    }
}

#[test]
fn a_folder_named_like_a_builtin_does_not_hide_it() {
    // `snowscape demo` writes out/lantern/; running `render lantern` from out/ must still
    // mean the built-in scene.
    let dir = tempdir();
    fs::create_dir(dir.path().join("lantern")).unwrap();
    let o = crate::util::snowscape()
        .current_dir(dir.path())
        .args(["check", "lantern"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
}
