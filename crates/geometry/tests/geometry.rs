//! Geometric facts about shapes: closed, outward tessellations of the right volume; inside
//! tests against volumes; winding numbers; transforms, bounds, ground and checks.

use glam::{Vec2, Vec3};
use snowscape_core::{Aabb, Checker, Material, TriMesh};
use snowscape_geometry::*;
use std::collections::HashMap;

fn all_shapes() -> Vec<(&'static str, Shape)> {
    let base = Vec3::new(0.1, -0.2, 0.3);
    vec![
        (
            "box",
            Shape::Box(BoxShape {
                center: base,
                size: Vec3::new(0.4, 0.3, 0.2),
            }),
        ),
        (
            "cylinder",
            Shape::Cylinder(Cylinder {
                base,
                height: 0.5,
                radius: 0.2,
            }),
        ),
        (
            "sphere",
            Shape::Sphere(Sphere {
                center: base,
                radius: 0.3,
            }),
        ),
        (
            "cone",
            Shape::Cone(Cone {
                base,
                height: 0.4,
                radius: 0.25,
                top_radius: 0.0,
            }),
        ),
        (
            "frustum",
            Shape::Cone(Cone {
                base,
                height: 0.4,
                radius: 0.25,
                top_radius: 0.1,
            }),
        ),
        (
            "capsule",
            Shape::Capsule(Capsule {
                a: base,
                b: base + Vec3::new(0.3, 0.2, -0.1),
                radius: 0.1,
            }),
        ),
        (
            "prism",
            Shape::Prism(Prism {
                base,
                size: Vec3::new(0.5, 0.2, 0.4),
            }),
        ),
        (
            "torus",
            Shape::Torus(Torus {
                center: base,
                major_radius: 0.3,
                minor_radius: 0.08,
            }),
        ),
        ("lathe", Shape::Lathe(lantern_roof(None))),
        ("lathe6", Shape::Lathe(lantern_roof(Some(6)))),
    ]
}

/// A roof-like profile with a hole-free axis run, a crease and a smooth curve.
fn lantern_roof(sides: Option<u32>) -> Lathe {
    let mut profile = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(0.5, 0.0),
        Vec2::new(0.5, 0.03),
    ];
    for i in 1..8 {
        let t = i as f32 / 8.0;
        profile.push(Vec2::new(0.5 - 0.45 * t, 0.03 + 0.2 * t * t));
    }
    profile.push(Vec2::new(0.0, 0.3));
    Lathe {
        base: Vec3::new(0.0, 0.1, 0.0),
        profile,
        sides,
    }
}

/// Welds positions (to 1e-5) and checks every directed edge has exactly one reverse twin.
fn assert_closed_oriented(name: &str, m: &TriMesh) {
    let mut ids: HashMap<[i64; 3], u32> = HashMap::new();
    let key = |p: Vec3| (p * 1e5).round().as_i64vec3().to_array();
    let welded: Vec<u32> = m
        .positions
        .iter()
        .map(|&p| {
            let n = ids.len() as u32;
            *ids.entry(key(p)).or_insert(n)
        })
        .collect();
    let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
    for t in &m.triangles {
        let w = t.map(|i| welded[i as usize]);
        if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
            continue;
        }
        for k in 0..3 {
            *edges.entry((w[k], w[(k + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &c) in &edges {
        assert_eq!(c, 1, "{name}: directed edge {a}->{b} used {c} times");
        assert_eq!(
            edges.get(&(b, a)),
            Some(&1),
            "{name}: edge {a}->{b} has no opposite twin (open or flipped)"
        );
    }
}

#[test]
fn tessellations_are_closed_outward_and_of_the_right_volume() {
    for (name, s) in all_shapes() {
        let m = s.tessellate(0.01);
        assert_eq!(m.normals.len(), m.positions.len(), "{name}");
        assert_closed_oriented(name, &m);
        let v = m.signed_volume();
        let want = s.volume().unwrap();
        assert!(
            (v - want).abs() < 0.01 * want,
            "{name}: tessellated volume {v}, analytic {want}"
        );
        // Vertex normals agree with the faces they belong to.
        for t in 0..m.len() {
            let [a, b, c] = m.corners(t);
            let f = (b - a).cross(c - a);
            if f.length() < 1e-12 {
                continue;
            }
            for &i in &m.triangles[t] {
                assert!(
                    m.normals[i as usize].dot(f.normalize()) > 0.2,
                    "{name}: normal against face {t}"
                );
            }
        }
        // Every vertex lies in the local bounds.
        let bb = s.local_bounds().expand(1e-5);
        assert!(
            m.positions.iter().all(|&p| bb.contains(p)),
            "{name}: vertex outside bounds"
        );
    }
}

#[test]
fn smooth_shapes_share_normals_and_creases_split_them() {
    let s = Shape::Sphere(Sphere {
        center: Vec3::ZERO,
        radius: 1.0,
    });
    let m = s.tessellate(0.1);
    for (p, n) in m.positions.iter().zip(&m.normals) {
        assert!(
            (*p - *n).length() < 1e-4,
            "sphere normal is the radial direction"
        );
    }
    let c = Shape::Cylinder(Cylinder {
        base: Vec3::ZERO,
        height: 1.0,
        radius: 1.0,
    })
    .tessellate(0.2);
    // The rim point (1, 1, 0) carries both the side normal +x and the cap normal +y.
    let at_rim: Vec<Vec3> = c
        .positions
        .iter()
        .zip(&c.normals)
        .filter(|(p, _)| (**p - Vec3::new(1.0, 1.0, 0.0)).length() < 1e-5)
        .map(|(_, n)| *n)
        .collect();
    assert!(
        at_rim.iter().any(|n| (*n - Vec3::X).length() < 1e-4)
            && at_rim.iter().any(|n| (*n - Vec3::Y).length() < 1e-4),
        "{at_rim:?}"
    );
}

/// Monte-Carlo volume of the inside test over the local bounds (a low-discrepancy lattice).
fn lattice_volume(s: &Shape, n: usize) -> f64 {
    let b = s.local_bounds();
    let size = b.size();
    let mut inside = 0usize;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let f = Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5) / n as f32;
                inside += s.contains_local(b.min + f * size) as usize;
            }
        }
    }
    inside as f64 / (n * n * n) as f64 * size.as_dvec3().element_product()
}

#[test]
fn inside_tests_match_analytic_volumes() {
    for (name, s) in all_shapes() {
        let v = lattice_volume(&s, 80);
        let want = s.volume().unwrap();
        assert!(
            (v - want).abs() < 0.015 * want,
            "{name}: inside-test volume {v}, analytic {want}"
        );
    }
}

#[test]
fn lathe_volumes_agree_with_cylinder_and_hexagonal_prism() {
    let rect = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(0.3, 0.0),
        Vec2::new(0.3, 0.5),
        Vec2::new(0.0, 0.5),
    ];
    let round = Lathe {
        base: Vec3::ZERO,
        profile: rect.clone(),
        sides: None,
    };
    let cyl = Cylinder {
        base: Vec3::ZERO,
        height: 0.5,
        radius: 0.3,
    };
    assert!((round.volume() - Shape::Cylinder(cyl).volume().unwrap()).abs() < 1e-9);
    // Clockwise profile: same solid.
    let cw = Lathe {
        base: Vec3::ZERO,
        profile: rect.iter().rev().copied().collect(),
        sides: Some(6),
    };
    let hex = 1.5 * 3f64.sqrt() * 0.09 * 0.5;
    assert!((cw.volume() - hex).abs() < 1e-6, "{} vs {hex}", cw.volume());
    // First corner of the hexagon on +x at full radius, face centre at cos 30°.
    let l = Shape::Lathe(cw);
    assert!(l.contains_local(Vec3::new(0.2999, 0.25, 0.0)));
    let face = Vec3::new(30f32.to_radians().cos(), 0.0, 30f32.to_radians().sin())
        * 0.3
        * 30f32.to_radians().cos();
    assert!(
        l.contains_local(face * 0.999 + Vec3::Y * 0.25)
            && !l.contains_local(face * 1.001 + Vec3::Y * 0.25)
    );
}

fn icosphere(r: f32, levels: usize) -> TriMesh {
    Shape::Sphere(Sphere {
        center: Vec3::ZERO,
        radius: r,
    })
    .tessellate(r * std::f32::consts::TAU / (8 << levels) as f32)
}

#[test]
fn fast_winding_number_agrees_with_exact_and_tolerates_holes() {
    let mut m = icosphere(1.0, 3);
    let fast = MeshInside::new(&m);
    for i in 0..200 {
        let f = i as f32 / 200.0;
        let q = Vec3::new((f * 37.0).sin(), (f * 23.0).cos(), (f * 11.0).sin()) * (0.2 + 1.6 * f);
        let (we, wf) = (winding::winding_number_exact(&m, q), fast.winding_number(q));
        assert!((we - wf).abs() < 0.02, "at {q}: exact {we}, fast {wf}");
        let inside = q.length() < 1.0;
        if (q.length() - 1.0).abs() > 0.02 {
            assert_eq!(we >= 0.5, inside, "at {q}: {we}");
        }
    }
    // Remove a few triangles: the inside is still inside.
    m.triangles.truncate(m.triangles.len() - 6);
    let holed = MeshInside::new(&m);
    for q in [
        Vec3::ZERO,
        Vec3::new(0.0, 0.8, 0.0),
        Vec3::new(0.0, -0.9, 0.1),
        Vec3::new(0.5, 0.5, 0.5),
    ] {
        assert!(
            holed.winding_number(q) > 0.8,
            "{q}: {}",
            holed.winding_number(q)
        );
    }
    assert!(holed.winding_number(Vec3::new(0.0, 1.3, 0.0)) < 0.3);
}

fn object(parts: Vec<Part>, transform: Transform) -> Object {
    Object {
        name: "o".into(),
        parts,
        transform,
        material: Material::preset("stone").unwrap(),
    }
}

#[test]
fn object_bounds_hold_rotated_parts_and_contains_is_a_union() {
    let t = Transform {
        translate: Vec3::new(1.0, 0.5, -0.3),
        rotate: Vec3::new(20.0, 35.0, -50.0),
        scale: Vec3::new(1.0, 2.0, 0.5),
    };
    let o = object(
        vec![
            Part {
                shape: Shape::Box(BoxShape {
                    center: Vec3::ZERO,
                    size: Vec3::ONE,
                }),
                transform: Transform::default(),
            },
            Part {
                shape: Shape::Sphere(Sphere {
                    center: Vec3::ZERO,
                    radius: 0.4,
                }),
                transform: Transform {
                    translate: Vec3::new(0.0, 0.9, 0.0),
                    ..Transform::default()
                },
            },
        ],
        t,
    );
    let b = o.bounds().expand(1e-4);
    let m = o.tessellate(0.05);
    assert!(m.positions.iter().all(|&p| b.contains(p)));
    let m0 = t.matrix();
    assert!(o.contains(m0.transform_point3(Vec3::new(0.45, 0.0, 0.0))));
    assert!(o.contains(m0.transform_point3(Vec3::new(0.0, 1.25, 0.0))));
    assert!(!o.contains(m0.transform_point3(Vec3::new(0.45, 0.6, 0.0))));
    let p = PreparedObject::new(&o);
    for i in 0..500 {
        let f = i as f32 / 500.0;
        let q = b.min + b.size() * Vec3::new(f, (f * 7.0).fract(), (f * 13.0).fract());
        assert_eq!(p.contains(q), o.contains(q), "{q}");
    }
    // Volume of the scaled tessellation: det(S) times the local volumes (box and the part of the sphere outside it).
    assert!(m.signed_volume() > 0.9 * 1.0);
}

#[test]
fn mirrored_transform_keeps_outward_winding() {
    let o = object(
        vec![Part {
            shape: Shape::Cone(Cone {
                base: Vec3::ZERO,
                height: 1.0,
                radius: 0.5,
                top_radius: 0.2,
            }),
            transform: Transform::default(),
        }],
        Transform {
            scale: Vec3::new(-1.0, 1.0, 1.0),
            ..Transform::default()
        },
    );
    let m = o.tessellate(0.05);
    let want = o.volume_sum().unwrap();
    assert!(
        (m.signed_volume() - want).abs() < 0.01 * want,
        "{} vs {want}",
        m.signed_volume()
    );
}

#[test]
fn ground_heights_normals_and_sheet() {
    let g = Ground::Plane {
        height: 0.2,
        slope: Vec2::new(0.1, 0.0),
    };
    assert!((g.height_at(1.0, 5.0) - 0.3).abs() < 1e-6);
    assert!((g.normal_at(0.0, 0.0) - Vec3::new(-0.1, 1.0, 0.0).normalize()).length() < 1e-6);
    assert!(g.below(Vec3::new(0.0, 0.1, 0.0)) && !g.below(Vec3::new(0.0, 0.3, 0.0)));
    let h = HeightField {
        origin: Vec2::new(-1.0, -1.0),
        size: Vec2::new(2.0, 2.0),
        nx: 3,
        nz: 2,
        heights: vec![0.0, 1.0, 2.0, 1.0, 2.0, 3.0],
    };
    let g = Ground::HeightField(h);
    assert!((g.height_at(-1.0, -1.0) - 0.0).abs() < 1e-6);
    assert!(
        (g.height_at(-0.5, 0.0) - 1.0).abs() < 1e-6,
        "{}",
        g.height_at(-0.5, 0.0)
    );
    assert!(
        (g.height_at(5.0, 5.0) - 3.0).abs() < 1e-6,
        "clamped beyond the edge"
    );
    assert!((g.height_at(-5.0, -5.0) - 0.0).abs() < 1e-6);
    let n = g.normal_at(0.0, 0.0);
    assert!(n.x < 0.0 && n.z < 0.0 && n.y > 0.0);
    let sheet = g.tessellate(Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0)), 0.1);
    assert_eq!(sheet.triangles.len(), 2 * 20 * 20);
    for t in 0..sheet.len() {
        let [a, b, c] = sheet.corners(t);
        assert!((b - a).cross(c - a).y > 0.0, "sheet faces up");
    }
    assert!(
        Ground::None
            .tessellate(Aabb::new(Vec3::ZERO, Vec3::ONE), 0.1)
            .is_empty()
    );
}

#[test]
fn checks_name_bad_fields() {
    let bad = [
        (
            Shape::Sphere(Sphere {
                center: Vec3::ZERO,
                radius: -1.0,
            }),
            "radius",
        ),
        (
            Shape::Box(BoxShape {
                center: Vec3::ZERO,
                size: Vec3::new(1.0, 0.0, 1.0),
            }),
            "size",
        ),
        (
            Shape::Torus(Torus {
                center: Vec3::ZERO,
                major_radius: 0.1,
                minor_radius: 0.2,
            }),
            "minor_radius",
        ),
        (
            Shape::Cylinder(Cylinder {
                base: Vec3::NAN,
                height: 1.0,
                radius: 1.0,
            }),
            "base",
        ),
        (
            Shape::Lathe(Lathe {
                base: Vec3::ZERO,
                profile: vec![Vec2::ZERO, Vec2::X],
                sides: None,
            }),
            "profile",
        ),
        (
            Shape::Lathe(Lathe {
                base: Vec3::ZERO,
                profile: vec![Vec2::ZERO, Vec2::X, Vec2::new(2.0, 0.0)],
                sides: None,
            }),
            "profile",
        ),
        (
            Shape::Lathe(Lathe {
                base: Vec3::ZERO,
                profile: vec![Vec2::new(-1.0, 0.0), Vec2::X, Vec2::Y],
                sides: None,
            }),
            "profile",
        ),
        (
            Shape::Lathe(Lathe {
                base: Vec3::ZERO,
                profile: vec![Vec2::ZERO, Vec2::X, Vec2::Y],
                sides: Some(2),
            }),
            "sides",
        ),
    ];
    for (s, key) in bad {
        let mut c = Checker::new();
        c.within("object", |c| s.check(c));
        assert!(
            c.found.iter().any(|f| f.path == format!("object.{key}")),
            "{s:?}: {:?}",
            c.found
        );
    }
    for (_, s) in all_shapes() {
        let mut c = Checker::new();
        s.check(&mut c);
        assert!(c.is_ok(), "{s:?}: {:?}", c.found);
    }
    let o = object(
        vec![],
        Transform {
            scale: Vec3::ZERO,
            ..Transform::default()
        },
    );
    let mut c = Checker::new();
    o.check(&mut c);
    assert!(
        c.found.iter().any(|f| f.path == "parts")
            && c.found.iter().any(|f| f.path == "transform.scale")
    );
}
