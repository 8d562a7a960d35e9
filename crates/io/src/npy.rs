//! `.npy` arrays (NumPy format version 1.0), the exchange format of voxel grids.
//!
//! Written files have a version 1.0 header padded with spaces to a multiple of 64 bytes and
//! ending in `\n`, C order, shape `(nx, ny, nz)`: exactly what `numpy.save` writes, so
//! `numpy.load` reads them and a grid round-trips byte for byte. The reader accepts what
//! users are likely to hand us: versions 1.0–3.0, `bool`, `uint8`, `uint16`, `float32`,
//! `float64` in either byte order, C or Fortran order, and converts to the grid type.

use crate::atomic::write_atomic;
use snowscape_core::{Dims, Grid3};
use std::io::{self, Write};
use std::path::Path;
use thiserror::Error;

/// What went wrong reading a `.npy` file.
#[derive(Debug, Error)]
pub enum NpyError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: io::Error,
    },
    /// The file is not a valid `.npy` array of a supported kind.
    #[error("{path}: not a usable .npy array: expected {expected}")]
    Format {
        /// The file.
        path: String,
        /// What was expected.
        expected: String,
    },
}

/// Element types we write.
pub trait NpyElement: Copy {
    /// The NumPy `descr` string, e.g. `"<f4"`.
    const DESCR: &'static str;
    /// Appends the little-endian bytes of `self`.
    fn put(self, out: &mut Vec<u8>);
}

impl NpyElement for u8 {
    const DESCR: &'static str = "|u1";
    fn put(self, out: &mut Vec<u8>) {
        out.push(self);
    }
}

impl NpyElement for u16 {
    const DESCR: &'static str = "<u2";
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

impl NpyElement for f32 {
    const DESCR: &'static str = "<f4";
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

/// The complete header (magic, version, length, dict, padding) for an array.
pub fn header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let shape_txt = match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut dict =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_txt}, }}");
    // numpy leaves room for the first axis to grow to 21 digits ...
    if let Some(first) = shape.first() {
        dict.push_str(&" ".repeat(21usize.saturating_sub(first.to_string().len())));
    }
    // ... then pads with spaces so that magic (6) + version (2) + length (2) + dict + '\n'
    // is a multiple of 64.
    let unpadded = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    dict.push('\n');
    let mut h = Vec::with_capacity(10 + dict.len());
    h.extend_from_slice(b"\x93NUMPY\x01\x00");
    h.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    h.extend_from_slice(dict.as_bytes());
    h
}

/// Writes a grid as a `.npy` array of shape `(nx, ny, nz)`, atomically.
pub fn write_grid<T: NpyElement>(path: &Path, grid: &Grid3<T>) -> io::Result<()> {
    write_atomic(path, |w| {
        w.write_all(&header(T::DESCR, &grid.dims().as_array()))?;
        let mut buf = Vec::with_capacity(1 << 20);
        for chunk in grid.as_slice().chunks(1 << 18) {
            buf.clear();
            for &v in chunk {
                v.put(&mut buf);
            }
            w.write_all(&buf)?;
        }
        Ok(())
    })
}

/// Writes `data` as a little-endian `float32` `.npy` array of `shape` (C order), atomically;
/// for pictures' channels such as a depth buffer of shape `(height, width)`.
pub fn write_array_f32(path: &Path, shape: &[usize], data: &[f32]) -> io::Result<()> {
    if shape.iter().product::<usize>() != data.len() {
        return Err(io::Error::other(format!(
            "{}: {} values do not fill the shape {shape:?}",
            path.display(),
            data.len()
        )));
    }
    write_atomic(path, |w| {
        w.write_all(&header("<f4", shape))?;
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        w.write_all(&bytes)
    })
}

/// A parsed header.
#[derive(Debug, Clone, PartialEq)]
struct Header {
    descr: String,
    fortran: bool,
    shape: Vec<usize>,
    data_offset: usize,
}

fn parse_header(bytes: &[u8], path: &str) -> Result<Header, NpyError> {
    let bad = |e: &str| NpyError::Format {
        path: path.to_string(),
        expected: e.to_string(),
    };
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad(
            "the magic string \\x93NUMPY at the start (is this a .npy file?)",
        ));
    }
    let (len, start): (usize, usize) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        _ => return Err(bad("format version 1, 2 or 3")),
    };
    let dict = bytes
        .get(start..start.saturating_add(len))
        .ok_or_else(|| bad("a complete header"))?;
    let dict = std::str::from_utf8(dict).map_err(|_| bad("a text header"))?;
    let field = |key: &str| -> Option<&str> {
        let at = dict.find(&format!("'{key}'"))? + key.len() + 2;
        let rest = dict[at..].trim_start().strip_prefix(':')?.trim_start();
        Some(rest)
    };
    let descr = field("descr")
        .and_then(|r| r.strip_prefix('\'').and_then(|r| r.split('\'').next()))
        .ok_or_else(|| bad("a 'descr' entry"))?
        .to_string();
    let fortran = field("fortran_order")
        .ok_or_else(|| bad("a 'fortran_order' entry"))?
        .starts_with("True");
    let shape_txt = field("shape")
        .and_then(|r| r.strip_prefix('(').and_then(|r| r.split(')').next()))
        .ok_or_else(|| bad("a 'shape' tuple"))?;
    let shape = shape_txt
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.trim_end_matches('L').parse::<usize>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|_| bad("a shape of non-negative integers"))?;
    Ok(Header {
        descr,
        fortran,
        shape,
        data_offset: start + len,
    })
}

/// Reads a 3-D `.npy` array as `f32` (booleans and integers become their numeric value).
pub fn read_grid_f32(path: &Path) -> Result<Grid3<f32>, NpyError> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| NpyError::Io {
        path: p.clone(),
        source,
    })?;
    read_grid_f32_bytes(&bytes, &p)
}

/// [`read_grid_f32`] of a file's bytes in memory; `name` names it in error messages.
pub fn read_grid_f32_bytes(bytes: &[u8], name: &str) -> Result<Grid3<f32>, NpyError> {
    let p = name;
    let h = parse_header(bytes, p)?;
    let bad = |e: String| NpyError::Format {
        path: p.to_string(),
        expected: e,
    };
    let [nx, ny, nz] = <[usize; 3]>::try_from(h.shape.as_slice()).map_err(|_| {
        bad(format!(
            "a 3-D array (nx, ny, nz), found shape {:?}",
            h.shape
        ))
    })?;
    let dims = Dims::new(nx, ny, nz);
    let n = nx
        .checked_mul(ny)
        .and_then(|v| v.checked_mul(nz))
        .ok_or_else(|| bad("a sane shape".into()))?;
    let data = bytes.get(h.data_offset..).unwrap_or_default();
    let (size, conv): (usize, fn(&[u8]) -> f32) = match h.descr.as_str() {
        "|b1" | "|u1" | "<u1" | ">u1" => (1, |b| b[0] as f32),
        "|i1" => (1, |b| b[0] as i8 as f32),
        "<u2" => (2, |b| u16::from_le_bytes([b[0], b[1]]) as f32),
        ">u2" => (2, |b| u16::from_be_bytes([b[0], b[1]]) as f32),
        "<f4" => (4, |b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        ">f4" => (4, |b| f32::from_be_bytes([b[0], b[1], b[2], b[3]])),
        "<f8" => (8, |b| {
            f64::from_le_bytes(b[..8].try_into().unwrap_or([0; 8])) as f32
        }),
        ">f8" => (8, |b| {
            f64::from_be_bytes(b[..8].try_into().unwrap_or([0; 8])) as f32
        }),
        other => {
            return Err(bad(format!(
                "element type bool, uint8, uint16, float32 or float64, found '{other}'"
            )));
        }
    };
    // Checked before allocating: the shape may announce far more than the file holds.
    let need = n.checked_mul(size).filter(|&b| b <= data.len());
    let Some(need) = need else {
        return Err(bad(format!(
            "{} x {size} bytes of data for shape {:?}, found {}",
            n,
            h.shape,
            data.len()
        )));
    };
    let mut out: Vec<f32> = data[..need].chunks_exact(size).map(conv).collect();
    if h.fortran {
        // Fortran order: x fastest. Reorder to C order (z fastest).
        let src = out.clone();
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    out[dims.index(i, j, k)] = src[(k * ny + j) * nx + i];
                }
            }
        }
    }
    if out.iter().any(|v| !v.is_finite()) {
        return Err(bad("finite values (the array holds NaN or infinity)".into()));
    }
    Grid3::from_vec(dims, out).ok_or_else(|| bad("a consistent shape".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_matches_numpy_byte_for_byte() {
        // What numpy 2.x `np.save` writes for these arrays (captured with
        // `np.lib.format.write_array_header_1_0`): a 128-byte header, length 0x76.
        for (descr, shape, dict) in [
            (
                "|u1",
                [3usize, 4, 5],
                "{'descr': '|u1', 'fortran_order': False, 'shape': (3, 4, 5), }",
            ),
            (
                "<f4",
                [400, 320, 400],
                "{'descr': '<f4', 'fortran_order': False, 'shape': (400, 320, 400), }",
            ),
        ] {
            let mut expected = b"\x93NUMPY\x01\x00\x76\x00".to_vec();
            expected.extend_from_slice(dict.as_bytes());
            expected.resize(127, b' ');
            expected.push(b'\n');
            assert_eq!(header(descr, &shape), expected);
        }
    }

    #[test]
    fn grids_round_trip() {
        let dir = std::env::temp_dir().join(format!("snowscape-npy-{}", std::process::id()));
        let dims = Dims::new(3, 2, 4);
        let g = Grid3::from_vec(dims, (0..24).map(|v| v as f32 * 0.5).collect()).unwrap();
        let p = dir.join("g.npy");
        write_grid(&p, &g).unwrap();
        assert_eq!(read_grid_f32(&p).unwrap(), g);
        let u = g.map(|&v| (v > 3.0) as u8);
        write_grid(&p, &u).unwrap();
        assert_eq!(read_grid_f32(&p).unwrap(), u.map(|&v| v as f32));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn rejects_garbage_without_panicking() {
        let dir = std::env::temp_dir().join(format!("snowscape-npy-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cases: [&[u8]; 5] = [
            b"",
            b"hello world",
            b"\x93NUMPY\x01\x00\xff\x00{'descr'",
            b"\x93NUMPY\x09\x00",
            b"\x93NUMPY\x01\x00\x40\x00{'descr': '<c8', 'fortran_order': False, 'shape': (1, 1, 1), }",
        ];
        for (n, c) in cases.iter().enumerate() {
            let p = dir.join(format!("{n}.npy"));
            std::fs::write(&p, c).unwrap();
            assert!(read_grid_f32(&p).is_err());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
