//! The bad-scene corpus through the real binary: `snowscape check FILE` on every file in
//! `tests/bad_scenes/` exits with status 2, names the file's expected line (`:N:`) and
//! message (`# expect:` header) on stderr, and never panics.

use crate::util::{run, text};
use std::path::{Path, PathBuf};

fn corpus() -> Vec<(PathBuf, usize, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("bad_scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/bad_scenes")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let body = std::fs::read_to_string(&p).expect("a corpus file");
            let header = |key: &str| {
                body.lines()
                    .find_map(|l| l.strip_prefix(key))
                    .unwrap_or_else(|| panic!("{}: no `{key}` header", p.display()))
                    .trim()
                    .to_string()
            };
            let line = header("# expect-line:").parse().expect("a line number");
            let expect = header("# expect:");
            (p, line, expect)
        })
        .collect()
}

#[test]
fn every_bad_scene_exits_2_naming_its_line() {
    let files = corpus();
    assert!(files.len() >= 28, "the corpus has {} files", files.len());
    let mut failures = Vec::new();
    for (path, line, expect) in &files {
        let o = run(&["check", path.to_str().expect("a UTF-8 path")]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        let ok = o.status.code() == Some(2)
            && stderr.contains(&format!(":{line}:"))
            && stderr.contains(expect.as_str())
            && !stderr.contains("panicked");
        if !ok {
            failures.push(format!(
                "{} (want line {line}, `{expect}`):\n{}",
                path.display(),
                text(&o)
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} failed:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}
