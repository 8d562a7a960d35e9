//! A pinhole camera: where the eye is, what it looks at, the vertical field of view and the
//! image size. Pixel `(x, y)` counts from the top-left corner.

use crate::Ray;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Eye position, metres.
    pub position: Vec3,
    /// Point the camera looks at.
    pub look_at: Vec3,
    /// World up hint (default +y).
    #[serde(default = "default_up")]
    pub up: Vec3,
    /// Vertical field of view, degrees.
    #[serde(default = "default_fov")]
    pub fov: f32,
    /// Image width, pixels.
    #[serde(default = "default_width")]
    pub width: u32,
    /// Image height, pixels.
    #[serde(default = "default_height")]
    pub height: u32,
}

fn default_up() -> Vec3 {
    Vec3::Y
}
fn default_fov() -> f32 {
    35.0
}
fn default_width() -> u32 {
    1280
}
fn default_height() -> u32 {
    720
}

impl Camera {
    /// Orthonormal camera frame `(right, up, forward)`.
    pub fn frame(&self) -> (Vec3, Vec3, Vec3) {
        let forward = (self.look_at - self.position).normalize();
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        (right, up, forward)
    }

    /// The primary ray through image position `(px, py)` in pixels (continuous; pixel
    /// centres are at `x + 0.5`), with a unit direction.
    pub fn ray(&self, px: f32, py: f32) -> Ray {
        let (right, up, forward) = self.frame();
        let tan_half = (0.5 * self.fov.to_radians()).tan();
        let aspect = self.width as f32 / self.height as f32;
        let sx = (2.0 * px / self.width as f32 - 1.0) * tan_half * aspect;
        let sy = (1.0 - 2.0 * py / self.height as f32) * tan_half;
        Ray::new(self.position, (forward + sx * right + sy * up).normalize())
    }

    /// True when the camera can form an image: finite, eye away from the target, up not
    /// parallel to the view direction, fov in (0, 180), non-zero size.
    pub fn is_degenerate(&self) -> bool {
        let d = self.look_at - self.position;
        !(self.position.is_finite() && self.look_at.is_finite() && self.up.is_finite())
            || d.length() < 1e-6
            || self.up.length() < 1e-6
            || d.normalize().cross(self.up.normalize()).length() < 1e-4
            || !(self.fov > 0.0 && self.fov < 180.0)
            || self.width == 0
            || self.height == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_points_at_target() {
        let c = Camera {
            position: Vec3::new(0.0, 1.0, 5.0),
            look_at: Vec3::new(0.0, 1.0, 0.0),
            up: Vec3::Y,
            fov: 40.0,
            width: 64,
            height: 32,
        };
        let r = c.ray(32.0, 16.0);
        assert!((r.dir - Vec3::NEG_Z).length() < 1e-6);
        assert!(!c.is_degenerate());
        let top = c.ray(32.0, 0.0);
        assert!(top.dir.y > 0.0);
        let looking_up = Camera {
            look_at: Vec3::new(0.0, 9.0, 5.0),
            ..c
        };
        assert!(looking_up.is_degenerate());
    }
}
