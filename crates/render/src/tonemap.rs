//! From linear light to an 8-bit sRGB picture: a filmic tone curve, then the sRGB transfer.
//!
//! The curve is Narkowicz's (2015) fit of the ACES reference rendering transform,
//! `f(x) = x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)`, clamped to 0..1: a gentle toe,
//! nearly linear mid-tones and a long shoulder, so sunlit snow (linear ≈ 1) keeps texture
//! instead of clipping and sparkles (linear ≫ 1) roll off to white. Promises: `f(0) = 0`,
//! monotone non-decreasing, values in 0..1, applied per channel.

use crate::LinearImage;

/// The filmic tone curve (see the module documentation).
#[inline]
pub fn filmic(x: f32) -> f32 {
    let x = if x.is_finite() {
        x.max(0.0)
    } else if x > 0.0 {
        1e6
    } else {
        0.0
    };
    let y = x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14);
    y.clamp(0.0, 1.0)
}

/// The sRGB opto-electronic transfer function (IEC 61966-2-1), 0..1 → 0..1.
#[inline]
pub fn srgb_oetf(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// One linear value to an 8-bit sRGB code: filmic curve, sRGB transfer, rounding.
#[inline]
pub fn encode8(x: f32) -> u8 {
    (srgb_oetf(filmic(x)) * 255.0 + 0.5) as u8
}

/// The picture as 8-bit sRGB, RGB interleaved, row-major from the top row.
pub fn to_srgb8(img: &LinearImage) -> Vec<u8> {
    img.rgb.iter().flat_map(|p| p.map(encode8)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curve_is_monotone_from_zero_to_white() {
        assert_eq!(filmic(0.0), 0.0);
        assert_eq!(encode8(0.0), 0);
        assert_eq!(encode8(1e9), 255);
        assert_eq!(encode8(f32::NAN), 0);
        let mut prev = 0.0;
        for i in 0..20000 {
            let x = i as f32 * 1e-3;
            let y = srgb_oetf(filmic(x));
            assert!(y >= prev, "not monotone at {x}");
            prev = y;
        }
        // Mid-grey stays a mid-tone, and sunlit snow does not clip.
        assert!((0.35..0.65).contains(&srgb_oetf(filmic(0.18))));
        assert!(encode8(1.0) < 250);
    }
}
