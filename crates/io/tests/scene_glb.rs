//! `scene_glb::write_scene_glb`: the file reads back through the `gltf` crate (which validates
//! the document) with every node's name, material, vertex count, bounds and unit normals; the
//! bytes are deterministic; empty meshes keep their named node; bad input is an error that
//! leaves no file.

use glam::Vec3;
use snowscape_core::TriMesh;
use snowscape_io::scene_glb::{GlbMaterial, GlbNode, write_scene_glb};
use std::path::PathBuf;

/// A fresh folder under the system temp dir, removed on drop.
struct TempDir(PathBuf);
impl TempDir {
    fn new(tag: &str) -> Self {
        let p =
            std::env::temp_dir().join(format!("snowscape-scene-glb-{tag}-{}", std::process::id()));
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

/// An axis-aligned box from `lo` to `hi`: 8 vertices, 12 outward triangles, no normals.
fn cuboid(lo: Vec3, hi: Vec3) -> TriMesh {
    let positions = (0..8)
        .map(|c| {
            Vec3::new(
                if c & 1 == 0 { lo.x } else { hi.x },
                if c & 2 == 0 { lo.y } else { hi.y },
                if c & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    let triangles = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    TriMesh {
        positions,
        normals: vec![],
        triangles,
    }
}

/// A bumpy open sheet (like the snow surface) with its own per-vertex normals.
fn sheet(n: u32) -> TriMesh {
    let mut m = TriMesh::default();
    for i in 0..=n {
        for k in 0..=n {
            let (x, z) = (i as f32 * 0.1 - 0.5, k as f32 * 0.1 - 0.5);
            m.positions
                .push(Vec3::new(x, 0.2 + 0.03 * (7.0 * x).sin() * z, z));
        }
    }
    for i in 0..n {
        for k in 0..n {
            let v = i * (n + 1) + k;
            m.triangles.push([v, v + 1, v + n + 1]);
            m.triangles.push([v + 1, v + n + 2, v + n + 1]);
        }
    }
    m.compute_normals();
    m
}

fn mat(name: &str, c: [f32; 3], roughness: f32, metallic: f32) -> GlbMaterial {
    GlbMaterial {
        name: name.into(),
        base_color: c,
        roughness,
        metallic,
    }
}

#[test]
fn scene_reads_back_with_names_materials_counts_and_bounds() {
    let dir = TempDir::new("read");
    let snow = sheet(10);
    let post = cuboid(Vec3::new(-0.1, 0.0, -0.1), Vec3::new(0.1, 0.9, 0.1));
    let rock = cuboid(Vec3::new(0.3, -0.05, 0.2), Vec3::new(0.55, 0.1, 0.45));
    let ground = cuboid(Vec3::new(-1.2, -0.05, -1.2), Vec3::new(1.2, 0.0, 1.2));
    let empty = TriMesh::default();
    let stone = mat("stone", [0.3, 0.3, 0.28], 0.8, 0.0);
    let nodes = [
        GlbNode {
            name: "snow",
            mesh: &snow,
            material: mat("snow", [0.90, 0.92, 0.95], 0.9, 0.0),
        },
        GlbNode {
            name: "post",
            mesh: &post,
            material: stone.clone(),
        },
        GlbNode {
            name: "lamp \"brass\"",
            mesh: &rock,
            material: mat("metal", [0.56, 0.57, 0.58], 0.35, 1.0),
        },
        GlbNode {
            name: "nothing",
            mesh: &empty,
            material: mat("unused", [0.1, 0.1, 0.1], 0.5, 0.0),
        },
        GlbNode {
            name: "ground",
            mesh: &ground,
            material: stone.clone(),
        },
    ];
    let p = dir.0.join("scene.glb");
    write_scene_glb(&p, &nodes).unwrap();
    // Only the file itself is left (the temporary was renamed).
    assert_eq!(std::fs::read_dir(&dir.0).unwrap().count(), 1);
    let bytes = std::fs::read(&p).unwrap();
    assert_eq!(&bytes[0..4], b"glTF");
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
        bytes.len()
    );

    let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
    assert_eq!(doc.as_json().asset.generator.as_deref(), Some("snowscape"));
    assert_eq!(doc.scenes().count(), 1);
    let scene = doc.default_scene().unwrap();
    let names: Vec<_> = scene
        .nodes()
        .map(|n| n.name().unwrap().to_string())
        .collect();
    assert_eq!(
        names,
        ["snow", "post", "lamp \"brass\"", "nothing", "ground"]
    );
    // Identical materials are shared; the empty node's is not written.
    let mat_names: Vec<_> = doc
        .materials()
        .map(|m| m.name().unwrap().to_string())
        .collect();
    assert_eq!(mat_names, ["snow", "stone", "metal"]);
    assert_eq!(doc.meshes().count(), 4);

    for (node, want) in scene.nodes().zip(&nodes) {
        // No transform: world coordinates as given.
        assert_eq!(
            node.transform().matrix(),
            gltf::scene::Transform::Decomposed {
                translation: [0.0; 3],
                rotation: [0.0, 0.0, 0.0, 1.0],
                scale: [1.0; 3],
            }
            .matrix()
        );
        let Some(mesh) = node.mesh() else {
            assert!(want.mesh.is_empty(), "{} lost its mesh", want.name);
            continue;
        };
        assert_eq!(mesh.name(), Some(want.name));
        let prims: Vec<_> = mesh.primitives().collect();
        assert_eq!(prims.len(), 1);
        let prim = &prims[0];
        assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles);
        let m = prim.material();
        assert_eq!(m.name(), Some(want.material.name.as_str()));
        let pbr = m.pbr_metallic_roughness();
        let [r, g, b] = want.material.base_color;
        assert_eq!(pbr.base_color_factor(), [r, g, b, 1.0]);
        assert_eq!(pbr.roughness_factor(), want.material.roughness);
        assert_eq!(pbr.metallic_factor(), want.material.metallic);

        let reader = prim.reader(|buf| Some(&buffers[buf.index()]));
        let pos: Vec<Vec3> = reader.read_positions().unwrap().map(Vec3::from).collect();
        assert_eq!(pos, want.mesh.positions, "{}", want.name);
        let bounds = prim.bounding_box();
        let wb = want.mesh.bounds();
        assert_eq!(Vec3::from(bounds.min), wb.min);
        assert_eq!(Vec3::from(bounds.max), wb.max);
        let normals: Vec<Vec3> = reader.read_normals().unwrap().map(Vec3::from).collect();
        assert_eq!(normals.len(), pos.len());
        assert!(normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
        if !want.mesh.normals.is_empty() {
            assert_eq!(normals, want.mesh.normals);
        }
        let idx: Vec<u32> = match reader.read_indices().unwrap() {
            gltf::mesh::util::ReadIndices::U32(it) => it.collect(),
            _ => panic!("indices are not u32"),
        };
        assert_eq!(idx, want.mesh.triangles.concat());
    }

    // Normals computed for the boxes point outward.
    let post_prim = doc.meshes().nth(1).unwrap().primitives().next().unwrap();
    let reader = post_prim.reader(|buf| Some(&buffers[buf.index()]));
    for (p, n) in reader
        .read_positions()
        .unwrap()
        .zip(reader.read_normals().unwrap())
    {
        let (p, n) = (Vec3::from(p), Vec3::from(n));
        assert!(n.dot(p - Vec3::new(0.0, 0.45, 0.0)) > 0.0);
    }

    // The declared bounds are the f32 extremes exactly, even read as f64.
    let jlen = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + jlen]).unwrap();
    let acc = &json["accessors"][0];
    let b = snow.bounds();
    for (i, (lo, hi)) in [(b.min.x, b.max.x), (b.min.y, b.max.y), (b.min.z, b.max.z)]
        .into_iter()
        .enumerate()
    {
        assert_eq!(acc["min"][i].as_f64().unwrap(), lo as f64);
        assert_eq!(acc["max"][i].as_f64().unwrap(), hi as f64);
    }

    // The same input gives the same bytes.
    let q = dir.0.join("again.glb");
    write_scene_glb(&q, &nodes).unwrap();
    assert_eq!(std::fs::read(&q).unwrap(), bytes);
}

#[test]
fn scenes_with_no_geometry_are_valid() {
    let dir = TempDir::new("empty");
    let p = dir.0.join("empty.glb");
    write_scene_glb(&p, &[]).unwrap();
    let (doc, _, _) = gltf::import(&p).unwrap();
    assert_eq!(doc.default_scene().unwrap().nodes().count(), 0);
    let e = TriMesh::default();
    write_scene_glb(
        &p,
        &[GlbNode {
            name: "snow",
            mesh: &e,
            material: mat("snow", [0.9, 0.92, 0.95], 0.9, 0.0),
        }],
    )
    .unwrap();
    let (doc, _, _) = gltf::import(&p).unwrap();
    let n = doc.default_scene().unwrap().nodes().next().unwrap();
    assert_eq!((n.name(), n.mesh().is_none()), (Some("snow"), true));
}

#[test]
fn bad_input_is_an_error_and_writes_nothing() {
    let dir = TempDir::new("bad");
    let good = cuboid(Vec3::ZERO, Vec3::ONE);
    let mut bad_index = good.clone();
    bad_index.triangles.push([0, 1, 8]);
    let mut nan = good.clone();
    nan.positions[3].y = f32::NAN;
    let ok = mat("stone", [0.3, 0.3, 0.3], 0.8, 0.0);
    let cases = [
        (&bad_index, ok.clone(), "names a vertex"),
        (&nan, ok.clone(), "not finite"),
        (&good, mat("x", [1.2, 0.0, 0.0], 0.5, 0.0), "within 0..1"),
        (
            &good,
            mat("x", [0.2, 0.2, 0.2], f32::NAN, 0.0),
            "within 0..1",
        ),
        (&good, mat("x", [0.2, 0.2, 0.2], 0.5, -0.1), "within 0..1"),
    ];
    for (i, (mesh, material, msg)) in cases.into_iter().enumerate() {
        let p = dir.0.join(format!("bad{i}.glb"));
        let e = write_scene_glb(
            &p,
            &[GlbNode {
                name: "thing",
                mesh,
                material,
            }],
        )
        .unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains(msg), "{e}");
        assert!(e.to_string().contains("thing"), "{e}");
        assert!(!p.exists());
    }
    assert_eq!(std::fs::read_dir(&dir.0).unwrap().count(), 0);
}
