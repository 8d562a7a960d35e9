//! glTF 2.0 (`.gltf` with external or embedded buffers, or binary `.glb`) via the `gltf`
//! crate: every mesh primitive of the default scene (or of the first scene; or every mesh
//! untransformed when the file has no scene), node transforms applied, triangle lists, strips
//! and fans; points and lines are skipped.

use super::ParseError;
use glam::{Mat4, Vec3};
use snowscape_core::TriMesh;
use std::path::Path;

/// Deepest node hierarchy followed (guards against absurd or cyclic files).
const MAX_DEPTH: usize = 256;

/// Parses glTF JSON or GLB bytes; `base` resolves relative buffer URIs.
pub(crate) fn parse(bytes: &[u8], base: Option<&Path>) -> Result<TriMesh, ParseError> {
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice(bytes).map_err(|e| format!("expected glTF JSON or GLB: {e}"))?;
    let base = base.map(|b| {
        if b.as_os_str().is_empty() {
            Path::new(".")
        } else {
            b
        }
    });
    let buffers = gltf::import_buffers(&document, base, blob).map_err(|e| match e {
        gltf::Error::Io(io) => ParseError::Io(io),
        e => ParseError::Corrupt(format!("expected readable buffers: {e}")),
    })?;
    let data: Vec<&[u8]> = buffers.iter().map(|b| &b.0[..]).collect();
    let mut mesh = TriMesh::default();
    let scene = document
        .default_scene()
        .or_else(|| document.scenes().next());
    match scene {
        Some(scene) => {
            for node in scene.nodes() {
                add_node(&node, Mat4::IDENTITY, &data, &mut mesh, 0)?;
            }
        }
        None => {
            for m in document.meshes() {
                add_mesh(&m, Mat4::IDENTITY, &data, &mut mesh)?;
            }
        }
    }
    Ok(mesh)
}

/// Adds a node's mesh and its children's, with `parent` the accumulated world matrix.
fn add_node(
    node: &gltf::Node,
    parent: Mat4,
    data: &[&[u8]],
    out: &mut TriMesh,
    depth: usize,
) -> Result<(), ParseError> {
    if depth > MAX_DEPTH {
        return Err(format!("expected a node hierarchy at most {MAX_DEPTH} deep").into());
    }
    let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
    if let Some(m) = node.mesh() {
        add_mesh(&m, world, data, out)?;
    }
    for child in node.children() {
        add_node(&child, world, data, out, depth + 1)?;
    }
    Ok(())
}

/// Adds every triangle primitive of a mesh, transformed by `world`.
fn add_mesh(
    m: &gltf::Mesh,
    world: Mat4,
    data: &[&[u8]],
    out: &mut TriMesh,
) -> Result<(), ParseError> {
    // A mirroring transform turns counter-clockwise triangles clockwise: swap two corners.
    let flip = world.determinant() < 0.0;
    for prim in m.primitives() {
        let reader = prim.reader(|b| data.get(b.index()).copied());
        let positions: Vec<Vec3> = match reader.read_positions() {
            Some(it) => it.map(|p| world.transform_point3(Vec3::from(p))).collect(),
            None => {
                return Err(format!(
                    "mesh {} primitive {}: expected a readable POSITION accessor",
                    m.index(),
                    prim.index()
                )
                .into());
            }
        };
        let n = positions.len() as u32;
        let indices: Vec<u32> = match reader.read_indices() {
            Some(it) => it.into_u32().collect(),
            None if prim.indices().is_some() => {
                return Err(format!(
                    "mesh {} primitive {}: expected readable indices",
                    m.index(),
                    prim.index()
                )
                .into());
            }
            None => (0..n).collect(),
        };
        let tris: Vec<[u32; 3]> = match prim.mode() {
            gltf::mesh::Mode::Triangles => indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
            gltf::mesh::Mode::TriangleStrip => (2..indices.len())
                .map(|i| {
                    let (a, b, c) = (indices[i - 2], indices[i - 1], indices[i]);
                    if i % 2 == 0 { [a, b, c] } else { [b, a, c] }
                })
                .collect(),
            gltf::mesh::Mode::TriangleFan => (2..indices.len())
                .map(|i| [indices[0], indices[i - 1], indices[i]])
                .collect(),
            _ => continue,
        };
        if let Some(t) = tris.iter().find(|t| t.iter().any(|&i| i >= n)) {
            return Err(format!(
                "mesh {} primitive {}: expected indices below {n}, found {t:?}",
                m.index(),
                prim.index()
            )
            .into());
        }
        let base = out.positions.len() as u32;
        out.positions.extend(positions);
        out.triangles.extend(tris.into_iter().map(|[a, b, c]| {
            if flip {
                [a + base, c + base, b + base]
            } else {
                [a + base, b + base, c + base]
            }
        }));
    }
    Ok(())
}
