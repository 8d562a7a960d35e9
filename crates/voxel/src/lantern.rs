//! A yukimi-dōrō (snow-viewing stone lantern) built from primitives, for tests and benches:
//! three splayed legs with feet, a hexagonal platform, a light box of six posts between
//! frames, a wide hexagonal umbrella roof with curled corner tips, and a jewel finial.
//! About 1 m tall and 1.1 m across the roof, standing on `y = ground`.

use glam::{Vec2, Vec3};
use snowscape_core::Material;
use snowscape_geometry::*;

/// The lantern as one object standing on the plane `y = ground`.
pub fn lantern(ground: f32) -> Object {
    let mut parts = Vec::new();
    let mut add = |shape: Shape| {
        parts.push(Part {
            shape,
            transform: Transform::default(),
        })
    };
    let hex = |profile: Vec<[f32; 2]>| {
        Shape::Lathe(Lathe {
            base: Vec3::ZERO,
            profile: profile.into_iter().map(Vec2::from).collect(),
            sides: Some(6),
        })
    };
    let at = |r: f32, deg: f32, y: f32| {
        let a = deg.to_radians();
        Vec3::new(r * a.cos(), y, r * a.sin())
    };
    // Legs and feet.
    for k in 0..3 {
        let deg = 90.0 + 120.0 * k as f32;
        add(Shape::Capsule(Capsule {
            a: at(0.36, deg, 0.05),
            b: at(0.17, deg, 0.40),
            radius: 0.045,
        }));
        add(Shape::Sphere(Sphere {
            center: at(0.37, deg, 0.045),
            radius: 0.06,
        }));
    }
    // Platform (chūdai).
    add(hex(vec![
        [0.0, 0.38],
        [0.26, 0.38],
        [0.30, 0.42],
        [0.28, 0.46],
        [0.0, 0.46],
    ]));
    // Light box (hibukuro): bottom frame, six posts, top frame.
    add(hex(vec![
        [0.0, 0.46],
        [0.21, 0.46],
        [0.21, 0.50],
        [0.0, 0.50],
    ]));
    for k in 0..6 {
        let c = at(0.18, 60.0 * k as f32, 0.61);
        add(Shape::Box(BoxShape {
            center: c,
            size: Vec3::new(0.05, 0.22, 0.05),
        }));
    }
    add(Shape::Cylinder(Cylinder {
        base: Vec3::new(0.0, 0.50, 0.0),
        height: 0.22,
        radius: 0.05,
    }));
    add(hex(vec![
        [0.0, 0.72],
        [0.22, 0.72],
        [0.22, 0.75],
        [0.0, 0.75],
    ]));
    // Umbrella roof (kasa) with curled tips (warabite) at the corners.
    add(hex(vec![
        [0.0, 0.75],
        [0.56, 0.77],
        [0.56, 0.80],
        [0.30, 0.87],
        [0.12, 0.93],
        [0.0, 0.94],
    ]));
    for k in 0..6 {
        add(Shape::Sphere(Sphere {
            center: at(0.55, 60.0 * k as f32, 0.815),
            radius: 0.035,
        }));
    }
    // Finial (hōju) on a lotus collar.
    add(Shape::Cone(Cone {
        base: Vec3::new(0.0, 0.93, 0.0),
        height: 0.04,
        radius: 0.07,
        top_radius: 0.05,
    }));
    add(Shape::Sphere(Sphere {
        center: Vec3::new(0.0, 1.02, 0.0),
        radius: 0.06,
    }));
    add(Shape::Cone(Cone {
        base: Vec3::new(0.0, 1.06, 0.0),
        height: 0.05,
        radius: 0.035,
        top_radius: 0.0,
    }));
    Object {
        name: "lantern".into(),
        parts,
        transform: Transform {
            translate: Vec3::new(0.0, ground, 0.0),
            ..Transform::default()
        },
        material: Material::preset("stone").expect("stone is a preset"),
    }
}
