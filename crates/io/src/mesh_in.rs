//! Reading obstacle meshes: Wavefront OBJ, glTF 2.0 (`.gltf` + buffers, or `.glb`) and PLY
//! (ASCII, binary little- and big-endian).
//!
//! Promise: [`read_mesh`] (and [`read_mesh_bytes`], the same for bytes in memory) returns a
//! triangle mesh (polygons fan-triangulated, glTF node transforms applied, no normals) or a
//! [`MeshReadError`] that names the file and says what was wrong. It never panics on corrupt
//! input (`fuzz/` fuzzes it), and a file without any triangle is an error. Every index is
//! checked against the vertex count and every position is finite.

mod gltf;
mod obj;
mod ply;
#[cfg(test)]
mod tests;

use snowscape_core::TriMesh;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a mesh file could not be read.
#[derive(Debug, Error)]
pub enum MeshReadError {
    /// The extension names no format we read.
    #[error("{}: unknown mesh format {ext:?}; expected a .obj, .gltf, .glb or .ply file", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// Its extension (empty when it has none).
        ext: String,
    },
    /// The file (or a buffer it refers to) could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The file's content is not a valid mesh of its format.
    #[error("{}: not a valid {format} file: {what}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// `"OBJ"`, `"glTF"` or `"PLY"`.
        format: &'static str,
        /// What was expected and what was found.
        what: String,
    },
    /// The file parsed but holds no triangle.
    #[error("{}: the mesh has no triangles", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
}

/// What a format parser reports: either an I/O error (of a referenced file) or a message.
pub(crate) enum ParseError {
    Io(std::io::Error),
    Corrupt(String),
}

impl From<String> for ParseError {
    fn from(s: String) -> Self {
        ParseError::Corrupt(s)
    }
}

impl From<&str> for ParseError {
    fn from(s: &str) -> Self {
        ParseError::Corrupt(s.to_string())
    }
}

/// A mesh file format the reader knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ text.
    Obj,
    /// glTF 2.0: `.gltf` JSON or binary `.glb` (told apart by content).
    Gltf,
    /// PLY, ASCII or binary.
    Ply,
}

impl MeshFormat {
    /// The format a file extension names (case-insensitive, without the dot): `obj`,
    /// `gltf` or `glb`, `ply`; `None` for any other.
    pub fn from_extension(ext: &str) -> Option<MeshFormat> {
        match ext.to_ascii_lowercase().as_str() {
            "obj" => Some(MeshFormat::Obj),
            "gltf" | "glb" => Some(MeshFormat::Gltf),
            "ply" => Some(MeshFormat::Ply),
            _ => None,
        }
    }

    /// The name used in messages: `"OBJ"`, `"glTF"` or `"PLY"`.
    fn name(self) -> &'static str {
        match self {
            MeshFormat::Obj => "OBJ",
            MeshFormat::Gltf => "glTF",
            MeshFormat::Ply => "PLY",
        }
    }
}

/// Reads a triangle mesh from an OBJ, glTF/GLB or PLY file, chosen by extension
/// (case-insensitive). Positions are in the file's units and frame (glTF: after node
/// transforms of the default scene); normals are left empty.
pub fn read_mesh(path: &Path) -> Result<TriMesh, MeshReadError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let Some(format) = MeshFormat::from_extension(ext) else {
        return Err(MeshReadError::UnknownFormat {
            path: path.to_path_buf(),
            ext: ext.to_ascii_lowercase(),
        });
    };
    let bytes = std::fs::read(path).map_err(|source| MeshReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let base = Some(path.parent().unwrap_or(Path::new("")));
    parse_mesh(&bytes, format, path, base)
}

/// Reads a triangle mesh from bytes in memory, with the same promise as [`read_mesh`];
/// `name` names the input in error messages. A glTF file must carry its buffers
/// (`data:` URIs or a GLB's binary chunk): a reference to another file is an error.
pub fn read_mesh_bytes(
    bytes: &[u8],
    format: MeshFormat,
    name: &Path,
) -> Result<TriMesh, MeshReadError> {
    parse_mesh(bytes, format, name, None)
}

/// Parses and validates; `base` is the folder a glTF's buffer files are read from (`None`:
/// none are).
fn parse_mesh(
    bytes: &[u8],
    format: MeshFormat,
    path: &Path,
    base: Option<&Path>,
) -> Result<TriMesh, MeshReadError> {
    let parsed = match format {
        MeshFormat::Obj => obj::parse(bytes),
        MeshFormat::Gltf => gltf::parse(bytes, base),
        MeshFormat::Ply => ply::parse(bytes),
    };
    let mesh = parsed.and_then(validate).map_err(|e| match e {
        ParseError::Io(source) => MeshReadError::Io {
            path: path.to_path_buf(),
            source,
        },
        ParseError::Corrupt(what) => MeshReadError::Corrupt {
            path: path.to_path_buf(),
            format: format.name(),
            what,
        },
    })?;
    if mesh.is_empty() {
        return Err(MeshReadError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(mesh)
}

/// Checks indices and positions, the common promise of every parser.
fn validate(mesh: TriMesh) -> Result<TriMesh, ParseError> {
    let n = mesh.positions.len();
    if let Some(t) = mesh
        .triangles
        .iter()
        .position(|t| t.iter().any(|&i| i as usize >= n))
    {
        return Err(format!(
            "expected vertex indices below {n}, found triangle {t} with {:?}",
            mesh.triangles[t]
        )
        .into());
    }
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(format!(
            "expected finite vertex positions, found {} at vertex {i}",
            mesh.positions[i]
        )
        .into());
    }
    Ok(mesh)
}
