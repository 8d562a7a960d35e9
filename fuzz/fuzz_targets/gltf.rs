//! Fuzz target: bytes as a Gltf mesh through `snowscape_io::mesh_in::read_mesh_bytes`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use snowscape_io::mesh_in::{MeshFormat, read_mesh_bytes};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    match read_mesh_bytes(data, MeshFormat::Gltf, Path::new("fuzz.gltf")) {
        Ok(mesh) => assert!(!mesh.triangles.is_empty()),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
