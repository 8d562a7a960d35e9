//! The `[melt]` table of a scene: the weather that melts the cover (the seed's chapter 4).
//!
//! Plain data with a default for every key; `check` records out-of-range values with their
//! key path so the scene crate can point at the offending line. The sun is not here: it is
//! the scene's `[sun]` (direction, or a place and a start time from which it moves through
//! the `hours`, and `irradiance`). Warm objects are `[[melt.heat]]` entries naming an
//! `[[object]]`; their long-wave emissivity is their material's `emissivity`.
//! Units are SI, temperatures °C.

use serde::{Deserialize, Serialize};
use snowscape_core::Checker;

/// A warm object that radiates onto the snow (`[[melt.heat]]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeatSource {
    /// The `[[object]]` whose surface is warm, by name.
    pub object: String,
    /// Its surface temperature, °C (held constant through the melt).
    pub temperature: f32,
}

/// Parameters of the melt stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeltParams {
    /// Duration of the melt, hours (0 < hours ≤ 240). Default 3.
    pub hours: f32,
    /// Length of one melt step, seconds (10..3600): the sun moves, shadows are traced and the
    /// surface energy balance is applied once per step; conduction sub-steps inside it. Default
    /// 600 s: the sun moves 2.5° in a step.
    pub step: f32,
    /// Hours between the frames of a time-lapse (`frames/melt_NNNN.png`, from the start to the
    /// end of the melt); 0 makes none. At least 0.05 h when set. Default 0.
    pub frame_interval: f32,
    /// Air temperature near the surface, °C (−40..40), constant through the melt: the
    /// sensible heat and the sky's long-wave emission. Default 2.
    pub air_temperature: f32,
    /// Cloud cover, 0 (clear) .. 1 (overcast): dims the direct sun, brightens the sky's
    /// long-wave emission. Default 0.
    pub cloudiness: f32,
    /// Relative humidity of the air, 0..1: the clear sky's long-wave emissivity (Brutsaert
    /// 1975). Default 0.7. Evaporation and condensation are not modelled.
    pub humidity: f32,
    /// Wind speed 2 m above the snow, m/s (0..30): the sensible heat's bulk transfer.
    /// Default 2.
    pub wind: f32,
    /// Temperature of the snow at the start, °C (−40..0). Default: the snowfall's ground
    /// virtual temperature, at most 0 (−1 without a `[snowfall]` table).
    pub snow_temperature: Option<f32>,
    /// Age of the snow at the start, days (0..60): its albedo has already fallen this far.
    /// Default 0 (the cover just fell).
    pub snow_age: f32,
    /// Heat flux from the ground into snow lying on it, W/m² (−50..50). Default 2 (a few
    /// W/m² under a seasonal snowpack: Male & Gray 1981).
    pub ground_flux: f32,
    /// Hemisphere rays per surface voxel for the sky-view fraction and the long-wave from the
    /// surroundings (16..1024). Default 64.
    pub sky_samples: u32,
    /// Warm objects radiating onto the snow.
    pub heat: Vec<HeatSource>,
}

impl Default for MeltParams {
    fn default() -> Self {
        Self {
            hours: 3.0,
            step: 600.0,
            frame_interval: 0.0,
            air_temperature: 2.0,
            cloudiness: 0.0,
            humidity: 0.7,
            wind: 2.0,
            snow_temperature: None,
            snow_age: 0.0,
            ground_flux: 2.0,
            sky_samples: 64,
            heat: Vec::new(),
        }
    }
}

impl MeltParams {
    /// Records every out-of-range value (paths relative to the `[melt]` table).
    pub fn check(&self, c: &mut Checker) {
        if !(self.hours > 0.0 && self.hours <= 240.0) {
            c.fail(
                "hours",
                format!("a number in 0 < hours <= 240, found {}", self.hours),
            );
        }
        c.range("step", self.step as f64, 10.0, 3600.0);
        if self.frame_interval != 0.0 {
            c.range("frame_interval", self.frame_interval as f64, 0.05, 240.0);
        }
        c.range("air_temperature", self.air_temperature as f64, -40.0, 40.0);
        c.range("cloudiness", self.cloudiness as f64, 0.0, 1.0);
        c.range("humidity", self.humidity as f64, 0.0, 1.0);
        c.range("wind", self.wind as f64, 0.0, 30.0);
        if let Some(t) = self.snow_temperature {
            c.range("snow_temperature", t as f64, -40.0, 0.0);
        }
        c.range("snow_age", self.snow_age as f64, 0.0, 60.0);
        c.range("ground_flux", self.ground_flux as f64, -50.0, 50.0);
        c.range("sky_samples", self.sky_samples as f64, 16.0, 1024.0);
        for (n, h) in self.heat.iter().enumerate() {
            c.within("heat", |c| {
                c.within(n, |c| {
                    c.range("temperature", h.temperature as f64, -50.0, 1500.0)
                })
            });
        }
    }

    /// Number of melt steps: `hours` cut into steps of at most `step` seconds.
    pub fn steps(&self) -> u64 {
        ((self.hours as f64 * 3600.0 / self.step as f64) - 1e-9)
            .ceil()
            .max(1.0) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_bad_values_are_named() {
        let mut c = Checker::new();
        MeltParams::default().check(&mut c);
        assert!(c.is_ok(), "{:?}", c.found);
        let p = MeltParams {
            hours: 0.0,
            cloudiness: 1.5,
            heat: vec![HeatSource {
                object: "x".into(),
                temperature: 5000.0,
            }],
            ..Default::default()
        };
        let mut c = Checker::new();
        p.check(&mut c);
        let keys: Vec<_> = c.found.iter().map(|f| f.path.as_str()).collect();
        assert_eq!(keys, ["hours", "cloudiness", "heat.0.temperature"]);
    }

    #[test]
    fn steps_cover_the_hours() {
        let p = MeltParams::default();
        assert_eq!(p.steps(), 18);
        let p = MeltParams {
            hours: 1.05,
            ..Default::default()
        };
        assert_eq!(p.steps(), 7);
    }
}
