//! The melt crate's integration tests, one binary for all of them: each module is one file of
//! this folder. Every test states the bound it checks and where the expected value comes from.

mod common;
mod conduction;
mod energy;
mod exposure;
mod resume;
mod spring_day;
