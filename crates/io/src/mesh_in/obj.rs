//! Wavefront OBJ via `tobj`: all objects and groups, polygons triangulated, materials ignored.

use super::ParseError;
use glam::Vec3;
use snowscape_core::TriMesh;

/// Parses OBJ text into one triangle mesh (all models concatenated).
// tobj's `merging`/`use_f64` features may be switched on elsewhere in a build, so the struct
// update and the casts are kept on purpose.
#[allow(clippy::needless_update, clippy::unnecessary_cast)]
pub(crate) fn parse(bytes: &[u8]) -> Result<TriMesh, ParseError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let bytes = positions_and_faces_only(bytes);
    let mut reader = std::io::BufReader::new(&bytes[..]);
    // Materials are not needed; a missing .mtl must not fail the geometry.
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| format!("expected OBJ statements: {e}"))?;
    let mut mesh = TriMesh::default();
    for model in &models {
        let m = &model.mesh;
        if m.positions.len() % 3 != 0 || m.indices.len() % 3 != 0 {
            return Err(format!(
                "object {:?}: expected whole xyz triples and triangles",
                model.name
            )
            .into());
        }
        let base = mesh.positions.len() as u32;
        let n = (m.positions.len() / 3) as u32;
        mesh.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)),
        );
        for t in m.indices.chunks_exact(3) {
            if t.iter().any(|&i| i >= n) {
                return Err(format!(
                    "object {:?}: expected face indices below {n}, found {t:?}",
                    model.name
                )
                .into());
            }
            mesh.triangles.push([t[0] + base, t[1] + base, t[2] + base]);
        }
    }
    Ok(mesh)
}

/// The OBJ text without its texture-coordinate and normal statements (`vt`, `vn`), which a
/// triangle mesh does not need: `tobj` multiplies a face's texture or normal index (a
/// negative or zero index becomes a huge one) without an overflow check, a panic in builds
/// with overflow checks, and reads a wrong element without. Lines are told apart as `tobj`
/// does (on `\n`, words split at Unicode whitespace); a line that is not UTF-8 is kept, for
/// `tobj` to refuse.
fn positions_and_faces_only(bytes: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(bytes.len());
    for line in bytes.split_inclusive(|&b| b == b'\n') {
        let first = std::str::from_utf8(line)
            .ok()
            .and_then(|l| l.split_whitespace().next());
        if !matches!(first, Some("vt" | "vn")) {
            out.extend_from_slice(line);
        }
    }
    out
}
