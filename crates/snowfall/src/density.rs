//! Ground temperature → fresh density, stickiness, angle of repose, lateral support, overhang.
//!
//! The second virtual temperature of the thesis, the one *near the ground*, decides how the
//! fallen snow behaves. The rules:
//!
//! 1. **Fresh density** (Anderson 1976, NOAA Tech. Rep. NWS 19, as used by SNTHERM, CLM and
//!    FSM; literature.md §1.3): ρ = 50 + 1.7 (T + 15)^1.5 kg/m³ for T > −15 °C, 50 kg/m³
//!    below.
//! 2. **Stickiness** s ∈ 0..1 (our reconstruction [R]): cohesion and adhesion of new snow rise
//!    steeply as the temperature nears the melting point (faster sintering, then a liquid
//!    film; wet-snow accretion happens at about −1 … +2 °C, Sakamoto 2000, Phil. Trans. R.
//!    Soc. A 358); we take a smoothstep from 0 at −6 °C to 1 at 0 °C.
//! 3. **Angle of repose** θ = 38° + 24° s: dry new snow about 35–40°, wet cohesive snow up to
//!    60–70° (literature.md §7: shed slopes 35–55°, cohesive 60°).
//! 4. **Lateral support**: a parcel with no support below may hang on its side neighbours if
//!    at least k = 3 − round(2 s) of its 4 side neighbours are solid or full snow
//!    (literature.md §1.3: k = 3 dry … 1 wet).
//! 5. **Standing height** H_s = 0.04 m + 0.26 m · s²: cohesive snow stands in a vertical
//!    wall at an edge, or in the face of a fresh deposit beside bare ground (a cut: `snow`
//!    rule 3), up to the critical height of a vertical cut, H = 4c / (ρ g) (soil
//!    mechanics, Terzaghi); with a cohesion c of order 100 Pa for new wet snow and
//!    ρ ≈ 150 kg/m³ that is about 0.3 m [R: order of magnitude]. Even dry new snow is not
//!    cohesionless (its branched crystals interlock: powder stacks up on a fence rail or a
//!    bench slat): c of a few Pa at ρ ≈ 50–80 kg/m³ gives a few centimetres [R], so a narrow
//!    board keeps a layer about 4 cm thick before its edges bevel at θ.
//! 6. **Overhang**: hanging snow may reach at most L = 0.10 m · s² sideways past the last
//!    voxel supported from below, so wet snow builds caps (冠雪) that grow past a roof's edge
//!    and dry snow (s = 0) builds none.

use serde::Serialize;

/// Fresh-snow density of Anderson (1976) at ground temperature `t` (°C), kg/m³.
pub fn fresh_density(t: f32) -> f32 {
    if t > -15.0 {
        50.0 + 1.7 * (t + 15.0).powf(1.5)
    } else {
        50.0
    }
}

/// Stickiness of new snow at ground temperature `t` (°C): 0 dry … 1 wet.
pub fn stickiness(t: f32) -> f32 {
    let x = ((t + 6.0) / 6.0).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The snow-cover rules that the ground temperature sets.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SnowRules {
    /// Fresh density, kg/m³.
    pub fresh_density_kg_m3: f32,
    /// Stickiness, 0 dry … 1 wet.
    pub stickiness: f32,
    /// Angle of repose, degrees.
    pub repose_angle_deg: f32,
    /// Side neighbours (of 4) needed to hold a parcel with nothing below it.
    pub lateral_support: u32,
    /// How far hanging snow may reach past its support, metres.
    pub max_overhang_m: f32,
    /// Height cohesive snow may stand in a vertical wall at an edge or in a cut face, metres.
    pub standing_height_m: f32,
}

impl SnowRules {
    /// The rules at ground temperature `t` (°C).
    pub fn from_ground(t: f32) -> SnowRules {
        let s = stickiness(t);
        SnowRules {
            fresh_density_kg_m3: fresh_density(t),
            stickiness: s,
            repose_angle_deg: 38.0 + 24.0 * s,
            lateral_support: 3 - (2.0 * s).round() as u32,
            max_overhang_m: 0.10 * s * s,
            standing_height_m: 0.04 + 0.26 * s * s,
        }
    }

    /// The maximum overhang in voxels of edge `h`.
    pub fn max_overhang_voxels(&self, h: f32) -> u32 {
        ((self.max_overhang_m / h) + 1e-4).floor().clamp(0.0, 250.0) as u32
    }

    /// tan θ of the angle of repose.
    pub fn tan_repose(&self) -> f32 {
        self.repose_angle_deg.to_radians().tan()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresh_density_matches_anderson() {
        for t in [-14.0f32, -10.0, -5.0, -1.0, 0.0, 1.0] {
            let expected = 50.0 + 1.7 * (t as f64 + 15.0).powf(1.5);
            assert!((fresh_density(t) as f64 - expected).abs() < 1e-3, "{t}");
        }
        // Anderson at 0 °C: 50 + 1.7·15^1.5 = 148.76 kg/m³; at −20 °C the floor of 50.
        assert!((fresh_density(0.0) - 148.76).abs() < 0.01);
        assert_eq!(fresh_density(-20.0), 50.0);
    }

    #[test]
    fn dry_snow_is_steep_free_and_wet_snow_sticks() {
        let dry = SnowRules::from_ground(-10.0);
        let wet = SnowRules::from_ground(0.0);
        assert!((35.0..=40.0).contains(&dry.repose_angle_deg));
        assert!((60.0..=70.0).contains(&wet.repose_angle_deg));
        assert_eq!((dry.lateral_support, wet.lateral_support), (3, 1));
        assert_eq!(dry.max_overhang_voxels(0.01), 0);
        assert!(wet.max_overhang_voxels(0.01) >= 5);
        assert!(wet.fresh_density_kg_m3 > dry.fresh_density_kg_m3);
    }
}
