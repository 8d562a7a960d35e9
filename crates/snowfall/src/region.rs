//! The box the animation's flakes live in: what the cameras see up to the distance `far`.
//!
//! Promise: [`flake_region`] returns a box that holds every point above the lowest ground
//! that any of the cameras sees at a distance of at most `far` from its eye (the view pyramid
//! cut by the ball of radius `far`), raised to the domain's top (flakes are born at the
//! region's top, so it must reach at least the sky over the cover), grown by [`MARGIN`] on
//! every side (so a flake entering the view comes from outside it) but not below the lowest
//! ground (no flake lives there).
//!
//! The box is exact for the pyramid ∩ ball, not just for the pyramid's far corners: along
//! each axis direction u the farthest point is eye + far · max(0, max_{d in the cone, |d| = 1}
//! u·d), and the maximum of u·d over the cone's unit directions is 1 when u lies inside the
//! cone, otherwise it is reached on one of the four faces (a wedge between two corner rays:
//! the projection of u onto the face's plane when that falls inside the wedge, otherwise the
//! better of the two corner rays). Cutting at depth `far` instead (the pyramid's far plane)
//! would be 1/cos of the half-diagonal larger (19 % at a 35° 16:9 view) and hold that many
//! more flakes.

use glam::Vec3;
use snowscape_core::{Aabb, Camera};

/// Metres the region extends beyond what the cameras see, on every side.
pub const MARGIN: f32 = 0.5;

/// The box holding every camera's view up to distance `far` from its eye (the union over a
/// camera path's cameras), its top raised to at least `top_y` (the domain's top), grown by
/// [`MARGIN`] on every side, then its bottom raised to `floor_y` (the lowest ground; −∞ for
/// none).
pub fn flake_region(cameras: &[Camera], far: f32, floor_y: f32, top_y: f32) -> Aabb {
    let mut b = cameras
        .iter()
        .fold(Aabb::EMPTY, |b, c| b.union(view_box(c, far)));
    if b.is_empty() {
        return b;
    }
    b.max.y = b.max.y.max(top_y);
    let mut b = b.expand(MARGIN);
    // No margin under the lowest ground: no flake lives there, and the box's volume is then
    // the air's over level ground (the number of flakes `count` asks for is in it).
    b.min.y = b.min.y.max(floor_y).min(b.max.y - MARGIN);
    b
}

/// The box of one camera's view pyramid cut by the ball of radius `far` about its eye (the
/// whole ball's box for a camera that forms no image).
fn view_box(c: &Camera, far: f32) -> Aabb {
    let e = c.position;
    if c.is_degenerate() {
        return Aabb::new(e - Vec3::splat(far), e + Vec3::splat(far));
    }
    let (w, h) = (c.width as f32, c.height as f32);
    // The corner rays, in order around the image.
    let corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)].map(|(x, y)| c.ray(x, y).dir);
    let reach = |u: Vec3| far * max_dot_in_cone(u, &corners).max(0.0);
    let mut min = Vec3::ZERO;
    let mut max = Vec3::ZERO;
    for (a, axis) in [Vec3::X, Vec3::Y, Vec3::Z].into_iter().enumerate() {
        max[a] = e[a] + reach(axis);
        min[a] = e[a] - reach(-axis);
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
        ];
        for c in &cams {
            let far = 7.0;
            let b = view_box(c, far);
            let pts = seen(c, far, 20000);
            let tight = Aabb::from_points(pts.iter().copied());
            for p in &pts {
                assert!(b.expand(1e-4).contains(*p), "{p} outside {b:?}");
            }
            // The samples reach the box's faces: within 1 % of far (it is exact, not a
            // bound of the pyramid's far plane, 19 % larger here).
            let slack = (b.max - tight.max).max(tight.min - b.min);
            assert!(slack.max_element() < 0.01 * far, "{slack} for {b:?}");
        }
        // The union, the floor, the top and the margin.
        let r = flake_region(&cams, 7.0, -0.2, 4.0);
        let u = cams
            .iter()
            .fold(Aabb::EMPTY, |u, c| u.union(view_box(c, 7.0)));
        assert_eq!(r.min.x, u.min.x - MARGIN);
        assert_eq!(r.max.z, u.max.z + MARGIN);
        assert_eq!(r.min.y, -0.2);
        assert!(r.max.y >= 4.0 + MARGIN && r.max.y == u.max.y.max(4.0) + MARGIN);
    }
}
