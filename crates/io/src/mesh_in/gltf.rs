//! glTF 2.0 (`.gltf` with external or embedded buffers, or binary `.glb`) via the `gltf`
//! crate: every mesh primitive of the default scene (or of the first scene; or every mesh
//! untransformed when the file has no scene), node transforms applied, triangle lists, strips
//! and fans; points and lines are skipped.
//!
//! The `gltf` crate's accessor reader trusts the file (it slices with unchecked offsets,
//! strides and counts, and panics on index types it does not expect), so every accessor
//! is checked here against the buffers actually present before it is read.

use super::ParseError;
use glam::{Mat4, Vec3};
use snowscape_core::TriMesh;
use std::path::Path;

/// Deepest node hierarchy followed (guards against absurd or cyclic files).
const MAX_DEPTH: usize = 256;

/// Parses glTF JSON or GLB bytes; `base` resolves relative buffer URIs.
pub(crate) fn parse(bytes: &[u8], base: Option<&Path>) -> Result<TriMesh, ParseError> {
    let not_gltf = |e: gltf::Error| format!("expected glTF JSON or GLB: {e}");
    // The crate subtracts the header's size from the GLB's declared length unchecked.
    if let Some(h) = bytes.strip_prefix(b"glTF")
        && let Some(len) = h.get(4..8)
    {
        let len = u32::from_le_bytes([len[0], len[1], len[2], len[3]]);
        if len < 12 {
            return Err(format!(
                "expected a GLB length of at least 12 bytes (its header), found {len}"
            )
            .into());
        }
    }
    // Validation is run after our own index check: the crate's validation indexes the
    // accessors by each primitive's POSITION attribute without checking it.
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(not_gltf)?;
    let json = document.into_json();
    check_attribute_indices(&json)?;
    let document = gltf::Document::from_json(json).map_err(not_gltf)?;
    let base = base.map(|b| {
        if b.as_os_str().is_empty() {
            Path::new(".")
        } else {
            b
        }
    });
    check_buffer_uris(&document, base)?;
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
            let mut seen = vec![false; document.nodes().len()];
            for node in scene.nodes() {
                add_node(&node, Mat4::IDENTITY, &data, &mut mesh, &mut seen, 0)?;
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
    seen: &mut [bool],
    depth: usize,
) -> Result<(), ParseError> {
    if depth > MAX_DEPTH {
        return Err(format!("expected a node hierarchy at most {MAX_DEPTH} deep").into());
    }
    // The hierarchy is a set of disjoint trees: a node met twice (a cycle, or a node with
    // two parents) would be drawn twice, or exponentially often.
    match seen.get_mut(node.index()) {
        Some(s) if !*s => *s = true,
        _ => {
            return Err(format!(
                "expected each node once in the scene's hierarchy, found node {} again",
                node.index()
            )
            .into());
        }
    }
    let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
    if let Some(m) = node.mesh() {
        add_mesh(&m, world, data, out)?;
    }
    for child in node.children() {
        add_node(&child, world, data, out, seen, depth + 1)?;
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
        let at = |what: String| format!("mesh {} primitive {}: {what}", m.index(), prim.index());
        if let Some(a) = prim.get(&gltf::Semantic::Positions) {
            check_accessor(&a, data, true).map_err(at)?;
        }
        if let Some(a) = prim.indices() {
            check_accessor(&a, data, false).map_err(at)?;
        }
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

/// Refuses primitive attributes that name an accessor the file does not have.
fn check_attribute_indices(json: &gltf::json::Root) -> Result<(), ParseError> {
    let n = json.accessors.len();
    for (mi, m) in json.meshes.iter().enumerate() {
        for (pi, p) in m.primitives.iter().enumerate() {
            if let Some(i) = p.attributes.values().map(|i| i.value()).find(|&i| i >= n) {
                return Err(format!(
                    "mesh {mi} primitive {pi}: expected attribute accessors below {n}, \
                     found {i}"
                )
                .into());
            }
        }
    }
    Ok(())
}

/// Checks buffer URIs before the `gltf` crate reads them: a relative URI's %-escapes must
/// decode to UTF-8 (the crate unwraps that decoding), and a file a URI names (with `base`
/// given; without, the crate refuses them) must be a regular file, not a device such as
/// `/dev/zero` that would be read forever.
fn check_buffer_uris(document: &gltf::Document, base: Option<&Path>) -> Result<(), ParseError> {
    for b in document.buffers() {
        let gltf::buffer::Source::Uri(uri) = b.source() else {
            continue;
        };
        let file = if let Some(rest) = uri.strip_prefix("file:") {
            Path::new(rest.strip_prefix("//").unwrap_or(rest)).to_path_buf()
        } else if uri.contains(':') {
            continue;
        } else {
            let decoded = percent_decode(uri);
            let Ok(decoded) = String::from_utf8(decoded) else {
                return Err(format!(
                    "buffer {}: expected a URI whose %-escapes decode to UTF-8, found {uri:?}",
                    b.index()
                )
                .into());
            };
            match base {
                Some(base) => base.join(decoded),
                None => continue,
            }
        };
        if base.is_some() && file.exists() && !file.is_file() {
            return Err(format!(
                "buffer {}: expected {} to be a regular file",
                b.index(),
                file.display()
            )
            .into());
        }
    }
    Ok(())
}

/// `%XX` escapes decoded to bytes; anything else kept as it is.
fn percent_decode(s: &str) -> Vec<u8> {
    let bytes = s.as_bytes();
    let hex = |c: Option<&u8>| c.and_then(|&c| (c as char).to_digit(16));
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match (bytes[i], hex(bytes.get(i + 1)), hex(bytes.get(i + 2))) {
            (b'%', Some(h), Some(l)) => {
                out.push((h * 16 + l) as u8);
                i += 3;
            }
            (c, _, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    out
}

/// Checks that an accessor can be read safely by the `gltf` crate: the element type it is
/// read as (`position`: float VEC3, else unsigned byte/short/int SCALAR indices), at least
/// one element, strides no shorter than an element, and every byte range (accessor in view,
/// view in buffer, sparse indices and values) inside the buffer data present.
fn check_accessor(a: &gltf::Accessor, data: &[&[u8]], position: bool) -> Result<(), String> {
    use gltf::accessor::{DataType, Dimensions};
    let i = a.index();
    let ok_type = if position {
        a.data_type() == DataType::F32 && a.dimensions() == Dimensions::Vec3
    } else {
        matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
            && a.dimensions() == Dimensions::Scalar
    };
    if !ok_type {
        let want = if position {
            "FLOAT VEC3 positions"
        } else {
            "UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT SCALAR indices"
        };
        return Err(format!(
            "accessor {i}: expected {want}, found {:?} {:?}",
            a.data_type(),
            a.dimensions()
        ));
    }
    let count = a.count();
    if count == 0 {
        return Err(format!(
            "accessor {i}: expected at least one element, found 0"
        ));
    }
    let elem = a.size();
    match a.view() {
        Some(view) => check_range(&view, a.offset(), count, elem, data)
            .map_err(|e| format!("accessor {i}: {e}"))?,
        None if a.sparse().is_some() => {
            return Err(format!(
                "accessor {i}: expected a bufferView (sparse accessors without one are not read)"
            ));
        }
        None => {}
    }
    if let Some(sparse) = a.sparse() {
        let n = sparse.count();
        if n == 0 || n > count {
            return Err(format!(
                "accessor {i}: expected 1 to {count} sparse elements, found {n}"
            ));
        }
        let idx = sparse.indices();
        check_range(&idx.view(), idx.offset(), n, idx.index_type().size(), data)
            .map_err(|e| format!("accessor {i} sparse indices: {e}"))?;
        let val = sparse.values();
        check_range(&val.view(), val.offset(), n, elem, data)
            .map_err(|e| format!("accessor {i} sparse values: {e}"))?;
    }
    Ok(())
}

/// Checks that `count` elements of `elem` bytes from `offset` in `view` (at the view's
/// stride) lie inside the view, and the view inside its buffer's data.
fn check_range(
    view: &gltf::buffer::View,
    offset: usize,
    count: usize,
    elem: usize,
    data: &[&[u8]],
) -> Result<(), String> {
    let buffer = data.get(view.buffer().index()).ok_or_else(|| {
        format!(
            "expected buffer {} to be loaded for view {}",
            view.buffer().index(),
            view.index()
        )
    })?;
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|e| e > buffer.len()) {
        return Err(format!(
            "expected view {} ({} bytes from {}) inside buffer {} of {} bytes",
            view.index(),
            view.length(),
            view.offset(),
            view.buffer().index(),
            buffer.len()
        ));
    }
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return Err(format!(
            "expected view {} to have a byte stride of at least {elem}, found {stride}",
            view.index()
        ));
    }
    let end = stride
        .checked_mul(count - 1)
        .and_then(|v| v.checked_add(offset))
        .and_then(|v| v.checked_add(elem));
    if end.is_none_or(|e| e > view.length()) {
        return Err(format!(
            "expected {count} elements of {elem} bytes from byte {offset} (stride {stride}) \
             inside view {} of {} bytes",
            view.index(),
            view.length()
        ));
    }
    Ok(())
}
