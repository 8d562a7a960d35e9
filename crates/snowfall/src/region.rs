//! The box the animation's flakes live in: what the cameras see up to the distance `far`.
//!
//! The box is turned about the vertical axis (its **yaw**) to the cameras' mean horizontal
//! view direction, so it hugs the view: a narrow view looking diagonally across the world's
//! axes would otherwise need an axis-aligned box of up to twice its area (a 12° view: 0.6 of
//! the aligned box). For a wide view the turn gains little: a sector of ±25° (the built-in
//! `hut`'s camera) spans nearly as far across as along, and its box holds 2.5 % less air than
//! the aligned one; most of the air simulated but not seen lies in the box's corners beside
//! the view's wedge and above or below its pyramid, which no turn removes.
//!
//! The box's own frame has the axes `u` = (cos yaw, 0, sin yaw), y and `v` = (−sin yaw, 0,
//! cos yaw); a point's coordinates in it are (p·u, p.y, p·v). Only the box's own tests
//! ([`FlakeRegion::contains`]), its wrapping ([`FlakeRegion::wrap`]) and its samples
//! ([`FlakeRegion::sample_top`], [`FlakeRegion::sample_volume`]) use that frame; the flakes,
//! the wind and the cover stay in world coordinates.
//!
//! Promise: [`flake_region`] returns a box that holds every point above the lowest ground
//! that any of the cameras sees at a distance of at most `far` from its eye (the view pyramid
//! cut by the ball of radius `far`), raised to the domain's top (flakes are born at the
//! region's top, so it must reach at least the sky over the cover), grown by [`MARGIN`] on
//! every side (so a flake entering the view comes from outside it) but not below the lowest
//! ground (no flake lives there).
//!
//! The box is exact for the pyramid ∩ ball, not just for the pyramid's far corners: along
//! each of its axis directions a the farthest point is eye + far · max(0, max_{d in the cone,
//! |d| = 1} a·d), and the maximum of a·d over the cone's unit directions is 1 when a lies
//! inside the cone, otherwise it is reached on one of the four faces (a wedge between two
//! corner rays: the projection of a onto the face's plane when that falls inside the wedge,
//! otherwise the better of the two corner rays). Cutting at depth `far` instead (the
//! pyramid's far plane) would be 1/cos of the half-diagonal larger (19 % at a 35° 16:9 view)
//! and hold that many more flakes.

use glam::Vec3;
use snowscape_core::{Aabb, Camera};

/// Metres the region extends beyond what the cameras see, on every side.
pub const MARGIN: f32 = 0.5;

/// A box turned about the vertical axis: where the animation's flakes live.
///
/// Plain data: the yaw, its two horizontal unit axes and the box's corners in its own frame
/// (coordinates (p·u, y, p·v)). The flakes are born at its top, fill it at the start, wrap
/// around its two horizontal sides and fall out of its bottom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlakeRegion {
    yaw: f32,
    u: Vec3,
    v: Vec3,
    min: Vec3,
    max: Vec3,
}

impl FlakeRegion {
    /// The box turned by `yaw` radians about the vertical axis (its first axis (cos yaw, 0,
    /// sin yaw)), spanning `min` to `max` in its own frame: (p·u, y, p·v).
    pub fn new(yaw: f32, min: Vec3, max: Vec3) -> Self {
        let (s, c) = if yaw == 0.0 {
            (0.0, 1.0)
        } else {
            yaw.sin_cos()
        };
        FlakeRegion {
            yaw,
            u: Vec3::new(c, 0.0, s),
            v: Vec3::new(-s, 0.0, c),
            min,
            max,
        }
    }

    /// The axis-aligned box `b` (yaw 0: its frame is the world's).
    pub fn aligned(b: Aabb) -> Self {
        FlakeRegion::new(0.0, b.min, b.max)
    }

    /// The yaw, radians: the box's first horizontal axis is (cos yaw, 0, sin yaw).
    pub fn yaw(&self) -> f32 {
        self.yaw
    }

    /// The yaw, degrees.
    pub fn yaw_degrees(&self) -> f32 {
        self.yaw.to_degrees()
    }

    /// The box's horizontal unit axes u and v, in world coordinates.
    pub fn axes(&self) -> (Vec3, Vec3) {
        (self.u, self.v)
    }

    /// The box's corners in its own frame (p·u, y, p·v).
    pub fn local_min(&self) -> Vec3 {
        self.min
    }

    /// See [`FlakeRegion::local_min`].
    pub fn local_max(&self) -> Vec3 {
        self.max
    }

    /// Edge lengths along u, y and v.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// Volume, m³.
    pub fn volume(&self) -> f64 {
        self.size().as_dvec3().element_product()
    }

    /// Area of the top (and of the bottom), m².
    pub fn top_area(&self) -> f64 {
        let s = self.size().as_dvec3();
        s.x * s.z
    }

    /// Height of the bottom, m.
    pub fn bottom(&self) -> f32 {
        self.min.y
    }

    /// Height of the top, m.
    pub fn top(&self) -> f32 {
        self.max.y
    }

    /// Height, m.
    pub fn height(&self) -> f32 {
        self.max.y - self.min.y
    }

    /// True when its sides are finite and positive and its yaw finite.
    pub fn is_valid(&self) -> bool {
        self.yaw.is_finite()
            && self.min.is_finite()
            && self.max.is_finite()
            && self.size().min_element() > 0.0
    }

    /// The world point `p` in the box's frame: (p·u, p.y, p·v).
    #[inline]
    pub fn to_local(&self, p: Vec3) -> Vec3 {
        Vec3::new(
            p.x * self.u.x + p.z * self.u.z,
            p.y,
            p.x * self.v.x + p.z * self.v.z,
        )
    }

    /// The point of the box's frame `l` in world coordinates.
    #[inline]
    pub fn to_world(&self, l: Vec3) -> Vec3 {
        Vec3::new(
            l.x * self.u.x + l.z * self.v.x,
            l.y,
            l.x * self.u.z + l.z * self.v.z,
        )
    }

    /// True when `p` lies inside the box or on its boundary.
    pub fn contains(&self, p: Vec3) -> bool {
        let l = self.to_local(p);
        l.cmpge(self.min).all() && l.cmple(self.max).all()
    }

    /// `p` moved by whole periods of the box's two horizontal sides (along u and v) into
    /// [min, max) of each; `p` itself, bit for bit, when it is inside already. Its height is
    /// kept.
    #[inline]
    pub fn wrap(&self, p: Vec3) -> Vec3 {
        let l = self.to_local(p);
        let wrap = |x: f32, lo: f32, hi: f32| {
            if x >= lo && x < hi {
                0.0
            } else {
                lo + (x - lo).rem_euclid(hi - lo) - x
            }
        };
        let (du, dv) = (
            wrap(l.x, self.min.x, self.max.x),
            wrap(l.z, self.min.z, self.max.z),
        );
        if du == 0.0 && dv == 0.0 {
            return p;
        }
        let (x, z) = (
            p.x + du * self.u.x + dv * self.v.x,
            p.z + du * self.u.z + dv * self.v.z,
        );
        Vec3::new(x, p.y, z)
    }

    /// The point of the top at the fractions `u` along the first horizontal side and `v`
    /// along the second (each in [0, 1]).
    #[inline]
    pub fn sample_top(&self, u: f32, v: f32) -> Vec3 {
        let s = self.size();
        self.to_world(Vec3::new(
            self.min.x + u * s.x,
            self.max.y,
            self.min.z + v * s.z,
        ))
    }

    /// The point of the box at the fractions `u` and `v` along its horizontal sides and `w`
    /// up its height (each in [0, 1]).
    #[inline]
    pub fn sample_volume(&self, u: f32, v: f32, w: f32) -> Vec3 {
        let s = self.size();
        self.to_world(Vec3::new(
            self.min.x + u * s.x,
            self.min.y + w * s.y,
            self.min.z + v * s.z,
        ))
    }

    /// The box's eight corners, world coordinates.
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            let pick = |bit: usize, a: f32, b: f32| if i >> bit & 1 == 0 { a } else { b };
            self.to_world(Vec3::new(
                pick(0, self.min.x, self.max.x),
                pick(1, self.min.y, self.max.y),
                pick(2, self.min.z, self.max.z),
            ))
        })
    }

    /// The axis-aligned box of its corners, world coordinates (for reports).
    pub fn bounds(&self) -> Aabb {
        if self.yaw == 0.0 {
            return Aabb::new(self.min, self.max);
        }
        Aabb::from_points(self.corners())
    }
}

impl From<Aabb> for FlakeRegion {
    fn from(b: Aabb) -> Self {
        FlakeRegion::aligned(b)
    }
}

/// The yaw of the cameras' mean horizontal view direction, radians: the mean of their unit
/// forward directions projected onto the ground plane (a camera looking straight down, or one
/// that forms no image, adds nothing); 0 (the x axis) when that mean vanishes.
pub fn mean_yaw(cameras: &[Camera]) -> f32 {
    let sum = cameras
        .iter()
        .filter(|c| !c.is_degenerate())
        .map(|c| {
            let f = (c.look_at - c.position).normalize();
            Vec3::new(f.x, 0.0, f.z)
        })
        .sum::<Vec3>();
    let n = cameras.len().max(1) as f32;
    if sum.length() / n < 1e-4 {
        return 0.0;
    }
    sum.z.atan2(sum.x)
}

/// The box holding every camera's view up to distance `far` from its eye (the union over a
/// camera path's cameras), turned to their mean horizontal view direction ([`mean_yaw`]),
/// its top raised to at least `top_y` (the domain's top), grown by [`MARGIN`] on every side,
/// then its bottom raised to `floor_y` (the lowest ground; −∞ for none). Its sides are empty
/// (min > max) without cameras.
pub fn flake_region(cameras: &[Camera], far: f32, floor_y: f32, top_y: f32) -> FlakeRegion {
    let frame = FlakeRegion::new(mean_yaw(cameras), Vec3::ZERO, Vec3::ZERO);
    let mut b = cameras
        .iter()
        .fold(Aabb::EMPTY, |b, c| b.union(view_box(c, far, &frame)));
    if b.is_empty() {
        return FlakeRegion::new(frame.yaw, b.min, b.max);
    }
    b.max.y = b.max.y.max(top_y);
    let mut b = b.expand(MARGIN);
    // No margin under the lowest ground: no flake lives there, and the box's volume is then
    // the air's over level ground (the number of flakes `count` asks for is in it).
    b.min.y = b.min.y.max(floor_y).min(b.max.y - MARGIN);
    FlakeRegion::new(frame.yaw, b.min, b.max)
}

/// The box, in the frame of `frame` (its coordinates (p·u, y, p·v)), of one camera's view
/// pyramid cut by the ball of radius `far` about its eye (the whole ball's box for a camera
/// that forms no image).
fn view_box(c: &Camera, far: f32, frame: &FlakeRegion) -> Aabb {
    let e = frame.to_local(c.position);
    if c.is_degenerate() {
        return Aabb::new(e - Vec3::splat(far), e + Vec3::splat(far));
    }
    let (w, h) = (c.width as f32, c.height as f32);
    // The corner rays, in order around the image.
    let corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)].map(|(x, y)| c.ray(x, y).dir);
    let reach = |a: Vec3| far * max_dot_in_cone(a, &corners).max(0.0);
    let (u, v) = frame.axes();
    let mut min = Vec3::ZERO;
    let mut max = Vec3::ZERO;
    for (k, axis) in [u, Vec3::Y, v].into_iter().enumerate() {
        max[k] = e[k] + reach(axis);
        min[k] = e[k] - reach(-axis);
    }
    Aabb::new(min, max)
}

/// max u·d over the unit vectors d of the convex cone spanned by the unit `corners` (in order
/// around it; the cone narrower than a half-space).
fn max_dot_in_cone(u: Vec3, corners: &[Vec3; 4]) -> f32 {
    let axis = corners.iter().copied().sum::<Vec3>();
    // Face normals pointing into the cone.
    let normal = |i: usize| {
        let n = corners[i].cross(corners[(i + 1) % 4]);
        if n.dot(axis) < 0.0 { -n } else { n }
    };
    if (0..4).all(|i| u.dot(normal(i)) >= 0.0) {
        return 1.0;
    }
    (0..4)
        .map(|i| {
            let (a, b) = (corners[i], corners[(i + 1) % 4]);
            let n = a.cross(b).normalize();
            let up = u - u.dot(n) * n;
            let len = up.length();
            let best_end = u.dot(a).max(u.dot(b));
            if len < 1e-9 {
                return best_end;
            }
            let wdir = up / len;
            // Inside the wedge: a turns towards w, and w towards b, the same way as a to b.
            if a.cross(wdir).dot(n) >= 0.0 && wdir.cross(b).dot(n) >= 0.0 {
                len.max(best_end)
            } else {
                best_end
            }
        })
        .fold(f32::NEG_INFINITY, f32::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    fn camera(position: Vec3, look_at: Vec3, fov: f32) -> Camera {
        Camera {
            position,
            look_at,
            up: Vec3::Y,
            fov,
            width: 1280,
            height: 720,
        }
    }

    /// Points the camera sees within `far`, sampled: through random pixels at random
    /// distances, and the extreme ones (corners, edges' midpoints, centre at `far`).
    fn seen(c: &Camera, far: f32, n: usize) -> Vec<Vec3> {
        let mut r = snowscape_core::rng::stream(2, "test", 0);
        let (w, h) = (c.width as f32, c.height as f32);
        let mut pts = Vec::new();
        for _ in 0..n {
            let ray = c.ray(r.random::<f32>() * w, r.random::<f32>() * h);
            pts.push(ray.origin + ray.dir * far * r.random::<f32>().sqrt());
        }
        for x in 0..=16 {
            for y in 0..=16 {
                let ray = c.ray(x as f32 / 16.0 * w, y as f32 / 16.0 * h);
                pts.push(ray.origin + ray.dir * far);
            }
        }
        pts
    }

    #[test]
    fn region_holds_the_view_up_to_far_and_little_more() {
        let cams = [
            camera(Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 0.5, 0.0), 35.0),
            camera(Vec3::new(-3.0, 2.0, 1.0), Vec3::new(0.0, 0.0, 0.0), 60.0),
            camera(Vec3::new(1.0, 0.3, -2.0), Vec3::new(1.5, 4.0, -2.2), 20.0),
            camera(Vec3::new(6.8, 3.4, 8.6), Vec3::new(0.0, 1.4, 0.0), 35.0),
        ];
        for c in &cams {
            let far = 7.0;
            let pts = seen(c, far, 20000);
            // In the world's frame, the camera's own and an arbitrary one.
            for yaw in [0.0, mean_yaw(std::slice::from_ref(c)), 0.7] {
                let frame = FlakeRegion::new(yaw, Vec3::ZERO, Vec3::ZERO);
                let b = view_box(c, far, &frame);
                let local: Vec<Vec3> = pts.iter().map(|&p| frame.to_local(p)).collect();
                let tight = Aabb::from_points(local.iter().copied());
                for p in &local {
                    assert!(
                        b.expand(1e-4).contains(*p),
                        "{p} outside {b:?} at yaw {yaw}"
                    );
                }
                // The samples reach the box's faces: within 1 % of far (it is exact, not a
                // bound of the pyramid's far plane, 19 % larger here).
                let slack = (b.max - tight.max).max(tight.min - b.min);
                assert!(
                    slack.max_element() < 0.01 * far,
                    "{slack} for {b:?} at yaw {yaw}"
                );
            }
        }
        // The union, the floor, the top and the margin, in the mean view's frame.
        let r = flake_region(&cams, 7.0, -0.2, 4.0);
        assert_eq!(r.yaw(), mean_yaw(&cams));
        let u = cams
            .iter()
            .fold(Aabb::EMPTY, |u, c| u.union(view_box(c, 7.0, &r)));
        assert_eq!(r.local_min().x, u.min.x - MARGIN);
        assert_eq!(r.local_max().z, u.max.z + MARGIN);
        assert_eq!(r.bottom(), -0.2);
        assert!(r.top() >= 4.0 + MARGIN && r.top() == u.max.y.max(4.0) + MARGIN);
        for c in &cams {
            for p in seen(c, 7.0, 2000) {
                if p.y >= -0.2 {
                    assert!(r.contains(p), "{p} outside {r:?}");
                }
            }
        }
    }

    #[test]
    fn the_region_turns_to_the_mean_view_and_hugs_a_narrow_diagonal_one() {
        // The hut's camera, looking diagonally across the world's axes.
        let c = camera(Vec3::new(6.8, 3.4, 8.6), Vec3::new(0.0, 1.4, 0.0), 35.0);
        let r = flake_region(&[c], 10.0, 0.0, 3.0);
        let f = c.look_at - c.position;
        let want = f.z.atan2(f.x);
        assert!((r.yaw() - want).abs() < 1e-6, "{} vs {want}", r.yaw());
        let (u, v) = r.axes();
        assert!((u.dot(Vec3::new(f.x, 0.0, f.z).normalize()) - 1.0).abs() < 1e-6);
        assert!(u.dot(v).abs() < 1e-7 && (v.length() - 1.0).abs() < 1e-6);
        // Against the aligned box of the same view (yaw 0): about the same for a wide view
        // (a sector of ±29° spans nearly as far across, 2 sin 29° = 0.98 of its length, as
        // along), much less air for a narrow one (12°: ±12° across).
        let frame = FlakeRegion::new(0.0, Vec3::ZERO, Vec3::ZERO);
        let area = |c: &Camera, yaw: f32| {
            let s = view_box(c, 10.0, &FlakeRegion::new(yaw, Vec3::ZERO, Vec3::ZERO)).size();
            s.x * s.z
        };
        let (turned, aligned) = (area(&c, r.yaw()), area(&c, 0.0));
        assert!(turned < 1.1 * aligned, "{turned} vs {aligned}");
        let narrow = camera(c.position, c.look_at, 12.0);
        let (turned, aligned) = (area(&narrow, r.yaw()), area(&narrow, 0.0));
        assert!(turned < 0.65 * aligned, "{turned} vs {aligned}");
        let a = view_box(&c, 10.0, &frame);
        // Its world bounds are its corners'; the aligned box is its own bounds.
        let b = r.bounds();
        for p in r.corners() {
            assert!(b.expand(1e-4).contains(p));
        }
        let aligned = FlakeRegion::aligned(a);
        assert_eq!(aligned.bounds(), a);
        assert!((aligned.volume() - a.size().as_dvec3().element_product()).abs() < 1e-6);
        // Opposite views cancel, and a camera looking straight down has no horizontal
        // direction: the x axis.
        let back = camera(Vec3::new(-6.8, 3.4, -8.6), Vec3::new(0.0, 1.4, 0.0), 35.0);
        assert_eq!(mean_yaw(&[c, back]), 0.0);
        let down = Camera {
            up: Vec3::Z,
            ..camera(Vec3::new(1.0, 5.0, 1.0), Vec3::new(1.0, 0.0, 1.0), 35.0)
        };
        assert_eq!(mean_yaw(&[down]), 0.0);
        assert!(flake_region(&[down], 4.0, 0.0, 1.0).contains(Vec3::new(1.0, 1.0, 1.0)));
    }

    #[test]
    fn wrap_and_samples_stay_in_the_turned_box() {
        let r = FlakeRegion::new(0.9, Vec3::new(-3.0, 0.0, -1.0), Vec3::new(5.0, 2.0, 4.0));
        assert!((r.volume() - 80.0).abs() < 1e-9 && (r.top_area() - 40.0).abs() < 1e-9);
        let mut g = snowscape_core::rng::stream(5, "test", 0);
        for _ in 0..10000 {
            let (a, b, c) = (g.random::<f32>(), g.random::<f32>(), g.random::<f32>());
            let p = r.sample_volume(a, b, c);
            assert!(r.contains(p), "{p}");
            // Inside: unchanged, bit for bit.
            assert_eq!(r.wrap(p), p);
            let t = r.sample_top(a, b);
            assert!((t.y - r.top()).abs() < 1e-6 && r.contains(t));
            // A whole period along either side away: back to the same place, height kept.
            let (u, v) = r.axes();
            let s = r.size();
            let k = [-2.0f32, -1.0, 1.0, 3.0][(a * 4.0) as usize % 4];
            let q = p + k * s.x * u - k * s.z * v;
            let w = r.wrap(q);
            assert_eq!(w.y, p.y);
            assert!((w - p).length() < 1e-4, "{q} wrapped to {w}, not {p}");
        }
        // The aligned box wraps as the world's axes.
        let a = FlakeRegion::aligned(Aabb::new(Vec3::ZERO, Vec3::new(2.0, 1.0, 3.0)));
        assert_eq!(a.wrap(Vec3::new(2.5, 0.5, -1.0)), Vec3::new(0.5, 0.5, 2.0));
    }
}
