//! What a valid scene may still get wrong, found before anything runs: an object outside
//! the domain (dropped) or cut by it, an object whose size says its file is in other units
//! (10× the domain or more, or under two voxels everywhere), a camera that sees none of the
//! domain; and, once the solid grid exists, an object that fills most of the domain.
//!
//! Promise: each [`Warning`] names the object or key, what was found in metres or voxels,
//! and the change that fixes it. A built-in scene gives none (tested).

use crate::Scene;
use snowscape_core::{Aabb, Vec3, Warning};
use snowscape_geometry::Ground;

/// An object this many times the domain's largest side or more is in the wrong units.
const TOO_LARGE: f32 = 10.0;
/// An object whose largest side is under this many voxels does not show.
const TOO_SMALL_VOXELS: f32 = 2.0;
/// Share of an object's bounding box that may lie outside the domain unremarked.
const CUT_TOLERANCE: f32 = 0.01;
/// Share of the domain's voxels above which one object is suspect.
const FILLS_TOO_MUCH: f64 = 0.5;

impl Scene {
    /// The warnings known from the scene alone, in file order.
    pub fn warnings(&self) -> Vec<Warning> {
        let mut w = Vec::new();
        for (n, ob) in self.objects.iter().enumerate() {
            w.extend(self.object_warning(n, ob.bounds()));
        }
        w.extend(self.camera_warning());
        w
    }

    /// The warnings that need the solid grid: `voxels[n]` is the number of voxels object
    /// `n` fills.
    pub fn voxel_warnings(&self, voxels: &[u64]) -> Vec<Warning> {
        let total = self.domain.dims.len() as u64;
        let mut w = Vec::new();
        for (n, (ob, &count)) in self.objects.iter().zip(voxels).enumerate() {
            if total > 0 && count as f64 > FILLS_TOO_MUCH * total as f64 {
                w.push(Warning::before_run(
                    "object-fills-domain",
                    format!("object.{n}"),
                    format!(
                        "object `{}` fills {:.0} % of the domain's voxels ({count} of {total}), leaving \
                         little room for snow to fall; is it in other units than metres? {}",
                        ob.name,
                        100.0 * count as f64 / total as f64,
                        scale_hint(size_of(ob.bounds()).max_element())
                    ),
                ));
            }
        }
        w
    }

    /// At most one warning about object `n`: outside, too large, too small, or cut.
    fn object_warning(&self, n: usize, b: Aabb) -> Option<Warning> {
        let name = &self.objects[n].name;
        let key = format!("object.{n}");
        let domain = self.domain.bounds();
        let size = size_of(b);
        let largest_domain = (domain.max - domain.min).max_element();
        if size.max_element() >= TOO_LARGE * largest_domain {
            return Some(Warning::before_run(
                "object-too-large",
                key,
                format!(
                    "object `{name}` is {} across, {:.0}× the domain's largest side ({} m); \
                     is its file in other units than metres? {}",
                    metres(size),
                    size.max_element() / largest_domain,
                    num(largest_domain),
                    scale_hint(size.max_element())
                ),
            ));
        }
        if b.intersect(domain).is_empty() {
            return Some(Warning::before_run(
                "object-outside-domain",
                key,
                format!(
                    "object `{name}` lies entirely outside the domain and is left out: it spans \
                     {} and the domain {}; move it with `translate` or widen [domain]",
                    span(b),
                    span(domain)
                ),
            ));
        }
        let h = self.domain.voxel;
        if size.max_element() < TOO_SMALL_VOXELS * h {
            return Some(Warning::before_run(
                "object-too-small",
                key,
                format!(
                    "object `{name}` is {} across, under two voxels ({} m) in every direction, so \
                     it will not show; is its file in other units than metres (`scale`), or is \
                     `domain.voxel` too coarse?",
                    metres(size),
                    num(2.0 * h)
                ),
            ));
        }
        // The part cut off by the domain's faces; below the floor, ground hides it anyway.
        let mut keep = domain;
        if !matches!(self.ground, Ground::None) {
            keep.min.y = f32::NEG_INFINITY;
        }
        let inside = b.intersect(keep);
        let (v_all, v_in) = (volume(size), volume(size_of(inside)));
        let cut = if v_all > 0.0 { 1.0 - v_in / v_all } else { 0.0 };
        (cut > CUT_TOLERANCE).then(|| {
            Warning::before_run(
                "object-cut-by-domain",
                key,
                format!(
                    "{:.0} % of object `{name}`'s bounding box lies outside the domain ({}) and \
                     is cut off: it spans {} and the domain {}; move it or widen [domain]",
                    100.0 * cut,
                    faces_crossed(b, keep),
                    span(b),
                    span(domain)
                ),
            )
        })
    }

    /// A warning when no ray of the camera meets the domain.
    fn camera_warning(&self) -> Option<Warning> {
        let c = &self.camera;
        let domain = self.domain.bounds();
        let n = 32;
        let sees = (0..=n).any(|a| {
            (0..=n).any(|b| {
                let ray = c.ray(
                    c.width as f32 * a as f32 / n as f32,
                    c.height as f32 * b as f32 / n as f32,
                );
                domain.hit(&ray, 0.0, f32::INFINITY).is_some()
            })
        });
        (!sees).then(|| {
            Warning::before_run(
                "camera-misses-domain",
                "camera",
                format!(
                    "the camera at {} looking at {} sees none of the domain {}: the picture will \
                     show only the snow surround and sky; point `camera.look_at` into the domain",
                    point(c.position),
                    point(c.look_at),
                    span(domain)
                ),
            )
        })
    }
}

fn size_of(b: Aabb) -> Vec3 {
    if b.is_empty() {
        Vec3::ZERO
    } else {
        b.max - b.min
    }
}

fn volume(s: Vec3) -> f32 {
    s.x.max(0.0) * s.y.max(0.0) * s.z.max(0.0)
}

/// The suggestion for an object `largest` metres across.
fn scale_hint(largest: f32) -> String {
    format!(
        "if it is in centimetres, write `scale = [0.01, 0.01, 0.01]` ({:.3} m across then); \
         in millimetres, `scale = [0.001, 0.001, 0.001]` ({:.3} m)",
        largest * 0.01,
        largest * 0.001
    )
}

/// A length for people: at most four decimals, no trailing zeros (the grid's 1.1999998
/// reads 1.2).
fn num(x: f32) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

fn metres(s: Vec3) -> String {
    format!("{:.3} × {:.3} × {:.3} m", s.x, s.y, s.z)
}

fn point(p: Vec3) -> String {
    format!("[{:.2}, {:.2}, {:.2}]", p.x, p.y, p.z)
}

fn span(b: Aabb) -> String {
    format!("{}..{} m", point(b.min), point(b.max))
}

/// Which faces of `keep` the box `b` sticks out of, e.g. "above y = 1.6 m, west of x = -1 m".
fn faces_crossed(b: Aabb, keep: Aabb) -> String {
    let mut v = Vec::new();
    let names = [
        ("x", "west of", "east of"),
        ("y", "below", "above"),
        ("z", "north of", "south of"),
    ];
    for (a, (axis, low, high)) in names.iter().enumerate() {
        if b.min[a] < keep.min[a] {
            v.push(format!("{low} {axis} = {} m", num(keep.min[a])));
        }
        if b.max[a] > keep.max[a] {
            v.push(format!("{high} {axis} = {} m", num(keep.max[a])));
        }
    }
    v.join(", ")
}
