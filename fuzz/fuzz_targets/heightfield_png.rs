//! Fuzz target: bytes as a height-field PNG through
//! `snowscape_io::heightfield::read_heightfield_png_bytes`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use snowscape_io::heightfield::read_heightfield_png_bytes;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    match read_heightfield_png_bytes(data, Path::new("fuzz.png")) {
        Ok(h) => assert_eq!(h.values.len(), h.width * h.height),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
