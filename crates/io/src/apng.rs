//! Animated PNG (APNG) output: a short loop of 8-bit sRGB frames that browsers (and GitHub's
//! README view) play, while viewers that know only PNG show the first frame.
//!
//! Frames are RGBA. The first is the whole picture; each later one holds only the pixels that
//! differ from what the viewer already shows by more than `tolerance` codes in some channel,
//! opaque, and leaves the others fully transparent, blended *over* the previous frame (APNG
//! `blend_op` OVER, `dispose_op` NONE): a still background costs nothing after the first
//! frame. What the viewer shows is tracked exactly, so a shown pixel is never more than
//! `tolerance` off its frame (0: lossless). One `fcTL` and one `IDAT` (first frame) or `fdAT`
//! (later frames) chunk each, filtered row by row with the adaptive filter and deflated at
//! the highest level. The file is tagged sRGB and written atomically (temporary name, then
//! rename).

use crate::atomic::write_atomic;
use std::io;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The highest frame rate accepted, frames per second.
pub const MAX_FPS: f32 = 120.0;

/// Why an animated PNG could not be written.
#[derive(Debug, Error)]
pub enum ApngError {
    /// No frames were given.
    #[error("{}: an animation needs at least one frame, got none", path.display())]
    NoFrames {
        /// The file.
        path: PathBuf,
    },
    /// The width or the height is zero.
    #[error("{}: frame size {width}×{height} is empty", path.display())]
    EmptySize {
        /// The file.
        path: PathBuf,
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
    },
    /// A frame's buffer does not hold `width × height × 3` bytes.
    #[error(
        "{}: frame {index} has {len} bytes, expected {expected} ({width}×{height} RGB)",
        path.display()
    )]
    FrameLength {
        /// The file.
        path: PathBuf,
        /// Which frame (0-based).
        index: usize,
        /// Its length in bytes.
        len: usize,
        /// `width × height × 3`.
        expected: usize,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// More frames than an APNG can count.
    #[error("{}: {count} frames are more than an APNG can hold", path.display())]
    TooManyFrames {
        /// The file.
        path: PathBuf,
        /// Frames given.
        count: usize,
    },
    /// The frame rate is not in (0, 120].
    #[error("{}: frame rate {fps} fps is outside (0, {MAX_FPS}]", path.display())]
    Fps {
        /// The file.
        path: PathBuf,
        /// The rate given.
        fps: f32,
    },
    /// Encoding or writing failed.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause (the operating system's error, or the encoder's).
        #[source]
        source: io::Error,
    },
}

/// Writes `frames` (8-bit sRGB RGB, row-major, top row first, each `width × height × 3`
/// bytes) as an animated PNG shown at `fps` frames per second, played `loops` times
/// (0 = forever), each later frame keeping what it does not change by more than `tolerance`
/// codes (see the module documentation; 0 is lossless).
///
/// The inputs are checked before anything is written: at least one frame, a non-empty size,
/// every frame the right length (the error names the first wrong one), `fps` in (0, 120].
/// The frame delay is the fraction `num / den` seconds (both at most 65535) nearest `1 / fps`,
/// with the smallest denominator that is as good to within a millionth: 24 fps → 1/24,
/// 29.97 fps → 100/2997, 0.5 fps → 2/1.
pub fn write_apng(
    path: &Path,
    width: u32,
    height: u32,
    frames: &[Vec<u8>],
    fps: f32,
    loops: u32,
    tolerance: u8,
) -> Result<(), ApngError> {
    let path_buf = || path.to_path_buf();
    if frames.is_empty() {
        return Err(ApngError::NoFrames { path: path_buf() });
    }
    if width == 0 || height == 0 {
        return Err(ApngError::EmptySize {
            path: path_buf(),
            width,
            height,
        });
    }
    let expected = width as usize * height as usize * 3;
    if let Some((index, f)) = frames.iter().enumerate().find(|(_, f)| f.len() != expected) {
        return Err(ApngError::FrameLength {
            path: path_buf(),
            index,
            len: f.len(),
            expected,
            width,
            height,
        });
    }
    let num_frames = u32::try_from(frames.len()).map_err(|_| ApngError::TooManyFrames {
        path: path_buf(),
        count: frames.len(),
    })?;
    // `!(fps > 0.0)` also rejects NaN.
    if !(fps > 0.0 && fps <= MAX_FPS) {
        return Err(ApngError::Fps {
            path: path_buf(),
            fps,
        });
    }
    let (delay_num, delay_den) = frame_delay(fps);

    write_atomic(path, |w| {
        let mut enc = png::Encoder::new(w, width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        enc.set_compression(png::Compression::High);
        enc.set_filter(png::Filter::Adaptive);
        enc.set_animated(num_frames, loops).map_err(enc_to_io)?;
        enc.set_frame_delay(delay_num, delay_den)
            .map_err(enc_to_io)?;
        enc.set_blend_op(png::BlendOp::Over).map_err(enc_to_io)?;
        enc.set_dispose_op(png::DisposeOp::None)
            .map_err(enc_to_io)?;
        let mut writer = enc.write_header().map_err(enc_to_io)?;
        // What the viewer shows after each frame.
        let mut shown: Vec<u8> = frames[0].clone();
        let mut rgba = vec![0u8; width as usize * height as usize * 4];
        for (k, f) in frames.iter().enumerate() {
            for ((px, s), out) in f.chunks(3).zip(shown.chunks_mut(3)).zip(rgba.chunks_mut(4)) {
                let differs = k == 0 || (0..3).any(|c| px[c].abs_diff(s[c]) > tolerance);
                if differs {
                    out.copy_from_slice(&[px[0], px[1], px[2], 255]);
                    s.copy_from_slice(px);
                } else {
                    out.copy_from_slice(&[0, 0, 0, 0]);
                }
            }
            writer.write_image_data(&rgba).map_err(enc_to_io)?;
        }
        writer.finish().map_err(enc_to_io)
    })
    .map_err(|source| ApngError::Write {
        path: path_buf(),
        source,
    })
}

/// Keeps the operating system's error when the encoder failed to write.
fn enc_to_io(e: png::EncodingError) -> io::Error {
    match e {
        png::EncodingError::IoError(e) => e,
        e => io::Error::other(e),
    }
}

/// The frame delay `(num, den)` in seconds for `fps` in (0, 120]: the smallest denominator
/// whose best numerator is within a relative 1e-6 of `1 / fps` (an `f32` rate carries about
/// 6e-8), else the closest fraction of all.
pub(crate) fn frame_delay(fps: f32) -> (u16, u16) {
    let fps = f64::from(fps);
    let mut best = (1u16, 1u16);
    let mut best_err = f64::INFINITY;
    for den in 1..=u16::MAX {
        let num = (f64::from(den) / fps)
            .round()
            .clamp(1.0, f64::from(u16::MAX));
        // Relative error of the delay: |num/den − 1/fps| · fps.
        let err = (num * fps / f64::from(den) - 1.0).abs();
        if err < best_err {
            best = (num as u16, den);
            best_err = err;
            if err <= 1e-6 {
                break;
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_delays_are_the_simple_fractions() {
        assert_eq!(frame_delay(24.0), (1, 24));
        assert_eq!(frame_delay(30.0), (1, 30));
        assert_eq!(frame_delay(120.0), (1, 120));
        assert_eq!(frame_delay(29.97), (100, 2997));
        assert_eq!(frame_delay(23.976), (125, 2997));
        assert_eq!(frame_delay(0.5), (2, 1));
        assert_eq!(frame_delay(12.5), (2, 25));
        // Very slow rates: the delay saturates at 65535 s.
        let (n, d) = frame_delay(1e-6);
        assert_eq!((n, d), (u16::MAX, 1));
    }
}
