//! Triangle meshes out: binary PLY, Wavefront OBJ and glTF 2.0 binary (GLB).
//!
//! Promises:
//! - PLY is exactly docs/design.md section 3's `snow_surface.ply`: binary little-endian, vertex
//!   properties float32 `x y z nx ny nz`, faces as `list uchar int vertex_indices`.
//! - OBJ has `v`, `vn` and `f a//a b//b c//c` lines (1-based indices).
//! - GLB is one scene, one node, one mesh with one triangle primitive: `POSITION` (with the
//!   `min`/`max` the spec requires), `NORMAL` (unit length) and `u32` indices, in one buffer
//!   of three 4-byte-aligned views; the JSON chunk is padded with spaces, the binary chunk
//!   with zeros.
//! - Positions are written as given (world coordinates, metres; glTF's +y up matches ours).
//!   Triangles stay counter-clockwise seen from outside, which all three formats expect.
//!   When the mesh has no normals (or not one per vertex) they are computed from the faces.
//! - Every file is written atomically ([`crate::atomic::write_atomic`]). Indices out of
//!   range, too large a mesh for the format, or an unknown extension are `InvalidInput`
//!   errors, never panics.

use crate::atomic::write_atomic;
use glam::Vec3;
use snowscape_core::TriMesh;
use std::borrow::Cow;
use std::io::{self, Write};
use std::path::Path;

/// Writes `mesh` in the format its extension names: `.ply`, `.obj` or `.glb` (any case).
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> io::Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("ply") => write_ply(path, mesh),
        Some("obj") => write_obj(path, mesh),
        Some("glb") => write_glb(path, mesh),
        _ => Err(invalid(format!(
            "cannot write a mesh to {}: the extension must be .ply, .obj or .glb",
            path.display()
        ))),
    }
}

/// Writes a binary little-endian PLY (docs/design.md section 3).
pub fn write_ply(path: &Path, mesh: &TriMesh) -> io::Result<()> {
    check_indices(mesh)?;
    if mesh.positions.len() > i32::MAX as usize {
        return Err(invalid("too many vertices for PLY int indices".into()));
    }
    let normals = normals_of(mesh);
    write_atomic(path, |w| {
        write!(
            w,
            "ply\nformat binary_little_endian 1.0\ncomment snowscape snow surface, world coordinates (m), +y up\n\
             element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
             property float nx\nproperty float ny\nproperty float nz\n\
             element face {}\nproperty list uchar int vertex_indices\nend_header\n",
            mesh.positions.len(),
            mesh.triangles.len()
        )?;
        let mut buf = Vec::with_capacity(1 << 16);
        for (p, n) in mesh.positions.iter().zip(normals.iter()) {
            for v in [p.x, p.y, p.z, n.x, n.y, n.z] {
                buf.extend_from_slice(&v.to_le_bytes());
            }
            flush_if_full(w, &mut buf)?;
        }
        for t in &mesh.triangles {
            buf.push(3u8);
            for &i in t {
                buf.extend_from_slice(&(i as i32).to_le_bytes());
            }
            flush_if_full(w, &mut buf)?;
        }
        w.write_all(&buf)
    })
}

/// Writes a Wavefront OBJ with per-vertex normals.
pub fn write_obj(path: &Path, mesh: &TriMesh) -> io::Result<()> {
    check_indices(mesh)?;
    let normals = normals_of(mesh);
    write_atomic(path, |w| {
        writeln!(w, "# snowscape snow surface, world coordinates (m), +y up")?;
        writeln!(
            w,
            "# {} vertices, {} triangles",
            mesh.positions.len(),
            mesh.triangles.len()
        )?;
        for p in &mesh.positions {
            writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
        }
        for n in normals.iter() {
            writeln!(w, "vn {} {} {}", n.x, n.y, n.z)?;
        }
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| i as u64 + 1);
            writeln!(w, "f {a}//{a} {b}//{b} {c}//{c}")?;
        }
        Ok(())
    })
}

/// glTF constants (glTF 2.0 specification, sections 3.6 and 4.4).
pub(crate) const GLB_MAGIC: u32 = 0x4654_6C67; // "glTF"
pub(crate) const CHUNK_JSON: u32 = 0x4E4F_534A; // "JSON"
pub(crate) const CHUNK_BIN: u32 = 0x004E_4942; // "BIN\0"
pub(crate) const FLOAT: u32 = 5126;
pub(crate) const UNSIGNED_INT: u32 = 5125;
pub(crate) const ARRAY_BUFFER: u32 = 34962;
pub(crate) const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// Writes a glTF 2.0 binary file (one scene, node, mesh and triangle primitive).
pub fn write_glb(path: &Path, mesh: &TriMesh) -> io::Result<()> {
    check_indices(mesh)?;
    let normals = normals_of(mesh);
    let (nv, nt) = (mesh.positions.len(), mesh.triangles.len());
    let pos_bytes = 12 * nv as u64;
    let idx_bytes = 12 * nt as u64;
    let bin_len = 2 * pos_bytes + idx_bytes; // every view is a multiple of 4 bytes
    let mut json = if nv == 0 || nt == 0 {
        // The spec forbids zero-count accessors: an empty mesh is a scene with an empty node.
        serde_json::json!({
            "asset": { "version": "2.0", "generator": "snowscape" },
            "scene": 0,
            "scenes": [{ "nodes": [0] }],
            "nodes": [{ "name": "snow_surface" }],
        })
    } else {
        let b = mesh.bounds();
        serde_json::json!({
            "asset": { "version": "2.0", "generator": "snowscape" },
            "scene": 0,
            "scenes": [{ "nodes": [0] }],
            "nodes": [{ "mesh": 0, "name": "snow_surface" }],
            "meshes": [{ "name": "snow_surface", "primitives": [{
                "attributes": { "POSITION": 0, "NORMAL": 1 }, "indices": 2, "mode": 4 }] }],
            "buffers": [{ "byteLength": bin_len }],
            "bufferViews": [
                { "buffer": 0, "byteOffset": 0, "byteLength": pos_bytes, "target": ARRAY_BUFFER },
                { "buffer": 0, "byteOffset": pos_bytes, "byteLength": pos_bytes, "target": ARRAY_BUFFER },
                { "buffer": 0, "byteOffset": 2 * pos_bytes, "byteLength": idx_bytes, "target": ELEMENT_ARRAY_BUFFER },
            ],
            "accessors": [
                { "bufferView": 0, "componentType": FLOAT, "count": nv, "type": "VEC3",
                  "min": [b.min.x, b.min.y, b.min.z], "max": [b.max.x, b.max.y, b.max.z] },
                { "bufferView": 1, "componentType": FLOAT, "count": nv, "type": "VEC3" },
                { "bufferView": 2, "componentType": UNSIGNED_INT, "count": 3 * nt, "type": "SCALAR" },
            ],
        })
    }
    .to_string()
    .into_bytes();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let has_bin = nv > 0 && nt > 0;
    let total = 12 + 8 + json.len() as u64 + if has_bin { 8 + bin_len } else { 0 };
    if total > u32::MAX as u64 {
        return Err(invalid(format!(
            "the mesh needs {total} bytes, more than a GLB file can hold (4 GiB)"
        )));
    }
    write_atomic(path, |w| {
        for v in [GLB_MAGIC, 2, total as u32, json.len() as u32, CHUNK_JSON] {
            w.write_all(&v.to_le_bytes())?;
        }
        w.write_all(&json)?;
        if has_bin {
            w.write_all(&(bin_len as u32).to_le_bytes())?;
            w.write_all(&CHUNK_BIN.to_le_bytes())?;
            let mut buf = Vec::with_capacity(1 << 16);
            put_mesh_bin(w, &mut buf, mesh, &normals)?;
            w.write_all(&buf)?;
        }
        Ok(())
    })
}

/// One mesh's part of a GLB binary chunk, in the order of its three views: positions,
/// normals (`f32` x y z each) and the `u32` indices, staged in `buf` and handed to `w` as
/// it fills.
pub(crate) fn put_mesh_bin(
    w: &mut impl Write,
    buf: &mut Vec<u8>,
    mesh: &TriMesh,
    normals: &[Vec3],
) -> io::Result<()> {
    for list in [&mesh.positions[..], normals] {
        for p in list {
            for v in [p.x, p.y, p.z] {
                buf.extend_from_slice(&v.to_le_bytes());
            }
            flush_if_full(w, buf)?;
        }
    }
    for t in &mesh.triangles {
        for &i in t {
            buf.extend_from_slice(&i.to_le_bytes());
        }
        flush_if_full(w, buf)?;
    }
    Ok(())
}

/// Hands a full staging buffer to the writer.
#[inline]
pub(crate) fn flush_if_full(w: &mut impl Write, buf: &mut Vec<u8>) -> io::Result<()> {
    if buf.len() >= 1 << 16 {
        w.write_all(buf)?;
        buf.clear();
    }
    Ok(())
}

pub(crate) fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// Every index must name a vertex.
pub(crate) fn check_indices(mesh: &TriMesh) -> io::Result<()> {
    let n = mesh.positions.len();
    match mesh
        .triangles
        .iter()
        .position(|t| t.iter().any(|&i| i as usize >= n))
    {
        Some(t) => Err(invalid(format!(
            "triangle {t} of the mesh names a vertex beyond its {n} vertices"
        ))),
        None => Ok(()),
    }
}

/// Unit normals, one per vertex: the mesh's own, or computed from the faces.
pub(crate) fn normals_of(mesh: &TriMesh) -> Cow<'_, [Vec3]> {
    if mesh.normals.len() == mesh.positions.len() && mesh.normals.iter().all(|n| n.is_finite()) {
        if mesh
            .normals
            .iter()
            .all(|n| (n.length_squared() - 1.0).abs() < 1e-3)
        {
            Cow::Borrowed(&mesh.normals)
        } else {
            Cow::Owned(
                mesh.normals
                    .iter()
                    .map(|n| n.normalize_or(Vec3::Y))
                    .collect(),
            )
        }
    } else {
        let mut m = TriMesh {
            positions: mesh.positions.clone(),
            normals: Vec::new(),
            triangles: mesh.triangles.clone(),
        };
        m.compute_normals();
        Cow::Owned(m.normals)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A fresh folder under the system temp dir, removed on drop.
    struct TempDir(PathBuf);
    impl TempDir {
        fn new(tag: &str) -> Self {
            let p = std::env::temp_dir()
                .join(format!("snowscape-mesh-out-{tag}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&p);
            std::fs::create_dir_all(&p).unwrap();
            Self(p)
        }
    }
    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    /// A unit cube, 8 vertices and 12 outward triangles, with normals.
    fn cube() -> TriMesh {
        let positions: Vec<Vec3> = (0..8)
            .map(|c| {
                Vec3::new((c & 1) as f32, (c >> 1 & 1) as f32, (c >> 2 & 1) as f32)
                    + Vec3::new(1.0, -2.0, 0.5)
            })
            .collect();
        let triangles = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6], // z faces
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7], // y faces
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5], // x faces
        ];
        let mut m = TriMesh {
            positions,
            normals: vec![],
            triangles,
        };
        m.compute_normals();
        m
    }

    fn f32_at(b: &[u8], at: usize) -> f32 {
        f32::from_le_bytes(b[at..at + 4].try_into().unwrap())
    }
    fn u32_at(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
    }

    /// A tiny reader for the PLY we write: header lines, then the binary body.
    fn read_ply(bytes: &[u8]) -> TriMesh {
        let end = bytes
            .windows(11)
            .position(|w| w == b"end_header\n")
            .unwrap()
            + 11;
        let header = std::str::from_utf8(&bytes[..end]).unwrap();
        let lines: Vec<&str> = header.lines().collect();
        assert_eq!(lines[0], "ply");
        assert_eq!(lines[1], "format binary_little_endian 1.0");
        let count = |el: &str| -> usize {
            lines
                .iter()
                .find_map(|l| l.strip_prefix(&format!("element {el} ")))
                .unwrap()
                .parse()
                .unwrap()
        };
        let props: Vec<&str> = lines
            .iter()
            .filter_map(|l| l.strip_prefix("property "))
            .collect();
        assert_eq!(
            props,
            [
                "float x",
                "float y",
                "float z",
                "float nx",
                "float ny",
                "float nz",
                "list uchar int vertex_indices"
            ]
        );
        let (nv, nf) = (count("vertex"), count("face"));
        let mut m = TriMesh::default();
        let mut at = end;
        for _ in 0..nv {
            let v: Vec<f32> = (0..6).map(|i| f32_at(bytes, at + 4 * i)).collect();
            m.positions.push(Vec3::new(v[0], v[1], v[2]));
            m.normals.push(Vec3::new(v[3], v[4], v[5]));
            at += 24;
        }
        for _ in 0..nf {
            assert_eq!(bytes[at], 3);
            m.triangles
                .push([0, 1, 2].map(|i| u32_at(bytes, at + 1 + 4 * i)));
            at += 13;
        }
        assert_eq!(at, bytes.len(), "no trailing bytes");
        m
    }

    /// A tiny reader for the OBJ we write.
    fn read_obj(text: &str) -> TriMesh {
        let mut m = TriMesh::default();
        let v3 = |s: &str| {
            let v: Vec<f32> = s.split_whitespace().map(|x| x.parse().unwrap()).collect();
            Vec3::new(v[0], v[1], v[2])
        };
        for l in text.lines() {
            if let Some(r) = l.strip_prefix("v ") {
                m.positions.push(v3(r));
            } else if let Some(r) = l.strip_prefix("vn ") {
                m.normals.push(v3(r));
            } else if let Some(r) = l.strip_prefix("f ") {
                let ids: Vec<u32> = r
                    .split_whitespace()
                    .map(|c| {
                        let (v, n) = c.split_once("//").unwrap();
                        assert_eq!(v, n);
                        v.parse::<u32>().unwrap() - 1
                    })
                    .collect();
                m.triangles.push([ids[0], ids[1], ids[2]]);
            }
        }
        m
    }

    #[test]
    fn ply_round_trips_exactly() {
        let dir = TempDir::new("ply");
        let m = cube();
        let p = dir.0.join("cube.ply");
        write_mesh(&p, &m).unwrap();
        assert_eq!(read_ply(&std::fs::read(&p).unwrap()), m);
        // Only the file itself is left in the folder (the temporary was renamed).
        assert_eq!(std::fs::read_dir(&dir.0).unwrap().count(), 1);
    }

    #[test]
    fn obj_round_trips_exactly() {
        let dir = TempDir::new("obj");
        let m = cube();
        let p = dir.0.join("cube.OBJ");
        write_mesh(&p, &m).unwrap();
        assert_eq!(read_obj(&std::fs::read_to_string(&p).unwrap()), m);
        // tobj reads it too, with the same triangles.
        let (models, _) = tobj::load_obj(
            &p,
            &tobj::LoadOptions {
                single_index: true,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(models[0].mesh.indices.len(), 36);
    }

    #[test]
    fn glb_is_valid_and_holds_the_mesh() {
        let dir = TempDir::new("glb");
        let m = cube();
        let p = dir.0.join("cube.glb");
        write_mesh(&p, &m).unwrap();
        let b = std::fs::read(&p).unwrap();
        // Header and chunk layout.
        assert_eq!(&b[0..4], b"glTF");
        assert_eq!(u32_at(&b, 4), 2);
        assert_eq!(u32_at(&b, 8) as usize, b.len());
        let jlen = u32_at(&b, 12) as usize;
        assert_eq!(u32_at(&b, 16), CHUNK_JSON);
        assert_eq!(jlen % 4, 0);
        let json: serde_json::Value = serde_json::from_slice(&b[20..20 + jlen]).unwrap();
        let bin_at = 20 + jlen;
        let blen = u32_at(&b, bin_at) as usize;
        assert_eq!(u32_at(&b, bin_at + 4), CHUNK_BIN);
        assert_eq!(blen % 4, 0);
        assert_eq!(bin_at + 8 + blen, b.len());
        let bin = &b[bin_at + 8..];
        // JSON: accessors, views and lengths agree.
        assert_eq!(json["buffers"][0]["byteLength"], blen);
        let acc = json["accessors"].as_array().unwrap();
        let views = json["bufferViews"].as_array().unwrap();
        assert_eq!(acc[0]["count"], 8);
        assert_eq!(acc[2]["count"], 36);
        assert_eq!(acc[2]["componentType"], UNSIGNED_INT);
        assert_eq!(acc[0]["min"], serde_json::json!([1.0, -2.0, 0.5]));
        assert_eq!(acc[0]["max"], serde_json::json!([2.0, -1.0, 1.5]));
        let mut end = 0;
        for (v, len) in views.iter().zip([96, 96, 144]) {
            assert_eq!(v["byteLength"], len);
            assert_eq!(v["byteOffset"], end);
            assert_eq!(v["byteOffset"].as_u64().unwrap() % 4, 0);
            end += len;
        }
        assert_eq!(end, blen);
        // Binary: positions and indices read back.
        for (i, p) in m.positions.iter().enumerate() {
            assert_eq!(
                Vec3::new(
                    f32_at(bin, 12 * i),
                    f32_at(bin, 12 * i + 4),
                    f32_at(bin, 12 * i + 8)
                ),
                *p
            );
        }
        for (t, tri) in m.triangles.iter().enumerate() {
            for (c, &i) in tri.iter().enumerate() {
                assert_eq!(u32_at(bin, 192 + 12 * t + 4 * c), i);
            }
        }
        // And the gltf crate accepts it (it validates the document).
        let g = gltf::Gltf::from_slice(&b).unwrap();
        let prim = g.meshes().next().unwrap().primitives().next().unwrap();
        assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles);
        assert_eq!(prim.indices().unwrap().count(), 36);
    }

    #[test]
    fn empty_mesh_writes_valid_files() {
        let dir = TempDir::new("empty");
        for ext in ["ply", "obj", "glb"] {
            let p = dir.0.join(format!("e.{ext}"));
            write_mesh(&p, &TriMesh::default()).unwrap();
        }
        let b = std::fs::read(dir.0.join("e.glb")).unwrap();
        assert_eq!(u32_at(&b, 8) as usize, b.len());
        gltf::Gltf::from_slice(&b).unwrap();
        assert!(
            read_ply(&std::fs::read(dir.0.join("e.ply")).unwrap())
                .positions
                .is_empty()
        );
    }

    #[test]
    fn missing_normals_are_computed_and_bad_input_is_an_error() {
        let dir = TempDir::new("bad");
        let mut m = cube();
        m.normals.clear();
        let p = dir.0.join("n.ply");
        write_ply(&p, &m).unwrap();
        let back = read_ply(&std::fs::read(&p).unwrap());
        // Corner normals point away from the cube centre.
        let c = Vec3::new(1.5, -1.5, 1.0);
        for (p, n) in back.positions.iter().zip(&back.normals) {
            assert!(n.dot(*p - c) > 0.0);
        }
        let e = write_mesh(&dir.0.join("x.stl"), &m).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains(".ply, .obj or .glb"));
        m.triangles.push([0, 1, 99]);
        for ext in ["ply", "obj", "glb"] {
            let e = write_mesh(&dir.0.join(format!("b.{ext}")), &m).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
            assert!(!dir.0.join(format!("b.{ext}")).exists());
        }
    }
}
