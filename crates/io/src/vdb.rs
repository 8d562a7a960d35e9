//! OpenVDB out: float grids as a sparse `.vdb` file that Blender, Houdini and the OpenVDB
//! tools read (no Rust crate writes VDB, so this is our own writer of the format).
//!
//! What it writes: one file with one `FloatGrid` (tree `Tree_float_5_4_3`: root, internal
//! nodes of 32³ and 16³ children, leaves of 8³ voxels) per [`VdbGrid`], in the given order.
//! Only voxels whose value is not zero are stored, as *active* voxels with their exact `f32`
//! value; every other voxel is the background 0 and inactive (so `-0.0` reads back as
//! an inactive `0.0`). There are no tiles: a leaf exists exactly where one of its 8³ voxels
//! is non-zero.
//!
//! What it promises:
//! - Coordinates: grid voxel `(i, j, k)` is OpenVDB index-space voxel `(i, j, k)` (x east,
//!   y up, z south, as in the project), and the transform is a `UniformScaleTranslateMap`
//!   with scale `voxel` and translation `origin + voxel / 2` (computed in `f64` from the
//!   `f32` spec), so the world position OpenVDB gives a voxel's centre is the project's
//!   `GridSpec::center` (`origin + (i + 0.5)·voxel`), in metres.
//! - Metadata per grid: `name`, `class` (`fog volume` for [`VdbClass::FogVolume`], else
//!   `unknown`), `creator` (`snowscape`), `file_voxel_count` (active voxels) and, when any
//!   voxel is active, `file_bbox_min` / `file_bbox_max` (inclusive index bounds of the
//!   active voxels). The file's own metadata is `creator` = `snowscape`.
//! - Format: file format version 224 (what OpenVDB 10 to 12 write, Blender's bundled
//!   library among them; OpenVDB 13 writes 225 and reads 224), library version 10.0,
//!   grid offsets present (so readers can load one grid or only the metadata), full 32-bit
//!   floats (no half floats), per-grid compression "active mask" and zip: inactive values are
//!   not stored, and each leaf's active values are one zlib stream when that is smaller
//!   (zlib is a required part of every OpenVDB build; no Blosc). Little-endian.
//! - Determinism: the same grids give byte-identical files. There is no timestamp, and the
//!   file's UUID (which OpenVDB fills with random bits) is a hash of the content.
//! - The file is written atomically (`crate::atomic::write_atomic`): an error leaves no
//!   partial file under the real name. Every check is made before the first byte is
//!   written.
//!
//! Errors (`io::ErrorKind::InvalidInput`, never a panic): a grid whose dims differ from its
//! spec's, an axis longer than [`MAX_AXIS`] voxels (OpenVDB coordinates are `i32`), a voxel
//! size that is not finite and positive or an origin that is not finite, an empty grid name,
//! one containing the byte `0x1E` (OpenVDB's suffix separator) or one used twice, and a
//! non-finite voxel value (NaN or infinity, which renderers cannot use: the error names
//! the grid and the voxel).
//!
//! Memory: the writer makes one pass over each grid to find its non-empty leaves (keeping
//! 64 bytes of mask per leaf), then compresses each leaf's values in turn and keeps only the
//! compressed bytes until the file is written. A grid is never copied.

use crate::atomic::write_atomic;
use snowscape_core::{Grid3, GridSpec};
use std::collections::HashSet;
use std::io::{self, Write};
use std::path::Path;

/// The longest axis (in voxels) a grid may have: every OpenVDB node holding a voxel must
/// have its 4096-voxel extent inside `i32` coordinates.
pub const MAX_AXIS: usize = (1 << 31) - 4096;

/// The OpenVDB file format version written (that of OpenVDB 10 to 12).
const FILE_VERSION: u32 = 224;
/// The library version recorded in the header (OpenVDB 10.0 writes this file version).
const LIBRARY_VERSION: (u32, u32) = (10, 0);
/// `OPENVDB_MAGIC`, stored as a little-endian 64-bit integer.
const MAGIC: i64 = 0x5644_4220;
/// Per-grid compression flags: `COMPRESS_ZIP | COMPRESS_ACTIVE_MASK`.
const COMPRESSION: u32 = 0x1 | 0x2;
/// Per-node byte `NO_MASK_OR_INACTIVE_VALS`: every inactive value is the background, so
/// only the active values follow.
const NO_MASK_OR_INACTIVE_VALS: u8 = 0;
/// The tree type of a `FloatGrid`.
const TREE_TYPE: &str = "Tree_float_5_4_3";
/// The map type of the transform.
const MAP_TYPE: &str = "UniformScaleTranslateMap";
/// What the `creator` metadata says.
const CREATOR: &str = "snowscape";

/// log2 of the voxels along one axis of a leaf (8), an internal node of leaves (128) and an
/// internal node of those (4096, the root's children).
const LEAF_LOG2: u32 = 3;
const INT1_LOG2: u32 = 7;
const INT2_LOG2: u32 = 12;

/// The OpenVDB grid class written as the grid's `class` metadata.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VdbClass {
    /// `fog volume`: a density in 0..1 with background 0 (the snow's volume fraction).
    /// Blender and Houdini shade it as a volume.
    #[default]
    FogVolume,
    /// `unknown`: any other scalar field (temperature, water content...).
    Unknown,
}

impl VdbClass {
    fn as_str(self) -> &'static str {
        match self {
            VdbClass::FogVolume => "fog volume",
            VdbClass::Unknown => "unknown",
        }
    }
}

/// One float grid to write.
#[derive(Clone, Copy, Debug)]
pub struct VdbGrid<'a> {
    /// The grid's name in the file (e.g. `density`); not empty, unique within a file.
    pub name: &'a str,
    /// The voxel values, C order with z fastest; only non-zero values are stored.
    pub grid: &'a Grid3<f32>,
    /// Where the grid sits in the world; its dims must equal the grid's.
    pub spec: &'a GridSpec,
    /// The grid class recorded in the file.
    pub class: VdbClass,
}

impl<'a> VdbGrid<'a> {
    /// A fog-volume grid (class `fog volume`), the class of the snow's volume fraction.
    pub fn fog(name: &'a str, grid: &'a Grid3<f32>, spec: &'a GridSpec) -> Self {
        Self {
            name,
            grid,
            spec,
            class: VdbClass::FogVolume,
        }
    }
}

/// Writes `grids` to `path` as one OpenVDB file, atomically (see the module documentation
/// for the layout and the promises). All inputs are checked before anything is written.
pub fn write_vdb(path: &Path, grids: &[VdbGrid<'_>]) -> io::Result<()> {
    let plans = plan_all(grids)?;
    write_atomic(path, |w| emit(w, grids, &plans))
}

/// Writes `grids` as one OpenVDB file to any writer (the bytes [`write_vdb`] puts in its
/// file). All inputs are checked before anything is written.
pub fn write_vdb_to<W: Write>(w: &mut W, grids: &[VdbGrid<'_>]) -> io::Result<()> {
    let plans = plan_all(grids)?;
    emit(w, grids, &plans)
}

/// One non-empty leaf: its origin (index coordinates, multiples of 8) and its value mask
/// (bit `x << 6 | y << 3 | z` of the 8³ voxels, as OpenVDB stores it).
struct Leaf {
    origin: [i32; 3],
    mask: [u64; 8],
}

/// Everything about one grid but its values: the bytes before the values, and the leaves.
struct Plan {
    /// From the compression flags to the end of the topology (grid position .. block
    /// position in OpenVDB's terms).
    head: Vec<u8>,
    /// The leaf buffers (block position .. end position): each leaf's value mask, per-node
    /// byte and zipped active values.
    buffers: Vec<u8>,
    /// Hash of the active values and their positions, for the UUID.
    value_hash: Hash128,
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

fn plan_all(grids: &[VdbGrid<'_>]) -> io::Result<Vec<Plan>> {
    let mut names = HashSet::new();
    for g in grids {
        if g.name.is_empty() {
            return Err(invalid("VDB grid name is empty".into()));
        }
        if g.name.contains('\u{1e}') {
            return Err(invalid(format!(
                "VDB grid name {:?} contains the byte 0x1E",
                g.name
            )));
        }
        if !names.insert(g.name) {
            return Err(invalid(format!("VDB grid name {:?} is used twice", g.name)));
        }
    }
    grids.iter().map(plan).collect()
}

/// Checks one grid, finds its leaves and serializes everything up to its values.
fn plan(g: &VdbGrid<'_>) -> io::Result<Plan> {
    let dims = g.grid.dims();
    if dims != g.spec.dims {
        return Err(invalid(format!(
            "VDB grid {:?}: grid dims {:?} differ from its spec's {:?}",
            g.name, dims, g.spec.dims
        )));
    }
    if dims.nx > MAX_AXIS || dims.ny > MAX_AXIS || dims.nz > MAX_AXIS {
        return Err(invalid(format!(
            "VDB grid {:?}: dims {}×{}×{} exceed {MAX_AXIS} voxels on an axis (OpenVDB \
             coordinates are 32-bit)",
            g.name, dims.nx, dims.ny, dims.nz
        )));
    }
    let h = g.spec.voxel;
    if !(h.is_finite() && h > 0.0) {
        return Err(invalid(format!(
            "VDB grid {:?}: voxel size {h} is not finite and positive",
            g.name
        )));
    }
    if !g.spec.origin.is_finite() {
        return Err(invalid(format!(
            "VDB grid {:?}: origin {} is not finite",
            g.name, g.spec.origin
        )));
    }
    let scan = scan(g)?;
    let mut leaves = scan.leaves;
    leaves.sort_unstable_by_key(|l| tree_order_key(l.origin));
    let active: u64 = leaves
        .iter()
        .map(|l| l.mask.iter().map(|w| w.count_ones() as u64).sum::<u64>())
        .sum();
    let buffers = leaf_buffers(g.grid, &leaves);

    let mut head = Vec::new();
    put_u32(&mut head, COMPRESSION);
    grid_metadata(&mut head, g, active, scan.bbox);
    transform(&mut head, g.spec);
    topology(&mut head, &leaves);
    Ok(Plan {
        head,
        buffers,
        value_hash: scan.hash,
    })
}

struct Scan {
    leaves: Vec<Leaf>,
    /// Inclusive index bounds of the active voxels, `None` when there are none.
    bbox: Option<([i32; 3], [i32; 3])>,
    hash: Hash128,
}

/// One pass over the grid in memory order: the value masks of the non-empty leaves, the
/// active bounding box, the content hash; rejects non-finite values.
fn scan(g: &VdbGrid<'_>) -> io::Result<Scan> {
    let dims = g.grid.dims();
    let (nx, ny, nz) = (dims.nx, dims.ny, dims.nz);
    let data = g.grid.as_slice();
    let nbz = nz.div_ceil(8);
    let mut leaves = Vec::new();
    let mut masks = vec![[0u64; 8]; nbz];
    let mut lo = [i32::MAX; 3];
    let mut hi = [i32::MIN; 3];
    let mut hash = Hash128::new();
    for bi in 0..nx.div_ceil(8) {
        for bj in 0..ny.div_ceil(8) {
            masks.iter_mut().for_each(|m| *m = [0; 8]);
            for i in bi * 8..(bi * 8 + 8).min(nx) {
                for j in bj * 8..(bj * 8 + 8).min(ny) {
                    let start = (i * ny + j) * nz;
                    let row = &data[start..start + nz];
                    let mut row_any = false;
                    for (k, &v) in row.iter().enumerate() {
                        if v == 0.0 {
                            continue;
                        }
                        if !v.is_finite() {
                            return Err(invalid(format!(
                                "VDB grid {:?}: voxel ({i}, {j}, {k}) is {v}; only finite \
                                 values can be written",
                                g.name
                            )));
                        }
                        let bit = ((i & 7) << 6) | ((j & 7) << 3) | (k & 7);
                        masks[k >> 3][bit >> 6] |= 1u64 << (bit & 63);
                        hash.add(((start + k) as u64) << 32 | v.to_bits() as u64);
                        lo[2] = lo[2].min(k as i32);
                        hi[2] = hi[2].max(k as i32);
                        row_any = true;
                    }
                    if row_any {
                        lo[0] = lo[0].min(i as i32);
                        hi[0] = hi[0].max(i as i32);
                        lo[1] = lo[1].min(j as i32);
                        hi[1] = hi[1].max(j as i32);
                    }
                }
            }
            for (bk, m) in masks.iter().enumerate() {
                if m.iter().any(|&w| w != 0) {
                    leaves.push(Leaf {
                        origin: [(bi * 8) as i32, (bj * 8) as i32, (bk * 8) as i32],
                        mask: *m,
                    });
                }
            }
        }
    }
    let bbox = (!leaves.is_empty()).then_some((lo, hi));
    Ok(Scan { leaves, bbox, hash })
}

/// The order in which OpenVDB writes leaves: root children by their origin (x, then y,
/// then z), inside each node its children by offset (x slowest, z fastest).
fn tree_order_key(o: [i32; 3]) -> [i32; 9] {
    let [x, y, z] = o;
    [
        x >> INT2_LOG2,
        y >> INT2_LOG2,
        z >> INT2_LOG2,
        x >> INT1_LOG2,
        y >> INT1_LOG2,
        z >> INT1_LOG2,
        x >> LEAF_LOG2,
        y >> LEAF_LOG2,
        z >> LEAF_LOG2,
    ]
}

/// Origin of the node of `2^log2` voxels per axis containing `o`.
fn node_origin(o: [i32; 3], log2: u32) -> [i32; 3] {
    let m = !((1i32 << log2) - 1);
    [o[0] & m, o[1] & m, o[2] & m]
}

/// Offset of the child containing `o` in a node of `2^node_log2` voxels per axis whose
/// children have `2^child_log2` (OpenVDB's `coordToOffset`).
fn child_offset(o: [i32; 3], node_log2: u32, child_log2: u32) -> usize {
    let n = node_log2 - child_log2;
    let local = |c: i32| ((c & ((1 << node_log2) - 1)) >> child_log2) as usize;
    (local(o[0]) << (2 * n)) | (local(o[1]) << n) | local(o[2])
}

/// The tree's topology: buffer count, root (background, no tiles, its children), and
/// depth-first each internal node's masks and (mask-compressed, hence empty) values, and
/// each leaf's value mask.
fn topology(out: &mut Vec<u8>, leaves: &[Leaf]) {
    put_i32(out, 1); // buffer count
    put_f32(out, 0.0); // background
    let groups2 = runs(leaves, |l| node_origin(l.origin, INT2_LOG2));
    put_u32(out, 0); // root tiles
    put_u32(out, groups2.len() as u32); // root children
    for r2 in groups2 {
        let node2 = &leaves[r2];
        for c in node_origin(node2[0].origin, INT2_LOG2) {
            put_i32(out, c);
        }
        let groups1 = runs(node2, |l| node_origin(l.origin, INT1_LOG2));
        let mut child_mask = vec![0u64; 1 << (3 * (INT2_LOG2 - INT1_LOG2)) >> 6];
        for r1 in &groups1 {
            set_bit(
                &mut child_mask,
                child_offset(node2[r1.start].origin, INT2_LOG2, INT1_LOG2),
            );
        }
        internal_node(out, &child_mask);
        for r1 in groups1 {
            let node1 = &node2[r1];
            let mut child_mask = vec![0u64; 1 << (3 * (INT1_LOG2 - LEAF_LOG2)) >> 6];
            for l in node1 {
                set_bit(
                    &mut child_mask,
                    child_offset(l.origin, INT1_LOG2, LEAF_LOG2),
                );
            }
            internal_node(out, &child_mask);
            for l in node1 {
                put_words(out, &l.mask);
            }
        }
    }
}

/// An internal node's own topology: child mask, value mask (no active tiles), then its
/// values mask-compressed: every value is the inactive background, so only the per-node
/// byte is written.
fn internal_node(out: &mut Vec<u8>, child_mask: &[u64]) {
    put_words(out, child_mask);
    out.resize(out.len() + child_mask.len() * 8, 0); // value mask: all off
    out.push(NO_MASK_OR_INACTIVE_VALS);
    zip_to(out, &[]); // no active values
}

fn set_bit(words: &mut [u64], n: usize) {
    words[n >> 6] |= 1u64 << (n & 63);
}

/// Ranges of consecutive leaves with the same key (leaves are in tree order).
fn runs<K: PartialEq>(leaves: &[Leaf], key: impl Fn(&Leaf) -> K) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=leaves.len() {
        if i == leaves.len() || key(&leaves[i]) != key(&leaves[start]) {
            out.push(start..i);
            start = i;
        }
    }
    out
}

/// The grid's metadata, a MetaMap in name order (as OpenVDB's `std::map` writes it).
fn grid_metadata(
    out: &mut Vec<u8>,
    g: &VdbGrid<'_>,
    active: u64,
    bbox: Option<([i32; 3], [i32; 3])>,
) {
    let mut entries: Vec<(&str, &str, Vec<u8>)> = vec![
        ("class", "string", g.class.as_str().as_bytes().to_vec()),
        ("creator", "string", CREATOR.as_bytes().to_vec()),
        (
            "file_voxel_count",
            "int64",
            (active as i64).to_le_bytes().to_vec(),
        ),
        ("name", "string", g.name.as_bytes().to_vec()),
    ];
    if let Some((lo, hi)) = bbox {
        let v = |c: [i32; 3]| c.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        entries.push(("file_bbox_min", "vec3i", v(lo)));
        entries.push(("file_bbox_max", "vec3i", v(hi)));
    }
    entries.sort_by(|a, b| a.0.cmp(b.0));
    put_metamap(out, &entries);
}

fn put_metamap(out: &mut Vec<u8>, entries: &[(&str, &str, Vec<u8>)]) {
    put_u32(out, entries.len() as u32);
    for (name, ty, value) in entries {
        put_str(out, name);
        put_str(out, ty);
        put_u32(out, value.len() as u32);
        out.extend_from_slice(value);
    }
}

/// The transform: index voxel (i, j, k) (centred on the integer point) to world
/// `origin + voxel · (i + ½, j + ½, k + ½)`. A `ScaleTranslateMap` stores translation,
/// scale, voxel size, 1/scale, 1/scale² and 1/(2·scale), each three doubles.
fn transform(out: &mut Vec<u8>, spec: &GridSpec) {
    put_str(out, MAP_TYPE);
    let h = spec.voxel as f64;
    let o = spec.origin.to_array().map(|c| c as f64 + 0.5 * h);
    for c in o {
        put_f64(out, c);
    }
    for v in [h, h, 1.0 / h, 1.0 / (h * h), 0.5 / h] {
        for _ in 0..3 {
            put_f64(out, v);
        }
    }
}

/// Writes the whole file: header, file metadata, grid count, then per grid its descriptor
/// (with absolute offsets), its head and its leaf buffers streamed from the grid.
fn emit<W: Write>(w: &mut W, grids: &[VdbGrid<'_>], plans: &[Plan]) -> io::Result<()> {
    let mut file_meta = Vec::new();
    put_metamap(
        &mut file_meta,
        &[("creator", "string", CREATOR.as_bytes().to_vec())],
    );

    let mut uuid_hash = Hash128::new();
    for (g, p) in grids.iter().zip(plans) {
        uuid_hash.add_bytes(g.name.as_bytes());
        uuid_hash.add_bytes(&p.head);
        uuid_hash.add(p.value_hash.0);
        uuid_hash.add(p.value_hash.1);
    }

    let mut header = Vec::with_capacity(64);
    header.extend_from_slice(&MAGIC.to_le_bytes());
    put_u32(&mut header, FILE_VERSION);
    put_u32(&mut header, LIBRARY_VERSION.0);
    put_u32(&mut header, LIBRARY_VERSION.1);
    header.push(1); // the file has grid offsets
    header.extend_from_slice(uuid_hash.uuid().as_bytes());
    header.extend_from_slice(&file_meta);
    put_i32(&mut header, grids.len() as i32);
    w.write_all(&header)?;

    let mut pos = header.len() as u64;
    for (g, p) in grids.iter().zip(plans) {
        let mut desc = Vec::new();
        put_str(&mut desc, g.name);
        put_str(&mut desc, TREE_TYPE);
        put_str(&mut desc, ""); // not an instance
        let grid_pos = pos + desc.len() as u64 + 24;
        let block_pos = grid_pos + p.head.len() as u64;
        let end_pos = block_pos + p.buffers.len() as u64;
        for v in [grid_pos, block_pos, end_pos] {
            desc.extend_from_slice(&(v as i64).to_le_bytes());
        }
        w.write_all(&desc)?;
        w.write_all(&p.head)?;
        w.write_all(&p.buffers)?;
        pos = end_pos;
    }
    Ok(())
}

/// Each leaf's buffer: value mask, the per-node byte, the active values in offset order as
/// OpenVDB's `zipToStream` writes them (the zlib stream's length then the stream, or minus
/// the raw length then the raw bytes when zlib does not make them smaller).
fn leaf_buffers(grid: &Grid3<f32>, leaves: &[Leaf]) -> Vec<u8> {
    let dims = grid.dims();
    let data = grid.as_slice();
    let mut out = Vec::new();
    let mut buf: Vec<u8> = Vec::with_capacity(4 * 512);
    for l in leaves {
        buf.clear();
        put_words(&mut out, &l.mask);
        out.push(NO_MASK_OR_INACTIVE_VALS);
        let [ox, oy, oz] = l.origin.map(|c| c as usize);
        for (x, word) in l.mask.iter().enumerate() {
            for y in 0..8 {
                let zbits = (word >> (8 * y)) as u8;
                if zbits == 0 {
                    continue;
                }
                let start = ((ox + x) * dims.ny + oy + y) * dims.nz + oz;
                for z in 0..8 {
                    if zbits & (1 << z) != 0 {
                        buf.extend_from_slice(&data[start + z].to_le_bytes());
                    }
                }
            }
        }
        zip_to(&mut out, &buf);
    }
    out
}

/// `bytes` as OpenVDB's `zipToStream` writes them: `Int64` length and the zlib stream when
/// it is smaller, else `Int64` minus the length and the bytes themselves.
fn zip_to(out: &mut Vec<u8>, bytes: &[u8]) {
    let zipped = (!bytes.is_empty())
        .then(|| miniz_oxide::deflate::compress_to_vec_zlib(bytes, 6))
        .filter(|z| z.len() < bytes.len());
    match zipped {
        Some(z) => {
            out.extend_from_slice(&(z.len() as i64).to_le_bytes());
            out.extend_from_slice(&z);
        }
        None => {
            out.extend_from_slice(&(-(bytes.len() as i64)).to_le_bytes());
            out.extend_from_slice(bytes);
        }
    }
}

fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_i32(out: &mut Vec<u8>, v: i32) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_f32(out: &mut Vec<u8>, v: f32) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_f64(out: &mut Vec<u8>, v: f64) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_words(out: &mut Vec<u8>, words: &[u64]) {
    for w in words {
        out.extend_from_slice(&w.to_le_bytes());
    }
}

/// An OpenVDB string: `u32` length, then the bytes.
fn put_str(out: &mut Vec<u8>, s: &str) {
    put_u32(out, s.len() as u32);
    out.extend_from_slice(s.as_bytes());
}

/// A small deterministic 128-bit hash (two multiply-rotate lanes and a final mix), only
/// for the file's UUID: stable across runs and platforms, not cryptographic.
#[derive(Clone, Copy)]
struct Hash128(u64, u64);

impl Hash128 {
    fn new() -> Self {
        Hash128(0x243f_6a88_85a3_08d3, 0x1319_8a2e_0370_7344)
    }

    #[inline]
    fn add(&mut self, v: u64) {
        self.0 = (self.0 ^ v)
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .rotate_left(29);
        self.1 = (self.1.wrapping_add(v) ^ self.0.rotate_left(17))
            .wrapping_mul(0xc2b2_ae3d_27d4_eb4f)
            .rotate_left(31);
    }

    fn add_bytes(&mut self, bytes: &[u8]) {
        self.add(bytes.len() as u64);
        for chunk in bytes.chunks(8) {
            let mut b = [0u8; 8];
            b[..chunk.len()].copy_from_slice(chunk);
            self.add(u64::from_le_bytes(b));
        }
    }

    fn finish(self) -> (u64, u64) {
        let mix = |mut z: u64| {
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        (mix(self.0 ^ self.1.rotate_left(7)), mix(self.1 ^ self.0))
    }

    /// 36 ASCII characters, `XXXXXXXX-XXXX-XXXX-XXXX-XXXXXXXXXXXX` in upper-case hex, the
    /// shape of the UUID OpenVDB writes.
    fn uuid(self) -> String {
        let (a, b) = self.finish();
        let hex = format!("{a:016X}{b:016X}");
        format!(
            "{}-{}-{}-{}-{}",
            &hex[0..8],
            &hex[8..12],
            &hex[12..16],
            &hex[16..20],
            &hex[20..32]
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::Dims;

    #[test]
    fn child_offsets_match_openvdb() {
        // Leaf (x, y, z) inside an internal node of 16³ leaves: x << 8 | y << 4 | z.
        assert_eq!(
            child_offset([8, 16, 24], INT1_LOG2, LEAF_LOG2),
            1 << 8 | 2 << 4 | 3
        );
        // The same coordinate offset by a whole node changes nothing.
        assert_eq!(
            child_offset([128 + 8, 16, 24], INT1_LOG2, LEAF_LOG2),
            1 << 8 | 2 << 4 | 3
        );
        assert_eq!(
            child_offset([128, 0, 256], INT2_LOG2, INT1_LOG2),
            1 << 10 | 2
        );
        assert_eq!(node_origin([4100, 130, 7], INT2_LOG2), [4096, 0, 0]);
        assert_eq!(node_origin([4100, 130, 7], INT1_LOG2), [4096, 128, 0]);
    }

    #[test]
    fn rejects_bad_input_without_panicking() {
        let dims = Dims::new(3, 2, 2);
        let mut grid = Grid3::<f32>::new(dims);
        let spec = GridSpec {
            origin: glam::Vec3::ZERO,
            voxel: 0.1,
            dims,
        };
        let mut sink = Vec::new();
        let ok = [VdbGrid::fog("a", &grid, &spec)];
        assert!(write_vdb_to(&mut sink, &ok).is_ok());
        let twice = [
            VdbGrid::fog("a", &grid, &spec),
            VdbGrid::fog("a", &grid, &spec),
        ];
        assert!(write_vdb_to(&mut Vec::new(), &twice).is_err());
        assert!(write_vdb_to(&mut Vec::new(), &[VdbGrid::fog("", &grid, &spec)]).is_err());
        let other = GridSpec {
            dims: Dims::new(3, 2, 3),
            ..spec
        };
        assert!(write_vdb_to(&mut Vec::new(), &[VdbGrid::fog("a", &grid, &other)]).is_err());
        let flat = GridSpec { voxel: 0.0, ..spec };
        assert!(write_vdb_to(&mut Vec::new(), &[VdbGrid::fog("a", &grid, &flat)]).is_err());
        *grid.get_mut(1, 1, 1) = f32::NAN;
        let e = write_vdb_to(&mut Vec::new(), &[VdbGrid::fog("a", &grid, &spec)]).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains("(1, 1, 1)"), "{e}");
    }

    #[test]
    fn empty_grid_has_an_empty_root() {
        let dims = Dims::new(9, 9, 9);
        let grid = Grid3::<f32>::new(dims);
        let spec = GridSpec {
            origin: glam::Vec3::ZERO,
            voxel: 1.0,
            dims,
        };
        let p = plan(&VdbGrid::fog("e", &grid, &spec)).unwrap();
        assert!(p.buffers.is_empty());
        // The head ends with: buffer count 1, background 0, 0 tiles, 0 children.
        let tail = &p.head[p.head.len() - 16..];
        assert_eq!(tail, &[1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
    }
}
