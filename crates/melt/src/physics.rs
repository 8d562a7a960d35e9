//! The physics of melting snow as plain functions of their inputs: constants, conductivity,
//! albedo, the sky's radiation, the turbulent heat, grain growth.
//!
//! Promise: every function is pure and cites its source; units are SI (temperatures in °C
//! where the name says `_c`, kelvin where it says `_k`). Defaults come from
//! `../shared/reference/literature.md` sections 4 and 7.

/// Latent heat of fusion of ice, J/kg.
pub const L_F: f64 = 3.34e5;
/// Specific heat of ice, J/(kg K) (FSM: 2100).
pub const C_ICE: f64 = 2100.0;
/// Density of ice, kg/m³.
pub const RHO_ICE: f64 = 917.0;
/// Stefan–Boltzmann constant, W/(m² K⁴).
pub const SIGMA: f64 = 5.670_374e-8;
/// 0 °C in kelvin.
pub const T0_K: f64 = 273.15;
/// Long-wave emissivity of snow (Shafer 1971 mean: 0.978; models use 0.97–0.99).
pub const EPS_SNOW: f64 = 0.98;
/// Liquid water a snow voxel holds against gravity, as a fraction of its ice mass (the
/// SNOW-17 and Anderson 1976 default of 5 %); the rest percolates down.
pub const WATER_HOLDING: f64 = 0.05;
/// Density of air near the surface, kg/m³ (about 1.27 at 0 °C and 1000 hPa).
pub const RHO_AIR: f64 = 1.27;
/// Specific heat of air, J/(kg K).
pub const C_AIR: f64 = 1005.0;

/// Effective thermal conductivity of snow of density `rho` kg/m³, W/(m K): Sturm et al.
/// (1997, J. Glaciol. 43(143)), the quadratic fit for 156 ≤ ρ ≤ 600 kg/m³ and the linear one
/// below; held at its 600 kg/m³ value above (refrozen, icy snow).
pub fn conductivity(rho: f64) -> f64 {
    let r = (rho / 1000.0).clamp(0.0, 0.6);
    if r < 0.156 {
        0.023 + 0.234 * r
    } else {
        0.138 - 1.01 * r + 3.233 * r * r
    }
}

/// Broadband albedo of snow `days` old: the VIC model (Laramie & Schaake 1972, as in VIC
/// and DHSVM), new snow 0.85, falling as `0.85·0.94^(d^0.58)` while the snow stays dry and
/// cold and as `0.85·0.82^(d^0.46)` once it has been wet.
pub fn albedo(days: f64, wet: bool) -> f64 {
    let d = days.max(0.0);
    let (a, b) = if wet { (0.82, 0.46) } else { (0.94, 0.58) };
    0.85 * f64::powf(a, d.powf(b))
}

/// Saturation vapour pressure over water at `t_c` °C, hPa (Magnus form, WMO 2008).
pub fn saturation_vapour_pressure(t_c: f64) -> f64 {
    6.112 * (17.62 * t_c / (243.12 + t_c)).exp()
}

/// Long-wave emissivity of the sky: the clear sky of Brutsaert (1975),
/// `1.24 (e_a/T_a)^(1/7)` (`e_a` hPa, `T_a` K), raised by cloud cover `c` as Unsworth &
/// Monteith (1975): `(1 − 0.84 c) ε_clear + 0.84 c`.
pub fn sky_emissivity(air_c: f64, humidity: f64, cloudiness: f64) -> f64 {
    let e_a = (humidity * saturation_vapour_pressure(air_c)).max(1e-3);
    let clear = 1.24 * (e_a / (air_c + T0_K)).powf(1.0 / 7.0);
    ((1.0 - 0.84 * cloudiness) * clear + 0.84 * cloudiness).min(1.0)
}

/// Bulk transfer coefficient of sensible heat over snow for wind measured at 2 m: neutral
/// stability, `κ² / ln(z/z0)²` with κ = 0.4 and a roughness length of 1 mm (Hock 2005,
/// Prog. Phys. Geogr. 29; Moore 1983).
pub fn bulk_transfer() -> f64 {
    let (kappa, z, z0) = (0.4f64, 2.0f64, 1e-3f64);
    (kappa / (z / z0).ln()).powi(2)
}

/// Sensible-heat coefficient `ρ_a c_p C_H U`, W/(m² K), for wind `wind` m/s at 2 m.
pub fn sensible_coefficient(wind: f64) -> f64 {
    RHO_AIR * C_AIR * bulk_transfer() * wind.max(0.0)
}

/// Relative optical air mass at elevation `elev_deg` (Kasten & Young 1989).
pub fn air_mass(elev_deg: f64) -> f64 {
    let e = elev_deg.max(0.0);
    1.0 / (e.to_radians().sin() + 0.50572 * (e + 6.07995).powf(-1.6364))
}

/// The direct and diffuse solar radiation of the scene's sky at sun elevation `elev_deg`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolarFlux {
    /// Direct beam on a surface facing the sun, W/m².
    pub direct_normal: f64,
    /// Diffuse sky light on a horizontal surface open to the whole sky, W/m².
    pub diffuse_horizontal: f64,
}

/// The sun's direct and diffuse light for a zenith beam of `dni_zenith` W/m² (the scene's
/// `sun.irradiance`), at elevation `elev_deg`, under cloud cover `cloudiness`:
/// - the beam thins with air mass as Meinel & Meinel (1976), `0.7^(AM^0.678)`, scaled so
///   that it equals `dni_zenith` at the zenith;
/// - the clear sky adds diffuse light of 10 % of the beam on a horizontal surface (the
///   ASHRAE clear-sky model's C ≈ 0.06–0.14, spring about 0.1);
/// - clouds cut the global light as Kasten & Czeplak (1980), `1 − 0.75 c^3.4`, and the
///   beam by `1 − c`; what the beam loses of the global light arrives as diffuse light.
pub fn solar_flux(dni_zenith: f64, elev_deg: f64, cloudiness: f64) -> SolarFlux {
    if elev_deg <= 0.0 {
        return SolarFlux {
            direct_normal: 0.0,
            diffuse_horizontal: 0.0,
        };
    }
    let sin_e = elev_deg.to_radians().sin();
    let dni_clear = dni_zenith * 0.7f64.powf(air_mass(elev_deg).powf(0.678)) / 0.7;
    let global_clear = dni_clear * sin_e + 0.1 * dni_clear;
    let global = global_clear * (1.0 - 0.75 * cloudiness.powf(3.4));
    let direct_normal = dni_clear * (1.0 - cloudiness);
    let diffuse_horizontal = (global - direct_normal * sin_e).max(0.0);
    SolarFlux {
        direct_normal,
        diffuse_horizontal,
    }
}

/// Mean grain diameter, m, after `seconds` in wet snow holding liquid water `theta` (mass
/// per cent of the snow) from diameter `d`: wet-snow grain growth of Brun (1989, Ann.
/// Glaciol. 13), `dv/dt = 1.28·10⁻⁸ + 4.22·10⁻¹⁰ θ³` mm³/s for the mean grain volume.
pub fn wet_grain_growth(d: f64, theta: f64, seconds: f64) -> f64 {
    let d_mm = d * 1e3;
    let v = std::f64::consts::PI / 6.0 * d_mm.powi(3);
    let dv = (1.28e-8 + 4.22e-10 * theta.clamp(0.0, 10.0).powi(3)) * seconds.max(0.0);
    (6.0 * (v + dv) / std::f64::consts::PI).cbrt() * 1e-3
}

/// Grain diameter of melt forms, m: wet snow that melts and refreezes turns into clustered
/// rounded grains (ざらめ雪, Fierz et al. 2009 class MFcr/MFcl) of about 1 mm and more.
pub const MELT_FORM_GRAIN: f64 = 1.0e-3;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sturm_matches_the_sheet() {
        // literature.md section 4: 0.1 → 0.046, 0.2 → 0.065, 0.3 → 0.126, 0.4 → 0.251.
        for (rho, k) in [
            (100.0, 0.046),
            (200.0, 0.065),
            (300.0, 0.126),
            (400.0, 0.251),
        ] {
            assert!(
                (conductivity(rho) - k).abs() < 2e-3,
                "{rho}: {}",
                conductivity(rho)
            );
        }
    }

    #[test]
    fn albedo_falls_faster_when_wet() {
        assert!((albedo(0.0, false) - 0.85).abs() < 1e-12);
        assert!(albedo(3.0, true) < albedo(3.0, false));
        assert!(albedo(10.0, false) < albedo(1.0, false));
    }

    #[test]
    fn clear_sky_emissivity_is_plausible() {
        // Brutsaert at 0 °C and 70 %: about 0.70; overcast: near 0.97.
        let e = sky_emissivity(0.0, 0.7, 0.0);
        assert!((0.66..0.74).contains(&e), "{e}");
        assert!(sky_emissivity(0.0, 0.7, 1.0) > 0.94);
    }

    #[test]
    fn beam_equals_irradiance_at_the_zenith_and_thins_low() {
        let z = solar_flux(900.0, 90.0, 0.0);
        assert!((z.direct_normal - 900.0).abs() < 1.0, "{z:?}");
        let low = solar_flux(900.0, 10.0, 0.0);
        assert!(low.direct_normal < 0.75 * z.direct_normal);
        let night = solar_flux(900.0, -1.0, 0.0);
        assert_eq!(night.direct_normal, 0.0);
        let overcast = solar_flux(900.0, 45.0, 1.0);
        assert_eq!(overcast.direct_normal, 0.0);
        assert!(overcast.diffuse_horizontal > 0.0);
    }

    #[test]
    fn grains_grow_in_wet_snow() {
        let d = wet_grain_growth(0.5e-3, 5.0, 86400.0);
        assert!(d > 0.5e-3 && d < 0.6e-3, "{d}");
    }
}
