//! Passes for compositing (arbitrary output variables) beside the picture: per pixel the
//! camera-space depth, the coverage (alpha matte), the snow mask, the normal and an object id,
//! found from the same camera samples as the picture (no ray is traced for them but one
//! straight down from each snow hit, for the id of what the snow lies on).
//!
//! Over a pixel's samples (one at its centre, or the `spp` of an anti-aliased pixel, as the
//! picture takes them, [`crate::film`]):
//!
//! - `z`: the nearest camera-space depth (along the camera's view axis, not along the ray:
//!   the "Z"/"Depth" of Blender and of Nuke's depth tools) of any sample's hit, metres;
//!   [`SKY_Z`] (1e10, as Blender writes for the background) where every sample saw the sky.
//!   The nearest, not the mean: an edge pixel's depth is a surface's, never one between.
//! - `coverage`: the fraction of the samples that hit a surface (sky 0, anti-aliased edges in
//!   between), the alpha matte to put the render over other footage. The picture is *not*
//!   premultiplied by it (the sky is drawn in the picture), so it is a separate matte rather
//!   than the picture's alpha.
//! - `snow`: the fraction of the samples whose hit is snow: the cover, the surround beyond
//!   the domain and the far snow plane. A matte of the snow, anti-aliased.
//! - `normal`: the mean world-space unit shading normal of the samples' hits (turned toward
//!   the eye), renormalised; zero for the sky.
//! - `object_id`: one integer per pixel, not anti-aliased: the id most of the samples hit
//!   (on a tie the nearest): [`SKY_ID`] 0 for the sky, an obstacle's label as in the solid
//!   grid (`labels.npy`: [`GROUND_ID`] 1 the ground, `n + 2` scene object `n`), and on snow
//!   the label of what the snow lies on (the first obstacle straight below the hit, the ground
//!   where there is none; the ground for the surround and the far plane). Snow carries no id
//!   of its own: `id == n + 2` is object `n` with its snow, `snow` splits the two.
//!
//! Which input object is which label ([`object_labels`]): the ground's mesh, the one whose
//! every vertex lies on [`crate::RenderInput::ground`], is 1; the others are the scene's
//! objects in their order, `2, 3, …`. The CLI's list (objects, then the ground) and the tests'
//! (the ground, then the objects) both number scene object `n` as `n + 2`.

use glam::{Vec2, Vec3};
use snowscape_core::{SolidGrid, TriMesh};

use crate::RenderObject;
use crate::integrator::Sample;

/// The object id of the sky.
pub const SKY_ID: u32 = SolidGrid::AIR as u32;
/// The object id of the ground (and of the snow on it).
pub const GROUND_ID: u32 = SolidGrid::GROUND as u32;
/// The depth ([`Passes::z`]) of a pixel that saw only the sky, metres (as Blender writes for
/// the background: compositors handle a large finite value better than infinity).
pub const SKY_Z: f32 = 1e10;

/// Per-pixel passes of a render for compositing, each row-major from the top-left like the
/// picture (see the [module documentation](self) for how each is found from the samples).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Passes {
    /// Camera-space depth (along the view axis) of the nearest hit, metres; [`SKY_Z`] for
    /// the sky.
    pub z: Vec<f32>,
    /// Fraction of the samples that hit a surface, 0..1 (sky 0): the alpha matte.
    pub coverage: Vec<f32>,
    /// Fraction of the samples that hit snow, 0..1: the snow matte.
    pub snow: Vec<f32>,
    /// Mean world-space unit normal of the hits (zero for the sky).
    pub normal: Vec<[f32; 3]>,
    /// The majority object id: 0 sky, 1 ground, `n + 2` scene object `n` (snow: what it
    /// lies on).
    pub object_id: Vec<u32>,
}

impl Passes {
    /// Bytes per pixel the passes hold.
    pub const BYTES_PER_PIXEL: u64 = 4 + 4 + 4 + 12 + 4;

    /// Empty passes with room for `n` pixels.
    pub(crate) fn with_capacity(n: usize) -> Self {
        Self {
            z: Vec::with_capacity(n),
            coverage: Vec::with_capacity(n),
            snow: Vec::with_capacity(n),
            normal: Vec::with_capacity(n),
            object_id: Vec::with_capacity(n),
        }
    }

    /// Appends `other`'s pixels.
    pub(crate) fn append(&mut self, other: Passes) {
        self.z.extend(other.z);
        self.coverage.extend(other.coverage);
        self.snow.extend(other.snow);
        self.normal.extend(other.normal);
        self.object_id.extend(other.object_id);
    }

    /// Appends one pixel.
    pub(crate) fn push(&mut self, p: Pixel) {
        self.z.push(p.z);
        self.coverage.push(p.coverage);
        self.snow.push(p.snow);
        self.normal.push(p.normal.to_array());
        self.object_id.push(p.object_id);
    }

    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.z.len()
    }

    /// True when there are no pixels.
    pub fn is_empty(&self) -> bool {
        self.z.is_empty()
    }
}

/// One pixel of the passes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pixel {
    pub z: f32,
    pub coverage: f32,
    pub snow: f32,
    pub normal: Vec3,
    pub object_id: u32,
}

/// The camera-space depth of a sample seen along the unit direction `dir` ([`SKY_Z`] for the
/// sky), with `forward` the camera's unit view axis.
#[inline]
pub(crate) fn camera_z(s: &Sample, dir: Vec3, forward: Vec3) -> f32 {
    if s.depth.is_finite() {
        s.depth * dir.dot(forward)
    } else {
        SKY_Z
    }
}

impl Pixel {
    /// A pixel of one sample (its centre's), `z` its camera-space depth.
    #[inline]
    pub(crate) fn single(s: &Sample, z: f32) -> Self {
        let hit = s.depth.is_finite();
        Self {
            z,
            coverage: f32::from(u8::from(hit)),
            snow: f32::from(u8::from(s.snow)),
            normal: s.normal,
            object_id: s.label,
        }
    }
}

/// Sums a pixel's samples into its passes.
#[derive(Default)]
pub(crate) struct Accum {
    n: u32,
    hits: u32,
    snow: u32,
    normal: Vec3,
    z: f32,
    /// (label, camera-space depth) per sample.
    ids: Vec<(u32, f32)>,
}

impl Accum {
    /// Starts a pixel whose nearest depth so far is `z` (its centre sample's).
    pub(crate) fn start(&mut self, z: f32) {
        self.n = 0;
        self.hits = 0;
        self.snow = 0;
        self.normal = Vec3::ZERO;
        self.z = z;
        self.ids.clear();
    }

    /// Adds one sample with camera-space depth `z`.
    #[inline]
    pub(crate) fn add(&mut self, s: &Sample, z: f32) {
        self.n += 1;
        if s.depth.is_finite() {
            self.hits += 1;
            self.normal += s.normal;
        }
        self.snow += u32::from(s.snow);
        self.z = self.z.min(z);
        self.ids.push((s.label, z));
    }

    /// The pixel: fractions over the samples added, the majority id (on a tie the one with
    /// the nearest sample).
    pub(crate) fn finish(&mut self) -> Pixel {
        let n = self.n.max(1) as f32;
        self.ids
            .sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        // Runs of equal labels, each led by its nearest sample: the longest, then nearest.
        let mut best = (0u32, f32::INFINITY, SKY_ID);
        let mut i = 0;
        while i < self.ids.len() {
            let (label, z) = self.ids[i];
            let mut j = i;
            while j < self.ids.len() && self.ids[j].0 == label {
                j += 1;
            }
            let count = (j - i) as u32;
            if count > best.0 || (count == best.0 && z < best.1) {
                best = (count, z, label);
            }
            i = j;
        }
        Pixel {
            z: self.z,
            coverage: self.hits as f32 / n,
            snow: self.snow as f32 / n,
            normal: self.normal.normalize_or_zero(),
            object_id: best.2,
        }
    }
}

/// The object id ([`Passes::object_id`]) of each input object, by index: [`GROUND_ID`] for
/// the ground's mesh (non-empty, every vertex on `ground`'s surface), then `2, 3, …` for the
/// others in their order (scene object `n` is `n + 2`, as in the solid grid's labels).
pub fn object_labels(
    objects: &[RenderObject],
    ground: Option<&snowscape_geometry::Ground>,
) -> Vec<u32> {
    let on_ground = |m: &TriMesh| {
        let Some(g) = ground else { return false };
        !m.positions.is_empty()
            && m.positions.iter().all(|p| {
                let y = g.height_at(p.x, p.z);
                y.is_finite() && (p.y - y).abs() <= 1e-5 * (1.0 + y.abs())
            })
    };
    let mut next = SolidGrid::object_label(0) as u32;
    let mut ground_seen = false;
    objects
        .iter()
        .map(|o| {
            if !ground_seen && on_ground(&o.mesh) {
                ground_seen = true;
                GROUND_ID
            } else {
                next += 1;
                next - 1
            }
        })
        .collect()
}

/// The object ids of a render's obstacles ([`object_labels`]) and, for the id of what snow
/// lies on, the plan (xz) boxes of the obstacles other than the ground: snow outside all of
/// them lies on the ground, with no ray to trace.
#[derive(Clone, Debug, Default)]
pub struct ObjectIds {
    /// Object id per input object.
    pub labels: Vec<u32>,
    /// Plan boxes (min, max of x and z) of the non-ground objects' meshes, grown by a hair.
    boxes: Vec<(Vec2, Vec2)>,
}

impl ObjectIds {
    /// The ids of `objects` over `ground` ([`object_labels`]) and their plan boxes.
    pub fn new(objects: &[RenderObject], ground: Option<&snowscape_geometry::Ground>) -> Self {
        let labels = object_labels(objects, ground);
        let boxes = objects
            .iter()
            .zip(&labels)
            .filter(|(o, l)| **l != GROUND_ID && !o.mesh.is_empty())
            .map(|(o, _)| {
                let b = o.mesh.bounds();
                let (lo, hi) = (Vec2::new(b.min.x, b.min.z), Vec2::new(b.max.x, b.max.z));
                let eps = 1e-4 * (hi - lo).max_element()
                    + 1e-5 * (1.0 + lo.abs().max(hi.abs()).max_element());
                (lo - Vec2::splat(eps), hi + Vec2::splat(eps))
            })
            .collect();
        Self { labels, boxes }
    }

    /// The id of input object `n` (the ground's for an unknown index).
    #[inline]
    pub fn of(&self, n: u32) -> u32 {
        self.labels.get(n as usize).copied().unwrap_or(GROUND_ID)
    }

    /// False when nothing but the ground can lie straight below the point `p`.
    #[inline]
    pub fn may_lie_on_object(&self, p: Vec3) -> bool {
        self.boxes
            .iter()
            .any(|(lo, hi)| p.x >= lo.x && p.x <= hi.x && p.z >= lo.y && p.z <= hi.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(label: u32, depth: f32, snow: bool, normal: Vec3) -> Sample {
        Sample {
            label,
            depth,
            snow,
            normal,
            ..Sample::default()
        }
    }

    /// Fractions over the samples, the majority id (the nearest on a tie), the nearest depth
    /// and the renormalised mean normal.
    #[test]
    fn a_pixel_of_four_samples() {
        let mut a = Accum::default();
        a.start(5.0);
        let sky = sample(SKY_ID, f32::INFINITY, false, Vec3::ZERO);
        a.add(&sky, SKY_Z);
        a.add(&sample(2, 3.0, true, Vec3::Y), 2.5);
        a.add(&sample(1, 4.0, true, Vec3::X), 3.5);
        a.add(&sky, SKY_Z);
        let p = a.finish();
        assert_eq!((p.coverage, p.snow, p.z), (0.5, 0.5, 2.5));
        assert_eq!(p.object_id, SKY_ID, "two of four saw the sky");
        assert!((p.normal - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6);
        // A tie between two ids goes to the nearer.
        a.start(SKY_Z);
        for (l, z) in [(3, 2.0), (2, 1.0), (3, 2.1), (2, 1.5)] {
            a.add(&sample(l, z, false, Vec3::Z), z);
        }
        let p = a.finish();
        assert_eq!((p.object_id, p.z, p.coverage, p.snow), (2, 1.0, 1.0, 0.0));
    }
}
