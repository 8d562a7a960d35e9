//! The sun as a directional light: where it stands in the sky and how bright it is.
//!
//! Azimuth is degrees clockwise from north (0 = north = −z, 90 = east = +x, 180 = south = +z),
//! elevation degrees above the horizon (docs/design.md section 2).

use glam::Vec3;

/// A directional sun.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sun {
    /// Unit vector from the scene toward the sun.
    pub direction: Vec3,
    /// Direct-beam irradiance on a surface facing the sun, W/m².
    pub irradiance: f32,
}

impl Sun {
    /// Unit vector toward the sun from azimuth and elevation in degrees.
    pub fn direction_from_angles(azimuth_deg: f32, elevation_deg: f32) -> Vec3 {
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        // North is -z, east is +x.
        Vec3::new(az.sin() * el.cos(), el.sin(), -az.cos() * el.cos()).normalize()
    }

    /// A sun from azimuth and elevation in degrees.
    pub fn from_angles(azimuth_deg: f32, elevation_deg: f32, irradiance: f32) -> Self {
        Self {
            direction: Self::direction_from_angles(azimuth_deg, elevation_deg),
            irradiance,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compass_directions() {
        let east = Sun::direction_from_angles(90.0, 0.0);
        assert!((east - Vec3::X).length() < 1e-6);
        let south = Sun::direction_from_angles(180.0, 0.0);
        assert!((south - Vec3::Z).length() < 1e-6);
        let zenith = Sun::direction_from_angles(0.0, 90.0);
        assert!((zenith - Vec3::Y).length() < 1e-6);
    }
}
