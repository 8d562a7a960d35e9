//! The surface energy balance of one melt step (the seed's chapter 4, literature.md 1.3):
//!
//! ```text
//! Q = (1−α)·[S_dir·max(0, n·s)·V_sun + S_dif·SVF]           direct sun (shadow ray) + diffuse sky
//!   + (1−α)·α·G·F_snow                                        sunlight reflected by the snow around
//!   + ε·L_sky·SVF + ε·Σ_j ε_j σ T_j⁴ F_j + ε·(σ T_a⁴ F_solid + ε σ T_0⁴ F_snow)   long-wave in
//!   + h·(T_a − T_s) − ε σ T_s⁴                                 sensible heat, emission
//! ```
//!
//! Promise: [`Weather::absorb`] gives the energy a surface voxel takes in over the step with
//! the terms that depend on its own temperature (emission, sensible heat) taken implicitly
//! (linearised about the start of the step), so even a nearly empty voxel does not overshoot;
//! the returned terms add up to the energy exactly.

use crate::physics::{self, EPS_SNOW, SIGMA, T0_K};
use crate::surface::View;
use crate::{EnergyTerms, MeltParams, WarmObject};
use glam::Vec3;

/// The sky and air of one step.
#[derive(Clone, Debug)]
pub struct Weather {
    /// Unit vector toward the sun.
    pub sun: Vec3,
    /// Direct beam, W/m² (0 at night).
    pub direct_normal: f64,
    /// Diffuse sky light on a horizontal surface, W/m².
    pub diffuse_horizontal: f64,
    /// Long-wave from the whole sky on a horizontal surface, W/m².
    pub longwave_sky: f64,
    /// Air temperature, °C.
    pub air_c: f64,
    /// Sensible-heat coefficient, W/(m² K).
    pub sensible: f64,
    /// `ε_j σ T_j⁴` of each warm object, W/m².
    pub warm_exitance: Vec<f64>,
}

impl Weather {
    /// The weather `seconds` into the melt with the sun toward `sun` at `elev_deg`.
    pub fn new(
        params: &MeltParams,
        irradiance: f64,
        sun: Vec3,
        elev_deg: f64,
        warm: &[WarmObject],
    ) -> Self {
        let flux = physics::solar_flux(irradiance, elev_deg, params.cloudiness as f64);
        let air_c = params.air_temperature as f64;
        let eps_sky =
            physics::sky_emissivity(air_c, params.humidity as f64, params.cloudiness as f64);
        Self {
            sun,
            direct_normal: flux.direct_normal,
            diffuse_horizontal: flux.diffuse_horizontal,
            longwave_sky: eps_sky * SIGMA * (air_c + T0_K).powi(4),
            air_c,
            sensible: physics::sensible_coefficient(params.wind as f64),
            warm_exitance: warm
                .iter()
                .map(|w| w.emissivity as f64 * SIGMA * (w.temperature as f64 + T0_K).powi(4))
                .collect(),
        }
    }

    /// Energy (J per m² of surface) absorbed over `dt` seconds by a surface at `t_c` °C with
    /// normal `n`, albedo `albedo`, sunlit fraction `lit` (0 or 1), view `view`, whose heat
    /// capacity per m² of surface is `capacity` J/(m² K); with the terms, in J/m².
    #[allow(clippy::too_many_arguments)] // one surface patch's plain numbers, named
    pub fn absorb(
        &self,
        n: Vec3,
        albedo: f64,
        lit: bool,
        view: &View,
        t_c: f64,
        capacity: f64,
        dt: f64,
    ) -> (f64, EnergyTerms) {
        let cos_sun = n.dot(self.sun).max(0.0) as f64;
        let absorbed = 1.0 - albedo;
        let direct = if lit {
            absorbed * self.direct_normal * cos_sun
        } else {
            0.0
        };
        let diffuse = absorbed * self.diffuse_horizontal * view.sky as f64;
        // The snow the voxel sees (the horizon's included) reflects the global light on it
        // isotropically, with the voxel's own albedo standing for theirs.
        let global = self.direct_normal * (self.sun.y.max(0.0) as f64) + self.diffuse_horizontal;
        let reflected = absorbed * albedo * global * view.snow as f64;
        let lw_sky = EPS_SNOW * self.longwave_sky * view.sky as f64;
        let lw_warm: f64 = EPS_SNOW
            * view
                .warm
                .iter()
                .zip(&self.warm_exitance)
                .map(|(&f, &m)| f as f64 * m)
                .sum::<f64>();
        let t_air_k = self.air_c + T0_K;
        let lw_env = EPS_SNOW
            * (view.solid_eps as f64 * SIGMA * t_air_k.powi(4)
                + view.snow as f64 * EPS_SNOW * SIGMA * T0_K.powi(4));
        let t_k = t_c + T0_K;
        let emitted0 = EPS_SNOW * SIGMA * t_k.powi(4);
        let sensible0 = self.sensible * (self.air_c - t_c);
        let q0 = direct + diffuse + reflected + lw_sky + lw_warm + lw_env + sensible0 - emitted0;
        // dQ/dT of the temperature-dependent terms (negative).
        let q1 = -(4.0 * EPS_SNOW * SIGMA * t_k.powi(3) + self.sensible);
        // Implicit in the surface temperature while it stays below 0 °C; a melting surface
        // stays at 0 °C.
        let mut dt_s = if t_c < 0.0 {
            q0 * dt / (capacity - q1 * dt)
        } else {
            0.0
        };
        if t_c + dt_s > 0.0 {
            dt_s = -t_c;
        }
        let e = (q0 + q1 * dt_s) * dt;
        let terms = EnergyTerms {
            direct_j: direct * dt,
            diffuse_j: diffuse * dt,
            reflected_j: reflected * dt,
            longwave_sky_j: lw_sky * dt,
            longwave_objects_j: (lw_warm + lw_env) * dt,
            longwave_warm_j: lw_warm * dt,
            sensible_j: (sensible0 - self.sensible * dt_s) * dt,
            emitted_j: (emitted0 + 4.0 * EPS_SNOW * SIGMA * t_k.powi(3) * dt_s) * dt,
            ground_j: 0.0,
            prescribed_j: 0.0,
        };
        (e, terms)
    }
}

/// Adds `b` to `a`, term by term.
pub fn add(a: &mut EnergyTerms, b: &EnergyTerms, scale: f64) {
    a.direct_j += b.direct_j * scale;
    a.diffuse_j += b.diffuse_j * scale;
    a.reflected_j += b.reflected_j * scale;
    a.longwave_sky_j += b.longwave_sky_j * scale;
    a.longwave_objects_j += b.longwave_objects_j * scale;
    a.longwave_warm_j += b.longwave_warm_j * scale;
    a.sensible_j += b.sensible_j * scale;
    a.emitted_j += b.emitted_j * scale;
    a.ground_j += b.ground_j * scale;
    a.prescribed_j += b.prescribed_j * scale;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open() -> View {
        View {
            sky: 1.0,
            ..Default::default()
        }
    }

    #[test]
    fn terms_add_up_and_shade_removes_the_beam() {
        let p = MeltParams::default();
        let w = Weather::new(&p, 900.0, Vec3::new(0.0, 0.7, 0.7).normalize(), 45.0, &[]);
        let (e, t) = w.absorb(Vec3::Y, 0.8, true, &open(), -3.0, 2000.0, 600.0);
        assert!((e - t.net()).abs() < 1e-9 * e.abs().max(1.0));
        let (e_shade, _) = w.absorb(Vec3::Y, 0.8, false, &open(), -3.0, 2000.0, 600.0);
        assert!(e_shade < e);
    }

    #[test]
    fn a_thin_voxel_does_not_overshoot() {
        // A cold night: a voxel of tiny heat capacity settles near equilibrium, never past it.
        let p = MeltParams {
            air_temperature: -10.0,
            ..Default::default()
        };
        let w = Weather::new(&p, 900.0, Vec3::Y, -10.0, &[]);
        let (e, _) = w.absorb(Vec3::Y, 0.8, false, &open(), -1.0, 1.0, 600.0);
        let t_end = -1.0 + e / 1.0;
        assert!(t_end > -60.0 && t_end < -1.0, "{t_end}");
    }
}
