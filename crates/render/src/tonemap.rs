//! From linear light to an 8-bit sRGB picture: a tone curve, then the sRGB transfer.
//!
//! The curve is linear up to a knee `k = 0.8` and above it rolls off exponentially toward
//! white, `f(x) = k + (1 − k)(1 − e^{−(x − k)/(1 − k)})`, which keeps the slope continuous at
//! the knee. A snow scene needs its mid-tones and the snow itself in the linear part: sunlit
//! snow exposed to about 0.9 keeps its ratio to a grey stone beside it (an S-shaped filmic
//! curve such as the ACES fit puts snow on its shoulder and lifts the stone toward it, so
//! granite reads as pale plaster), while sparkles (linear ≫ 1) still roll off to white.
//! Promises: `f(0) = 0`, monotone non-decreasing, values in 0..1, applied per channel.

use crate::LinearImage;

/// Where the tone curve leaves the identity.
const KNEE: f32 = 0.8;

/// The tone curve (see the module documentation).
#[inline]
pub fn filmic(x: f32) -> f32 {
    let x = if x.is_finite() {
        x.max(0.0)
    } else if x > 0.0 {
        1e6
    } else {
        0.0
    };
    if x <= KNEE {
        x
    } else {
        let r = 1.0 - KNEE;
        (KNEE + r * (1.0 - (-(x - KNEE) / r).exp())).min(1.0)
    }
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
