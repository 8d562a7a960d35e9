//! Fuzz target: bytes as a `.npy` grid through `snowscape_io::npy::read_grid_f32_bytes`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use snowscape_io::npy::read_grid_f32_bytes;

fuzz_target!(|data: &[u8]| {
    match read_grid_f32_bytes(data, "fuzz.npy") {
        Ok(g) => assert!(g.as_slice().iter().all(|v| v.is_finite())),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
