//! TEST FIXTURE, not the simulation: a hand-made snow scene for the renderer's tests and
//! benches. A stone box on a soil plate, a flat snow slab on the plate and a rounded snow
//! cap on the box, made by formulas (never shipped as a result of the snowfall stages).
#![allow(dead_code)]

use snowscape_core::{Camera, Dims, Grid3, GridSpec, Material, SolidGrid, Sun, TriMesh, Vec3};
use snowscape_geometry::Ground;
use snowscape_render::RenderObject;

#[path = "contrast.rs"]
pub mod contrast;

/// An axis-aligned box as a closed mesh, counter-clockwise seen from outside.
pub fn box_mesh(min: Vec3, max: Vec3) -> TriMesh {
    let c = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        )
    };
    // Faces as quads (outward by the right-hand rule), each with its own corners so the
    // computed vertex normals stay flat per face.
    let quads = [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];
    let mut m = TriMesh::default();
    for q in quads {
        let b = m.positions.len() as u32;
        m.positions.extend(q.iter().map(|&i| c(i)));
        m.triangles.extend([[b, b + 1, b + 2], [b, b + 2, b + 3]]);
    }
    m.compute_normals();
    m
}

/// A horizontal quad at height `y`, facing up.
pub fn ground_quad(half: f32, y: f32) -> TriMesh {
    let positions = vec![
        Vec3::new(-half, y, -half),
        Vec3::new(-half, y, half),
        Vec3::new(half, y, half),
        Vec3::new(half, y, -half),
    ];
    TriMesh {
        positions,
        normals: vec![Vec3::Y; 4],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    }
}

/// The fixture: snow grid, its spec, the solid grid (the box), the ground and the obstacles.
pub struct Fixture {
    pub snow: Grid3<f32>,
    pub spec: GridSpec,
    pub solid: SolidGrid,
    pub ground: Ground,
    pub objects: Vec<RenderObject>,
}

/// Box half-width and height, slab depth and cap height, metres.
pub const BOX_HALF: f32 = 0.08;
pub const BOX_TOP: f32 = 0.16;
pub const SLAB: f32 = 0.05;
pub const CAP: f32 = 0.05;

/// The fixture at voxel edge `h`.
pub fn fixture(h: f32) -> Fixture {
    let spec = GridSpec::from_domain(Vec3::new(-0.3, 0.0, -0.3), Vec3::new(0.6, 0.3, 0.6), h);
    let d = spec.dims;
    let mut snow = Grid3::new(d);
    let mut labels = Grid3::new(d);
    for i in 0..d.nx {
        for j in 0..d.ny {
            for k in 0..d.nz {
                let c = spec.center(i, j, k);
                let on_box = c.x.abs() < BOX_HALF && c.z.abs() < BOX_HALF;
                if on_box && c.y < BOX_TOP {
                    *labels.get_mut(i, j, k) = SolidGrid::object_label(0);
                }
                // Snow surface height over this column.
                let top = if on_box {
                    let r = (c.x.abs().max(c.z.abs()) / BOX_HALF).min(1.0);
                    let s = (c.x * c.x + c.z * c.z).sqrt() / (BOX_HALF * 1.4);
                    BOX_TOP + CAP * (1.0 - s * s).max(0.0).sqrt() * (1.0 - r.powi(8))
                } else {
                    SLAB
                };
                let bottom = if on_box { BOX_TOP } else { 0.0 };
                let y0 = c.y - 0.5 * h;
                let fill = ((top - y0) / h).clamp(0.0, 1.0) * f32::from(u8::from(y0 + h > bottom));
                *snow.get_mut(i, j, k) = fill;
            }
        }
    }
    let objects = vec![
        RenderObject {
            mesh: ground_quad(0.6, 0.0),
            material: Material::preset("soil").unwrap(),
        },
        RenderObject {
            mesh: box_mesh(
                Vec3::new(-BOX_HALF, 0.0, -BOX_HALF),
                Vec3::new(BOX_HALF, BOX_TOP, BOX_HALF),
            ),
            material: Material::preset("stone").unwrap(),
        },
    ];
    let _ = Dims::new(0, 0, 0);
    Fixture {
        snow,
        spec,
        solid: SolidGrid { spec, labels },
        ground: Ground::Plane {
            height: 0.0,
            slope: glam::Vec2::ZERO,
        },
        objects,
    }
}

/// The fixture's camera, looking down at the box from the south-east.
pub fn camera(width: u32, height: u32) -> Camera {
    Camera {
        position: Vec3::new(0.42, 0.34, 0.52),
        look_at: Vec3::new(0.0, 0.1, 0.0),
        up: Vec3::Y,
        fov: 42.0,
        width,
        height,
    }
}

/// A camera that sees nothing but the snow slab (for the fine-structure test).
pub fn camera_on_slab(width: u32, height: u32) -> Camera {
    Camera {
        position: Vec3::new(0.18, 0.22, 0.2),
        look_at: Vec3::new(0.18, SLAB, 0.06),
        up: Vec3::Y,
        fov: 30.0,
        width,
        height,
    }
}

/// The fixture's sun: south-east, 35° up.
pub fn sun() -> Sun {
    Sun::from_angles(135.0, 35.0, 800.0)
}
