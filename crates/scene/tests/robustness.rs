//! Scene files on random mutations: the built-in scenes and a scene with mesh and
//! height-field files, bit-flipped, cut, spliced, with numbers such as `1e30`, `-1` and
//! `4294967295` put in, or strung together from the format's own tokens; and the files a
//! scene names, mutated the same way. [`parse`] returns a scene or a clean error (a
//! message, a line inside the text, a report that renders), never a panic. The stable,
//! CI-sized companion of the cargo-fuzz target `fuzz/fuzz_targets/scene.rs` (whose crashes
//! would be kept in `tests/fixtures/fuzz/`; the fuzzer found none, and its corpus is replayed).
//!
//! Deterministic: a fixed seed and no failure-persistence files.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use snowscape_scene::{SceneError, builtins, parse};
use std::path::{Path, PathBuf};

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x5eed_5cee),
        ..Config::default()
    }
}

/// A scene with every kind of table and a mesh object and height-field ground.
const FULL: &str = r#"name = "full"
seed = 7
[domain]
origin = [-0.5, 0.0, -0.5]
size = [1.0, 0.8, 1.0]
voxel = 0.05
[ground]
heightfield = { path = "hill.png", height_scale = 0.2, base = 0.05 }
material = "soil"
[[object]]
name = "rock"
mesh = "rock.obj"
scale = [0.2, 0.2, 0.2]
translate = [0.0, 0.1, 0.0]
[[object]]
name = "block"
[[object.part]]
mesh = { path = "block.ply" }
[[object.part]]
box = { center = [0.2, 0.3, 0.2], size = [0.1, 0.1, 0.1] }
[snowfall]
cloud_temperature = -3.0
ground_temperature = -0.5
depth = 0.08
[sun]
azimuth = 160
elevation = 35
[camera]
position = [0.9, 0.7, 1.1]
look_at = [0.0, 0.2, 0.0]
fov = 40
width = 96
height = 64
"#;

const OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
const PLY: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
                   property float z\nelement face 4\nproperty list uchar int vertex_indices\n\
                   end_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

fn png() -> Vec<u8> {
    let img = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(4, 4, |x, y| {
        image::Luma([(x * 9000 + y * 4000) as u16])
    });
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// Numbers that break code that trusts them.
const NUMBERS: [&str; 12] = [
    "1e30",
    "-1",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "0",
    "-0.0",
    "nan",
    "inf",
    "-inf",
    "1e-45",
    "2147483648",
];

#[derive(Clone, Debug)]
enum Edit {
    Flip(usize, u8),
    Truncate(usize),
    Splice { from: usize, len: usize, to: usize },
    Delete(usize, usize),
    Number(usize, usize),
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let edit = prop_oneof![
        3 => (any::<usize>(), 0u8..8).prop_map(|(p, b)| Edit::Flip(p, b)),
        1 => any::<usize>().prop_map(Edit::Truncate),
        2 => (any::<usize>(), 1usize..80, any::<usize>())
            .prop_map(|(from, len, to)| Edit::Splice { from, len, to }),
        1 => (any::<usize>(), 1usize..20).prop_map(|(p, n)| Edit::Delete(p, n)),
        4 => (any::<usize>(), 0..NUMBERS.len()).prop_map(|(p, n)| Edit::Number(p, n)),
    ];
    prop::collection::vec(edit, 1..6)
}

fn apply(mut b: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        if b.is_empty() {
            break;
        }
        let n = b.len();
        match *e {
            Edit::Flip(p, bit) => b[p % n] ^= 1 << bit,
            Edit::Truncate(p) => b.truncate(p % n),
            Edit::Splice { from, len, to } => {
                let from = from % n;
                let chunk: Vec<u8> = b[from..(from + len).min(n)].to_vec();
                let to = to % n;
                b.splice(to..to, chunk);
            }
            Edit::Delete(p, len) => {
                let p = p % n;
                b.drain(p..(p + len).min(n));
            }
            Edit::Number(p, k) => {
                // Numbers go where numbers are: replace the next number after p.
                let Some(s) = b[p % n..].iter().position(|c| c.is_ascii_digit()) else {
                    continue;
                };
                let s = p % n + s;
                let end = b[s..]
                    .iter()
                    .position(|c| !(c.is_ascii_alphanumeric() || b".-+_".contains(c)))
                    .map_or(n, |e| s + e);
                b.splice(s..end, NUMBERS[k].bytes());
            }
        }
    }
    b
}

/// What `parse` promises on any text.
fn check(text: &str, base: &Path) -> Result<(), TestCaseError> {
    match parse(text, "m.toml", base) {
        Ok(scene) => prop_assert!(!scene.describe().is_empty()),
        Err(e) => check_error(&e, text)?,
    }
    Ok(())
}

fn check_error(e: &SceneError, text: &str) -> Result<(), TestCaseError> {
    let shown = e.to_string();
    prop_assert!(shown.starts_with("m.toml"), "{shown}");
    prop_assert!(!e.message().trim().is_empty(), "{shown}");
    prop_assert!(
        e.line() >= 1 && e.line() <= text.lines().count() + 1,
        "{shown}"
    );
    if let Some(s) = e.span() {
        prop_assert!(s.start <= s.end && s.end <= text.len(), "{shown}: {s:?}");
    }
    let report = format!("{:?}", miette::Report::new(e.clone()));
    prop_assert!(!report.is_empty());
    Ok(())
}

/// The scene texts mutations start from.
fn texts() -> Vec<String> {
    let mut t: Vec<String> = builtins().iter().map(|(_, s)| s.to_string()).collect();
    t.push(FULL.to_string());
    t
}

/// A folder of this test's own under cargo's scratch space.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("scene-robust-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_full_scene_is_valid() {
    let dir = scratch("valid");
    std::fs::write(dir.join("rock.obj"), OBJ).unwrap();
    std::fs::write(dir.join("block.ply"), PLY).unwrap();
    std::fs::write(dir.join("hill.png"), png()).unwrap();
    let s = parse(FULL, "m.toml", &dir).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.objects.len(), 2);
}

proptest! {
    #![proptest_config(config(500))]

    #[test]
    fn mutated_scenes_load_or_fail_cleanly(which in any::<prop::sample::Index>(), e in edits()) {
        let texts = texts();
        let text = &texts[which.index(texts.len())];
        let bytes = apply(text.clone().into_bytes(), &e);
        let text = String::from_utf8_lossy(&bytes);
        // Mesh and height-field paths resolve in a folder that does not exist.
        check(&text, Path::new("/nonexistent/snowscape-robustness"))?;
    }

    #[test]
    fn scenes_of_format_tokens_load_or_fail_cleanly(
        parts in prop::collection::vec((any::<prop::sample::Index>(), any::<prop::sample::Index>()), 1..40)
    ) {
        // Lines of the full scene and numbers, shuffled together.
        let lines: Vec<&str> = FULL.lines().collect();
        let mut text = String::new();
        for (l, n) in parts {
            let line = lines[l.index(lines.len())];
            if n.index(4) == 0 {
                let k = line.find(|c: char| c.is_ascii_digit()).unwrap_or(line.len());
                text += &line[..k];
                text += NUMBERS[n.index(NUMBERS.len())];
                text += "\n";
            } else {
                text += line;
                text += "\n";
            }
        }
        check(&text, Path::new("/nonexistent/snowscape-robustness"))?;
    }
}

proptest! {
    #![proptest_config(config(100))]

    #[test]
    fn mutated_mesh_and_height_files_are_refused_cleanly(
        which in 0..3usize,
        e in edits(),
    ) {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("scene-robust-files");
        std::fs::create_dir_all(&dir).unwrap();
        let mut files = [OBJ.as_bytes().to_vec(), PLY.as_bytes().to_vec(), png()];
        files[which] = apply(files[which].clone(), &e);
        for (name, b) in ["rock.obj", "block.ply", "hill.png"].iter().zip(&files) {
            std::fs::write(dir.join(name), b).unwrap();
        }
        match parse(FULL, "m.toml", &dir) {
            Ok(s) => prop_assert_eq!(s.objects.len(), 2),
            Err(e) => {
                check_error(&e, FULL)?;
                let all = format!("{e} {:?}", miette::Report::new(e.clone()));
                prop_assert!(
                    ["rock.obj", "block.ply", "hill.png"].iter().any(|f| all.contains(f)),
                    "{all}"
                );
            }
        }
    }
}

/// Every scene text of the committed cargo-fuzz corpus (`fuzz/corpus/scene`, about 500
/// inputs that reach distinct code; the fuzzer found no crash in the scene reader) is parsed
/// without a panic and, when refused, with a clean error.
#[test]
fn fuzz_corpus_loads_or_fails_cleanly() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/scene");
    let entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .collect();
    assert!(
        entries.len() > 100,
        "{} inputs in {}",
        entries.len(),
        dir.display()
    );
    for entry in entries {
        let path = entry.unwrap().path();
        let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).to_string();
        if let Err(e) = parse(&text, "m.toml", Path::new("/nonexistent/snowscape-fuzz")) {
            check_error(&e, &text).unwrap_or_else(|f| panic!("{}: {f}", path.display()));
        }
    }
}
