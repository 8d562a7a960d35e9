//! The `snowscape` command line.
fn main() {}
