//! End-to-end tests that drive the real `snowscape` binary (ripgrep style: one integration
//! test target, one module per concern).

mod architecture;
mod bad_scenes;
mod blender;
mod cli;
mod floor;
mod keys;
mod limits;
mod melt;
mod resume;
mod snowfall;
mod util;
mod warnings;
