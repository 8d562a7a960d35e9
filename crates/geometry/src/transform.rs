//! Transforms as matrices: scale, then rotate about x, then y, then z (degrees), then
//! translate. Promise: `matrix()` maps local points to the parent frame exactly in that
//! order; `inverse()` maps back; normals use the inverse transpose.

use crate::Transform;
use glam::{Affine3A, Mat3A, Quat, Vec3};

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Transform = Transform {
        translate: Vec3::ZERO,
        rotate: Vec3::ZERO,
        scale: Vec3::ONE,
    };

    /// The rotation part: `R = R_z · R_y · R_x` (x applied first).
    pub fn rotation(&self) -> Quat {
        let r = self.rotate * (std::f32::consts::PI / 180.0);
        Quat::from_rotation_z(r.z) * Quat::from_rotation_y(r.y) * Quat::from_rotation_x(r.x)
    }

    /// Local-to-parent matrix `T · R · S`.
    pub fn matrix(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation(), self.translate)
    }

    /// Parent-to-local matrix (the inverse of [`Transform::matrix`]).
    pub fn inverse(&self) -> Affine3A {
        self.matrix().inverse()
    }

    /// True when this is (numerically) the identity.
    pub fn is_identity(&self) -> bool {
        self.translate == Vec3::ZERO && self.rotate == Vec3::ZERO && self.scale == Vec3::ONE
    }

    /// Checks the values: finite, scale factors non-zero (negative mirrors).
    pub fn check(&self, c: &mut snowscape_core::Checker) {
        c.finite("translate", &self.translate.to_array());
        c.finite("rotate", &self.rotate.to_array());
        c.finite("scale", &self.scale.to_array());
        if self.scale.to_array().iter().any(|s| s.abs() < 1e-6) {
            c.fail(
                "scale",
                format!("non-zero scale factors, found {:?}", self.scale.to_array()),
            );
        }
    }
}

/// The matrix that maps normals under the affine map `m`: the inverse transpose of its
/// linear part.
pub fn normal_matrix(m: &Affine3A) -> Mat3A {
    m.matrix3.inverse().transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_is_scale_then_x_then_y_then_z_then_translate() {
        let t = Transform {
            translate: Vec3::new(1.0, 2.0, 3.0),
            rotate: Vec3::new(90.0, 90.0, 0.0),
            scale: Vec3::new(2.0, 1.0, 1.0),
        };
        // (1,0,0) → scale (2,0,0) → about x: (2,0,0) → about y 90°: (0,0,-2) → translate.
        let p = t.matrix().transform_point3(Vec3::X);
        assert!((p - Vec3::new(1.0, 2.0, 1.0)).length() < 1e-5, "{p}");
        // (0,1,0) → about x 90°: (0,0,1) → about y 90°: (1,0,0).
        let q = t.matrix().transform_vector3(Vec3::Y);
        assert!((q - Vec3::X).length() < 1e-5, "{q}");
        let back = t.inverse().transform_point3(p);
        assert!((back - Vec3::X).length() < 1e-5);
        let r = Transform {
            rotate: Vec3::new(0.0, 0.0, 90.0),
            ..Transform::IDENTITY
        };
        assert!((r.matrix().transform_vector3(Vec3::X) - Vec3::Y).length() < 1e-6);
    }
}
