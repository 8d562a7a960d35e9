//! The `[render]` table of a scene: how the snow cover is turned into a picture.
//!
//! Plain data with a default for every key; `check` records out-of-range values with their
//! key path so the scene crate can point at the offending line.

use serde::{Deserialize, Serialize};
use snowscape_core::Checker;

/// Which picture(s) to make (the seed's figure 38 compares the two).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum RenderMode {
    /// Equation (26) in full: surface term plus the 1/f-noise volume term.
    #[default]
    Full,
    /// Surface polygons only.
    Polygon,
    /// Both, the polygon picture written as `image_polygon.png`.
    Both,
}

/// Parameters of snow-cover rendering.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderParams {
    /// full | polygon | both.
    pub mode: RenderMode,
    /// Passes of the 3×3×3 box filter before surface extraction (the seed's 1..3).
    pub blur_passes: u32,
    /// Iso-level of the surface in the blurred field (the seed's 0.3..0.7).
    pub threshold: f32,
}

impl Default for RenderParams {
    fn default() -> Self {
        Self { mode: RenderMode::Full, blur_passes: 2, threshold: 0.5 }
    }
}

impl RenderParams {
    /// Records every out-of-range value (paths relative to the `[render]` table).
    pub fn check(&self, c: &mut Checker) {
        c.range("blur_passes", self.blur_passes as f64, 1.0, 3.0);
        c.range("threshold", self.threshold as f64, 0.3, 0.7);
    }
}
