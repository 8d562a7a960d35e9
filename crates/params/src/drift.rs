//! The `[snowfall.drift]` table: snow that the wind moves after it has landed.
//!
//! Plain data with a default for every key; `check` records out-of-range values with their
//! key path. Drifting is on by default, and does anything only where the wind's friction
//! velocity at the snow surface exceeds the snow's threshold (a calm or light wind leaves the
//! cover exactly as the snowfall laid it).

use serde::{Deserialize, Serialize};
use snowscape_core::Checker;

/// What happens at the domain's sides for drifting snow and the mean wind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DriftBoundary {
    /// The domain tiles the plane: snow blown out of a side comes in at the opposite one,
    /// so one fence is a row of fences a domain length apart.
    #[default]
    Tiled,
    /// Open along the wind: on the sides the wind blows in through, the air comes in with
    /// the log profile and carries the incoming flux `inflow`; on the sides it leaves by,
    /// air and snow flow out freely (the snow is counted as escaped). Sides parallel to the
    /// wind still tile.
    Open,
}

/// Drifting snow: saltation along the snow surface under the mean wind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DriftParams {
    /// Drifting on (it moves snow only where the friction velocity exceeds the threshold).
    pub enabled: bool,
    /// Hours the snowfall lasts: drifting runs during it, interleaved with the falling
    /// snow, 0.1 .. 240.
    pub during: f32,
    /// Hours the wind goes on blowing after the snowfall, 0 .. 1000.
    pub after: f32,
    /// Threshold friction velocity, m/s, 0.05 .. 2; 0 = from the snow (its ground
    /// temperature: fresh dry snow 0.2 m/s, rising toward 0 °C).
    pub threshold: f32,
    /// The sides of the domain for drifting snow and the mean wind.
    pub boundary: DriftBoundary,
    /// With `boundary = "open"`: the snow flux blowing in, as a fraction 0 .. 2 of the
    /// saturated flux of the wind coming in (1 = a long fetch of snow upwind).
    pub inflow: f32,
}

impl Default for DriftParams {
    fn default() -> Self {
        Self {
            enabled: true,
            during: 6.0,
            after: 0.0,
            threshold: 0.0,
            boundary: DriftBoundary::Tiled,
            inflow: 1.0,
        }
    }
}

impl DriftParams {
    /// Records every out-of-range value (paths relative to the `[snowfall.drift]` table).
    pub fn check(&self, c: &mut Checker) {
        c.range("during", self.during as f64, 0.1, 240.0);
        c.range("after", self.after as f64, 0.0, 1000.0);
        if self.threshold != 0.0 {
            c.range("threshold", self.threshold as f64, 0.05, 2.0);
        }
        c.range("inflow", self.inflow as f64, 0.0, 2.0);
    }

    /// Hours of drifting in all.
    pub fn hours(&self) -> f32 {
        self.during + self.after
    }
}
