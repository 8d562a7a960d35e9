//! The one stone lantern: the built-in scene `crates/scene/scenes/lantern.toml` (what
//! `snowscape demo` runs), voxelized by the real voxelize stage at a chosen voxel size.
//! Shared by the accumulate bench and the `acc_timing` and `snow_views` examples (as
//! `crates/render/tests/common/lantern.rs` does for the renderer).

use snowscape_core::{GridSpec, NoProgress, SolidGrid};

/// The built-in lantern scene (its lantern, two garden stones and level ground) voxelized
/// over its own domain, 2.4 × 1.6 × 2.4 m from (−1.2, −0.05, −1.2), at voxel `h` metres
/// (the scene's final quality is 1 cm, its preview 2 cm).
pub fn builtin_lantern(h: f32) -> SolidGrid {
    let scene = snowscape_scene::resolve("lantern").expect("built-in lantern");
    let spec = GridSpec::from_domain(scene.domain.origin, scene.domain_size, h);
    snowscape_voxel::voxelize(&scene.ground, &scene.objects, &spec, &NoProgress)
}
