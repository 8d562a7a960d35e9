//! The `[snowfall]` table of a scene: weather that makes the snow cover.
//!
//! Plain data with a default for every key; `check` records out-of-range values with their
//! key path so the scene crate can point at the offending line.

use glam::Vec3;
use serde::{Deserialize, Serialize};
use snowscape_core::Checker;

/// One vortex element of the wind field (chapter 2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vortex {
    /// Centre of the vortex core at the start, metres.
    pub center: Vec3,
    /// Direction of the vortex axis (right-hand rule gives the sense of rotation).
    pub axis: Vec3,
    /// Circulation Γ, m²/s.
    pub strength: f32,
    /// Core radius, metres.
    pub radius: f32,
}

/// Weather of one snowfall: the two virtual temperatures, amount and wind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SnowfallParams {
    /// Virtual temperature inside the snow cloud, °C: crystal habit, flake size, fall speed.
    pub cloud_temperature: f32,
    /// Virtual temperature near the ground, °C: fresh density, stickiness, repose angle.
    pub ground_temperature: f32,
    /// Metres of fresh snow on open level ground.
    pub depth: f32,
    /// Mean wind, m/s.
    pub wind: Vec3,
    /// Vortex elements of the wind field.
    pub vortex: Vec<Vortex>,
}

impl Default for SnowfallParams {
    fn default() -> Self {
        Self {
            cloud_temperature: -8.0,
            ground_temperature: -1.0,
            depth: 0.25,
            wind: Vec3::ZERO,
            vortex: Vec::new(),
        }
    }
}

impl SnowfallParams {
    /// Records every out-of-range value (paths relative to the `[snowfall]` table).
    pub fn check(&self, c: &mut Checker) {
        c.range("cloud_temperature", self.cloud_temperature as f64, -40.0, 5.0);
        c.range("ground_temperature", self.ground_temperature as f64, -40.0, 5.0);
        c.positive("depth", self.depth as f64);
        c.finite("wind", &self.wind.to_array());
        c.within("vortex", |c| {
            for (n, v) in self.vortex.iter().enumerate() {
                c.within(n, |c| {
                    c.finite("center", &v.center.to_array());
                    if !(v.axis.is_finite() && v.axis.length() > 1e-6) {
                        c.fail("axis", "a non-zero finite direction");
                    }
                    c.range("strength", v.strength as f64, -100.0, 100.0);
                    c.positive("radius", v.radius as f64);
                })
            }
        });
    }
}
