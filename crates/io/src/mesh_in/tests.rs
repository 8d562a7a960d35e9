//! Round trips of small hand-written OBJ, PLY and glTF files, and corrupt-input fuzzing.

use super::*;
use glam::Vec3;

/// A fresh folder under the system temp dir for one test.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("snowscape-mesh-in-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The unit cube [0,1]³: 8 corners, 6 quads wound counter-clockwise from outside.
fn cube() -> (Vec<Vec3>, Vec<[u32; 4]>) {
    let p = (0..8)
        .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
        .collect();
    let quads = vec![
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    (p, quads)
}

fn obj_text() -> String {
    let (p, q) = cube();
    let mut s = String::from("# cube\nmtllib missing.mtl\no cube\n");
    for v in p {
        s += &format!("v {} {} {}\n", v.x, v.y, v.z);
    }
    for f in q {
        s += &format!("f {} {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1, f[3] + 1);
    }
    s
}

fn ply_ascii() -> Vec<u8> {
    let (p, q) = cube();
    let mut s = String::from(
        "ply\r\nformat ascii 1.0\r\ncomment unit cube\r\nelement vertex 8\r\nproperty float x\r\nproperty float y\r\n\
         property float z\r\nproperty uchar red\r\nelement face 6\r\nproperty list uchar int vertex_indices\r\nend_header\r\n",
    );
    for v in p {
        s += &format!("{} {} {} 255\n", v.x, v.y, v.z);
    }
    for f in q {
        s += &format!("4 {} {} {} {}\n", f[0], f[1], f[2], f[3]);
    }
    s.into_bytes()
}

fn ply_binary(big: bool) -> Vec<u8> {
    let (p, q) = cube();
    let fmt = if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut b = format!(
        "ply\nformat {fmt} 1.0\nelement vertex 8\nproperty double x\nproperty float y\nproperty float z\n\
         element face 6\nproperty list uchar uint vertex_index\nproperty short flags\nend_header\n"
    )
    .into_bytes();
    let f64b = |x: f64| {
        if big {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        }
    };
    let f32b = |x: f32| {
        if big {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        }
    };
    let u32b = |x: u32| {
        if big {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        }
    };
    for v in p {
        b.extend(f64b(v.x as f64));
        b.extend(f32b(v.y));
        b.extend(f32b(v.z));
    }
    for f in q {
        b.push(4);
        for i in f {
            b.extend(u32b(i));
        }
        b.extend([0u8, 7]);
    }
    b
}

/// glTF JSON for the cube as one indexed triangle primitive in a node translated by
/// (10, 0, 0) and scaled by 2, buffer at `uri`; and the buffer bytes.
fn gltf_parts(uri: Option<&str>) -> (String, Vec<u8>) {
    let (p, q) = cube();
    let mut bin = Vec::new();
    for v in &p {
        for c in v.to_array() {
            bin.extend(c.to_le_bytes());
        }
    }
    let pos_len = bin.len();
    for f in &q {
        for i in [f[0], f[1], f[2], f[0], f[2], f[3]] {
            bin.extend((i as u16).to_le_bytes());
        }
    }
    let idx_len = bin.len() - pos_len;
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let uri = uri.map(|u| format!(r#""uri":"{u}","#)).unwrap_or_default();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
"nodes":[{{"children":[1],"translation":[10,0,0]}},{{"mesh":0,"scale":[2,2,2]}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
"buffers":[{{{uri}"byteLength":{}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{pos_len}}},{{"buffer":0,"byteOffset":{pos_len},"byteLength":{idx_len}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":8,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}},
{{"bufferView":1,"componentType":5123,"count":36,"type":"SCALAR"}}]}}"#,
        bin.len()
    );
    (json, bin)
}

fn glb() -> Vec<u8> {
    let (json, bin) = gltf_parts(None);
    let mut j = json.into_bytes();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let total = 12 + 8 + j.len() + 8 + bin.len();
    let mut b = Vec::new();
    b.extend(b"glTF");
    b.extend(2u32.to_le_bytes());
    b.extend((total as u32).to_le_bytes());
    b.extend((j.len() as u32).to_le_bytes());
    b.extend(b"JSON");
    b.extend(j);
    b.extend((bin.len() as u32).to_le_bytes());
    b.extend(b"BIN\0");
    b.extend(bin);
    b
}

fn assert_unit_cube(m: &TriMesh, scale: f32, offset: Vec3) {
    assert_eq!(m.triangles.len(), 12);
    let v = m.signed_volume();
    let want = (scale as f64).powi(3);
    assert!((v - want).abs() < 1e-5 * want, "volume {v}, want {want}");
    let b = m.bounds();
    assert!(
        (b.min - offset).length() < 1e-5 && (b.max - offset - Vec3::splat(scale)).length() < 1e-5,
        "{b:?}"
    );
}

#[test]
fn reads_obj_ply_and_gltf_cubes() {
    let dir = temp_dir("roundtrip");
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    assert_unit_cube(
        &read_mesh(&write("cube.obj", obj_text().as_bytes())).unwrap(),
        1.0,
        Vec3::ZERO,
    );
    assert_unit_cube(
        &read_mesh(&write("cube.PLY", &ply_ascii())).unwrap(),
        1.0,
        Vec3::ZERO,
    );
    assert_unit_cube(
        &read_mesh(&write("le.ply", &ply_binary(false))).unwrap(),
        1.0,
        Vec3::ZERO,
    );
    assert_unit_cube(
        &read_mesh(&write("be.ply", &ply_binary(true))).unwrap(),
        1.0,
        Vec3::ZERO,
    );
    let (json, bin) = gltf_parts(Some("cube.bin"));
    write("cube.bin", &bin);
    let t = Vec3::new(10.0, 0.0, 0.0);
    assert_unit_cube(
        &read_mesh(&write("cube.gltf", json.as_bytes())).unwrap(),
        2.0,
        t,
    );
    assert_unit_cube(&read_mesh(&write("cube.glb", &glb())).unwrap(), 2.0, t);
}

#[test]
fn errors_name_the_file_and_the_problem() {
    let dir = temp_dir("errors");
    let p = dir.join("x.stl");
    std::fs::write(&p, b"solid").unwrap();
    let e = read_mesh(&p).unwrap_err();
    assert!(
        matches!(e, MeshReadError::UnknownFormat { .. }) && e.to_string().contains("x.stl"),
        "{e}"
    );

    let e = read_mesh(&dir.join("absent.obj")).unwrap_err();
    assert!(
        matches!(e, MeshReadError::Io { .. }) && e.to_string().contains("absent.obj"),
        "{e}"
    );

    let p = dir.join("empty.obj");
    std::fs::write(&p, b"v 0 0 0\nv 1 0 0\n").unwrap();
    assert!(matches!(read_mesh(&p), Err(MeshReadError::Empty { .. })));

    let p = dir.join("bad.ply");
    std::fs::write(&p, b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n3 0 1 2\n").unwrap();
    let e = read_mesh(&p).unwrap_err();
    assert!(
        matches!(e, MeshReadError::Corrupt { .. })
            && e.to_string().contains("expected vertex indices"),
        "{e}"
    );

    let (json, _) = gltf_parts(Some("nothere.bin"));
    let p = dir.join("nobuf.gltf");
    std::fs::write(&p, json).unwrap();
    assert!(read_mesh(&p).is_err());
}

/// A small deterministic generator for garbage bytes (xorshift64*).
fn garbage(seed: u64, n: usize) -> Vec<u8> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            (s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 56) as u8
        })
        .collect()
}

#[test]
fn corrupt_files_give_errors_not_panics() {
    let dir = temp_dir("fuzz");
    let (json, bin) = gltf_parts(Some("f.bin"));
    std::fs::write(dir.join("f.bin"), &bin).unwrap();
    let files: Vec<(&str, Vec<u8>)> = vec![
        ("f.obj", obj_text().into_bytes()),
        ("a.ply", ply_ascii()),
        ("l.ply", ply_binary(false)),
        ("b.ply", ply_binary(true)),
        ("f.gltf", json.into_bytes()),
        ("f.glb", glb()),
    ];
    for (name, good) in &files {
        let p = dir.join(name);
        // Truncations at every length (the files are small).
        for cut in 0..good.len() {
            std::fs::write(&p, &good[..cut]).unwrap();
            let _ = read_mesh(&p);
        }
        // Byte flips and garbage.
        for seed in 0..200u64 {
            let mut bad = good.clone();
            let g = garbage(seed, 8);
            for w in g.chunks(2) {
                let at = (w[0] as usize * 7919 + seed as usize * 31) % bad.len();
                bad[at] = w[1];
            }
            std::fs::write(&p, &bad).unwrap();
            let _ = read_mesh(&p);
            std::fs::write(&p, garbage(seed + 1000, 300)).unwrap();
            assert!(read_mesh(&p).is_err());
        }
        // Truncated binary PLY must be an error, not a partial mesh.
        if name.ends_with(".ply") && *name != "a.ply" {
            std::fs::write(&p, &good[..good.len() - 3]).unwrap();
            assert!(matches!(read_mesh(&p), Err(MeshReadError::Corrupt { .. })));
        }
    }
}

#[test]
fn huge_counts_in_a_header_do_not_allocate() {
    let dir = temp_dir("huge");
    let p = dir.join("h.ply");
    std::fs::write(&p, b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n").unwrap();
    assert!(matches!(read_mesh(&p), Err(MeshReadError::Corrupt { .. })));
}
