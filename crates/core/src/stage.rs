//! The stages of the pipeline, by name: the one list that the scene (which stages it
//! configures), the command line (`--stages`), the report (`stages.NAME`) and the progress
//! bars all read.
//!
//! Promise: [`Stage::ALL`] is in pipeline order; [`Stage::name`] and [`Stage::from_str`] are
//! inverse; a stage that is not built yet would say so ([`Stage::is_available`]; in this
//! version every stage is built).

use std::fmt;
use std::str::FromStr;

/// One stage of the pipeline (docs/design.md section 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// Ground and obstacles into the labelled solid grid; every other stage stands on it.
    Voxelize,
    /// Snow falling through the wind and settling into the snow grid (chapters 2–3).
    Accumulate,
    /// Sun, sky and warm objects melting the cover (chapter 4).
    Melt,
    /// The snow cover rendered by the seed's equation (26) (chapter 6).
    Render,
    /// The snowfall animation: flakes in the wind, as frames (chapter 5), run when the scene
    /// has a `[snowfall.animation]` table.
    Snowfall,
}

impl Stage {
    /// Every stage, in pipeline order.
    pub const ALL: [Stage; 5] = [
        Stage::Voxelize,
        Stage::Accumulate,
        Stage::Melt,
        Stage::Render,
        Stage::Snowfall,
    ];

    /// The stage's name in scene files, `--stages`, `report.json` and progress bars.
    pub const fn name(self) -> &'static str {
        match self {
            Stage::Voxelize => "voxelize",
            Stage::Accumulate => "accumulate",
            Stage::Melt => "melt",
            Stage::Render => "render",
            Stage::Snowfall => "snowfall",
        }
    }

    /// Whether this version of snowscape can run the stage: true for every stage now (the
    /// snowfall animation was the last to be built).
    pub const fn is_available(self) -> bool {
        true
    }

    /// The names of the stages that can run, comma-separated, in pipeline order.
    pub fn available_names() -> String {
        Self::ALL
            .iter()
            .filter(|s| s.is_available())
            .map(|s| s.name())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The names of every stage, comma-separated, in pipeline order.
    pub fn all_names() -> String {
        Self::ALL
            .iter()
            .map(|s| s.name())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a stage.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown stage '{0}'; the stages are {all}", all = Stage::all_names())]
pub struct UnknownStage(pub String);

impl FromStr for Stage {
    type Err = UnknownStage;
    fn from_str(s: &str) -> Result<Self, UnknownStage> {
        Stage::ALL
            .into_iter()
            .find(|st| st.name() == s)
            .ok_or_else(|| UnknownStage(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_order_is_the_pipeline() {
        for s in Stage::ALL {
            assert_eq!(s.name().parse::<Stage>(), Ok(s));
        }
        assert!(Stage::ALL.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(
            Stage::available_names(),
            "voxelize, accumulate, melt, render, snowfall"
        );
        assert!(Stage::ALL.iter().all(|s| s.is_available()));
        assert_eq!(Stage::available_names(), Stage::all_names());
        assert!("sledging".parse::<Stage>().is_err());
    }
}
