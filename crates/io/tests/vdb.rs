//! OpenVDB files written by `write_vdb` read back with the OpenVDB library itself
//! (`scripts/check_vdb.py`, Debian's python3-openvdb), and written byte-identically twice.

use glam::Vec3;
use serde_json::Value;
use snowscape_core::{Dims, Grid3, GridSpec};
use snowscape_io::vdb::{VdbClass, VdbGrid, write_vdb};
use std::path::{Path, PathBuf};
use std::process::Command;

const PYTHON: &str = "/usr/bin/python3";

fn temp_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("io-vdb-{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small deterministic integer hash for the sparse pattern.
fn mix(i: usize, j: usize, k: usize) -> u32 {
    let mut h = (i as u32).wrapping_mul(0x9e37_79b1)
        ^ (j as u32).wrapping_mul(0x85eb_ca77)
        ^ (k as u32).wrapping_mul(0xc2b2_ae3d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2c1b_3c6d);
    h ^ (h >> 12)
}

/// A grid with a sparse scatter (about 1 voxel in 23), special values, and a dense block
/// `block` (half-open ranges) of distinct values.
fn pattern(dims: Dims, seed: u32, block: [(usize, usize); 3]) -> Grid3<f32> {
    let mut g = Grid3::<f32>::new(dims);
    for i in 0..dims.nx {
        for j in 0..dims.ny {
            for k in 0..dims.nz {
                let h = mix(i, j, k) ^ seed;
                let inside = (0..3).all(|a| {
                    let c = [i, j, k][a];
                    block[a].0 <= c && c < block[a].1
                });
                let v = if inside {
                    0.25 + (h % 1000) as f32 / 1333.0
                } else if h.is_multiple_of(23) {
                    match (h / 23) % 7 {
                        0 => -0.5 - (h % 100) as f32 / 7.0, // negative
                        1 => 1e-40,                         // subnormal
                        2 => f32::MIN_POSITIVE,
                        3 => 1.0,
                        4 => 3.0e7,
                        _ => (h % 4096) as f32 / 4096.0 + 1e-3,
                    }
                } else if h.is_multiple_of(41) {
                    -0.0 // zero all the same: must be inactive
                } else {
                    0.0
                };
                *g.get_mut(i, j, k) = v;
            }
        }
    }
    g
}

/// The non-zero voxels as `(i, j, k, bits)`, sorted.
fn nonzeros(g: &Grid3<f32>) -> Vec<(i64, i64, i64, u32)> {
    let d = g.dims();
    let mut out = Vec::new();
    for i in 0..d.nx {
        for j in 0..d.ny {
            for k in 0..d.nz {
                let v = *g.get(i, j, k);
                if v != 0.0 {
                    out.push((i as i64, j as i64, k as i64, v.to_bits()));
                }
            }
        }
    }
    out.sort_unstable();
    out
}

/// Whether `/usr/bin/python3` can import the OpenVDB module; `Err` with the reason when not.
fn openvdb_python() -> Result<(), String> {
    let probe = Command::new(PYTHON)
        .args([
            "-c",
            "import importlib.util, sys\n\
             sys.exit(0 if importlib.util.find_spec('pyopenvdb') \
             or importlib.util.find_spec('openvdb') else 3)",
        ])
        .output();
    match probe {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(format!("{PYTHON} not found")),
        Err(e) => panic!("could not run {PYTHON}: {e}"),
        Ok(o) if o.status.code() == Some(3) => Err(format!("{PYTHON} has no pyopenvdb")),
        Ok(o) if o.status.success() => Ok(()),
        Ok(o) => panic!(
            "{PYTHON} module probe failed: {}",
            String::from_utf8_lossy(&o.stderr)
        ),
    }
}

fn check_vdb(path: &Path, points: &[[i64; 3]]) -> Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/check_vdb.py");
    let pts = serde_json::to_string(points).unwrap();
    let mut child = Command::new(PYTHON)
        .arg(&script)
        .arg(path)
        .args(["--active", "--stdin"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        child
            .stdin
            .take()
            .unwrap()
            .write_all(pts.as_bytes())
            .unwrap();
    }
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "check_vdb.py failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn as_i64s(v: &Value) -> Vec<i64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_i64().unwrap())
        .collect()
}

struct Case {
    name: &'static str,
    grid: Grid3<f32>,
    spec: GridSpec,
    class: VdbClass,
}

fn cases() -> Vec<Case> {
    // 139 along x crosses the 128-voxel internal-node boundary; none of the dims is a
    // multiple of 8; the block crosses leaf boundaries on every axis and x = 128.
    let d1 = Dims::new(139, 21, 45);
    let s1 = GridSpec {
        origin: Vec3::new(-1.25, 0.1, 2.0),
        voxel: 0.02,
        dims: d1,
    };
    let d2 = Dims::new(37, 21, 45);
    let s2 = GridSpec {
        origin: Vec3::new(0.5, -2.0, 3.3),
        voxel: 0.05,
        dims: d2,
    };
    // 4100 along x: two root children (x < 4096 and x ≥ 4096).
    let d3 = Dims::new(4100, 3, 2);
    let s3 = GridSpec {
        origin: Vec3::new(10.0, 0.0, -7.5),
        voxel: 0.125,
        dims: d3,
    };
    let mut far = Grid3::<f32>::new(d3);
    *far.get_mut(5, 1, 0) = 0.5;
    *far.get_mut(4095, 2, 1) = 0.75;
    *far.get_mut(4099, 0, 1) = -2.0;
    vec![
        Case {
            name: "density",
            grid: pattern(d1, 0, [(120, 135), (5, 12), (4, 20)]),
            spec: s1,
            class: VdbClass::FogVolume,
        },
        Case {
            name: "melted",
            grid: pattern(d2, 0x5eed, [(3, 17), (0, 21), (30, 45)]),
            spec: s2,
            class: VdbClass::FogVolume,
        },
        Case {
            name: "far",
            grid: far,
            spec: s3,
            class: VdbClass::Unknown,
        },
    ]
}

#[test]
fn grids_read_back_exactly_with_the_openvdb_library() {
    let dir = temp_dir("readback");
    let path = dir.join("snow.vdb");
    let cases = cases();
    let grids: Vec<VdbGrid> = cases
        .iter()
        .map(|c| VdbGrid {
            name: c.name,
            grid: &c.grid,
            spec: &c.spec,
            class: c.class,
        })
        .collect();
    write_vdb(&path, &grids).unwrap();

    if let Err(why) = openvdb_python() {
        println!(
            "SKIPPED vdb read-back: {why}; install Debian's python3-openvdb \
             (apt-get install -y python3-openvdb)"
        );
        return;
    }

    // Probe points: corners, a few inside, one outside each grid, and a negative zero.
    let mut points: Vec<[i64; 3]> = vec![[0, 0, 0], [-1, 3, 2], [1, 1, 1], [7, 8, 9]];
    for c in &cases {
        let d = c.spec.dims;
        let (x, y, z) = (d.nx as i64, d.ny as i64, d.nz as i64);
        points.extend([[x - 1, y - 1, z - 1], [x / 2, y / 3, z - 2], [x, y, z]]);
    }
    let negative_zero = {
        let g = &cases[0].grid;
        let d = g.dims();
        let idx = g
            .as_slice()
            .iter()
            .position(|v| v.to_bits() == (-0.0f32).to_bits())
            .expect("the pattern has a negative zero");
        let (i, j, k) = d.coords(idx);
        [i as i64, j as i64, k as i64]
    };
    points.push(negative_zero);

    let report = check_vdb(&path, &points);
    // The metadata-only read (through the grid offsets) sees every grid.
    let listed = report["metadata_only"].as_array().unwrap();
    assert_eq!(listed.len(), cases.len());
    for l in listed {
        let c = cases.iter().find(|c| l["name"] == c.name).unwrap();
        assert_eq!(
            l["metadata"]["file_voxel_count"].as_u64(),
            Some(nonzeros(&c.grid).len() as u64)
        );
    }
    assert_eq!(report["file_metadata"]["creator"], "snowscape");
    let read = report["grids"].as_array().unwrap();
    assert_eq!(read.len(), cases.len());
    // The library lists a file's grids by name, not in file order.
    let mut names: Vec<&str> = read.iter().map(|r| r["name"].as_str().unwrap()).collect();
    names.sort_unstable();
    let mut want_names: Vec<&str> = cases.iter().map(|c| c.name).collect();
    want_names.sort_unstable();
    assert_eq!(names, want_names);
    for c in &cases {
        let name = c.name;
        let r = read.iter().find(|r| r["name"] == name).unwrap();
        let class = match c.class {
            VdbClass::FogVolume => "fog volume",
            VdbClass::Unknown => "unknown",
        };
        assert_eq!(r["class"], class, "{name}");
        assert_eq!(r["metadata"]["class"], class, "{name}");
        assert_eq!(r["value_type"], "float", "{name}");
        assert_eq!(r["background"].as_f64(), Some(0.0), "{name}");
        assert_eq!(r["save_float_as_half"], false, "{name}");
        assert_eq!(r["transform_type"], "UniformScaleTranslateMap", "{name}");
        let h = c.spec.voxel as f64;
        for s in r["voxel_size"].as_array().unwrap() {
            assert_eq!(s.as_f64(), Some(h), "{name}: voxel size");
        }

        // Every non-zero voxel active with its exact value, nothing else active.
        let want = nonzeros(&c.grid);
        assert!(!want.is_empty());
        assert_eq!(
            r["active_voxel_count"].as_u64(),
            Some(want.len() as u64),
            "{name}"
        );
        assert_eq!(
            r["metadata"]["file_voxel_count"].as_u64(),
            Some(want.len() as u64)
        );
        let mut got: Vec<(i64, i64, i64, u32)> = r["active_voxels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| {
                let a = v
                    .as_array()
                    .unwrap_or_else(|| panic!("{name}: a tile: {v}"));
                (
                    a[0].as_i64().unwrap(),
                    a[1].as_i64().unwrap(),
                    a[2].as_i64().unwrap(),
                    a[4].as_u64().unwrap() as u32,
                )
            })
            .collect();
        got.sort_unstable();
        assert!(
            got == want,
            "{name}: active voxels differ from the non-zero voxels"
        );

        // Active bounding box.
        let lo: Vec<i64> = (0..3)
            .map(|a| want.iter().map(|v| [v.0, v.1, v.2][a]).min().unwrap())
            .collect();
        let hi: Vec<i64> = (0..3)
            .map(|a| want.iter().map(|v| [v.0, v.1, v.2][a]).max().unwrap())
            .collect();
        let bbox = &r["active_bbox"];
        assert_eq!(as_i64s(&bbox[0]), lo, "{name}: bbox min");
        assert_eq!(as_i64s(&bbox[1]), hi, "{name}: bbox max");
        assert_eq!(as_i64s(&r["metadata"]["file_bbox_min"]), lo, "{name}");
        assert_eq!(as_i64s(&r["metadata"]["file_bbox_max"]), hi, "{name}");

        // Probes: world position of each index point is the voxel centre of the spec;
        // values and activity as in our grid (zero outside it).
        let probes = r["probes"].as_array().unwrap();
        assert_eq!(probes.len(), points.len());
        for (p, q) in points.iter().zip(probes) {
            let world = q["world"].as_array().unwrap();
            let o = c.spec.origin.to_array();
            for a in 0..3 {
                let expect = o[a] as f64 + (p[a] as f64 + 0.5) * h;
                let w = world[a].as_f64().unwrap();
                assert!(
                    (w - expect).abs() <= 1e-6,
                    "{name}: voxel {p:?} axis {a}: world {w}, expected {expect}"
                );
            }
            let inside = (0..3).all(|a| p[a] >= 0 && (p[a] as usize) < c.spec.dims.as_array()[a]);
            let v = if inside {
                *c.grid.get(p[0] as usize, p[1] as usize, p[2] as usize)
            } else {
                0.0
            };
            let bits = q["bits"].as_u64().unwrap() as u32;
            assert_eq!(q["active"].as_bool(), Some(v != 0.0), "{name}: {p:?}");
            if v != 0.0 {
                assert_eq!(bits, v.to_bits(), "{name}: value at {p:?}");
            } else {
                assert_eq!(bits, 0, "{name}: zero at {p:?} reads as +0");
            }
        }
    }
}

#[test]
fn same_grids_write_the_same_bytes() {
    let dir = temp_dir("deterministic");
    let cases = cases();
    let grids: Vec<VdbGrid> = cases
        .iter()
        .map(|c| VdbGrid::fog(c.name, &c.grid, &c.spec))
        .collect();
    let (a, b) = (dir.join("a.vdb"), dir.join("b.vdb"));
    write_vdb(&a, &grids).unwrap();
    write_vdb(&b, &grids).unwrap();
    let (ba, bb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(ba == bb, "two writes of the same grids differ");
    // A different value gives a different file, UUID included (header bytes 21..57).
    let mut changed = cases[1].grid.clone();
    *changed.get_mut(0, 0, 0) += 0.5;
    let mut grids2 = grids.clone();
    grids2[1].grid = &changed;
    let c = dir.join("c.vdb");
    write_vdb(&c, &grids2).unwrap();
    let bc = std::fs::read(&c).unwrap();
    assert_ne!(ba[21..57], bc[21..57], "the UUID follows the content");
    assert_eq!(&ba[..8], &[0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0], "magic");
    assert_eq!(u32::from_le_bytes(ba[8..12].try_into().unwrap()), 224);
    assert_eq!(grid_offsets(&ba).last().unwrap().2, ba.len() as u64);
}

/// Each grid's (grid, block, end) positions from the descriptors of a file, checking
/// that each grid starts right after its descriptor and the next descriptor at its end.
fn grid_offsets(b: &[u8]) -> Vec<(u64, u64, u64)> {
    let u32_at = |p: usize| u32::from_le_bytes(b[p..p + 4].try_into().unwrap()) as usize;
    let i64_at = |p: usize| i64::from_le_bytes(b[p..p + 8].try_into().unwrap()) as u64;
    let mut p = 57; // magic, versions, offsets flag, UUID
    let entries = u32_at(p);
    p += 4;
    for _ in 0..entries {
        p += 4 + u32_at(p); // name
        p += 4 + u32_at(p); // type
        p += 4 + u32_at(p); // value
    }
    let count = u32_at(p);
    p += 4;
    let mut out = Vec::new();
    for _ in 0..count {
        for _ in 0..3 {
            p += 4 + u32_at(p); // unique name, grid type, instance parent
        }
        let (g, bl, e) = (i64_at(p), i64_at(p + 8), i64_at(p + 16));
        p += 24;
        assert_eq!(g, p as u64, "grid position");
        assert!(g < bl && bl <= e, "block and end positions");
        out.push((g, bl, e));
        p = e as usize;
    }
    out
}
