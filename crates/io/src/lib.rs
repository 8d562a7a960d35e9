//! Files in and out: .npy, PNG/EXR, PLY/OBJ/glTF meshes, report.json, atomic writes
#![forbid(unsafe_code)]
#![warn(missing_docs)]
