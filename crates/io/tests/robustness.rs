//! The readers of user files (OBJ, PLY, glTF/GLB meshes, height-field PNGs, `.npy` grids)
//! on random bytes and on random mutations of valid files: bit flips, truncations,
//! splices, deletions and inserted numbers such as `1e30`, `-1` and `4294967295`. Each
//! returns a value or a clean error with a message, never a panic; the `.npy` writer and
//! reader round-trip. The stable, CI-sized companion of the cargo-fuzz targets in `fuzz/`
//! (whose crashes are kept as regression files in `tests/fixtures/fuzz/`).
//!
//! Deterministic: a fixed seed and no failure-persistence files.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use snowscape_core::{Dims, Grid3, TriMesh};
use snowscape_io::heightfield::{read_heightfield_png, read_heightfield_png_bytes};
use snowscape_io::mesh_in::{MeshFormat, MeshReadError, read_mesh, read_mesh_bytes};
use snowscape_io::npy::{header, read_grid_f32, read_grid_f32_bytes, write_grid};
use std::path::{Path, PathBuf};

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x5eed_f022),
        ..Config::default()
    }
}

// ---------------------------------------------------------------------------------------
// Valid files to start from.

const CUBE: [[f32; 3]; 8] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 1.0],
    [0.0, 1.0, 1.0],
    [1.0, 1.0, 1.0],
];
const QUADS: [[u32; 4]; 6] = [
    [0, 2, 3, 1],
    [4, 5, 7, 6],
    [0, 1, 5, 4],
    [2, 6, 7, 3],
    [0, 4, 6, 2],
    [1, 3, 7, 5],
];

fn obj() -> Vec<u8> {
    let mut s = String::from("# cube\nmtllib m.mtl\no cube\n");
    for [x, y, z] in CUBE {
        s += &format!("v {x} {y} {z}\n");
    }
    s += "vt 0 0\nvn 0 0 1\nusemtl snow\ns 1\n";
    for q in QUADS {
        s += &format!(
            "f {}/1/1 {}/1/1 {}/1/1 {}/1/1\n",
            q[0] + 1,
            q[1] + 1,
            q[2] + 1,
            q[3] + 1
        );
    }
    s += "g second\nv 0 0 2\nv 1 0 2\nv 0 1 2\nf -3 -2 -1\nl 1 2\n";
    s.into_bytes()
}

fn ply_header(format: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment cube\nelement vertex 8\nproperty float x\n\
         property float y\nproperty float z\nproperty uchar red\nelement face 6\n\
         property list uchar int vertex_indices\nend_header\n"
    )
}

fn ply_ascii() -> Vec<u8> {
    let mut s = ply_header("ascii");
    for [x, y, z] in CUBE {
        s += &format!("{x} {y} {z} 200\n");
    }
    for q in QUADS {
        s += &format!("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]);
    }
    s.into_bytes()
}

fn ply_binary(big: bool) -> Vec<u8> {
    let fmt = if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut b = ply_header(fmt).into_bytes();
    let f = |v: f32| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let i = |v: i32| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    for p in CUBE {
        for c in p {
            b.extend_from_slice(&f(c));
        }
        b.push(200);
    }
    for q in QUADS {
        b.push(4);
        for c in q {
            b.extend_from_slice(&i(c as i32));
        }
    }
    b
}

/// The glTF buffer: positions, then u16 triangle indices.
fn gltf_buffer() -> Vec<u8> {
    let mut b = Vec::new();
    for p in CUBE {
        for c in p {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for q in QUADS {
        for i in [q[0], q[1], q[2], q[0], q[2], q[3]] {
            b.extend_from_slice(&(i as u16).to_le_bytes());
        }
    }
    b
}

/// glTF JSON for [`gltf_buffer`] (`uri`: the buffer's URI, none for a GLB), with a parent
/// node holding a mirrored, rotated child, and a sparse accessor.
fn gltf_json(uri: Option<&str>) -> String {
    let len = gltf_buffer().len();
    let uri = uri
        .map(|u| format!(r#""uri": "{u}", "#))
        .unwrap_or_default();
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
"nodes": [{{"mesh": 0, "children": [1], "translation": [1, 2, 3]}},
          {{"mesh": 1, "scale": [-1, 1, 1], "rotation": [0, 0, 0.7071068, 0.7071068]}}],
"meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}},
           {{"primitives": [{{"attributes": {{"POSITION": 2}}, "indices": 1, "mode": 5}}]}}],
"accessors": [
  {{"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3",
    "min": [0, 0, 0], "max": [1, 1, 1]}},
  {{"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"}},
  {{"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3",
    "min": [0, 0, 0], "max": [1, 1, 1],
    "sparse": {{"count": 2, "indices": {{"bufferView": 1, "componentType": 5123}},
               "values": {{"bufferView": 0, "byteOffset": 24}}}}}}],
"bufferViews": [{{"buffer": 0, "byteLength": 96}},
                {{"buffer": 0, "byteOffset": 96, "byteLength": 72}}],
"buffers": [{{{uri}"byteLength": {len}}}]}}"#
    )
}

fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn gltf_embedded() -> Vec<u8> {
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64(&gltf_buffer())
    );
    gltf_json(Some(&uri)).into_bytes()
}

fn glb() -> Vec<u8> {
    let mut json = gltf_json(None).into_bytes();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let bin = gltf_buffer();
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut b = b"glTF".to_vec();
    b.extend_from_slice(&2u32.to_le_bytes());
    b.extend_from_slice(&(total as u32).to_le_bytes());
    b.extend_from_slice(&(json.len() as u32).to_le_bytes());
    b.extend_from_slice(b"JSON");
    b.extend_from_slice(&json);
    b.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    b.extend_from_slice(b"BIN\0");
    b.extend_from_slice(&bin);
    b
}

fn png16() -> Vec<u8> {
    let img = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(5, 4, |x, y| {
        image::Luma([(x * 9000 + y * 3000) as u16])
    });
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

fn png8() -> Vec<u8> {
    let img = image::ImageBuffer::<image::Luma<u8>, _>::from_fn(3, 3, |x, y| {
        image::Luma([(x * 80 + y) as u8])
    });
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

fn npy_f4() -> Vec<u8> {
    let mut b = header("<f4", &[2, 3, 2]);
    for v in 0..12 {
        b.extend_from_slice(&(v as f32 * 0.25).to_le_bytes());
    }
    b
}

fn npy_u1_fortran() -> Vec<u8> {
    let mut b = header("|u1", &[2, 2, 3]);
    let at = b.windows(5).position(|w| w == b"False").unwrap();
    b.splice(at..at + 5, b"True ".iter().copied());
    b.extend(0..12u8);
    b
}

// ---------------------------------------------------------------------------------------
// Mutations.

/// Numbers that make readers allocate, overflow or index out of range when trusted.
const NUMBERS: [&str; 12] = [
    "1e30",
    "-1",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "0",
    "-0",
    "nan",
    "inf",
    "1e-45",
    "99999999999",
    "2147483648",
];

/// One edit of a byte string; positions are taken modulo its length.
#[derive(Clone, Debug)]
enum Edit {
    Flip(usize, u8),
    Truncate(usize),
    /// Copies `len` bytes from `from` over to `to` (inserting them).
    Splice {
        from: usize,
        len: usize,
        to: usize,
    },
    Delete(usize, usize),
    Number(usize, usize),
    /// Four raw bytes (a binary count or offset), little-endian `u32::MAX`, zero, or random.
    Word(usize, u32),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), 0u8..8).prop_map(|(p, b)| Edit::Flip(p, b)),
        1 => any::<usize>().prop_map(Edit::Truncate),
        2 => (any::<usize>(), 1usize..64, any::<usize>())
            .prop_map(|(from, len, to)| Edit::Splice { from, len, to }),
        1 => (any::<usize>(), 1usize..16).prop_map(|(p, n)| Edit::Delete(p, n)),
        3 => (any::<usize>(), 0..NUMBERS.len()).prop_map(|(p, n)| Edit::Number(p, n)),
        2 => (any::<usize>(), prop_oneof![Just(u32::MAX), Just(0), Just(0x7fff_ffff), any::<u32>()])
            .prop_map(|(p, w)| Edit::Word(p, w)),
    ]
}

fn apply(mut b: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        if b.is_empty() {
            break;
        }
        let n = b.len();
        match *e {
            Edit::Flip(p, bit) => b[p % n] ^= 1 << bit,
            Edit::Truncate(p) => b.truncate(p % n),
            Edit::Splice { from, len, to } => {
                let from = from % n;
                let chunk: Vec<u8> = b[from..(from + len).min(n)].to_vec();
                let to = to % n;
                b.splice(to..to, chunk);
            }
            Edit::Delete(p, len) => {
                let p = p % n;
                b.drain(p..(p + len).min(n));
            }
            Edit::Number(p, k) => {
                let p = p % n;
                // Replace the token at p (up to the next separator) by the number.
                let end = b[p..]
                    .iter()
                    .position(|c| !c.is_ascii_alphanumeric() && *c != b'.' && *c != b'-')
                    .map_or(n, |e| p + e);
                b.splice(p..end, NUMBERS[k].bytes());
            }
            Edit::Word(p, w) => {
                let p = p % n;
                let end = (p + 4).min(n);
                b.splice(p..end, w.to_le_bytes());
            }
        }
    }
    b
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(edit(), 1..6)
}

// ---------------------------------------------------------------------------------------
// What every reader promises.

fn check_mesh(r: Result<TriMesh, MeshReadError>, name: &str) -> Result<(), TestCaseError> {
    match r {
        Ok(m) => {
            prop_assert!(!m.triangles.is_empty());
            let n = m.positions.len() as u32;
            prop_assert!(m.triangles.iter().flatten().all(|&i| i < n));
            prop_assert!(m.positions.iter().all(|p| p.is_finite()));
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(msg.starts_with(name), "{msg}");
            prop_assert!(msg.len() > name.len() + 2, "{msg}");
        }
    }
    Ok(())
}

fn check_mesh_bytes(bytes: &[u8], format: MeshFormat) -> Result<(), TestCaseError> {
    check_mesh(
        read_mesh_bytes(bytes, format, Path::new("in.mesh")),
        "in.mesh",
    )
}

fn check_height(bytes: &[u8]) -> Result<(), TestCaseError> {
    match read_heightfield_png_bytes(bytes, Path::new("h.png")) {
        Ok(h) => {
            prop_assert!(h.width >= 2 && h.height >= 2);
            prop_assert_eq!(h.values.len(), h.width * h.height);
            prop_assert!(h.values.iter().all(|v| (0.0..=1.0).contains(v)));
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("h.png: ") && msg.len() > 10, "{msg}");
        }
    }
    Ok(())
}

fn check_npy(bytes: &[u8]) -> Result<(), TestCaseError> {
    match read_grid_f32_bytes(bytes, "g.npy") {
        Ok(g) => prop_assert!(g.as_slice().iter().all(|v| v.is_finite())),
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("g.npy: ") && msg.len() > 10, "{msg}");
        }
    }
    Ok(())
}

#[test]
fn the_valid_inputs_are_valid() {
    for (b, f) in [
        (obj(), MeshFormat::Obj),
        (ply_ascii(), MeshFormat::Ply),
        (ply_binary(false), MeshFormat::Ply),
        (ply_binary(true), MeshFormat::Ply),
        (gltf_embedded(), MeshFormat::Gltf),
        (glb(), MeshFormat::Gltf),
    ] {
        let m = read_mesh_bytes(&b, f, Path::new("ok")).unwrap_or_else(|e| panic!("{e}"));
        assert!(m.triangles.len() >= 12, "{f:?}: {}", m.triangles.len());
    }
    assert_eq!(
        read_heightfield_png_bytes(&png16(), Path::new("h"))
            .unwrap()
            .width,
        5
    );
    assert_eq!(
        read_heightfield_png_bytes(&png8(), Path::new("h"))
            .unwrap()
            .height,
        3
    );
    let g = read_grid_f32_bytes(&npy_f4(), "g").unwrap();
    assert_eq!(g.as_slice()[5], 1.25);
    let g = read_grid_f32_bytes(&npy_u1_fortran(), "g").unwrap();
    // Fortran order: x fastest in the file.
    assert_eq!(*g.get(1, 0, 0), 1.0);
    assert_eq!(*g.get(0, 1, 0), 2.0);
}

proptest! {
    #![proptest_config(config(1000))]

    #[test]
    fn mutated_obj_is_read_or_refused(e in edits()) {
        check_mesh_bytes(&apply(obj(), &e), MeshFormat::Obj)?;
    }

    #[test]
    fn mutated_ply_is_read_or_refused(which in 0..3usize, e in edits()) {
        let b = [ply_ascii(), ply_binary(false), ply_binary(true)][which].clone();
        check_mesh_bytes(&apply(b, &e), MeshFormat::Ply)?;
    }

    #[test]
    fn mutated_gltf_and_glb_are_read_or_refused(binary in any::<bool>(), e in edits()) {
        let b = if binary { glb() } else { gltf_embedded() };
        check_mesh_bytes(&apply(b, &e), MeshFormat::Gltf)?;
    }

    #[test]
    fn mutated_heightfield_pngs_are_read_or_refused(deep in any::<bool>(), e in edits()) {
        check_height(&apply(if deep { png16() } else { png8() }, &e))?;
    }

    #[test]
    fn mutated_npy_is_read_or_refused(fortran in any::<bool>(), e in edits()) {
        check_npy(&apply(if fortran { npy_u1_fortran() } else { npy_f4() }, &e))?;
    }

    #[test]
    fn random_bytes_are_refused_cleanly(
        b in prop::collection::vec(any::<u8>(), 0..512),
        magic in 0..6usize,
    ) {
        // With and without each format's magic, so the bytes get past the first check.
        let prefix: &[u8] = [&b""[..], b"ply\nformat ascii 1.0\n", b"glTF\x02\0\0\0",
            b"\x89PNG\r\n\x1a\n", b"\x93NUMPY\x01\0", b"v 1 2 3\nf "][magic];
        let b: Vec<u8> = prefix.iter().chain(&b).copied().collect();
        check_mesh_bytes(&b, MeshFormat::Obj)?;
        check_mesh_bytes(&b, MeshFormat::Ply)?;
        check_mesh_bytes(&b, MeshFormat::Gltf)?;
        check_height(&b)?;
        check_npy(&b)?;
    }

}

proptest! {
    // Each case writes (and syncs) two files.
    #![proptest_config(config(100))]

    #[test]
    fn npy_grids_round_trip(
        (nx, ny, nz) in (1usize..6, 1usize..6, 1usize..6),
        seed in any::<u64>(),
    ) {
        let dims = Dims::new(nx, ny, nz);
        let data: Vec<f32> = (0..dims.len())
            .map(|i| ((seed.wrapping_mul(i as u64 + 1) >> 20) as f32 - 1e6) * 1e-3)
            .collect();
        let g = Grid3::from_vec(dims, data).unwrap();
        // The writer's file, read by the path reader and the bytes reader alike.
        let p = temp("round.npy");
        write_grid(&p, &g).unwrap();
        prop_assert_eq!(&read_grid_f32(&p).unwrap(), &g);
        prop_assert_eq!(&read_grid_f32_bytes(&std::fs::read(&p).unwrap(), "g").unwrap(), &g);
        let u = g.map(|&v| (v.abs() as u32 % 256) as u8);
        write_grid(&p, &u).unwrap();
        prop_assert_eq!(read_grid_f32(&p).unwrap(), u.map(|&v| v as f32));
    }
}

/// A folder under the system temp dir for this test binary.
fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("snowscape-io-robust-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn npy_files_round_trip_and_path_readers_name_the_file() {
    let dims = Dims::new(3, 1, 2);
    let g = Grid3::from_vec(dims, vec![0.5, -2.0, 1e30, 0.0, 3.0, 7.25]).unwrap();
    let p = temp("g.npy");
    write_grid(&p, &g).unwrap();
    assert_eq!(read_grid_f32(&p).unwrap(), g);
    std::fs::write(&p, &npy_f4()[..70]).unwrap();
    let e = read_grid_f32(&p).unwrap_err().to_string();
    assert!(e.contains("g.npy"), "{e}");

    let m = temp("bad.glb");
    std::fs::write(&m, &glb()[..100]).unwrap();
    let e = read_mesh(&m).unwrap_err().to_string();
    assert!(e.contains("bad.glb") && e.contains("glTF"), "{e}");
    let h = temp("bad.png");
    std::fs::write(&h, &png16()[..40]).unwrap();
    let e = read_heightfield_png(&h).unwrap_err().to_string();
    assert!(e.contains("bad.png"), "{e}");
}

/// A regression file of `tests/fixtures/fuzz/`: its path and bytes.
fn fixture(name: &str) -> (PathBuf, Vec<u8>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/fuzz")
        .join(name);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    (path, bytes)
}

/// The message of reading a mesh regression file, which must be refused.
fn mesh_error(name: &str) -> String {
    let (path, bytes) = fixture(name);
    match read_mesh_bytes(&bytes, MeshFormat::Gltf, &path) {
        Ok(_) => panic!("{name}: accepted"),
        Err(e) => e.to_string(),
    }
}

// Found by `mutated_gltf_and_glb_are_read_or_refused` (gltf-json's validation indexed the
// accessors with the primitive's POSITION attribute unchecked).
#[test]
fn gltf_position_accessor_out_of_range_is_refused() {
    let e = mesh_error("gltf-position-accessor-out-of-range.gltf");
    assert!(
        e.contains("expected attribute accessors below 0, found 7"),
        "{e}"
    );
}

// Found by the `gltf` fuzz target: the crate subtracted 12 from a GLB's declared length.
#[test]
fn glb_length_below_its_header_is_refused() {
    let e = mesh_error("gltf-glb-length-below-header.glb");
    assert!(
        e.contains("expected a GLB length of at least 12 bytes"),
        "{e}"
    );
}

// Found by the `obj` fuzz target: tobj multiplied a negative or zero texture or normal
// index (`f 1/-11/1`, `f 1/1/-21`) without an overflow check. Those statements are not
// read any more, so the faces are read by their positions alone.
#[test]
fn obj_texture_and_normal_index_overflow_is_no_panic() {
    for name in [
        "obj-texcoord-index-overflow.obj",
        "obj-normal-index-overflow.obj",
    ] {
        let (path, bytes) = fixture(name);
        if let Err(e) = read_mesh_bytes(&bytes, MeshFormat::Obj, &path) {
            assert!(e.to_string().contains(name), "{e}");
        }
    }
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/-9/-9 2/0/0 3/1/1\n";
    let m = read_mesh_bytes(text.as_bytes(), MeshFormat::Obj, Path::new("t.obj")).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
}

// Found by reading the `gltf` crate's accessor reader, which trusts the file: it panics
// on FLOAT indices (`unreachable!`), on a stride shorter than an element (a short slice),
// on a count of 0 or offsets that overflow (overflow checks). Each is refused first.
#[test]
fn gltf_accessors_the_crate_would_misread_are_refused() {
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64(&gltf_buffer())
    );
    let good = gltf_json(Some(&uri));
    for (from, to, expect) in [
        (
            r#""componentType": 5123, "count": 36"#,
            r#""componentType": 5126, "count": 36"#,
            "",
        ),
        (
            r#"{"buffer": 0, "byteLength": 96}"#,
            r#"{"buffer": 0, "byteLength": 96, "byteStride": 4}"#,
            "",
        ),
        (
            r#""count": 8, "type": "VEC3",
    "min""#,
            r#""count": 0, "type": "VEC3",
    "min""#,
            "",
        ),
        (
            r#"{"buffer": 0, "byteOffset": 96, "byteLength": 72}"#,
            r#"{"buffer": 0, "byteOffset": 18446744073709551600, "byteLength": 72}"#,
            "",
        ),
        (
            r#""sparse": {"count": 2"#,
            r#""sparse": {"count": 9"#,
            "expected 1 to 8 sparse elements, found 9",
        ),
        (
            r#""values": {"bufferView": 0, "byteOffset": 24}"#,
            r#""values": {"bufferView": 0, "byteOffset": 90}"#,
            "sparse values",
        ),
    ] {
        assert!(good.contains(from), "{from}");
        let bad = good.replacen(from, to, 1);
        let e = read_mesh_bytes(bad.as_bytes(), MeshFormat::Gltf, Path::new("a.gltf"))
            .map(|m| format!("accepted {} triangles", m.triangles.len()))
            .unwrap_or_else(|e| e.to_string());
        assert!(
            e.starts_with("a.gltf: not a valid glTF file: "),
            "{to}: {e}"
        );
        assert!(e.contains(expect), "{to}: {e}");
    }
}

// Found by reading the code: the node hierarchy was followed as written, so a node with
// two parents was drawn twice, and a chain of such nodes 2^depth times.
#[test]
fn gltf_nodes_met_twice_are_refused() {
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64(&gltf_buffer())
    );
    let good = gltf_json(Some(&uri));
    let from = r#""children": [1]"#;
    assert!(good.contains(from));
    let bad = good.replacen(from, r#""children": [1, 1]"#, 1);
    let e = read_mesh_bytes(bad.as_bytes(), MeshFormat::Gltf, Path::new("n.gltf"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("found node 1 again"), "{e}");
    let dag = good.replacen(
        r#""scenes": [{"nodes": [0]}]"#,
        r#""scenes": [{"nodes": [0, 0]}]"#,
        1,
    );
    let e = read_mesh_bytes(dag.as_bytes(), MeshFormat::Gltf, Path::new("n.gltf"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("again"), "{e}");
}

// Found by reading the code: the `gltf` crate unwraps the UTF-8 decoding of a relative
// buffer URI's %-escapes.
#[test]
fn gltf_buffer_uri_escaping_no_utf8_is_refused() {
    let e = mesh_error("gltf-buffer-uri-not-utf8.gltf");
    assert!(
        e.contains("expected a URI whose %-escapes decode to UTF-8"),
        "{e}"
    );
}

// Found by reading the code: a buffer URI naming a device (`/dev/zero`) was read forever.
#[test]
fn gltf_buffer_naming_a_device_is_refused() {
    if !Path::new("/dev/zero").exists() {
        return;
    }
    for uri in [
        "/dev/zero",
        "file:///dev/zero",
        "../../../../../../../../dev/zero",
    ] {
        let p = temp("dev.gltf");
        let json = format!(
            r#"{{"asset": {{"version": "2.0"}}, "buffers": [{{"uri": "{uri}", "byteLength": 12}}]}}"#
        );
        std::fs::write(&p, json).unwrap();
        let e = read_mesh(&p).unwrap_err().to_string();
        assert!(
            e.contains("dev.gltf") && e.contains("to be a regular file"),
            "{uri}: {e}"
        );
    }
}

// Found by reading the code: a shape whose byte count overflows `usize` (a panic in
// builds with overflow checks, a wrapped size check without).
#[test]
fn npy_byte_count_overflow_is_refused() {
    let (_, bytes) = fixture("npy-byte-count-overflow.npy");
    let e = read_grid_f32_bytes(&bytes, "o.npy")
        .unwrap_err()
        .to_string();
    assert!(e.contains("bytes of data for shape"), "{e}");
}

// Found by reading the code: an element of 10^18 records without properties was skipped
// record by record.
#[test]
fn ply_element_without_properties_is_skipped_at_once() {
    let (path, bytes) = fixture("ply-element-without-properties.ply");
    let t = std::time::Instant::now();
    let m = read_mesh_bytes(&bytes, MeshFormat::Ply, &path).unwrap();
    assert_eq!(m.triangles.len(), 1);
    assert!(t.elapsed().as_secs() < 2);
}

/// Every regression file that cargo-fuzz (or review) found crashing before its fix is
/// read, or refused with a message naming it.
#[test]
fn fuzz_regressions_are_refused_cleanly() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/fuzz");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    for entry in entries {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let bytes = std::fs::read(&path).unwrap();
        let prefix = name.split('-').next().unwrap_or("");
        let shown = match prefix {
            "obj" | "ply" | "gltf" => {
                let f = MeshFormat::from_extension(prefix).unwrap();
                read_mesh_bytes(&bytes, f, &path)
                    .err()
                    .map(|e| e.to_string())
            }
            "heightfield_png" => read_heightfield_png_bytes(&bytes, &path)
                .err()
                .map(|e| e.to_string()),
            "npy" => read_grid_f32_bytes(&bytes, &name)
                .err()
                .map(|e| e.to_string()),
            _ => continue,
        };
        let Some(e) = shown else {
            continue;
        };
        assert!(
            e.contains(&name) && e.len() > name.len() + 10,
            "{name}: {e}"
        );
    }
}
