//! The `[snowfall]` table of a scene: weather that makes the snow cover.
//!
//! Plain data with a default for every key; `check` records out-of-range values with their
//! key path so the scene crate can point at the offending line.
//!
//! The two virtual temperatures of the thesis (`cloud_temperature`, `ground_temperature`)
//! drive every snow property (the snowfall crate's `habit` and `density` models); `depth`
//! sets the amount; `preset`, `wind`, `turbulence`, `roughness`, `shedding` and `vortex` set
//! the air flow from calm (しんしん, straight down) to blizzard (吹雪) (its `wind` model).

use glam::Vec3;
use serde::{Deserialize, Serialize};
use snowscape_core::Checker;

/// One vortex element of the wind field (chapter 2): a Lamb–Oseen vortex tube.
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
    /// Half length of the tube along its axis, metres; 0 = unbounded (a line vortex).
    #[serde(default)]
    pub span: f32,
}

/// Named weather of the air flow, from calm to blizzard.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WindPreset {
    /// No preset: `wind`, `turbulence`, `roughness` are used as written.
    #[default]
    None,
    /// しんしん: still air, flakes fall straight down (only their own flutter).
    Calm,
    /// A light breeze: 1 m/s, a few eddies.
    Breeze,
    /// Windy snowfall: 3 m/s, eddies, a boundary layer.
    Windy,
    /// 吹雪: 8 m/s, strong eddies.
    Blizzard,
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
    /// A named wind (calm … blizzard); it sets `wind`, `turbulence` and `roughness` where the
    /// scene does not write them.
    pub preset: WindPreset,
    /// Mean wind at the top of the domain, m/s.
    pub wind: Vec3,
    /// Roughness length z₀ of the logarithmic boundary layer over the ground, metres;
    /// 0 = the mean wind is the same at every height.
    pub roughness: f32,
    /// Ambient eddies, 0 (none) … 1 (blizzard): random vortex elements carried by the wind.
    pub turbulence: f32,
    /// Strength of the vortices shed in the lee of obstacles, 0 (none) … 2; 1 = nominal.
    pub shedding: f32,
    /// Life time of the `vortex` elements, seconds (circulation decays as exp(−t/T));
    /// 0 = they do not decay.
    pub vortex_lifetime: f32,
    /// Vortex elements of the wind field.
    pub vortex: Vec<Vortex>,
    /// Scale of the flakes' random flutter force, 0 (none) … 4; 1 = nominal for the habit.
    pub flutter: f32,
    /// Snow parcels per voxel: each parcel is 1/n of a voxel of fresh snow (2 … 8).
    pub parcels_per_voxel: u32,
    /// The snowfall animation (`[snowfall.animation]`): falling flakes drawn as frames over
    /// the cover. None: no animation.
    pub animation: Option<crate::animation::AnimationParams>,
    /// Drifting snow (`[snowfall.drift]`): the wind moving landed snow by saltation.
    pub drift: crate::drift::DriftParams,
    /// Open-area fraction per scene object (index n for object n, label n + 2), 0 = solid
    /// (the default for objects past the end): the object's `porosity` key, a screen the
    /// mean wind and drifting snow pass partly through (a slatted fence, a hedge). Not a key
    /// of this table: the scene fills it in from `[[object]]`.
    #[serde(skip)]
    pub porosity: Vec<f32>,
}

impl Default for SnowfallParams {
    fn default() -> Self {
        Self {
            cloud_temperature: -8.0,
            ground_temperature: -1.0,
            depth: 0.25,
            preset: WindPreset::None,
            wind: Vec3::ZERO,
            roughness: 0.0,
            turbulence: 0.0,
            shedding: 1.0,
            vortex_lifetime: 0.0,
            vortex: Vec::new(),
            flutter: 1.0,
            parcels_per_voxel: 4,
            animation: None,
            drift: crate::drift::DriftParams::default(),
            porosity: Vec::new(),
        }
    }
}

impl SnowfallParams {
    /// Records every out-of-range value (paths relative to the `[snowfall]` table).
    pub fn check(&self, c: &mut Checker) {
        c.range(
            "cloud_temperature",
            self.cloud_temperature as f64,
            -40.0,
            5.0,
        );
        c.range(
            "ground_temperature",
            self.ground_temperature as f64,
            -40.0,
            5.0,
        );
        c.positive("depth", self.depth as f64);
        if self.depth.is_finite() && self.depth > 20.0 {
            c.fail(
                "depth",
                format!("at most 20 m of snow, found {}", self.depth),
            );
        }
        c.finite("wind", &self.wind.to_array());
        if self.wind.is_finite() && self.wind.length() > 40.0 {
            c.fail(
                "wind",
                format!("a wind of at most 40 m/s, found {:.1}", self.wind.length()),
            );
        }
        c.range("roughness", self.roughness as f64, 0.0, 1.0);
        c.range("turbulence", self.turbulence as f64, 0.0, 1.0);
        c.range("shedding", self.shedding as f64, 0.0, 2.0);
        c.range("vortex_lifetime", self.vortex_lifetime as f64, 0.0, 1.0e6);
        c.range("flutter", self.flutter as f64, 0.0, 4.0);
        if !(2..=8).contains(&self.parcels_per_voxel) {
            c.fail(
                "parcels_per_voxel",
                format!("an integer in 2..=8, found {}", self.parcels_per_voxel),
            );
        }
        c.within("drift", |c| self.drift.check(c));
        for (n, &phi) in self.porosity.iter().enumerate() {
            if !(0.0..0.95).contains(&phi) {
                c.fail(
                    &format!("porosity of object {n}"),
                    format!("an open fraction in 0..0.95, found {phi}"),
                );
            }
        }
        if let Some(a) = &self.animation {
            c.within("animation", |c| a.check(c));
        }
        c.within("vortex", |c| {
            for (n, v) in self.vortex.iter().enumerate() {
                c.within(n, |c| {
                    c.finite("center", &v.center.to_array());
                    if !(v.axis.is_finite() && v.axis.length() > 1e-6) {
                        c.fail("axis", "a non-zero finite direction");
                    }
                    c.range("strength", v.strength as f64, -100.0, 100.0);
                    c.positive("radius", v.radius as f64);
                    c.range("span", v.span as f64, 0.0, 1.0e4);
                })
            }
        });
    }

    /// The open-area fraction of the voxels labelled `label` (`SolidGrid` labels: object n
    /// is n + 2): the object's `porosity`, 0 for solid objects, the ground and air.
    pub fn open_fraction(&self, label: u16) -> f32 {
        (label as usize)
            .checked_sub(2)
            .and_then(|n| self.porosity.get(n))
            .copied()
            .unwrap_or(0.0)
    }

    /// The parameters with `preset` applied, for parameters made in code: a key still at
    /// its default value takes the preset's (scenes read from a file use
    /// [`SnowfallParams::with_preset`], which knows what was written).
    pub fn effective(&self) -> SnowfallParams {
        let d = SnowfallParams::default();
        self.with_preset(|key| match key {
            "wind" => self.wind != d.wind,
            "turbulence" => self.turbulence != d.turbulence,
            "roughness" => self.roughness != d.roughness,
            _ => true,
        })
    }

    /// The parameters with `preset` applied: each key the preset sets (`wind`, `turbulence`,
    /// `roughness`) takes the preset's value unless `written(key)` says the scene wrote it
    /// (a written key always wins, even when it equals the default). The result has no
    /// preset, so applying it again changes nothing.
    pub fn with_preset(&self, written: impl Fn(&str) -> bool) -> SnowfallParams {
        let (speed, turbulence, roughness) = match self.preset {
            WindPreset::None => return self.clone(),
            WindPreset::Calm => (0.0, 0.0, 0.0),
            WindPreset::Breeze => (1.0, 0.2, 0.01),
            WindPreset::Windy => (3.0, 0.5, 0.02),
            WindPreset::Blizzard => (8.0, 1.0, 0.03),
        };
        let mut p = self.clone();
        if !written("wind") {
            p.wind = Vec3::new(speed, 0.0, 0.0);
        }
        if !written("turbulence") {
            p.turbulence = turbulence;
        }
        if !written("roughness") {
            p.roughness = roughness;
        }
        p.preset = WindPreset::None;
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_check_clean_and_bad_values_are_named() {
        let mut c = Checker::new();
        SnowfallParams::default().check(&mut c);
        assert!(c.is_ok(), "{:?}", c.found);
        let p = SnowfallParams {
            parcels_per_voxel: 0,
            turbulence: 2.0,
            ..Default::default()
        };
        let mut c = Checker::new();
        p.check(&mut c);
        let paths: Vec<_> = c.found.iter().map(|f| f.path.as_str()).collect();
        assert_eq!(paths, ["turbulence", "parcels_per_voxel"]);
    }

    #[test]
    fn preset_fills_defaults_only() {
        let p = SnowfallParams {
            preset: WindPreset::Blizzard,
            ..Default::default()
        }
        .effective();
        assert_eq!(p.wind, Vec3::new(8.0, 0.0, 0.0));
        assert_eq!(p.turbulence, 1.0);
        let p = SnowfallParams {
            preset: WindPreset::Blizzard,
            wind: Vec3::new(0.0, 0.0, 2.0),
            ..Default::default()
        }
        .effective();
        assert_eq!(p.wind, Vec3::new(0.0, 0.0, 2.0));
    }
}
