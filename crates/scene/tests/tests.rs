//! The scene crate's integration tests, one binary (one link) for all of them: each module
//! is one file of this folder.

mod builtins;
mod corpus;
mod errors;
mod every_key;
mod robustness;
