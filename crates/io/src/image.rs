//! Image output: 8-bit sRGB PNG for pictures, linear float EXR on request.
//! Both are written atomically (temporary name, then rename).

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
    let flat: Vec<f32> = rgb.iter().flatten().copied().collect();
    let bytes: Vec<u8> = flat.iter().flat_map(|v| v.to_ne_bytes()).collect();
    write_atomic(path, |w| {
        image::codecs::openexr::OpenExrEncoder::new(w)
            .write_image(&bytes, width, height, image::ExtendedColorType::Rgb32F)
            .map_err(to_io)
    })
}

/// Reads a PNG (any bit depth) as 8-bit RGB: `(width, height, bytes)`.
pub fn read_png_rgb8(path: &Path) -> io::Result<(u32, u32, Vec<u8>)> {
    let img = image::open(path).map_err(to_io)?.to_rgb8();
    Ok((img.width(), img.height(), img.into_raw()))
}
