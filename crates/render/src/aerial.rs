//! Aerial perspective: what lies far away fades toward the colour of the air between.
//!
//! One model for everything the camera sees through the air: the radiance `L` of a surface at
//! distance `d` arrives as
//!
//! ```text
//! L' = L T(d) + L_air (1 − T(d)),     T(d) = exp(−σ max(d − d_0, 0))
//! ```
//!
//! (single scattering in a uniform medium: Koschmieder 1924; the visibility, the distance at
//! which a black object keeps 2 % contrast, is ln 50 / σ ≈ 3.912 / σ). In falling snow the
//! medium is the snow itself: the flakes nearer than `d_0` are drawn one by one, and beyond it
//! they are a continuum of the same extinction, σ = n ⟨A⟩ (number density times mean opaque
//! cross-section, [`Haze::from_flakes`]), whose radiance `L_air` is the flakes' own. The sky
//! (`d` infinite) takes the air's colour where σ > 0.

use glam::Vec3;

/// A uniform haze beyond a distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Haze {
    /// Extinction coefficient σ, 1/m.
    pub sigma: f32,
    /// Distance at which the haze begins, metres (`d_0`).
    pub start: f32,
    /// The radiance of the air (of the haze seen to infinity), unexposed.
    pub airlight: Vec3,
}

impl Haze {
    /// No haze at all.
    pub const CLEAR: Haze = Haze {
        sigma: 0.0,
        start: 0.0,
        airlight: Vec3::ZERO,
    };

    /// The haze of flakes of number density `n` (1/m³) and mean opaque cross-section
    /// `cross_section` (m²), beginning at `start`, of radiance `airlight`.
    pub fn from_flakes(n: f32, cross_section: f32, start: f32, airlight: Vec3) -> Haze {
        Haze {
            sigma: (n * cross_section).max(0.0),
            start,
            airlight,
        }
    }

    /// The meteorological visibility, metres (infinite without haze).
    pub fn visibility(&self) -> f32 {
        if self.sigma > 0.0 {
            50f32.ln() / self.sigma
        } else {
            f32::INFINITY
        }
    }

    /// Transmittance from the eye to distance `d` (infinite: the sky).
    #[inline]
    pub fn transmittance(&self, d: f32) -> f32 {
        if self.sigma <= 0.0 {
            1.0
        } else if d.is_infinite() {
            0.0
        } else {
            (-self.sigma * (d - self.start).max(0.0)).exp()
        }
    }

    /// Radiance `c` seen at distance `d` through the haze, both scaled by `exposure`
    /// (`c` already is).
    #[inline]
    pub fn apply(&self, c: Vec3, d: f32, exposure: f32) -> Vec3 {
        let t = self.transmittance(d);
        c * t + self.airlight * (exposure * (1.0 - t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn koschmieder_visibility_and_limits() {
        let h = Haze::from_flakes(250.0, 2.0e-5, 10.0, Vec3::ONE);
        // σ = 5e-3 /m: about 780 m of visibility, moderate snowfall.
        assert!((h.visibility() - 782.4).abs() < 1.0, "{}", h.visibility());
        assert_eq!(h.transmittance(5.0), 1.0);
        assert!((h.transmittance(10.0 + 200.0) - (-1.0f32).exp()).abs() < 1e-6);
        assert_eq!(h.transmittance(f32::INFINITY), 0.0);
        // Far enough, anything takes the air's colour.
        let c = h.apply(Vec3::new(0.1, 0.2, 0.3), 1.0e5, 2.0);
        assert!((c - Vec3::splat(2.0)).length() < 1e-4);
        assert_eq!(Haze::CLEAR.apply(Vec3::X, f32::INFINITY, 1.0), Vec3::X);
    }
}
