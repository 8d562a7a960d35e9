//! Image output: 8-bit sRGB PNG for pictures, linear float EXR on request.
//! Both are written atomically (temporary name, then rename), and both are the same bytes
//! for the same picture: the EXR's scan-line blocks are written in increasing order (the
//! `exr` crate's default order, "unspecified", writes blocks as its threads finish them).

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

/// Reads a PNG (any bit depth) as 8-bit RGB: `(width, height, bytes)`.
pub fn read_png_rgb8(path: &Path) -> io::Result<(u32, u32, Vec<u8>)> {
    let img = image::open(path).map_err(to_io)?.to_rgb8();
    Ok((img.width(), img.height(), img.into_raw()))
}

#[cfg(test)]
mod tests {
    use super::*;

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
