//! The texture crate's integration tests, one binary (one link) for all of them: each module
//! is one file of this folder.

mod grain;
mod noise;
