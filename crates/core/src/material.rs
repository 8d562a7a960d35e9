//! Surface materials of obstacles and ground: named presets with colour and roughness, or
//! explicit values. Colours are linear RGB albedo in 0..1.

use serde::{Deserialize, Serialize};

/// How an obstacle's surface looks (and, for melt, how it absorbs and emits).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Preset or user name.
    pub name: String,
    /// Linear RGB diffuse albedo, 0..1.
    pub albedo: [f32; 3],
    /// Microfacet roughness 0 (mirror) .. 1 (matte).
    pub roughness: f32,
    /// Thermal emissivity (long-wave), 0..1.
    pub emissivity: f32,
}

impl Material {
    /// Names of the built-in presets.
    pub const PRESETS: [&'static str; 7] =
        ["stone", "wood", "soil", "grass", "roof", "metal", "snow"];

    /// A built-in preset by name.
    pub fn preset(name: &str) -> Option<Material> {
        let (albedo, roughness, emissivity) = match name {
            // Weathered granite: mid grey, slightly warm.
            "stone" => ([0.32, 0.31, 0.29], 0.85, 0.93),
            // Dark weathered cedar.
            "wood" => ([0.23, 0.14, 0.08], 0.75, 0.90),
            // Wet dark soil.
            "soil" => ([0.12, 0.09, 0.07], 0.95, 0.95),
            // Dry winter grass.
            "grass" => ([0.16, 0.17, 0.08], 0.90, 0.96),
            // Dark roofing (slate / tarred shingles).
            "roof" => ([0.10, 0.10, 0.11], 0.70, 0.92),
            // Dull steel.
            "metal" => ([0.55, 0.56, 0.57], 0.35, 0.30),
            // Snow as a plain surface (used where no snow rendering applies).
            "snow" => ([0.90, 0.92, 0.95], 0.90, 0.98),
            _ => return None,
        };
        Some(Material {
            name: name.to_string(),
            albedo,
            roughness,
            emissivity,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_exists_and_is_physical() {
        for n in Material::PRESETS {
            let m = Material::preset(n).unwrap();
            assert!(m.albedo.iter().all(|&a| (0.0..=1.0).contains(&a)));
            assert!((0.0..=1.0).contains(&m.roughness));
        }
        assert!(Material::preset("plastic").is_none());
    }
}
