//! Height-field images: the ground's shape from a grayscale PNG.
//!
//! The documented format is a 16-bit grayscale PNG; 8-bit grayscale is accepted too. Values
//! are normalised to 0..1 (0 = lowest, 1 = highest; the scene maps them to metres). Row 0 of
//! the image is the north edge (−z), column 0 the west edge (−x), so the picture reads like
//! a map seen from above with north up. Never panics on a corrupt file.

use std::path::{Path, PathBuf};
use thiserror::Error;

/// A decoded height image.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightImage {
    /// Samples along x (columns).
    pub width: usize,
    /// Samples along z (rows).
    pub height: usize,
    /// Heights 0..1, row-major, x fastest: `values[row * width + col]`; row 0 = north (−z).
    pub values: Vec<f32>,
}

/// Why a height-field image could not be read.
#[derive(Debug, Error)]
pub enum HeightFieldError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a decodable PNG.
    #[error("{}: not a valid PNG: {what}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// The decoder's message.
        what: String,
    },
    /// A PNG, but not a grayscale one.
    #[error(
        "{}: expected a 16-bit (or 8-bit) grayscale PNG, found {found}; convert it, e.g. \
         `magick in.png -colorspace gray -depth 16 out.png`",
        path.display()
    )]
    NotGray {
        /// The file.
        path: PathBuf,
        /// The colour type found.
        found: String,
    },
    /// Fewer than 2 × 2 samples.
    #[error("{}: expected at least 2 x 2 pixels, found {width} x {height}", path.display())]
    TooSmall {
        /// The file.
        path: PathBuf,
        /// Width found.
        width: usize,
        /// Height found.
        height: usize,
    },
}

/// Reads a grayscale PNG height field (16-bit, or 8-bit) into values 0..1.
pub fn read_heightfield_png(path: &Path) -> Result<HeightImage, HeightFieldError> {
    let bytes = std::fs::read(path).map_err(|source| HeightFieldError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_heightfield_png_bytes(&bytes, path)
}

/// [`read_heightfield_png`] of a file's bytes in memory; `path` names it in error messages.
pub fn read_heightfield_png_bytes(
    bytes: &[u8],
    path: &Path,
) -> Result<HeightImage, HeightFieldError> {
    let corrupt = |e: ::image::ImageError| HeightFieldError::Corrupt {
        path: path.to_path_buf(),
        what: e.to_string(),
    };
    let img =
        ::image::load_from_memory_with_format(bytes, ::image::ImageFormat::Png).map_err(corrupt)?;
    let (width, height) = (img.width() as usize, img.height() as usize);
    let values: Vec<f32> = match img {
        ::image::DynamicImage::ImageLuma16(b) => b
            .into_raw()
            .into_iter()
            .map(|v| v as f32 / 65535.0)
            .collect(),
        ::image::DynamicImage::ImageLuma8(b) => {
            b.into_raw().into_iter().map(|v| v as f32 / 255.0).collect()
        }
        other => {
            return Err(HeightFieldError::NotGray {
                path: path.to_path_buf(),
                found: format!("{:?}", other.color()),
            });
        }
    };
    if width < 2 || height < 2 {
        return Err(HeightFieldError::TooSmall {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    Ok(HeightImage {
        width,
        height,
        values,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("snowscape-hf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn reads_16_bit_gray_with_north_row_first() {
        let p = temp("h16.png");
        let img = ::image::ImageBuffer::<::image::Luma<u16>, _>::from_fn(3, 2, |x, y| {
            ::image::Luma([(x * 1000 + y * 30000) as u16])
        });
        img.save(&p).unwrap();
        let h = read_heightfield_png(&p).unwrap();
        assert_eq!((h.width, h.height), (3, 2));
        assert_eq!(h.values.len(), 6);
        assert!((h.values[2] - 2000.0 / 65535.0).abs() < 1e-7);
        assert!((h.values[3] - 30000.0 / 65535.0).abs() < 1e-7);
    }

    #[test]
    fn reads_8_bit_gray_and_refuses_rgb_and_garbage() {
        let p = temp("h8.png");
        ::image::ImageBuffer::<::image::Luma<u8>, _>::from_fn(2, 2, |x, _| {
            ::image::Luma([(x * 255) as u8])
        })
        .save(&p)
        .unwrap();
        let h = read_heightfield_png(&p).unwrap();
        assert_eq!(h.values, vec![0.0, 1.0, 0.0, 1.0]);

        let p = temp("rgb.png");
        ::image::RgbImage::new(4, 4).save(&p).unwrap();
        assert!(matches!(
            read_heightfield_png(&p),
            Err(HeightFieldError::NotGray { .. })
        ));

        let good = std::fs::read(temp("h8.png")).unwrap();
        // Cuts inside the image data (losing only the final IEND chunk may still decode).
        for cut in [0, 8, 20, good.len() / 2, good.len() - 13] {
            let p = temp("cut.png");
            std::fs::write(&p, &good[..cut]).unwrap();
            assert!(read_heightfield_png(&p).is_err(), "cut at {cut}");
        }
        let e = read_heightfield_png(&temp("missing.png")).unwrap_err();
        assert!(e.to_string().contains("missing.png"), "{e}");
    }
}
