//! Scene files: TOML to validated plain data with source locations, built-in scenes
#![forbid(unsafe_code)]
#![warn(missing_docs)]
