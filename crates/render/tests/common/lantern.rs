//! The built-in lantern scene through the real pipeline (scene → voxelize → accumulate),
//! and its obstacles tessellated for rendering, for the renderer's bench and pictures.
#![allow(dead_code)]

use snowscape_core::{Camera, Grid3, GridSpec, NoProgress, SolidGrid, Sun};
use snowscape_geometry::Ground;
use snowscape_render::{RenderObject, RenderParams};

/// The lantern after its snowfall, ready to render.
pub struct Lantern {
    pub snow: Grid3<f32>,
    pub spec: GridSpec,
    pub solid: SolidGrid,
    pub ground: Ground,
    pub objects: Vec<RenderObject>,
    pub camera: Camera,
    pub sun: Sun,
    pub params: RenderParams,
    pub seed: u64,
}

/// Runs the lantern scene's voxelize and accumulate stages.
pub fn lantern() -> Lantern {
    let scene = snowscape_scene::resolve("lantern").expect("built-in lantern");
    // SNOWSCAPE_LANTERN_CACHE=FILE keeps the accumulated snow between runs (raw f32, C order).
    let cache = std::env::var("SNOWSCAPE_LANTERN_CACHE").ok();
    let cached = cache
        .as_ref()
        .and_then(|p| std::fs::read(p).ok())
        .map(|b| {
            b.chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect::<Vec<f32>>()
        })
        .and_then(|v| Grid3::from_vec(scene.domain.dims, v));
    let solid =
        snowscape_voxel::voxelize(&scene.ground, &scene.objects, &scene.domain, &NoProgress);
    let snow = match cached {
        Some(g) => g,
        None => {
            let snowfall = scene.snowfall.as_ref().expect("lantern has a snowfall");
            let snow = snowscape_snowfall::accumulate(&solid, snowfall, scene.seed, &NoProgress)
                .expect("accumulate")
                .snow;
            if let Some(p) = &cache {
                let bytes: Vec<u8> = snow
                    .as_slice()
                    .iter()
                    .flat_map(|v| v.to_le_bytes())
                    .collect();
                let _ = std::fs::write(p, bytes);
            }
            snow
        }
    };
    let h = scene.domain.voxel;
    let mut objects = vec![RenderObject {
        mesh: scene.ground.tessellate(scene.domain.bounds(), 4.0 * h),
        material: scene.ground_material.clone(),
    }];
    for o in &scene.objects {
        objects.push(RenderObject {
            mesh: o.tessellate(2.0 * h),
            material: o.material.clone(),
        });
    }
    Lantern {
        snow,
        spec: scene.domain,
        solid,
        ground: scene.ground.clone(),
        objects,
        camera: scene.camera,
        sun: scene.sun,
        params: scene.render.clone(),
        seed: scene.seed,
    }
}
