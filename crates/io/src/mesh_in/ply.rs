//! PLY (Stanford polygon file), ASCII and binary little-/big-endian, read by hand.
//!
//! Reads the `vertex` element's `x y z` (any numeric type) and the `face` element's
//! `vertex_indices` (or `vertex_index`) list, fan-triangulating polygons; every other
//! element and property is parsed and skipped. Counts in the header are never trusted for
//! allocation beyond what the file's size can hold.

use super::ParseError;
use glam::Vec3;
use snowscape_core::TriMesh;

/// Largest header accepted, bytes.
const MAX_HEADER: usize = 1 << 20;

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

/// A property: a scalar, or a list with a count type and an item type.
#[derive(Clone, Debug)]
struct Property {
    name: String,
    count: Option<Scalar>,
    item: Scalar,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

/// Parses a whole PLY file.
pub(crate) fn parse(bytes: &[u8]) -> Result<TriMesh, ParseError> {
    let (encoding, elements, body) = parse_header(bytes)?;
    let mut src: Box<dyn Source> = match encoding {
        Encoding::Ascii => Box::new(AsciiSource::new(body)?),
        Encoding::Little => Box::new(BinarySource {
            data: body,
            pos: 0,
            big: false,
        }),
        Encoding::Big => Box::new(BinarySource {
            data: body,
            pos: 0,
            big: true,
        }),
    };
    let min_record = |e: &Element| -> usize {
        match encoding {
            // At least one character and one separator per value.
            Encoding::Ascii => 2 * e.properties.len().max(1),
            _ => e
                .properties
                .iter()
                .map(|p| p.count.unwrap_or(p.item).size())
                .sum::<usize>()
                .max(1),
        }
    };
    let mut mesh = TriMesh::default();
    let mut seen_vertex = false;
    for e in &elements {
        let cap = e.count.min(body.len() / min_record(e) + 1);
        if e.name == "vertex" && !seen_vertex {
            seen_vertex = true;
            let axis = |n: &str| {
                e.properties
                    .iter()
                    .position(|p| p.name == n && p.count.is_none())
            };
            let (Some(ix), Some(iy), Some(iz)) = (axis("x"), axis("y"), axis("z")) else {
                return Err("expected scalar properties x, y and z on element vertex".into());
            };
            mesh.positions.reserve(cap);
            let mut v = [0.0f64; 3];
            for r in 0..e.count {
                for (pi, p) in e.properties.iter().enumerate() {
                    read_property(&mut *src, p, |x| {
                        if pi == ix {
                            v[0] = x;
                        } else if pi == iy {
                            v[1] = x;
                        } else if pi == iz {
                            v[2] = x;
                        }
                    })
                    .map_err(|m| format!("vertex {r}: {m}"))?;
                }
                mesh.positions
                    .push(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32));
            }
        } else if e.name == "face" {
            let list = e.properties.iter().position(|p| {
                (p.name == "vertex_indices" || p.name == "vertex_index") && p.count.is_some()
            });
            let Some(il) = list else {
                return Err("expected a list property vertex_indices on element face".into());
            };
            mesh.triangles.reserve(cap);
            let mut poly: Vec<f64> = Vec::new();
            for r in 0..e.count {
                for (pi, p) in e.properties.iter().enumerate() {
                    if pi == il {
                        poly.clear();
                    }
                    read_property(&mut *src, p, |x| {
                        if pi == il {
                            poly.push(x)
                        }
                    })
                    .map_err(|m| format!("face {r}: {m}"))?;
                }
                // Fan triangulation of the polygon; fewer than 3 corners is no face.
                let idx: Result<Vec<u32>, String> = poly
                    .iter()
                    .map(|&x| {
                        if x >= 0.0 && x <= u32::MAX as f64 && x.fract() == 0.0 {
                            Ok(x as u32)
                        } else {
                            Err(format!("face {r}: expected a vertex index, found {x}"))
                        }
                    })
                    .collect();
                let idx = idx?;
                for i in 2..idx.len() {
                    mesh.triangles.push([idx[0], idx[i - 1], idx[i]]);
                }
            }
        } else if !e.properties.is_empty() {
            // (An element without properties has records of no bytes: nothing to skip,
            // however large its count.)
            for r in 0..e.count {
                for p in &e.properties {
                    read_property(&mut *src, p, |_| {})
                        .map_err(|m| format!("{} {r}: {m}", e.name))?;
                }
            }
        }
    }
    Ok(mesh)
}

/// Reads one property value (a scalar, or a count and that many items), handing each
/// number to `sink`.
fn read_property(
    src: &mut dyn Source,
    p: &Property,
    mut sink: impl FnMut(f64),
) -> Result<(), String> {
    match p.count {
        None => sink(src.read(p.item)?),
        Some(ct) => {
            let n = src.read(ct)?;
            if !(n >= 0.0 && n.fract() == 0.0 && n <= 1e6) {
                return Err(format!("expected a list length for {}, found {n}", p.name));
            }
            for _ in 0..n as usize {
                sink(src.read(p.item)?);
            }
        }
    }
    Ok(())
}

/// Splits the header from the body and parses it.
fn parse_header(bytes: &[u8]) -> Result<(Encoding, Vec<Element>, &[u8]), ParseError> {
    if !bytes.starts_with(b"ply") {
        return Err("expected the magic word \"ply\" on the first line".into());
    }
    let search = &bytes[..bytes.len().min(MAX_HEADER)];
    let marker = b"end_header";
    let end = search
        .windows(marker.len())
        .position(|w| w == marker)
        .ok_or("expected an \"end_header\" line")?;
    let mut body_start = end + marker.len();
    // The body starts after the end-of-line that closes the header (\n or \r\n).
    if bytes.get(body_start) == Some(&b'\r') {
        body_start += 1;
    }
    if bytes.get(body_start) == Some(&b'\n') {
        body_start += 1;
    }
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| "expected an ASCII header")?;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for (ln, line) in header.lines().enumerate().skip(1) {
        let words: Vec<&str> = line.split_whitespace().collect();
        let at = |msg: &str| {
            format!(
                "header line {}: expected {msg}, found {:?}",
                ln + 1,
                line.trim()
            )
        };
        match words.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                encoding = Some(match words.get(1).copied() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::Little,
                    Some("binary_big_endian") => Encoding::Big,
                    _ => {
                        return Err(
                            at("format ascii|binary_little_endian|binary_big_endian 1.0").into(),
                        );
                    }
                });
            }
            Some("element") => {
                let (Some(name), Some(count), None) = (words.get(1), words.get(2), words.get(3))
                else {
                    return Err(at("element NAME COUNT").into());
                };
                let count = count
                    .parse::<usize>()
                    .map_err(|_| at("element NAME COUNT"))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| at("an element before its properties"))?;
                let prop = match words.as_slice() {
                    ["property", "list", ct, it, name] => {
                        let ct =
                            Scalar::parse(ct).filter(|c| !matches!(c, Scalar::F32 | Scalar::F64));
                        match (ct, Scalar::parse(it)) {
                            (Some(ct), Some(it)) => Property {
                                name: name.to_string(),
                                count: Some(ct),
                                item: it,
                            },
                            _ => return Err(at("property list INTTYPE TYPE NAME").into()),
                        }
                    }
                    ["property", ty, name] => match Scalar::parse(ty) {
                        Some(t) => Property {
                            name: name.to_string(),
                            count: None,
                            item: t,
                        },
                        None => return Err(at("property TYPE NAME with a PLY type").into()),
                    },
                    _ => return Err(at("property TYPE NAME").into()),
                };
                e.properties.push(prop);
            }
            Some(_) => return Err(at("comment, format, element or property").into()),
        }
    }
    let encoding = encoding.ok_or("expected a format line in the header")?;
    Ok((encoding, elements, &bytes[body_start.min(bytes.len())..]))
}

/// A stream of numbers from the body.
trait Source {
    fn read(&mut self, t: Scalar) -> Result<f64, String>;
}

/// Whitespace-separated ASCII numbers.
struct AsciiSource<'a> {
    tokens: std::str::SplitAsciiWhitespace<'a>,
}

impl<'a> AsciiSource<'a> {
    fn new(body: &'a [u8]) -> Result<Self, ParseError> {
        let text =
            std::str::from_utf8(body).map_err(|_| "expected ASCII numbers after the header")?;
        Ok(Self {
            tokens: text.split_ascii_whitespace(),
        })
    }
}

impl Source for AsciiSource<'_> {
    fn read(&mut self, t: Scalar) -> Result<f64, String> {
        let tok = self
            .tokens
            .next()
            .ok_or("expected a number, found the end of the file")?;
        let v: f64 = tok
            .parse()
            .map_err(|_| format!("expected a number, found {tok:?}"))?;
        if !matches!(t, Scalar::F32 | Scalar::F64) && v.fract() != 0.0 {
            return Err(format!("expected an integer, found {tok:?}"));
        }
        Ok(v)
    }
}

/// Packed binary numbers.
struct BinarySource<'a> {
    data: &'a [u8],
    pos: usize,
    big: bool,
}

impl Source for BinarySource<'_> {
    fn read(&mut self, t: Scalar) -> Result<f64, String> {
        let n = t.size();
        let b = self
            .data
            .get(self.pos..self.pos + n)
            .ok_or("expected more binary data, found the end of the file")?;
        self.pos += n;
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(b);
        if self.big {
            a[..n].reverse();
        }
        Ok(match t {
            Scalar::I8 => a[0] as i8 as f64,
            Scalar::U8 => a[0] as f64,
            Scalar::I16 => i16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(a),
        })
    }
}
