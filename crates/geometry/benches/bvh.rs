//! Triangle BVH: build time and closest-hit primary rays (1280 × 720) into about a million
//! triangles (a bumpy ground sheet plus tessellated spheres), ours against `obvhs`'s CWBVH
//! (PLOC build, 8-wide SIMD traversal) on the same rays.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Vec2, Vec3, Vec3A};
use rayon::prelude::*;
use snowscape_core::{Aabb, Ray, TriMesh};
use snowscape_geometry::{Bvh, Ground, HeightField, Shape, Sphere};
use std::hint::black_box;

fn scene() -> TriMesh {
    let n = 601;
    let heights = (0..n * n)
        .map(|i| {
            let (x, z) = ((i % n) as f32 / n as f32, (i / n) as f32 / n as f32);
            0.05 * (x * 40.0).sin() * (z * 30.0).cos()
        })
        .collect();
    let g = Ground::HeightField(HeightField {
        origin: Vec2::splat(-1.0),
        size: Vec2::splat(2.0),
        nx: n,
        nz: n,
        heights,
    });
    let mut m = g.tessellate(Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0)), 2.0 / 600.0);
    for k in 0..40 {
        let c = Vec3::new(
            -0.8 + 0.4 * (k % 5) as f32,
            0.1 + 0.05 * (k % 3) as f32,
            -0.8 + 0.2 * (k / 5) as f32,
        );
        m.append(
            &Shape::Sphere(Sphere {
                center: c,
                radius: 0.08,
            })
            .tessellate(0.0025),
        );
    }
    m
}

fn rays() -> Vec<Ray> {
    let (w, h) = (1280, 720);
    let eye = Vec3::new(1.6, 1.1, 2.2);
    let fwd = (Vec3::new(0.0, 0.0, 0.0) - eye).normalize();
    let right = fwd.cross(Vec3::Y).normalize();
    let up = right.cross(fwd);
    let tan = (35f32.to_radians() * 0.5).tan();
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            let sx = (2.0 * x / w as f32 - 1.0) * tan * w as f32 / h as f32;
            let sy = (1.0 - 2.0 * y / h as f32) * tan;
            Ray::new(eye, (fwd + sx * right + sy * up).normalize())
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mesh = scene();
    let rays = rays();
    eprintln!("{} triangles, {} rays", mesh.len(), rays.len());
    let mut g = c.benchmark_group("bvh");
    g.sample_size(10);
    g.bench_function("build_ours", |b| {
        b.iter(|| black_box(Bvh::build(&mesh)).node_count())
    });
    let bvh = Bvh::build(&mesh);
    g.bench_function("primary_rays_ours", |b| {
        b.iter(|| {
            rays.par_iter()
                .filter(|r| bvh.intersect(&mesh, r, 0.0, f32::INFINITY).is_some())
                .count()
        })
    });
    g.bench_function("shadow_rays_ours", |b| {
        b.iter(|| {
            rays.par_iter()
                .filter(|r| bvh.occluded(&mesh, r, 0.0, f32::INFINITY))
                .count()
        })
    });
    let tris: Vec<obvhs::triangle::Triangle> = (0..mesh.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            obvhs::triangle::Triangle {
                v0: a.into(),
                v1: b.into(),
                v2: c.into(),
            }
        })
        .collect();
    let build = || {
        obvhs::cwbvh::builder::build_cwbvh_from_tris(
            &tris,
            obvhs::BvhBuildParams::medium_build(),
            &mut Default::default(),
        )
    };
    g.bench_function("build_obvhs", |b| b.iter(|| black_box(build()).nodes.len()));
    let cw = build();
    let ours_hits = rays
        .par_iter()
        .filter(|r| bvh.intersect(&mesh, r, 0.0, f32::INFINITY).is_some())
        .count();
    let theirs = |r: &Ray| {
        let ray = obvhs::ray::Ray::new_inf(Vec3A::from(r.origin), Vec3A::from(r.dir));
        let mut hit = obvhs::ray::RayHit::none();
        cw.ray_traverse(ray, &mut hit, |ray, id| {
            tris[cw.primitive_indices[id] as usize].intersect(ray)
        })
    };
    eprintln!(
        "hits: ours {ours_hits}, obvhs {}",
        rays.par_iter().filter(|r| theirs(r)).count()
    );
    g.bench_function("primary_rays_obvhs", |b| {
        b.iter(|| rays.par_iter().filter(|r| theirs(r)).count())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
