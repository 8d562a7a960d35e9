//! Fuzz target: text as a scene file through `snowscape_scene::parse` (TOML, document model,
//! validation). Relative mesh and height-field paths resolve against a folder that does
//! not exist, so they come back as errors (and an absolute path to a device is refused:
//! the scene reads only regular files).
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let base = Path::new("/nonexistent/snowscape-fuzz");
    match snowscape_scene::parse(text, "fuzz.toml", base) {
        Ok(scene) => {
            let _ = scene.describe();
        }
        Err(e) => {
            assert!(!e.to_string().is_empty());
            let _ = e.line();
        }
    }
});
