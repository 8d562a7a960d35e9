//! Voxelization facts: volumes of every primitive (plain, rotated, scaled), meshes closed and
//! holed, ground fill, overlap order, and identical results for 1 and 2 threads.

use glam::{Vec2, Vec3};
use snowscape_core::{GridSpec, Material, NoProgress, SolidGrid, TriMesh};
use snowscape_geometry::*;
use snowscape_voxel::{estimate_memory, voxelize};

fn object(shape: Shape, transform: Transform) -> Object {
    Object {
        name: "o".into(),
        parts: vec![Part {
            shape,
            transform: Transform::default(),
        }],
        transform,
        material: Material::preset("stone").unwrap(),
    }
}

/// A grid with `n` voxels across the object's largest extent, two voxels of margin.
fn grid_around(o: &Object, n: usize) -> GridSpec {
    let b = o.bounds();
    let h = b.size().max_element() / n as f32;
    let b = b.expand(2.0 * h);
    GridSpec::from_domain(b.min, b.size(), h)
}

fn voxel_volume(o: &Object, n: usize) -> f64 {
    let spec = grid_around(o, n);
    let g = voxelize(&Ground::None, std::slice::from_ref(o), &spec, &NoProgress);
    let label = SolidGrid::object_label(0);
    g.labels.as_slice().iter().filter(|&&l| l == label).count() as f64 * spec.voxel_volume()
}

fn primitives() -> Vec<(&'static str, Shape)> {
    let c = Vec3::new(0.05, 0.1, -0.02);
    let roof = |sides| {
        Shape::Lathe(Lathe {
            base: c,
            profile: [
                [0.0, 0.0],
                [0.5, 0.02],
                [0.5, 0.06],
                [0.2, 0.2],
                [0.0, 0.25],
            ]
            .map(Vec2::from)
            .to_vec(),
            sides,
        })
    };
    vec![
        (
            "box",
            Shape::Box(BoxShape {
                center: c,
                size: Vec3::new(0.4, 0.3, 0.2),
            }),
        ),
        (
            "cylinder",
            Shape::Cylinder(Cylinder {
                base: c,
                height: 0.5,
                radius: 0.2,
            }),
        ),
        (
            "sphere",
            Shape::Sphere(Sphere {
                center: c,
                radius: 0.3,
            }),
        ),
        (
            "cone",
            Shape::Cone(Cone {
                base: c,
                height: 0.4,
                radius: 0.25,
                top_radius: 0.0,
            }),
        ),
        (
            "frustum",
            Shape::Cone(Cone {
                base: c,
                height: 0.4,
                radius: 0.25,
                top_radius: 0.12,
            }),
        ),
        (
            "capsule",
            Shape::Capsule(Capsule {
                a: c,
                b: c + Vec3::new(0.3, 0.2, -0.1),
                radius: 0.12,
            }),
        ),
        (
            "prism",
            Shape::Prism(Prism {
                base: c,
                size: Vec3::new(0.5, 0.2, 0.4),
            }),
        ),
        (
            "torus",
            Shape::Torus(Torus {
                center: c,
                major_radius: 0.3,
                minor_radius: 0.12,
            }),
        ),
        ("lathe round", roof(None)),
        ("lathe hexagonal", roof(Some(6))),
    ]
}

#[test]
fn primitive_volumes_within_one_percent_at_64_voxels() {
    let transforms = [
        ("plain", Transform::default()),
        (
            "rotated",
            Transform {
                rotate: Vec3::new(30.0, 45.0, 60.0),
                translate: Vec3::new(0.3, 0.0, -0.2),
                ..Transform::default()
            },
        ),
        (
            "scaled",
            Transform {
                scale: Vec3::new(1.5, 0.8, 1.2),
                rotate: Vec3::new(0.0, 20.0, 10.0),
                ..Transform::default()
            },
        ),
    ];
    for (name, shape) in primitives() {
        for (tname, t) in transforms {
            let o = object(shape.clone(), t);
            let want = o.volume_sum().unwrap();
            let got = voxel_volume(&o, 64);
            let err = (got - want).abs() / want;
            assert!(
                err < 0.01,
                "{name} {tname}: voxel volume {got:.6}, analytic {want:.6} ({:.2} %)",
                100.0 * err
            );
        }
    }
}

fn sphere_mesh(r: f32) -> TriMesh {
    Shape::Sphere(Sphere {
        center: Vec3::ZERO,
        radius: r,
    })
    .tessellate(r * 0.03)
}

#[test]
fn mesh_sphere_voxelizes_like_the_analytic_sphere() {
    let mesh = sphere_mesh(0.4);
    let o = object(
        Shape::Mesh(MeshShape {
            path: "sphere".into(),
            mesh,
        }),
        Transform::default(),
    );
    let want = 4.0 / 3.0 * std::f64::consts::PI * 0.4f64.powi(3);
    let got = voxel_volume(&o, 64);
    assert!(
        (got - want).abs() < 0.01 * want,
        "mesh sphere {got}, analytic {want}"
    );
}

/// Writes a mesh as OBJ text.
fn obj_text(m: &TriMesh) -> String {
    let mut s = String::new();
    for p in &m.positions {
        s += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for t in &m.triangles {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

#[test]
fn obj_with_a_small_hole_still_voxelizes_solid() {
    let dir = std::env::temp_dir().join(format!("snowscape-voxel-hole-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut mesh = sphere_mesh(0.4);
    let closed = object(
        Shape::Mesh(MeshShape {
            path: "closed".into(),
            mesh: mesh.clone(),
        }),
        Transform::default(),
    );
    // Remove a few triangles near the +x side of the equator.
    let mut removed = 0;
    mesh.triangles.retain(|t| {
        let c = t.iter().map(|&i| mesh.positions[i as usize]).sum::<Vec3>() / 3.0;
        let cut = removed < 6 && c.x > 0.39 && c.y.abs() < 0.03;
        removed += cut as usize;
        !cut
    });
    assert_eq!(removed, 6);
    let path = dir.join("holed.obj");
    std::fs::write(&path, obj_text(&mesh)).unwrap();
    let read = snowscape_io::mesh_in::read_mesh(&path).unwrap();
    let holed = object(
        Shape::Mesh(MeshShape {
            path: "holed.obj".into(),
            mesh: read,
        }),
        Transform::default(),
    );
    let (vc, vh) = (voxel_volume(&closed, 48), voxel_volume(&holed, 48));
    assert!((vh - vc).abs() < 0.03 * vc, "holed {vh} vs closed {vc}");
}

#[test]
fn ground_plane_and_height_field_fill_below_the_surface() {
    let spec = GridSpec::from_domain(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(2.0, 1.0, 2.0), 0.05);
    let plane = Ground::Plane {
        height: 0.3,
        slope: Vec2::new(0.1, -0.05),
    };
    let hf = Ground::HeightField(HeightField {
        origin: Vec2::new(-1.0, -1.0),
        size: Vec2::new(2.0, 2.0),
        nx: 3,
        nz: 3,
        heights: vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.2, 0.2, 0.9],
    });
    for g in [plane, hf] {
        let s = voxelize(&g, &[], &spec, &NoProgress);
        let d = spec.dims;
        for i in 0..d.nx {
            for j in 0..d.ny {
                for k in 0..d.nz {
                    let c = spec.center(i, j, k);
                    let want = if c.y < g.height_at(c.x, c.z) {
                        SolidGrid::GROUND
                    } else {
                        SolidGrid::AIR
                    };
                    assert_eq!(*s.labels.get(i, j, k), want, "{i} {j} {k}");
                }
            }
        }
        assert!(s.solid_count() > 0);
    }
}

#[test]
fn later_objects_win_and_objects_cover_ground() {
    let spec = GridSpec::from_domain(Vec3::splat(-0.5), Vec3::splat(1.0), 0.02);
    let a = object(
        Shape::Box(BoxShape {
            center: Vec3::ZERO,
            size: Vec3::splat(0.6),
        }),
        Transform::default(),
    );
    let b = object(
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 0.2,
        }),
        Transform::default(),
    );
    let g = Ground::Plane {
        height: 0.0,
        slope: Vec2::ZERO,
    };
    let s = voxelize(&g, &[a, b], &spec, &NoProgress);
    let at = |p: Vec3| {
        let v = spec.voxel_of(p);
        *s.labels.get(v.x as usize, v.y as usize, v.z as usize)
    };
    assert_eq!(at(Vec3::new(0.0, 0.01, 0.0)), SolidGrid::object_label(1));
    assert_eq!(at(Vec3::new(0.25, -0.1, 0.0)), SolidGrid::object_label(0));
    assert_eq!(at(Vec3::new(0.4, -0.1, 0.0)), SolidGrid::GROUND);
    assert_eq!(at(Vec3::new(0.4, 0.1, 0.0)), SolidGrid::AIR);
}

#[test]
fn identical_with_one_and_two_threads() {
    // The built-in lantern scene's objects (the lantern first, then two garden stones) over
    // its domain at 2 cm, on a sloped ground, with a mesh ball added.
    let scene = snowscape_scene::resolve("lantern").expect("built-in lantern");
    let spec = GridSpec::from_domain(scene.domain.origin, scene.domain_size, 0.02);
    let ground = Ground::Plane {
        height: 0.05,
        slope: Vec2::new(0.02, 0.0),
    };
    let ball = object(
        Shape::Mesh(MeshShape {
            path: "ball".into(),
            mesh: sphere_mesh(0.15),
        }),
        Transform {
            translate: Vec3::new(0.6, 0.3, 0.5),
            ..Transform::default()
        },
    );
    let mut objects = scene.objects.clone();
    assert_eq!(objects[0].name, "lantern");
    objects.push(ball);
    let run = |n: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap();
        pool.install(|| voxelize(&ground, &objects, &spec, &NoProgress))
    };
    let (one, two) = (run(1), run(2));
    assert!(one.labels == two.labels);
    // The lantern is there and about its analytic size: its parts overlap, so at least its
    // largest part and less than the sum of its parts.
    let voxels = |n: usize| {
        one.labels
            .as_slice()
            .iter()
            .filter(|&&l| l == SolidGrid::object_label(n))
            .count() as f64
            * spec.voxel_volume()
    };
    let lantern = &objects[0];
    let largest = (0..lantern.parts.len())
        .map(|i| {
            let o = Object {
                parts: vec![lantern.parts[i].clone()],
                ..lantern.clone()
            };
            o.volume_sum().unwrap()
        })
        .fold(0.0, f64::max);
    let (v, sum) = (voxels(0), lantern.volume_sum().unwrap());
    // 0.1315 m³ against 0.0689 and 0.1386 m³ at 2 cm.
    assert!(
        v > largest && v < sum,
        "lantern volume {v}, largest part {largest}, sum {sum}"
    );
}

#[test]
fn memory_estimate_is_the_label_grid() {
    let spec = GridSpec::from_domain(Vec3::ZERO, Vec3::new(2.0, 1.6, 2.0), 0.005);
    let e = estimate_memory(&spec);
    assert_eq!(e.bytes, 400 * 320 * 400 * 2);
    assert!(e.reduce_by.contains("domain.voxel"));
}
