//! The `[render]` table of a scene: how the snow cover is turned into a picture.
//!
//! Plain data with a default for every key; `check` records out-of-range values with their
//! key path so the scene crate can point at the offending line. Every symbol of the seed's
//! equation (26) has its own key, named after the symbol:
//!
//! ```text
//! I_e = i_0 (k_d cos θ + K_s G) + i_a k_d
//!     + (1 − K_s) Σ_{t_in}^{t_out} I(t) exp(−gamma Σ ρ(s) step)
//! ```
//!
//! with `K_s` read from the ice-grain texture (`grain_size`, `snow_type`) and `ρ` from the 1/f
//! noise (`noise_size`³ texels, spectral slope `beta`, tiled every `tile_size` metres). The
//! seed's specular lobe `K_s cos^n ψ` is replaced by `K_s G`, the glint of each grain's own
//! mirror facet filtered by the pixel's footprint: an ice facet is a mirror, so its lobe is
//! the sun's disc, not a Phong exponent, and no `n` is read (the `phong_n` key of 0.1.0 is
//! gone; see the README's changelog).
//! Defaults and their reasons are on each field; units are SI (metres).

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

use crate::SnowType;

impl RenderMode {
    /// The mode's name as scene files and `--mode` write it.
    pub const fn name(self) -> &'static str {
        match self {
            RenderMode::Full => "full",
            RenderMode::Polygon => "polygon",
            RenderMode::Both => "both",
        }
    }
}

impl std::fmt::Display for RenderMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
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
    /// `I_0`: intensity of the sun (linear, relative; its colour follows the sun's
    /// elevation). 1.0 makes a white Lambertian surface facing the sun read 1.0 before exposure.
    pub i_0: f32,
    /// `I_a`: intensity of the ambient sky light relative to the sun. Default 0.3: on a clear
    /// day the diffuse sky gives roughly 15–25 % of the irradiance on a horizontal surface,
    /// and snow in shadow reads about a third as bright as snow in sun.
    pub i_a: f32,
    /// `K_d`: diffuse reflection coefficient of the polygon surface. Default 0.6: snow's
    /// visible albedo is about 0.9 in total; the volume term supplies the rest (about 0.3).
    pub k_d: f32,
    /// `γ`: attenuation coefficient per unit noise density, 1/m (the seed leaves it undefined).
    /// Default 250: with the noise's mean density of about 0.5 the view ray's transmittance
    /// falls by 1/e in 8 mm, so the fine structure of the top centimetre or two shows, as in
    /// the seed's figure 38(b); bulk snow is optically thick at this scale (its flux
    /// e-folding of 3–30 1/m, Perovich 2007, is about diffusion deep inside, which the
    /// ambient term stands for).
    pub gamma: f32,
    /// Length of one ray-marching step through the snow, metres. Default 3 mm: half a noise
    /// texel at the default tile size, so the march does not alias the noise.
    pub step: f32,
    /// Deepest point below the surface that the volume march reaches (`t_out` when the ray has
    /// not left the snow before), metres. Default 3 cm, about 4 e-folding lengths at the
    /// default `gamma`: the view transmittance is under 3 % there, so deeper light cannot show.
    pub max_depth: f32,
    /// Edge of one tile of the 1/f-noise 3-D texture in the world, metres. Default 0.4 m: with
    /// 64³ texels one texel is about 6 mm, so the density variation shows as soft bumps of a
    /// centimetre or so at scene scale (the seed's "feel of fine surface bumps"), not as
    /// sub-pixel grain.
    pub tile_size: f32,
    /// Texels per edge of the 1/f-noise texture (a power of two, 16..256). Default 64.
    pub noise_size: u32,
    /// `β`: spectral slope of the noise, power ∝ 1/f^β. Default 2.0: β = 1 is the seed's
    /// "1/f" but looks grainy at this tile size; 2.0 keeps the soft bumps of new snow and
    /// drops the stucco-like speckle that the linear part of the tone curve would show.
    pub beta: f32,
    /// Kind of snow, for the ice-grain texture (new | compacted | granular).
    pub snow_type: SnowType,
    /// Mean ice-grain diameter of the specular texture, metres (0.05 mm .. 20 mm); 0 picks the
    /// snow type's own (0.5 mm new, 1 mm compacted, 2 mm granular: Fierz et al. 2009).
    pub grain_size: f32,
    /// Weight of the specular lobe of the flake shading function used as the volume's
    /// scattering function (the diffuse weight is `k_d`; `k_d + scatter_k_s ≤ 1`). Default 0.2.
    pub scatter_k_s: f32,
    /// Phong exponent of that specular lobe. Default 20: iso-density surfaces of the noise are
    /// soft, curved "faces"; a sharp lobe on them draws thin bright lines that read as wire,
    /// a broad one gives the satin sheen of snow seen in low sun.
    pub scatter_n: f32,
    /// Most samples per pixel (anti-aliasing). Every pixel gets one sample at its centre;
    /// pixels at edges or strong contrast get up to this many, on a fixed stratified pattern,
    /// so the picture stays deterministic and free of noise. Default 4.
    pub samples: u32,
    /// Exposure multiplier applied before the tone curve. Default 1.15: sunlit snow (about
    /// 0.8 before exposure) then lands near 0.9, at the top of the curve's linear part, as a
    /// photographer exposes snow +1.5 to +2 stops over a grey card, so a grey stone beside it
    /// keeps its true ratio (mid-grey) and shadows stay in the mid-tones.
    pub exposure: f32,
    /// Filter the volume's noise by pixel footprint (default true): where a pixel covers more
    /// than one texel of the noise, the march reads a pre-filtered pyramid of its density and
    /// shading instead of point samples, so distant snow averages out as in a photograph
    /// rather than turning to static noise. False: the seed's point sampling at every distance.
    pub filter: bool,
    /// Share of the snow's Lambert term taken from the sun's light carried through the pack
    /// rather than where it falls, 0..1 (default 0: the seed's equation (26), local). Above 0
    /// the sun's light on the surface is spread through the snow by a diffusion solved on the
    /// snow's grid: shadows on snow fill from their lit edges, faces turned from the sun are lit
    /// through the snow; wherever the light is even, nothing changes.
    pub translucency: f32,
    /// Meteorological visibility of the air, metres (default 30 km, a clear winter day; WMO:
    /// the distance at which a black object keeps 2 % contrast against the sky): what lies far
    /// away fades toward the sky's colour at the horizon (aerial perspective, Koschmieder),
    /// so the snow plane meets the sky without a band. 100 m .. 10⁷ m.
    pub visibility: f32,
    /// Also write the linear picture as OpenEXR (`image.exr`, 32-bit float), as the `--exr`
    /// flag does (either one is enough).
    pub exr: bool,
}

impl Default for RenderParams {
    fn default() -> Self {
        Self {
            mode: RenderMode::Full,
            blur_passes: 2,
            threshold: 0.5,
            i_0: 1.0,
            i_a: 0.3,
            k_d: 0.6,
            gamma: 250.0,
            step: 0.003,
            max_depth: 0.03,
            tile_size: 0.4,
            noise_size: 64,
            beta: 2.0,
            snow_type: SnowType::New,
            grain_size: 0.0,
            scatter_k_s: 0.2,
            scatter_n: 20.0,
            samples: 4,
            exposure: 1.15,
            filter: true,
            translucency: 0.0,
            visibility: 30_000.0,
            exr: false,
        }
    }
}

impl RenderParams {
    /// Records every out-of-range value (paths relative to the `[render]` table).
    pub fn check(&self, c: &mut Checker) {
        c.range("blur_passes", self.blur_passes as f64, 1.0, 3.0);
        c.range("threshold", self.threshold as f64, 0.3, 0.7);
        c.range("i_0", self.i_0 as f64, 0.0, 1e3);
        c.range("i_a", self.i_a as f64, 0.0, 1e3);
        c.range("k_d", self.k_d as f64, 0.0, 1.0);
        c.range("gamma", self.gamma as f64, 1.0, 1e5);
        c.range("step", self.step as f64, 1e-5, 0.1);
        c.range("max_depth", self.max_depth as f64, 0.0, 10.0);
        if self.step.is_finite()
            && self.max_depth.is_finite()
            && self.max_depth / self.step > 4096.0
        {
            c.fail(
                "step",
                format!(
                    "at most 4096 steps per ray (max_depth / step), found {}",
                    self.max_depth / self.step
                ),
            );
        }
        c.range("tile_size", self.tile_size as f64, 1e-3, 100.0);
        if !(16..=256).contains(&self.noise_size) || !self.noise_size.is_power_of_two() {
            c.fail(
                "noise_size",
                format!("a power of two in 16..=256, found {}", self.noise_size),
            );
        }
        c.range("beta", self.beta as f64, 0.0, 4.0);
        if self.grain_size != 0.0 {
            c.range("grain_size", self.grain_size as f64, 5e-5, 0.02);
        }
        c.range("scatter_k_s", self.scatter_k_s as f64, 0.0, 1.0);
        if self.k_d + self.scatter_k_s > 1.0 + 1e-6 {
            c.fail(
                "scatter_k_s",
                format!(
                    "k_d + scatter_k_s <= 1 (energy), found {}",
                    self.k_d + self.scatter_k_s
                ),
            );
        }
        c.range("scatter_n", self.scatter_n as f64, 1.0, 1e4);
        c.range("samples", self.samples as f64, 1.0, 64.0);
        c.range("visibility", self.visibility as f64, 100.0, 1e7);
        c.range("translucency", self.translucency as f64, 0.0, 1.0);
        c.range("exposure", self.exposure as f64, 1e-4, 1e4);
    }

    /// True when `check` finds nothing.
    pub fn is_valid(&self) -> bool {
        let mut c = Checker::new();
        self.check(&mut c);
        c.is_ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_out_of_range_is_caught() {
        assert!(RenderParams::default().is_valid());
        let mut c = Checker::new();
        RenderParams {
            noise_size: 48,
            gamma: -1.0,
            k_d: 0.9,
            scatter_k_s: 0.5,
            ..Default::default()
        }
        .check(&mut c);
        let paths: Vec<_> = c.found.iter().map(|i| i.path.as_str()).collect();
        assert!(
            paths.contains(&"noise_size")
                && paths.contains(&"gamma")
                && paths.contains(&"scatter_k_s"),
            "{paths:?}"
        );
    }
}
