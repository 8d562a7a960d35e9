//! glTF 2.0 binary (GLB) scenes out: the snow surface, the ground and every obstacle as
//! separate named meshes, each with its own metallic-roughness material, in one file that
//! Blender (File > Import > glTF 2.0) and other tools open as a scene.
//!
//! Promises:
//! - One scene (`scene` 0) whose root nodes are the given [`GlbNode`]s, in order. Each node
//!   and its mesh carry the node's name; names are written as given (glTF allows repeats,
//!   importers such as Blender then add `.001`).
//! - Each non-empty mesh is one triangle primitive (`mode` 4) with `POSITION` (with the
//!   `min`/`max` the spec requires, exactly the extremes of the stored `f32` values),
//!   `NORMAL` (unit length: the mesh's own when it has one per vertex, otherwise
//!   area-weighted from the faces) and `u32` indices, each in its own 4-byte-aligned view of
//!   the one buffer. Triangles stay counter-clockwise seen from outside.
//! - An empty mesh (no triangles or no vertices) is not an error: its node is still written,
//!   named, without a mesh (the spec forbids zero-count accessors), so importers show an empty
//!   placeholder of that name and no geometry.
//! - One material per distinct [`GlbMaterial`] (identical ones, name included, are shared):
//!   `pbrMetallicRoughness` with `baseColorFactor` = linear RGB and alpha 1, `roughnessFactor`,
//!   `metallicFactor`; single-sided. Materials of empty nodes are not written.
//! - Coordinates are written as given: world coordinates in metres, +y up, which is glTF's
//!   convention, so there is no node transform. Blender's importer turns +y up into its +z up
//!   as Blender (x, y, z) = glTF (x, −z, y), at scale 1.
//! - `asset.generator` is `"snowscape"`. The same input gives the same bytes (no time stamps,
//!   no hash-ordered maps; bounds printed as the exact `f32` values widened to `f64`,
//!   material factors by their shortest round-trip form).
//! - The file is written atomically ([`crate::atomic::write_atomic`]). Indices out of range,
//!   non-finite positions or material values, a colour, roughness or metallic outside 0..1,
//!   or more than a GLB can hold (4 GiB) are `InvalidInput` errors, never panics.

use crate::atomic::write_atomic;
use crate::mesh_out::{
    ARRAY_BUFFER, CHUNK_BIN, CHUNK_JSON, ELEMENT_ARRAY_BUFFER, FLOAT, GLB_MAGIC, UNSIGNED_INT,
    check_indices, invalid, normals_of, put_mesh_bin,
};
use serde_json::{Value, json};
use snowscape_core::TriMesh;
use std::io::{self, Write};
use std::path::Path;

/// A material for a glTF scene (metallic-roughness PBR).
#[derive(Clone, Debug, PartialEq)]
pub struct GlbMaterial {
    /// The material's name in the file (Blender's material name).
    pub name: String,
    /// Base colour, linear RGB, each 0..1 (glTF's `baseColorFactor`, alpha 1).
    pub base_color: [f32; 3],
    /// Perceptual roughness, 0 (mirror) .. 1 (matte).
    pub roughness: f32,
    /// Metalness, 0 (dielectric) .. 1 (metal).
    pub metallic: f32,
}

/// One named mesh of a scene.
#[derive(Clone, Debug)]
pub struct GlbNode<'a> {
    /// The node's and its mesh's name (Blender's object and mesh name).
    pub name: &'a str,
    /// The geometry, world coordinates in metres, +y up.
    pub mesh: &'a TriMesh,
    /// Its material.
    pub material: GlbMaterial,
}

/// A bound as JSON: the `f32` widened exactly, so the declared `min`/`max` equal the data
/// whether a reader compares them in `f32` or in `f64`.
fn exact(x: f32) -> Value {
    json!(x as f64)
}

/// A factor as JSON, printed by the shortest form that reads back as the same `f32`.
fn num(x: f32) -> Value {
    // Display of an f32 is its shortest round-trip form; as f64 it prints the same digits.
    let v: f64 = x.to_string().parse().expect("an f32 prints as a number");
    json!(v)
}

fn check_material(node: &GlbNode<'_>) -> io::Result<()> {
    let m = &node.material;
    let ok = |x: f32| x.is_finite() && (0.0..=1.0).contains(&x);
    if !m.base_color.iter().all(|&c| ok(c)) || !ok(m.roughness) || !ok(m.metallic) {
        return Err(invalid(format!(
            "material '{}' of node '{}': base colour, roughness and metallic must each be \
             within 0..1 (found {:?}, {}, {})",
            m.name, node.name, m.base_color, m.roughness, m.metallic
        )));
    }
    Ok(())
}

/// Writes `nodes` as one glTF 2.0 binary scene at `path` (see the module's promises).
pub fn write_scene_glb(path: &Path, nodes: &[GlbNode<'_>]) -> io::Result<()> {
    for n in nodes {
        check_indices(n.mesh).map_err(|e| invalid(format!("mesh '{}': {e}", n.name)))?;
        if let Some(i) = n.mesh.positions.iter().position(|p| !p.is_finite()) {
            return Err(invalid(format!(
                "mesh '{}': vertex {i} is not finite ({})",
                n.name, n.mesh.positions[i]
            )));
        }
        check_material(n)?;
    }

    let mut materials: Vec<&GlbMaterial> = Vec::new();
    let mut json_nodes = Vec::with_capacity(nodes.len());
    let mut meshes = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    // Per written mesh: its normals (borrowed or computed) in buffer order.
    let mut written = Vec::new();
    let mut offset: u64 = 0;
    for n in nodes {
        let (nv, nt) = (n.mesh.positions.len(), n.mesh.triangles.len());
        if nv == 0 || nt == 0 {
            json_nodes.push(json!({ "name": n.name }));
            continue;
        }
        let material = match materials.iter().position(|&m| *m == n.material) {
            Some(i) => i,
            None => {
                materials.push(&n.material);
                materials.len() - 1
            }
        };
        let b = n.mesh.bounds();
        let (vb, ib) = (12 * nv as u64, 12 * nt as u64);
        let v0 = views.len();
        for (len, target) in [
            (vb, ARRAY_BUFFER),
            (vb, ARRAY_BUFFER),
            (ib, ELEMENT_ARRAY_BUFFER),
        ] {
            views.push(
                json!({ "buffer": 0, "byteOffset": offset, "byteLength": len, "target": target }),
            );
            offset += len; // every view is a multiple of 4 bytes long
        }
        let a0 = accessors.len();
        accessors.push(
            json!({ "bufferView": v0, "componentType": FLOAT, "count": nv, "type": "VEC3",
            "min": [exact(b.min.x), exact(b.min.y), exact(b.min.z)],
            "max": [exact(b.max.x), exact(b.max.y), exact(b.max.z)] }),
        );
        accessors.push(
            json!({ "bufferView": v0 + 1, "componentType": FLOAT, "count": nv, "type": "VEC3" }),
        );
        accessors.push(json!({ "bufferView": v0 + 2, "componentType": UNSIGNED_INT, "count": 3 * nt, "type": "SCALAR" }));
        json_nodes.push(json!({ "name": n.name, "mesh": meshes.len() }));
        meshes.push(json!({ "name": n.name, "primitives": [{
            "attributes": { "POSITION": a0, "NORMAL": a0 + 1 }, "indices": a0 + 2,
            "material": material, "mode": 4 }] }));
        written.push((n.mesh, normals_of(n.mesh)));
    }
    let bin_len = offset;

    let mut doc = json!({
        "asset": { "version": "2.0", "generator": "snowscape" },
        "scene": 0,
        "scenes": [{ "name": "snowscape", "nodes": (0..nodes.len()).collect::<Vec<_>>() }],
        "nodes": json_nodes,
    });
    if !meshes.is_empty() {
        let mats: Vec<Value> = materials
            .iter()
            .map(|m| {
                let [r, g, b] = m.base_color;
                json!({ "name": m.name, "pbrMetallicRoughness": {
                    "baseColorFactor": [num(r), num(g), num(b), 1.0],
                    "metallicFactor": num(m.metallic), "roughnessFactor": num(m.roughness) } })
            })
            .collect();
        doc["materials"] = Value::Array(mats);
        doc["meshes"] = Value::Array(meshes);
        doc["buffers"] = json!([{ "byteLength": bin_len }]);
        doc["bufferViews"] = Value::Array(views);
        doc["accessors"] = Value::Array(accessors);
    }
    let mut json = doc.to_string().into_bytes();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let has_bin = bin_len > 0;
    let total = 12 + 8 + json.len() as u64 + if has_bin { 8 + bin_len } else { 0 };
    if total > u32::MAX as u64 {
        return Err(invalid(format!(
            "the scene needs {total} bytes, more than a GLB file can hold (4 GiB)"
        )));
    }

    write_atomic(path, |w| {
        for v in [GLB_MAGIC, 2, total as u32, json.len() as u32, CHUNK_JSON] {
            w.write_all(&v.to_le_bytes())?;
        }
        w.write_all(&json)?;
        if !has_bin {
            return Ok(());
        }
        w.write_all(&(bin_len as u32).to_le_bytes())?;
        w.write_all(&CHUNK_BIN.to_le_bytes())?;
        let mut buf = Vec::with_capacity(1 << 16);
        for (mesh, normals) in &written {
            put_mesh_bin(w, &mut buf, mesh, normals)?;
        }
        w.write_all(&buf)
    })
}
