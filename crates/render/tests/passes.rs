//! The compositing passes (`RenderOutput::passes`, `snowscape_render::aov`) on the test
//! fixture (a stone box on a soil plate, a level snow slab on the plate and a rounded cap on
//! the box; `common::fixture`): the snow mask, coverage, object id, normals and depth at
//! pixels whose surface is known from the fixture's geometry.

use crate::common::*;
use glam::Vec3;
use snowscape_core::{Camera, NoProgress, SolidGrid};
use snowscape_render::aov::{GROUND_ID, SKY_ID, SKY_Z, object_labels};
use snowscape_render::{RenderInput, RenderMode, RenderOutput, RenderParams, render};

fn input<'a>(f: &'a Fixture, params: &'a RenderParams, camera: Camera) -> RenderInput<'a> {
    RenderInput {
        snow: &f.snow,
        spec: f.spec,
        solid: Some(&f.solid),
        ground: Some(&f.ground),
        objects: &f.objects,
        camera,
        sun: sun(),
        params,
        seed: 11,
        grain: None,
    }
}

fn params() -> RenderParams {
    RenderParams {
        mode: RenderMode::Polygon,
        ..RenderParams::default()
    }
}

/// The pixel (column, row) whose area holds the world point `p`.
fn pixel_of(c: &Camera, p: Vec3) -> (usize, usize) {
    let (right, up, forward) = c.frame();
    let d = p - c.position;
    let z = d.dot(forward);
    let tan_half = (0.5 * c.fov.to_radians()).tan();
    let aspect = c.width as f32 / c.height as f32;
    let sx = d.dot(right) / z / (tan_half * aspect);
    let sy = d.dot(up) / z / tan_half;
    let px = 0.5 * (sx + 1.0) * c.width as f32;
    let py = 0.5 * (1.0 - sy) * c.height as f32;
    assert!(
        px >= 0.0 && py >= 0.0 && px < c.width as f32 && py < c.height as f32,
        "{p} is out of view"
    );
    (px as usize, py as usize)
}

/// The passes at pixel (x, y).
struct At<'a>(&'a RenderOutput, u32);

impl At<'_> {
    fn i(&self, (x, y): (usize, usize)) -> usize {
        y * self.1 as usize + x
    }
    fn snow(&self, p: (usize, usize)) -> f32 {
        self.0.passes.snow[self.i(p)]
    }
    fn coverage(&self, p: (usize, usize)) -> f32 {
        self.0.passes.coverage[self.i(p)]
    }
    fn id(&self, p: (usize, usize)) -> u32 {
        self.0.passes.object_id[self.i(p)]
    }
    fn normal(&self, p: (usize, usize)) -> Vec3 {
        Vec3::from_array(self.0.passes.normal[self.i(p)])
    }
    fn z(&self, p: (usize, usize)) -> f32 {
        self.0.passes.z[self.i(p)]
    }
}

/// The 3×3 block of pixels around `p`.
fn block((x, y): (usize, usize)) -> impl Iterator<Item = (usize, usize)> {
    (0..9).map(move |k| (x + k % 3 - 1, y + k / 3 - 1))
}

const BOX_LABEL: u32 = SolidGrid::object_label(0) as u32;

#[test]
fn labels_follow_the_solid_grid_whatever_the_order() {
    let f = fixture(0.02);
    // The fixture lists the ground first; the CLI lists the scene's objects, then the ground.
    assert_eq!(
        object_labels(&f.objects, Some(&f.ground)),
        [GROUND_ID, BOX_LABEL]
    );
    let cli_order = [f.objects[1].clone(), f.objects[0].clone()];
    assert_eq!(
        object_labels(&cli_order, Some(&f.ground)),
        [BOX_LABEL, GROUND_ID]
    );
    // Without a ground every mesh is an object.
    assert_eq!(object_labels(&cli_order, None), [2, 3]);
}

#[test]
fn passes_over_snow_stone_and_cap() {
    let f = fixture(0.01);
    let p = params();
    let cam = camera(160, 120);
    let out = render(&input(&f, &p, cam), &NoProgress).unwrap();
    let n = (cam.width * cam.height) as usize;
    let ps = &out.passes;
    assert_eq!(
        [
            ps.z.len(),
            ps.coverage.len(),
            ps.snow.len(),
            ps.normal.len(),
            ps.object_id.len()
        ],
        [n; 5]
    );
    let at = At(&out, cam.width);

    // Open snow on the slab in front of the box: all snow, on the ground, facing up, at the
    // depth of the plane y = SLAB.
    let slab = Vec3::new(0.16, SLAB, 0.24);
    let px = pixel_of(&cam, slab);
    for q in block(px) {
        assert_eq!(at.snow(q), 1.0, "snow mask at {q:?}");
        assert_eq!(at.coverage(q), 1.0);
        assert_eq!(at.id(q), GROUND_ID, "snow on the plate lies on the ground");
        let nrm = at.normal(q);
        assert!((nrm.length() - 1.0).abs() < 1e-4, "{nrm}");
        assert!(nrm.y > 3f32.to_radians().cos(), "level snow's normal {nrm}");
    }
    let ray = cam.ray(px.0 as f32 + 0.5, px.1 as f32 + 0.5);
    let t = (SLAB - ray.origin.y) / ray.dir.y;
    let want = t * ray.dir.dot(cam.frame().2);
    let got = at.z(px);
    assert!(
        (got - want).abs() < 0.01 * want,
        "camera-space depth {got} m, the plane's {want} m"
    );
    assert!(
        got <= out.depth[at.i(px)] + 1e-5,
        "z is along the axis, not the ray"
    );

    // The box's bare +z face, halfway between the slab and the box's top: no snow, the
    // box's label, a horizontal normal facing +z.
    let face = Vec3::new(0.0, 0.5 * (SLAB + BOX_TOP), BOX_HALF);
    for q in block(pixel_of(&cam, face)) {
        assert_eq!(at.snow(q), 0.0, "snow on the box's side at {q:?}");
        assert_eq!(at.coverage(q), 1.0);
        assert_eq!(at.id(q), BOX_LABEL);
        let nrm = at.normal(q);
        assert!(
            nrm.y.abs() < 3f32.to_radians().sin(),
            "vertical face's normal {nrm}"
        );
        assert!(nrm.z > 0.99, "{nrm}");
    }

    // The cap on the box (its side toward the camera): snow that lies on the box.
    let cap = Vec3::new(0.03, BOX_TOP + 0.8 * CAP, 0.03);
    for q in block(pixel_of(&cam, cap)) {
        assert_eq!(at.snow(q), 1.0, "cap at {q:?}");
        assert_eq!(at.id(q), BOX_LABEL, "the cap lies on the box");
    }

    // Edges are anti-aliased in the mattes; the id is one of the labels, never a blend.
    let partial = ps.snow.iter().filter(|&&s| s > 0.0 && s < 1.0).count();
    assert!(partial > 20, "{partial} pixels of partial snow");
    assert!(
        ps.object_id
            .iter()
            .all(|&i| [SKY_ID, GROUND_ID, BOX_LABEL].contains(&i))
    );
    for i in 0..n {
        assert!(ps.snow[i] <= ps.coverage[i]);
        assert!(ps.z[i] > 0.0 && ps.z[i] <= SKY_Z);
    }
}

#[test]
fn sky_and_horizon() {
    let f = fixture(0.02);
    let p = params();
    // Low over the slab, looking out: the sky at the top, the surround's snow below.
    let cam = Camera {
        position: Vec3::new(0.12, 0.16, 0.12),
        look_at: Vec3::new(1.0, 0.02, 1.0),
        up: Vec3::Y,
        fov: 30.0,
        width: 96,
        height: 64,
    };
    let out = render(&input(&f, &p, cam), &NoProgress).unwrap();
    let at = At(&out, cam.width);
    let w = cam.width as usize;
    for x in 0..w {
        let top = (x, 0);
        assert_eq!(
            (at.coverage(top), at.snow(top), at.id(top), at.z(top)),
            (0.0, 0.0, SKY_ID, SKY_Z)
        );
        assert_eq!(at.normal(top), Vec3::ZERO);
        assert!(out.depth[x].is_infinite());
        // The bottom row sees snow (the slab or the surround beyond the domain).
        let bottom = (x, cam.height as usize - 1);
        assert_eq!((at.coverage(bottom), at.snow(bottom)), (1.0, 1.0));
        assert_eq!(at.id(bottom), GROUND_ID);
    }
    // The horizon: pixels partly sky, partly snow.
    let edge = out
        .passes
        .coverage
        .iter()
        .filter(|&&c| c > 0.0 && c < 1.0)
        .count();
    assert!(edge >= w / 2, "{edge} pixels on the horizon");
}

/// The passes come from the same samples, whatever the thread count.
#[test]
fn same_passes_for_one_and_two_threads() {
    let f = fixture(0.02);
    let p = params();
    let cam = camera(64, 48);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render(&input(&f, &p, cam), &NoProgress).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.image, b.image);
    assert_eq!(a.passes, b.passes);
}
