//! Image output: 8-bit sRGB PNG for pictures, linear float EXR on request (the picture alone,
//! [`write_exr_rgb32f`], or with its compositing passes as layers, [`write_exr_layers`]).
//! Both are written atomically (temporary name, then rename), and both are the same bytes
//! for the same picture: the EXR's scan-line blocks are written in increasing order (the
//! `exr` crate's default order, "unspecified", writes blocks as its threads finish them).
//! [`resize_rgb8`] shrinks an 8-bit sRGB picture by averaging in linear light (previews of
//! large frames, e.g. for an animated PNG).

use crate::atomic::write_atomic;
use image::ImageEncoder;
use std::io;
use std::path::Path;

fn to_io(e: image::ImageError) -> io::Error {
    io::Error::other(e.to_string())
}

/// Writes an 8-bit RGB image (row-major, top row first, 3 bytes per pixel) as PNG.
pub fn write_png_rgb8(path: &Path, width: u32, height: u32, rgb: &[u8]) -> io::Result<()> {
    if rgb.len() != width as usize * height as usize * 3 {
        return Err(io::Error::other(format!(
            "{}: image buffer of {} bytes does not match {width}×{height} RGB",
            path.display(),
            rgb.len()
        )));
    }
    write_atomic(path, |w| {
        image::codecs::png::PngEncoder::new(w)
            .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
            .map_err(to_io)
    })
}

/// Writes a linear RGB float image (row-major, top row first) as 32-bit float OpenEXR.
pub fn write_exr_rgb32f(path: &Path, width: u32, height: u32, rgb: &[[f32; 3]]) -> io::Result<()> {
    if rgb.len() != width as usize * height as usize {
        return Err(io::Error::other(format!(
            "{}: image buffer of {} pixels does not match {width}×{height}",
            path.display(),
            rgb.len()
        )));
    }
    use exr::prelude::{Encoding, Image, Layer, LayerAttributes, SpecificChannels, WritableImage};
    let w = width as usize;
    // ZIP over 16 scan lines, blocks in increasing order: lossless, small, deterministic.
    let layer = Layer::new(
        (w, height as usize),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        SpecificChannels::rgb(|p: exr::math::Vec2<usize>| {
            let [r, g, b] = rgb[p.y() * w + p.x()];
            (r, g, b)
        }),
    );
    write_atomic(path, |out| {
        Image::from_layer(layer)
            .write()
            .to_buffered(out)
            .map_err(io::Error::other)
    })
}

/// The passes written beside the picture by [`write_exr_layers`], per pixel, row-major from
/// the top-left like the picture.
#[derive(Clone, Copy, Debug)]
pub struct ExrPasses<'a> {
    /// Camera-space depth (along the view axis), metres; a large value (1e10) for the sky.
    /// Channel `Z`.
    pub z: &'a [f32],
    /// Fraction of the pixel covered by a surface, 0..1 (sky 0). Channel `coverage.A`.
    pub coverage: &'a [f32],
    /// Fraction of the pixel covered by snow, 0..1. Channel `snow.A`.
    pub snow: &'a [f32],
    /// World-space unit normal (zero for the sky). Channels `N.X`, `N.Y`, `N.Z`.
    pub normal: &'a [[f32; 3]],
    /// Object id: 0 sky, 1 ground, `n + 2` scene object `n`. Channel `id.X`, as `float32`
    /// (exact up to 2²⁴; compositors read float channels best).
    pub object_id: &'a [u32],
}

/// The channels of [`write_exr_layers`], in the file's (alphabetical) order.
pub const EXR_LAYER_CHANNELS: [&str; 10] = [
    "B",
    "G",
    "N.X",
    "N.Y",
    "N.Z",
    "R",
    "Z",
    "coverage.A",
    "id.X",
    "snow.A",
];

/// Writes a linear RGB float picture with its compositing passes as one scan-line OpenEXR
/// (single part, all channels `float32`, ZIP over 16 lines, blocks in increasing order, so
/// the same picture gives the same bytes), atomically: `R`, `G`, `B` the picture (not
/// premultiplied: the sky is in it, so there is no `A`); `Z` the depth; `N.X`, `N.Y`, `N.Z`
/// the normal; `coverage.A` and `snow.A` the mattes; `id.X` the object id (see
/// [`ExrPasses`]). Dotted names are layers (Nuke, Blender, Natron read `N` as one
/// three-channel layer; `snow.A` shows in Nuke as `snow.alpha`).
pub fn write_exr_layers(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[[f32; 3]],
    passes: &ExrPasses,
) -> io::Result<()> {
    let n = width as usize * height as usize;
    let lens = [
        ("picture", rgb.len()),
        ("z", passes.z.len()),
        ("coverage", passes.coverage.len()),
        ("snow", passes.snow.len()),
        ("normal", passes.normal.len()),
        ("object_id", passes.object_id.len()),
    ];
    if let Some((what, len)) = lens.iter().find(|(_, len)| *len != n) {
        return Err(io::Error::other(format!(
            "{}: {what} buffer of {len} pixels does not match {width}×{height}",
            path.display()
        )));
    }
    use exr::prelude::{
        AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes, SmallVec,
        WritableImage,
    };
    let channel = |name: &str, v: Vec<f32>| AnyChannel::new(name, FlatSamples::F32(v));
    let rgb_c = |c: usize| rgb.iter().map(|p| p[c]).collect();
    let normal_c = |c: usize| passes.normal.iter().map(|p| p[c]).collect();
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::from_vec(vec![
        channel("R", rgb_c(0)),
        channel("G", rgb_c(1)),
        channel("B", rgb_c(2)),
        channel("Z", passes.z.to_vec()),
        channel("N.X", normal_c(0)),
        channel("N.Y", normal_c(1)),
        channel("N.Z", normal_c(2)),
        channel("coverage.A", passes.coverage.to_vec()),
        channel("snow.A", passes.snow.to_vec()),
        channel("id.X", passes.object_id.iter().map(|&i| i as f32).collect()),
    ]);
    // ZIP over 16 scan lines, blocks in increasing order: lossless, small, deterministic.
    let layer = Layer::new(
        (width as usize, height as usize),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(list),
    );
    write_atomic(path, |out| {
        Image::from_layer(layer)
            .write()
            .to_buffered(out)
            .map_err(io::Error::other)
    })
}

/// Reads a PNG (any bit depth) as 8-bit RGB: `(width, height, bytes)`.
pub fn read_png_rgb8(path: &Path) -> io::Result<(u32, u32, Vec<u8>)> {
    let img = image::open(path).map_err(to_io)?.to_rgb8();
    Ok((img.width(), img.height(), img.into_raw()))
}

/// Shrinks an 8-bit sRGB RGB image (row-major, top row first, `w × h × 3` bytes) to
/// `new_w × new_h` by area averaging: each destination pixel is the mean of the source over
/// its exact footprint (a `w / new_w` by `h / new_h` box, partial source pixels weighted by
/// the part covered), taken in linear light (sRGB decoded, averaged, encoded back with
/// correct rounding), so a fine black-and-white pattern becomes sRGB 188, not 128.
///
/// Meant for downscaling. The same rule is applied along an axis that grows or keeps its
/// size: kept, it is an exact copy; enlarged, each destination pixel takes the source pixel
/// it lies in, or the area-weighted blend of the two it straddles (no interpolation beyond
/// that). Equal sizes return a copy of `src`; an empty destination returns an empty vector.
/// Separable, single-threaded: 1280×720 → 480×270 takes a few milliseconds.
///
/// # Panics
/// If `src.len() != w × h × 3`, or the source is empty and the destination is not.
pub fn resize_rgb8(src: &[u8], w: u32, h: u32, new_w: u32, new_h: u32) -> Vec<u8> {
    let (w, h, nw, nh) = (w as usize, h as usize, new_w as usize, new_h as usize);
    assert_eq!(
        src.len(),
        w * h * 3,
        "resize_rgb8: buffer of {} bytes does not match {w}×{h} RGB",
        src.len()
    );
    if nw == 0 || nh == 0 {
        return Vec::new();
    }
    assert!(
        w > 0 && h > 0,
        "resize_rgb8: cannot resize an empty {w}×{h} image to {nw}×{nh}"
    );
    if (nw, nh) == (w, h) {
        return src.to_vec();
    }
    let to_linear = srgb_to_linear_table();
    let cols = Footprints::new(w, nw);
    let rows = Footprints::new(h, nh);

    // Vertical pass first, on the bytes as they come (decoding fused with the weighting,
    // contiguous and branch-free), then a horizontal pass on the one summed row; the
    // gather-like horizontal work is done only `nh` times.
    let encode = SrgbEncoder::new();
    let mut out = vec![0u8; nw * nh * 3];
    let mut acc = vec![0f32; w * 3];
    for (y, out_row) in out.chunks_exact_mut(nw * 3).enumerate() {
        let (first, weights) = rows.get(y);
        acc.fill(0.0);
        for (i, &wt) in weights.iter().enumerate().filter(|(_, wt)| **wt != 0.0) {
            let row = &src[(first + i) * w * 3..(first + i + 1) * w * 3];
            for (a, &c) in acc.iter_mut().zip(row) {
                *a += wt * to_linear[c as usize];
            }
        }
        for (x, px) in out_row.chunks_exact_mut(3).enumerate() {
            let (first, weights) = cols.get(x);
            let taps = &acc[first * 3..(first + weights.len()) * 3];
            let mut sum = [0f32; 3];
            for (s, &wt) in taps.chunks_exact(3).zip(weights) {
                sum[0] += wt * s[0];
                sum[1] += wt * s[1];
                sum[2] += wt * s[2];
            }
            for (o, v) in px.iter_mut().zip(sum) {
                *o = encode.encode(v);
            }
        }
    }
    out
}

/// For each destination pixel along one axis, the source pixels its footprint covers and
/// their weights (overlap / footprint, summing to 1). Exact: overlaps are computed in units
/// of `1 / dst` source pixels. Every pixel gets the same number of taps (zero weights pad
/// the short ones, the first tap moved back at the far edge) so the inner loops have one
/// length.
struct Footprints {
    /// Per destination pixel, its first source pixel.
    first: Vec<usize>,
    /// `taps` weights per destination pixel.
    weights: Vec<f32>,
    taps: usize,
}

impl Footprints {
    fn new(src: usize, dst: usize) -> Self {
        // Destination pixel d covers [d·src, (d+1)·src) and source pixel i covers
        // [i·dst, (i+1)·dst), both in units of 1/dst source pixels.
        let span = |d: usize| (d * src / dst, ((d + 1) * src - 1) / dst);
        let taps = (0..dst)
            .map(|d| span(d).1 - span(d).0 + 1)
            .max()
            .unwrap_or(1);
        let mut first = Vec::with_capacity(dst);
        let mut weights = vec![0f32; dst * taps];
        for d in 0..dst {
            let (lo, hi) = (d * src, (d + 1) * src);
            let (a, b) = span(d);
            let start = a.min(src - taps);
            for i in a..=b {
                let overlap = hi.min((i + 1) * dst) - lo.max(i * dst);
                weights[d * taps + i - start] = (overlap as f64 / src as f64) as f32;
            }
            first.push(start);
        }
        Footprints {
            first,
            weights,
            taps,
        }
    }

    fn get(&self, d: usize) -> (usize, &[f32]) {
        (
            self.first[d],
            &self.weights[d * self.taps..(d + 1) * self.taps],
        )
    }
}

/// The sRGB curve (IEC 61966-2-1): code value 0..=1 → linear light 0..=1.
fn srgb_decode(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// sRGB code value (0..=255) → linear light (0..=1).
fn srgb_to_linear_table() -> [f32; 256] {
    std::array::from_fn(|k| srgb_decode(k as f64 / 255.0) as f32)
}

/// Linear light → nearest 8-bit sRGB code, exactly: `thresholds[k]` is the linear value
/// halfway (in code space) between codes `k` and `k + 1`, and a value encodes to the number
/// of thresholds it reaches. A table over 4096 equal steps of linear light gives the code at
/// each step's lower end; the steps are narrower than the closest two thresholds
/// (1/4096 < 1/(255·12.92)), so at most one more comparison finishes the count.
struct SrgbEncoder {
    thresholds: [f32; 255],
    coarse: Vec<u8>,
}

impl SrgbEncoder {
    const STEPS: usize = 4096;

    fn new() -> Self {
        let thresholds: [f32; 255] =
            std::array::from_fn(|k| srgb_decode((k as f64 + 0.5) / 255.0) as f32);
        let coarse = (0..=Self::STEPS)
            .map(|i| {
                let l = i as f32 / Self::STEPS as f32;
                thresholds.partition_point(|&t| t <= l) as u8
            })
            .collect();
        SrgbEncoder { thresholds, coarse }
    }

    fn encode(&self, l: f32) -> u8 {
        let l = l.clamp(0.0, 1.0); // NaN stays NaN and encodes as 0 below.
        let mut c = self.coarse[(l * Self::STEPS as f32) as usize];
        if c < 255 && l >= self.thresholds[c as usize] {
            c += 1;
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resize_keeps_a_constant_image_constant() {
        for v in [0u8, 1, 7, 54, 128, 200, 254, 255] {
            let (w, h) = (37u32, 23u32);
            let src = vec![v; (w * h * 3) as usize];
            for (nw, nh) in [(1, 1), (5, 3), (10, 7), (36, 22), (37, 5), (50, 30)] {
                let out = resize_rgb8(&src, w, h, nw, nh);
                assert_eq!(out.len(), (nw * nh * 3) as usize);
                assert!(out.iter().all(|&o| o == v), "{v} → {nw}×{nh}: {out:?}");
            }
        }
    }

    #[test]
    fn resize_averages_in_linear_light() {
        // 2×2 black/white checker → 1×1: linear 0.5, which is sRGB 187.5… → 188, not 128.
        let mut src = Vec::new();
        for v in [0u8, 255, 255, 0] {
            src.extend([v; 3]);
        }
        let out = resize_rgb8(&src, 2, 2, 1, 1);
        assert_eq!(out.len(), 3);
        for c in out {
            assert!((187..=189).contains(&c), "{c}");
        }
        assert_eq!(resize_rgb8(&src, 2, 2, 1, 1), vec![188; 3]);
    }

    #[test]
    fn resize_footprints_are_exact() {
        // 3 → 2: each destination pixel covers 1.5 source pixels.
        let f = Footprints::new(3, 2);
        assert_eq!(f.get(0), (0, &[2.0 / 3.0, 1.0 / 3.0][..]));
        assert_eq!(f.get(1), (1, &[1.0 / 3.0, 2.0 / 3.0][..]));
        // 4 → 3: the middle pixel covers halves of two, the outer ones a whole and a third.
        let f = Footprints::new(4, 3);
        assert_eq!(f.get(0), (0, &[0.75, 0.25][..]));
        assert_eq!(f.get(1), (1, &[0.5, 0.5][..]));
        assert_eq!(f.get(2), (2, &[0.25, 0.75][..]));
        // 5 → 2: taps padded to one length, the last moved back to stay inside.
        let f = Footprints::new(5, 2);
        assert_eq!(f.get(0), (0, &[0.4, 0.4, 0.2][..]));
        assert_eq!(f.get(1), (2, &[0.2, 0.4, 0.4][..]));
        // 5 → 3: 2, 3 and 2 taps; the short ones padded with a zero weight.
        let f = Footprints::new(5, 3);
        assert_eq!(f.get(0), (0, &[0.6, 0.4, 0.0][..]));
        assert_eq!(f.get(1), (1, &[0.2, 0.6, 0.2][..]));
        assert_eq!(f.get(2), (2, &[0.0, 0.4, 0.6][..]));
        for (src, dst) in [(1280, 480), (720, 270), (7, 3), (5, 5), (3, 8)] {
            let f = Footprints::new(src, dst);
            for d in 0..dst {
                let (first, w) = f.get(d);
                assert!(first + w.len() <= src);
                assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-5);
            }
        }
        // Encoding inverts decoding at every code, and matches a plain search everywhere.
        let (lin, enc) = (srgb_to_linear_table(), SrgbEncoder::new());
        for k in 0..=255u8 {
            assert_eq!(enc.encode(lin[k as usize]), k);
        }
        for i in 0..=200_000 {
            let l = i as f32 / 200_000.0;
            let want = enc.thresholds.partition_point(|&t| t <= l) as u8;
            assert_eq!(enc.encode(l), want, "{l}");
        }
        for &t in &enc.thresholds {
            let want = enc.thresholds.partition_point(|&u| u <= t) as u8;
            assert_eq!(enc.encode(t), want);
            assert_eq!(enc.encode(f32::from_bits(t.to_bits() - 1)), want - 1);
        }
        assert_eq!(
            (enc.encode(-1.0), enc.encode(2.0), enc.encode(f32::NAN)),
            (0, 255, 0)
        );
    }

    #[test]
    fn resize_sizes_and_a_preview_of_a_large_frame() {
        let (w, h) = (1280u32, 720u32);
        let src: Vec<u8> = (0..w * h * 3)
            .map(|i| (i.wrapping_mul(2654435761) >> 24) as u8)
            .collect();
        let mut best = f64::INFINITY;
        let mut out = Vec::new();
        for _ in 0..5 {
            let t = std::time::Instant::now();
            out = resize_rgb8(&src, w, h, 480, 270);
            best = best.min(t.elapsed().as_secs_f64());
        }
        eprintln!(
            "resize 1280×720 → 480×270: {:.2} ms (best of 5)",
            best * 1e3
        );
        assert_eq!(out.len(), 480 * 270 * 3);
        assert_eq!(resize_rgb8(&src, w, h, w, h), src);
        assert_eq!(resize_rgb8(&src, w, h, 1, 1).len(), 3);
        assert!(resize_rgb8(&src, w, h, 0, 5).is_empty());
        // Enlarging by an integer factor repeats pixels.
        let small = resize_rgb8(&src, w, h, 4, 3);
        let big = resize_rgb8(&small, 4, 3, 8, 6);
        assert_eq!(big.len(), 8 * 6 * 3);
        for y in 0..6 {
            for x in 0..8 {
                let (b, s) = ((y * 8 + x) * 3, ((y / 2) * 4 + x / 2) * 3);
                assert_eq!(big[b..b + 3], small[s..s + 3]);
            }
        }
    }

    /// The EXR reads back exactly, and writing it twice gives the same bytes (it did not when
    /// the blocks were written in the order the threads finished them).
    #[test]
    fn exr_is_lossless_and_the_same_bytes_every_time() {
        let (w, h) = (97u32, 131u32);
        let rgb: Vec<[f32; 3]> = (0..w * h)
            .map(|i| {
                let x = i as f32 * 0.618;
                [x.sin().abs() * 3.0, (x * 0.3).cos().abs(), 1.0 / (1.0 + x)]
            })
            .collect();
        let dir = std::env::temp_dir().join(format!("snowscape-exr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
        write_exr_rgb32f(&a, w, h, &rgb).unwrap();
        write_exr_rgb32f(&b, w, h, &rgb).unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        let back = image::open(&a).unwrap().into_rgb32f();
        assert_eq!((back.width(), back.height()), (w, h));
        for (p, q) in back.pixels().zip(&rgb) {
            assert_eq!(p.0, *q);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
