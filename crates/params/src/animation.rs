//! The `[snowfall.animation]` table of a scene: falling snow on screen (the seed's chapters 2
//! and 5, figures 39 and 40).
//!
//! Plain data with a default for every key; `check` records out-of-range values with their
//! key path (relative to `[snowfall.animation]`) so the scene crate can point at the line.
//! The weather is the `[snowfall]` table's: the flakes' habit, size and fall speed come from
//! its `cloud_temperature`, the air from its `preset`, `wind`, `turbulence` and vortices,
//! exactly as in the accumulation stage. What is here is only what an animation adds: how
//! long, how many flakes, the camera's shutter and lens, and whether the cover grows.

use glam::Vec3;
use serde::{Deserialize, Serialize};
use snowscape_core::Checker;

use crate::snowfall::WindPreset;

/// How each flake texel's orientation (the local plate normal) is stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OrientationData {
    /// The thesis's improved method: one normal per crystal of the aggregate and a one-byte
    /// crystal index per texel (at least 4× less memory than `full`).
    #[default]
    Compact,
    /// The basic method: a normal per texel, kept for comparison.
    Full,
}

/// One key of a camera path: where the camera is at `time` (seconds into the animation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraKey {
    /// Seconds into the animation (0 ≤ time ≤ duration; keys in increasing time).
    pub time: f32,
    /// Eye position, metres.
    pub position: Vec3,
    /// Point looked at, metres.
    pub look_at: Vec3,
}

/// Parameters of the snowfall animation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnimationParams {
    /// Length of the animation, seconds (0 < duration ≤ 600). Default 4.
    pub duration: f32,
    /// Frames per second (1..120). Default 24.
    pub fps: f32,
    /// Flakes arriving per second on each square metre of ground (1..100 000). Default: by
    /// the `[snowfall]` preset ([`AnimationParams::default_rate`]). Not with `count`.
    pub rate: Option<f32>,
    /// Instead of `rate`: how many flakes are in the air around the camera at once
    /// (100..2 000 000).
    pub count: Option<u32>,
    /// Distance from the camera up to which flakes are simulated and drawn, metres (1..200);
    /// beyond it the falling snow is a haze of the same extinction. Default 10.
    pub far: f32,
    /// Fraction of each frame's interval the shutter is open (0..1): motion blur. Default 0.5
    /// (a 180° shutter).
    pub shutter: f32,
    /// Lens aperture diameter, metres (0..0.2): flakes away from the focus distance blur into
    /// soft discs. Default 0 (a pinhole, everything sharp).
    pub aperture: f32,
    /// Focus distance, metres. Default: the distance from the camera to its `look_at`.
    pub focus: Option<f32>,
    /// Spread of the flakes' diameters: the standard deviation of their logarithm (0..1).
    /// Default 0.3.
    pub size_spread: f32,
    /// How the flakes' 3-D textures store their plates' orientation. Default compact.
    pub orientation: OrientationData,
    /// true: the cover grows from bare ground to the scene's depth over the frames (a
    /// time-lapse of the accumulation with the flakes falling over each stage). Default false.
    pub timelapse: bool,
    /// In a time-lapse, how many stages of the cover are rendered (2..1000: bare ground, …,
    /// the whole cover); the frames between two show the earlier. Default 24 (at most one per
    /// frame).
    pub checkpoints: u32,
    /// Width in pixels of the animated preview `snowfall_preview.png` (APNG), 0 for none
    /// (0 or 64..1920). Default 480.
    pub preview_width: u32,
    /// A camera path: keys in time order, linear in between, held before the first and after
    /// the last. Empty (default): the scene's `[camera]` throughout. A moving camera renders
    /// the cover once per frame instead of once.
    pub camera: Vec<CameraKey>,
}

impl Default for AnimationParams {
    fn default() -> Self {
        Self {
            duration: 4.0,
            fps: 24.0,
            rate: None,
            count: None,
            far: 10.0,
            shutter: 0.5,
            aperture: 0.0,
            focus: None,
            size_spread: 0.3,
            orientation: OrientationData::Compact,
            timelapse: false,
            checkpoints: 24,
            preview_width: 480,
            camera: Vec::new(),
        }
    }
}

impl AnimationParams {
    /// Records every out-of-range value (paths relative to `[snowfall.animation]`).
    pub fn check(&self, c: &mut Checker) {
        if !(self.duration > 0.0 && self.duration <= 600.0) {
            c.fail(
                "duration",
                format!(
                    "a number of seconds in 0 < duration <= 600, found {}",
                    self.duration
                ),
            );
        }
        c.range("fps", self.fps as f64, 1.0, 120.0);
        if let Some(r) = self.rate {
            c.range("rate", r as f64, 1.0, 100_000.0);
        }
        if let Some(n) = self.count {
            c.range("count", n as f64, 100.0, 2_000_000.0);
            if self.rate.is_some() {
                c.fail("count", "either rate or count, not both");
            }
        }
        c.range("far", self.far as f64, 1.0, 200.0);
        c.range("shutter", self.shutter as f64, 0.0, 1.0);
        c.range("aperture", self.aperture as f64, 0.0, 0.2);
        if let Some(f) = self.focus {
            c.range("focus", f as f64, 0.05, 10_000.0);
        }
        c.range("size_spread", self.size_spread as f64, 0.0, 1.0);
        c.range("checkpoints", self.checkpoints as f64, 2.0, 1000.0);
        if self.timelapse && self.frame_count() < 2 {
            c.fail(
                "timelapse",
                format!(
                    "a time-lapse of at least 2 frames (bare ground, then the cover), found {} (duration × fps)",
                    self.frame_count()
                ),
            );
        }
        if self.preview_width != 0 {
            c.range("preview_width", self.preview_width as f64, 64.0, 1920.0);
        }
        c.within("camera", |c| {
            let mut last = f32::NEG_INFINITY;
            for (n, k) in self.camera.iter().enumerate() {
                c.within(n, |c| {
                    if !(k.time.is_finite() && k.time >= 0.0 && k.time <= self.duration.max(0.0)) {
                        c.fail(
                            "time",
                            format!(
                                "seconds in 0..={} (the duration), found {}",
                                self.duration, k.time
                            ),
                        );
                    } else if k.time <= last {
                        c.fail(
                            "time",
                            format!("a time after the previous key's {last}, found {}", k.time),
                        );
                    }
                    c.finite("position", &k.position.to_array());
                    c.finite("look_at", &k.look_at.to_array());
                    if (k.look_at - k.position).length() < 1e-3 {
                        c.fail("look_at", "a point away from the position");
                    }
                });
                last = last.max(k.time);
            }
        });
    }

    /// Frames in the whole animation: `duration × fps`, rounded, at least 1.
    pub fn frame_count(&self) -> u32 {
        ((self.duration as f64 * self.fps as f64).round() as u32).max(1)
    }

    /// The flakes per second per square metre of ground that a preset brings when `rate` and
    /// `count` are not written: from quiet snowfall to a blizzard the air fills with flakes
    /// (250 calm or none, 300 breeze, 400 windy, 800 blizzard). For flakes of a few
    /// milligrams this is about 1–3 mm of water an hour, moderate to heavy snowfall.
    pub fn default_rate(preset: WindPreset) -> f32 {
        match preset {
            WindPreset::None | WindPreset::Calm => 250.0,
            WindPreset::Breeze => 300.0,
            WindPreset::Windy => 400.0,
            WindPreset::Blizzard => 800.0,
        }
    }

    /// The camera at animation time `t` along the path (linear between keys, held outside
    /// them), as (position, look_at); `None` without a path.
    pub fn camera_at(&self, t: f32) -> Option<(Vec3, Vec3)> {
        let keys = &self.camera;
        let first = keys.first()?;
        if t <= first.time || keys.len() == 1 {
            return Some((first.position, first.look_at));
        }
        for w in keys.windows(2) {
            let (a, b) = (w[0], w[1]);
            if t <= b.time {
                let s = ((t - a.time) / (b.time - a.time)).clamp(0.0, 1.0);
                return Some((a.position.lerp(b.position, s), a.look_at.lerp(b.look_at, s)));
            }
        }
        let last = keys[keys.len() - 1];
        Some((last.position, last.look_at))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_bad_values_are_named() {
        let mut c = Checker::new();
        AnimationParams::default().check(&mut c);
        assert!(c.is_ok(), "{:?}", c.found);
        let p = AnimationParams {
            fps: 0.0,
            rate: Some(10.0),
            count: Some(1000),
            camera: vec![
                CameraKey {
                    time: 1.0,
                    position: Vec3::ZERO,
                    look_at: Vec3::X,
                },
                CameraKey {
                    time: 0.5,
                    position: Vec3::ZERO,
                    look_at: Vec3::X,
                },
            ],
            ..Default::default()
        };
        let mut c = Checker::new();
        p.check(&mut c);
        let keys: Vec<_> = c.found.iter().map(|f| f.path.as_str()).collect();
        assert_eq!(keys, ["fps", "count", "camera.1.time"]);
    }

    #[test]
    fn frames_and_camera_path() {
        let p = AnimationParams {
            duration: 2.0,
            fps: 12.5,
            camera: vec![
                CameraKey {
                    time: 0.0,
                    position: Vec3::ZERO,
                    look_at: Vec3::X,
                },
                CameraKey {
                    time: 2.0,
                    position: Vec3::new(2.0, 0.0, 0.0),
                    look_at: Vec3::new(3.0, 0.0, 0.0),
                },
            ],
            ..Default::default()
        };
        assert_eq!(p.frame_count(), 25);
        let (pos, at) = p.camera_at(0.5).unwrap();
        assert!((pos - Vec3::new(0.5, 0.0, 0.0)).length() < 1e-6);
        assert!((at - Vec3::new(1.5, 0.0, 0.0)).length() < 1e-6);
        assert_eq!(p.camera_at(5.0).unwrap().0, Vec3::new(2.0, 0.0, 0.0));
        assert!(AnimationParams::default().camera_at(1.0).is_none());
    }
}
