//! The sky: a warm sun whose colour follows its elevation, and a bluish clear sky.
//!
//! Sun colour: the extraterrestrial sun (white, by our normalisation) seen through the air
//! mass of its elevation, `T(λ) = exp(−(τ_R(λ) + τ_A(λ)) m)`, with Rayleigh optical depths
//! `τ_R = 0.008569 λ^-4 (1 + 0.0113 λ^-2 + 0.00013 λ^-4)` (Hansen & Travis 1974, λ in µm) and
//! an aerosol term `τ_A = 0.1 (λ / 0.55)^-1.3` (Ångström), at 680, 550 and 440 nm for R, G, B,
//! air mass by Kasten & Young (1989). Divided by its value at the zenith, so a high sun is
//! white and a low sun is warm and dimmer.
//!
//! Sky radiance: a gradient from a pale horizon to a deeper blue zenith, brightened around
//! the sun (a cheap stand-in for Mie forward scattering). Its mean over the upper hemisphere
//! is the bluish ambient colour that fills shadows. All colours are linear RGB.

use glam::Vec3;

/// Wavelengths used for the R, G and B channels, µm.
const LAMBDA_RGB: [f32; 3] = [0.68, 0.55, 0.44];

/// Rec. 709 luminance of a linear RGB colour.
#[inline]
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// Optical depth of the clear atmosphere at the zenith, per channel.
fn optical_depth() -> Vec3 {
    let tau = |l: f32| {
        let rayleigh = 0.008569 * l.powi(-4) * (1.0 + 0.0113 * l.powi(-2) + 0.00013 * l.powi(-4));
        let aerosol = 0.1 * (l / 0.55).powf(-1.3);
        rayleigh + aerosol
    };
    Vec3::new(tau(LAMBDA_RGB[0]), tau(LAMBDA_RGB[1]), tau(LAMBDA_RGB[2]))
}

/// Relative optical air mass at `elevation_deg` above the horizon (Kasten & Young 1989).
pub fn air_mass(elevation_deg: f32) -> f32 {
    let e = elevation_deg.clamp(-0.5, 90.0);
    1.0 / (e.to_radians().sin() + 0.50572 * (e + 6.07995).powf(-1.6364))
}

/// Colour of the sun's beam at an elevation, relative to the sun at the zenith (white = 1).
pub fn sun_color(elevation_deg: f32) -> Vec3 {
    let tau = optical_depth();
    let m = air_mass(elevation_deg);
    let t = (-tau * m).exp();
    let t_zenith = (-tau).exp();
    t / t_zenith
}

/// The sky of a render: sun colour and sky radiance.
#[derive(Clone, Copy, Debug)]
pub struct Sky {
    /// Unit vector toward the sun.
    pub sun_dir: Vec3,
    /// Colour of the direct sun (times `I_0` gives the beam).
    pub sun: Vec3,
    /// Sky radiance at the zenith.
    pub zenith: Vec3,
    /// Sky radiance at the horizon.
    pub horizon: Vec3,
    /// Mean sky radiance over the upper hemisphere, normalised to luminance 1: the colour of
    /// the ambient light `I_a`.
    pub ambient: Vec3,
    /// Luminance of that mean before normalising: [`Sky::radiance`] divided by it is the sky
    /// seen directly at the scale of the ambient term.
    pub mean_luminance: f32,
}

impl Sky {
    /// The clear sky for a sun direction (unit vector toward the sun, +y up).
    pub fn clear(sun_dir: Vec3) -> Self {
        let sun_dir = sun_dir.normalize_or(Vec3::Y);
        let elevation = sun_dir.y.clamp(-1.0, 1.0).asin().to_degrees();
        let sun = sun_color(elevation.max(0.0));
        // Deeper blue overhead, pale and brighter toward the horizon; a low sun warms the
        // horizon a little.
        let zenith = Vec3::new(0.20, 0.36, 0.80);
        let warm = (1.0 - (elevation / 30.0).clamp(0.0, 1.0)) * 0.15;
        let horizon = Vec3::new(0.62 + warm, 0.72 + 0.5 * warm, 0.88);
        // Mean over the hemisphere (cosine-weighted) of the gradient below.
        let mut sum = Vec3::ZERO;
        let n = 32;
        for i in 0..n {
            let mu = (i as f32 + 0.5) / n as f32;
            sum += Self::gradient(zenith, horizon, mu) * mu;
        }
        let mean = sum / (0.5 * n as f32);
        let mean_luminance = luminance(mean).max(1e-6);
        let ambient = mean / mean_luminance;
        Self {
            sun_dir,
            sun,
            zenith,
            horizon,
            ambient,
            mean_luminance,
        }
    }

    fn gradient(zenith: Vec3, horizon: Vec3, up: f32) -> Vec3 {
        let t = up.clamp(0.0, 1.0).powf(0.5);
        horizon.lerp(zenith, t)
    }

    /// Sky radiance seen along unit direction `d` (below the horizon: a dim bluish grey, the
    /// far snow field that the scene does not model). Relative to `I_a = 1`.
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        let base = if d.y >= 0.0 {
            Self::gradient(self.zenith, self.horizon, d.y)
        } else {
            self.horizon * (0.85 - 0.3 * (-d.y).min(1.0))
        };
        // Aureole around the sun (forward scattering by aerosol), tinted by the sun.
        let cos_sun = d.dot(self.sun_dir).max(0.0);
        let aureole = 0.6 * cos_sun.powi(32) + 0.15 * cos_sun.powi(4);
        base + self.sun * aureole
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_sun_is_warm_high_sun_is_white_sky_is_blue() {
        let high = sun_color(90.0);
        assert!((high - Vec3::ONE).abs().max_element() < 2e-3, "{high}");
        let low = sun_color(10.0);
        assert!(low.x > low.y && low.y > low.z, "warm: {low}");
        assert!(sun_color(5.0).z < sun_color(30.0).z);
        let sky = Sky::clear(Vec3::new(0.3, 0.5, 0.8).normalize());
        assert!(
            sky.ambient.z > sky.ambient.x,
            "ambient bluish: {}",
            sky.ambient
        );
        assert!((luminance(sky.ambient) - 1.0).abs() < 1e-4);
        assert!((air_mass(90.0) - 1.0).abs() < 1e-3 && air_mass(0.0) > 30.0);
    }
}
